"""A dataset's settings (conf/dataset/*.yaml): which files, which joints, how to split them. One
typed section for every format; the keys only one format reads are optional, and ``check``
says which a format needs. Kept apart from the readers so that reading a configuration loads
nothing else."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

from motionrnn.errors import ConfigError
from motionrnn.sections import parse_section, positive

FORMATS = ("h36m_expmap", "bvh", "asfamc")
# The keys a format cannot do without (beyond those every dataset has).
FORMAT_KEYS = {"h36m_expmap": ("subjects", "actions", "subsequences"), "bvh": ("pattern",),
               "asfamc": ("pattern", "skeleton_pattern", "fps")}


@dataclass(frozen=True)
class Split:
    """``by: fraction``: seeded shuffle cut by the train/validation/test fractions; ``by: subject``:
    the validation and test subjects' motions there, the rest in train (data.splits)."""

    by: Literal["fraction", "subject"]
    train: float | None = None
    validation: float | list | None = None   # a fraction, or subjects
    test: float | list | None = None
    seed: int | None = None                  # the split's own seed (else the pipeline's)


@dataclass(frozen=True)
class DatasetConfig:
    name: str
    format: Literal["h36m_expmap", "bvh", "asfamc"]  # FORMATS
    root: str
    joints: str | list           # all | auto | a list of joint names
    split: Split
    unit_mm: float = positive()  # millimetres per length unit of the files
    on_bad_file: Literal["fail", "skip"]
    pattern: str | None = None           # bvh, asfamc: the files in root
    index: str | None = None             # the CMU database listing (descriptions, frame rates)
    skeleton_pattern: str | None = None  # asfamc: the .asf of each .amc, e.g. '{subject}.asf'
    fps: float | None = positive(default=None)   # asfamc: the frame rate where the index has none
    subjects: list | None = None         # h36m_expmap
    actions: list | None = None
    subsequences: list | None = None
    test_root: str | None = None         # a second folder whose motions are the test split
    min_frames: int | None = positive(default=None)  # shortest motion kept, over resample.min_frames
    static_joint_degrees: float | None = positive(default=None)  # joints: auto; else ingest's default

    @classmethod
    def from_dict(cls, cfg, prefix: str = "dataset") -> "DatasetConfig":
        if isinstance(cfg, dict) and cfg.get("unit_mm") == "auto":
            cfg = {**cfg, "unit_mm": _told_unit(cfg, prefix)}
        dataset = parse_section(cls, cfg, prefix)
        dataset.check(prefix)
        return dataset

    def check(self, prefix: str) -> None:
        for key in FORMAT_KEYS[self.format]:
            if getattr(self, key) is None:
                raise ConfigError(f"{prefix}.{key}", f"format {self.format} needs it")
        if isinstance(self.joints, str) and self.joints not in ("all", "auto"):
            raise ConfigError(f"{prefix}.joints", f"must be all, auto or a list of joint names, got {self.joints!r}")


def _told_unit(cfg: dict, prefix: str) -> float:
    """``unit_mm: auto``: the millimetres per unit that the folder's skeleton tells (motionrnn.units);
    the composer writes the number into params.yaml."""
    from motionrnn.errors import UserError

    if cfg.get("format") != "bvh" or not cfg.get("root") or not cfg.get("pattern"):
        raise ConfigError(f"{prefix}.unit_mm", "auto needs a dataset of format bvh with a root and a pattern")
    try:
        return _folder_unit(str(cfg["root"]), str(cfg["pattern"]))
    except UserError as exc:
        raise ConfigError(f"{prefix}.unit_mm", f"auto: {exc}; give the unit (cm: 10, inches: 25.4, m: 1000)") from None


@functools.lru_cache(maxsize=None)
def _folder_unit(root: str, pattern: str) -> float:
    """One folder's unit, read and said once (the predictor's and the smoother's dataset are often one)."""
    import logging

    from motionrnn.units import folder_unit

    unit = folder_unit(root, pattern)
    logging.getLogger("motionrnn.config").warning(
        "%s: unit_mm %g, %s", root, unit.mm, unit.describe().replace("give the unit", "set dataset.unit_mm"))
    return unit.mm
