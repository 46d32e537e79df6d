"""The noise model's settings (data/noise.py draws the noise): one validated dataclass per noise
model, and the weighted mixes of them that the smoother trains on. Kept apart from the sampling
code so that reading a configuration loads nothing else."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Mapping

import numpy as np

from motionrnn.errors import ConfigError


@dataclass(frozen=True)
class NoiseConfig:
    bias_mean: float = 0.005
    bias_std: float = 0.002
    imprecision_mean: float = 0.005
    imprecision_std: float = 0.002
    lost_mean: float = 1.0
    lost_std: float = 0.01
    p: float = 0.01
    lost_granularity: str = "joint"
    burst_mean_length: float = 1.0
    ar_coefficient: float = 0.0
    dead_view_fraction: float = 0.0
    dead_view_mode: str = "noise"
    dropped_frame_p: float = 0.0
    renormalize: bool = False

    @classmethod
    def from_dict(cls, cfg: Mapping, prefix: str = "noise") -> "NoiseConfig":
        """Validate a config mapping; every problem names its key, before any work is done."""
        known = {f.name: f for f in fields(cls)}
        for key in cfg:
            if key not in known:
                raise ConfigError(f"{prefix}.{key}", f"unknown noise component or parameter; known: {sorted(known)}")
        values = {}
        for key, value in cfg.items():
            default = known[key].default
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise ConfigError(f"{prefix}.{key}", f"must be true or false, got {value!r}")
            elif isinstance(default, float):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                    raise ConfigError(f"{prefix}.{key}", f"must be a number, got {value!r}")
                value = float(value)
            values[key] = value
        config = cls(**values)
        config._check(prefix)
        return config

    def _check(self, prefix: str) -> None:
        def fail(key: str, message: str):
            raise ConfigError(f"{prefix}.{key}", message)

        for key in ("bias_mean", "bias_std", "imprecision_mean", "imprecision_std", "lost_mean", "lost_std"):
            if getattr(self, key) < 0:
                fail(key, f"a standard deviation cannot be negative, got {getattr(self, key)}")
        for key in ("p", "dead_view_fraction", "dropped_frame_p"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                fail(key, f"a probability must lie in [0, 1], got {getattr(self, key)}")
        if self.dropped_frame_p == 1.0:
            fail("dropped_frame_p", "1 would drop every frame of every view")
        if self.lost_granularity not in ("joint", "component"):
            fail("lost_granularity", f"must be 'joint' or 'component', got {self.lost_granularity!r}")
        if self.burst_mean_length < 1:
            fail("burst_mean_length", f"a mean run length is at least 1 frame, got {self.burst_mean_length}")
        if self.burst_mean_length > 1 and self.p * self.burst_mean_length > 1:
            fail("p", f"p = {self.p} with bursts of mean length {self.burst_mean_length} would lose more than every frame")
        if not -1.0 < self.ar_coefficient < 1.0:
            fail("ar_coefficient", f"an AR(1) coefficient must lie in (-1, 1), got {self.ar_coefficient}")
        if self.dead_view_mode not in ("noise", "missing"):
            fail("dead_view_mode", f"must be 'noise' or 'missing', got {self.dead_view_mode!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def masks_frames(self) -> bool:
        """Whether views of this noise can lack frames (dropped frames or a missing view)."""
        return self.dropped_frame_p > 0 or (self.dead_view_fraction > 0 and self.dead_view_mode == "missing")


def noise_mix(base: Mapping, entries: list[Mapping], prefix: str = "smoother.training_mix") -> list[tuple[float, NoiseConfig]]:
    """(weight, NoiseConfig) pairs: each entry is ``base`` with the entry's keys overridden, plus
    its ``weight`` (a positive number; the weights need not sum to 1)."""
    if not entries:
        raise ConfigError(prefix, "needs at least one entry (an empty mapping {weight: 1} is the noise itself)")
    mix = []
    for i, entry in enumerate(entries):
        key = f"{prefix}[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(key, f"must be a mapping of noise parameters and a weight, got {entry!r}")
        overrides = dict(entry)
        weight = overrides.pop("weight", None)
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight > 0 or not np.isfinite(weight):
            raise ConfigError(f"{key}.weight", f"must be a positive number, got {weight!r}")
        mix.append((float(weight), NoiseConfig.from_dict({**base, **overrides}, prefix=key)))
    return mix
