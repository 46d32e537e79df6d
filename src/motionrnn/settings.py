"""The composed configuration as typed, validated sections: ``parse(cfg)`` once at each entry
point, before any work; unknown keys and values of the wrong type or range fail with a
ConfigError naming the dotted key.

A section is a frozen dataclass whose fields are its keys: adding a key to conf/config.yaml
means adding one line here (``name: type``, with ``positive()`` or ``choice(...)`` where the
value has a range). Values come from conf/ only: the fields have no defaults of their own,
so a key missing from the composed configuration is an error too."""

from __future__ import annotations

import copy
import difflib
import math
import types
import typing
from dataclasses import MISSING, asdict, dataclass, field, fields, is_dataclass, replace
from typing import Any, Literal, Mapping

from motionrnn.data.noise_config import NoiseConfig, noise_mix
from motionrnn.errors import ConfigError

TASKS = ("predictor", "smoother", "smoother_online")
# The smoother's two models: the offline one (`smoother`, what `motionrnn smooth` uses) and the
# causal one for live use (`smoother_online`: the `smoother` settings with `smoother.online` over them).
SMOOTHERS = ("smoother", "smoother_online")
# The noise scales a sweep's `noise_level` multiplies (conf/sweep/noise_levels.yaml).
NOISE_LEVEL_KEYS = ("p", "imprecision_mean", "imprecision_std", "bias_mean", "bias_std")


def positive(minimum: float = 0, strict: bool = True, **kw):
    """A number above ``minimum`` (at or above it when not ``strict``)."""
    return field(metadata={"minimum": minimum, "strict": strict}, **kw)


def probability(**kw):
    """A number in [0, 1]."""
    return field(metadata={"minimum": 0, "strict": False, "maximum": 1}, **kw)


def choice(*allowed, **kw):
    return field(metadata={"choices": tuple(allowed)}, **kw)


@dataclass(frozen=True)
class Model:
    cell: str = choice("lstm", "gru")
    hidden_size: int = positive()
    num_layers: int = positive()


@dataclass(frozen=True)
class Trainer:
    profile: str
    max_steps: int = positive()
    smoother_max_steps: int | None = positive()
    max_minutes: float | None = positive()
    steps_per_epoch: int = positive()
    val_every_n_epochs: int = positive()
    val_stride: int = positive()
    early_stopping_patience: int = positive()
    accelerator: str
    devices: int | str
    strategy: str
    threads: int = positive()
    num_workers: int = positive(strict=False)
    deterministic: bool
    log_every_n_steps: int = positive()
    progress_bar: bool | Literal["auto"]
    progress_every_s: float = positive(strict=False)
    snapshot_every_n_steps: int | None = positive()  # keep a checkpoint every N steps (models/<name>/snapshots/)


@dataclass(frozen=True)
class Optim:
    lr: float = positive()
    lr_decay: float = positive()
    grad_clip: float | None = positive()
    batch_size: int = positive()


@dataclass(frozen=True)
class TeacherForcing:
    start: float = positive(strict=False)
    decay: float = positive()


@dataclass(frozen=True)
class Predictor:
    observed: int = positive()
    predicted: int = positive()
    velocity: bool
    loss_on_observed: bool
    mirror: float = probability()
    teacher_forcing: TeacherForcing


@dataclass(frozen=True)
class Augment:
    mirror: float = probability()
    speed: list
    heading: bool


# The smoother's design (conf/config.yaml, `smoother:`): one line per key.
@dataclass(frozen=True)
class Smoother:
    window: int = positive(minimum=3, strict=False)  # the acceleration loss needs 3 frames
    fusion: Literal["none", "mean", "gate"]  # models.smoother.FUSIONS (kept from importing torch models
    taps: list                               # into every stage's code deps; tests/test_config.py compares)
    base: Literal["none", "kalman_rts", "kalman_forward"]  # models.smoother.BASES
    base_params: list                        # of baselines.kalman.kalman_rts keyword arguments
    features: bool
    loss: Literal["l1", "sign_invariant"]    # models.losses.LOSSES
    position_weight: float = positive(strict=False)
    acceleration_weight: float = positive(strict=False)
    bidirectional: bool
    augment: Augment
    use_masks: bool | Literal["auto"]
    fresh_noise: bool
    training_mix: list  # checked entry by entry by data.noise.noise_mix
    hidden_size: int | None = positive(default=None)  # this model's, over model.hidden_size (null: that one)
    # The causal model's settings over these (the smoother_online task); checked as a whole by
    # Settings.smoother_for.
    online: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Pipeline:
    predictor: bool  # false: the predictor's stages write "skipped" reports (setup=own_data)


@dataclass(frozen=True)
class Tuning:
    max_frames: int = positive()
    grid: Literal["full", "small"]  # evaluation.smoothing.GRIDS


@dataclass(frozen=True)
class Evaluation:
    classical: bool
    tuning: Tuning
    realistic_noise: NoiseConfig
    predictors: list
    compare_with: list


@dataclass(frozen=True)
class Paths:
    raw: str
    ingested: str
    resampled: str
    splits: str
    noisy: str
    models: str
    reports: str
    paper_table3: str
    test_root: str | None = None  # the dataset's test_root, when set (conf/config.yaml derives it)


@dataclass(frozen=True)
class Resample:
    fps: float = positive()
    min_frames: int = positive()


@dataclass(frozen=True)
class MLflow:
    tracking_uri: str
    artifact_location: str
    sweep_experiment: str


@dataclass(frozen=True)
class Ablation:
    trainer: str
    n_jobs: int = positive()


@dataclass(frozen=True)
class Experiment:
    name: str


@dataclass(frozen=True)
class Settings:
    seed: int
    paths: Paths
    resample: Resample
    model: Model
    trainer: Trainer
    optim: Optim
    predictor: Predictor
    smoother: Smoother
    noise: NoiseConfig
    pipeline: Pipeline
    evaluation: Evaluation
    mlflow: MLflow
    ablation: Ablation
    dataset: dict            # dataset sections stay mappings: each reader checks its own keys
    prediction_dataset: dict
    extra_datasets: dict | None = None
    # The experiment app's keys (conf/experiment.yaml, conf/sweep/).
    task: str | None = choice(*TASKS, None, default=None)
    experiment: Experiment | None = None
    noise_level: float | None = positive(strict=False, default=None)
    # The validated mapping (noise scaled by noise_level), for modules that still read dicts.
    raw: dict = field(default_factory=dict, metadata={"internal": True})

    def smoother_for(self, task: str) -> Smoother:
        """The settings of one of the smoother's models (SMOOTHERS)."""
        if task == "smoother_online":
            merged = {**asdict(self.smoother), **self.smoother.online, "online": {}}
            return _section(Smoother, merged, "smoother.online")
        return self.smoother


def _type_name(hint) -> str:
    names = {int: "an integer", float: "a number", bool: "true or false", str: "a string",
             list: "a list", dict: "a mapping", type(None): "null"}
    if typing.get_origin(hint) is Literal:
        return " or ".join(repr(a) for a in typing.get_args(hint))
    return names.get(hint, getattr(hint, "__name__", str(hint)))


def _value(hint, value, key: str):
    """``value`` checked (and converted: an int where a float goes) against the type ``hint``."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        for option in options:
            try:
                return _value(option, value, key)
            except ConfigError:
                pass
        wanted = " or ".join(_type_name(o) for o in options if o is not type(None))
        raise ConfigError(key, f"must be {wanted}, got {value!r}")
    if origin is Literal:
        if value not in typing.get_args(hint):
            raise ConfigError(key, f"must be {_type_name(hint)}, got {value!r}")
        return value
    if hint is NoiseConfig:
        if not isinstance(value, Mapping):
            raise ConfigError(key, f"must be a mapping, got {value!r}")
        return NoiseConfig.from_dict(value, prefix=key)
    if is_dataclass(hint):
        return _section(hint, value, key)
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    ok = isinstance(value, origin or hint) and not (hint in (int, float) and isinstance(value, bool))
    if not ok or (hint is float and not math.isfinite(value)):
        raise ConfigError(key, f"must be {_type_name(hint)}, got {value!r}")
    return value


def _check_range(spec, value, key: str) -> None:
    if "choices" in spec.metadata and value not in spec.metadata["choices"]:
        raise ConfigError(key, f"must be one of {list(spec.metadata['choices'])}, got {value!r}")
    if "minimum" in spec.metadata and value is not None and isinstance(value, (int, float)):
        low, strict = spec.metadata["minimum"], spec.metadata["strict"]
        if value < low or (strict and value == low):
            kind = "integer" if isinstance(value, int) else "number"
            bound = f"a positive {kind}" if strict and low == 0 else f"above {low}" if strict else f"at least {low}"
            raise ConfigError(key, f"must be {bound}, got {value!r}")
    if "maximum" in spec.metadata and isinstance(value, (int, float)) and value > spec.metadata["maximum"]:
        raise ConfigError(key, f"must be at most {spec.metadata['maximum']}, got {value!r}")


def _section(cls, data, prefix: str):
    if not isinstance(data, Mapping):
        raise ConfigError(prefix or "(top level)", f"must be a mapping, got {data!r}")
    specs = {f.name: f for f in fields(cls) if not f.metadata.get("internal")}
    for key in data:
        if key not in specs:
            close = difflib.get_close_matches(str(key), specs, n=1)
            hint = f" (did you mean {close[0]}?)" if close else f"; known: {sorted(specs)}"
            raise ConfigError(f"{prefix}.{key}" if prefix else str(key), f"unknown key{hint}")
    hints = typing.get_type_hints(cls)
    values = {}
    for name, spec in specs.items():
        key = f"{prefix}.{name}" if prefix else name
        if name not in data:
            if spec.default is MISSING:
                raise ConfigError(key, "missing")
            continue
        values[name] = _value(hints[name], data[name], key)
        _check_range(spec, values[name], key)
    return cls(**values)


def scale_noise(cfg: dict) -> dict:
    """``cfg`` with the configured noise's scales and lost-tracking rate multiplied by
    ``noise_level`` when it is set (the noise_levels sweep), whatever `noise=` composed."""
    level = cfg.get("noise_level")
    if level is None or not isinstance(cfg.get("noise"), Mapping):
        return cfg
    if isinstance(level, bool) or not isinstance(level, (int, float)) or level < 0:
        raise ConfigError("noise_level", f"must be a number at least 0, got {level!r}")
    cfg = copy.deepcopy(cfg)
    for key in NOISE_LEVEL_KEYS:
        if isinstance(cfg["noise"].get(key), (int, float)):
            cfg["noise"][key] = cfg["noise"][key] * level
    return cfg


def parse(cfg: Mapping) -> Settings:
    """The composed configuration (conf/ through Hydra, or params.yaml) as Settings."""
    raw = scale_noise(dict(cfg))
    settings = _section(Settings, raw, "")
    # the causal model's settings and the training noise mix, checked now rather than in training
    settings.smoother_for("smoother_online")
    noise_mix(raw["noise"], settings.smoother.training_mix)
    return replace(settings, raw=raw)


def as_dict(section) -> dict[str, Any]:
    """A section as the plain mapping that checkpoints and MLflow params store."""
    return asdict(section)
