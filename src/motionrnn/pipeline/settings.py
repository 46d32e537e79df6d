"""The composed configuration as typed, validated sections: ``parse(cfg)`` once at each entry
point, before any work; unknown keys and values of the wrong type or range fail with a
ConfigError naming the dotted key.

A section is a frozen dataclass whose fields are its keys: adding a key to conf/config.yaml
means adding one line here (``name: type``, with ``positive()`` or ``choice(...)`` where the
value has a range). Values come from conf/ only: the fields have no defaults of their own,
so a key missing from the composed configuration is an error too."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal, Mapping

from motionrnn.data.dataset_config import DatasetConfig
from motionrnn.data.noise_config import NoiseConfig, noise_mix
from motionrnn.sections import choice, parse_section, positive, probability

TASKS = ("predictor", "smoother", "smoother_online")
# The smoother's two models: the offline one (`smoother`, what `motionrnn smooth` uses) and the
# causal one for live use (`smoother_online`: the `smoother` settings with `smoother.online` over them).
SMOOTHERS = ("smoother", "smoother_online")
# The noise scales a sweep's `noise_level` multiplies (conf/sweep/noise_levels.yaml).
NOISE_LEVEL_KEYS = ("p", "imprecision_mean", "imprecision_std", "bias_mean", "bias_std")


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
    base: Literal["none", "kalman_rts", "kalman_forward", "self_tuning"]  # models.smoother.BASES
    base_params: list                        # of baselines.kalman.kalman_rts keyword arguments (Kalman bases)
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
class Rates:
    fps: list              # the smoother's dataset resampled to each (its own rate among them)
    datasets: list         # other configured datasets, each at its own rate
    max_frames: int = positive()       # test frames per cell (and validation frames), whole motions
    chunk_seconds: float = positive()  # a dataset without a split: its takes cut into chunks


@dataclass(frozen=True)
class Evaluation:
    classical: bool
    tuning: Tuning
    rates: Rates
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
    noise_levels: str | float  # Hydra's sweep syntax: 0.25,0.5,1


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
    noise: NoiseConfig          # scaled by noise_level when that is set
    pipeline: Pipeline
    evaluation: Evaluation
    mlflow: MLflow
    ablation: Ablation
    dataset: DatasetConfig             # the smoother's
    prediction_dataset: DatasetConfig  # the predictor's
    extra_datasets: dict | None = None  # name -> DatasetConfig: ingested and summarised as well
    # The experiment app's keys (conf/experiment.yaml, conf/sweep/).
    task: str | None = choice(*TASKS, None, default=None)
    experiment: Experiment | None = None
    noise_level: float | None = positive(strict=False, default=None)

    def smoother_for(self, task: str) -> Smoother:
        """The settings of one of the smoother's models (SMOOTHERS)."""
        if task == "smoother_online":
            merged = {**asdict(self.smoother), **self.smoother.online, "online": {}}
            return parse_section(Smoother, merged, "smoother.online")
        return self.smoother

    def datasets(self) -> list[DatasetConfig]:
        """Every dataset the pipeline ingests: the predictor's, the smoother's and the extras,
        each once (by name)."""
        unique: dict[str, DatasetConfig] = {}
        for ds in (self.prediction_dataset, self.dataset, *(self.extra_datasets or {}).values()):
            unique.setdefault(ds.name, ds)
        return list(unique.values())


def scaled_noise(noise: NoiseConfig, level: float | None) -> NoiseConfig:
    """``noise`` with its scales and lost-tracking rate multiplied by ``level`` when it is set (the
    noise_levels sweep), whatever `noise=` composed."""
    if level is None:
        return noise
    scaled = {key: getattr(noise, key) * level for key in NOISE_LEVEL_KEYS}
    return NoiseConfig.from_dict({**noise.to_dict(), **scaled}, prefix="noise (scaled by noise_level)")


def parse(cfg: Mapping) -> Settings:
    """The composed configuration (conf/ through Hydra, or params.yaml) as Settings."""
    settings = parse_section(Settings, cfg)
    extras = settings.extra_datasets
    if extras is not None:
        extras = {name: DatasetConfig.from_dict(ds, f"extra_datasets.{name}") for name, ds in extras.items()}
    settings = replace(settings, noise=scaled_noise(settings.noise, settings.noise_level), extra_datasets=extras)
    # the causal model's settings and the training noise mix, checked now rather than in training
    settings.smoother_for("smoother_online")
    noise_mix(settings.noise.to_dict(), settings.smoother.training_mix)
    return settings


def as_dict(section) -> dict[str, Any]:
    """A section as the plain mapping that checkpoints and MLflow params store."""
    return asdict(section)
