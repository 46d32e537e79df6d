"""A dataset's settings (conf/dataset/*.yaml): which files, which joints, how to split them. One
typed section for every format; the keys only one format reads are optional, and ``check``
says which a format needs. Kept apart from the readers so that reading a configuration loads
nothing else."""

from __future__ import annotations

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
        dataset = parse_section(cls, cfg, prefix)
        dataset.check(prefix)
        return dataset

    def check(self, prefix: str) -> None:
        for key in FORMAT_KEYS[self.format]:
            if getattr(self, key) is None:
                raise ConfigError(f"{prefix}.{key}", f"format {self.format} needs it")
        if isinstance(self.joints, str) and self.joints not in ("all", "auto"):
            raise ConfigError(f"{prefix}.joints", f"must be all, auto or a list of joint names, got {self.joints!r}")
