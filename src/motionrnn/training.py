"""Train one task end to end from a composed configuration: data, model, Lightning trainer,
MLflow run, checkpoints and a training report."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
from pytorch_lightning.callbacks import EarlyStopping, ModelCheckpoint
from pytorch_lightning.loggers import MLFlowLogger

from motionrnn.config import get
from motionrnn.data.datamodules import PredictionData, SmoothingData
from motionrnn.data.noise import NoiseConfig, noise_mix
from motionrnn.errors import ConfigError, UserError
from motionrnn.models.losses import LOSSES
from motionrnn.models.smoother import FUSIONS
from motionrnn.models.tasks import PredictorTask, SmootherTask

log = logging.getLogger(__name__)
TASKS = ("predictor", "smoother", "smoother_online")
# The smoother's two models: the offline one (`smoother`, what `motionrnn smooth` uses) and the
# causal one for live use (`smoother_online`: the `smoother` settings with `smoother.online` over them).
SMOOTHERS = ("smoother", "smoother_online")


def smoother_settings(cfg: dict, task: str) -> dict:
    """The settings of one of the smoother's models."""
    settings = {k: v for k, v in get(cfg, "smoother").items() if k != "online"}
    if task == "smoother_online":
        settings.update(get(cfg, "smoother.online"))
    return settings


def flatten(cfg: dict, prefix: str = "") -> dict[str, object]:
    out = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        out.update(flatten(value, f"{name}.") if isinstance(value, dict) else {name: value})
    return out


def task_config(cfg: dict, task: str) -> dict:
    """The parts of the configuration that determine a task's trained weights."""
    if task not in TASKS:
        raise ConfigError("task", f"must be one of {TASKS}, got {task!r}")
    parts = {"seed": get(cfg, "seed"), "model": get(cfg, "model"), "optim": get(cfg, "optim"),
             "trainer": get(cfg, "trainer")}
    if task == "predictor":
        parts["predictor"] = get(cfg, "predictor")
        parts["dataset"] = get(cfg, "prediction_dataset.name")
    else:
        parts["smoother"] = smoother_settings(cfg, task)
        parts["dataset"] = get(cfg, "dataset.name")
        parts["unit_mm"] = float(get(cfg, "dataset").get("unit_mm", 1.0))
        parts["noise"] = get(cfg, "noise")
    return parts


def _check(cfg: dict) -> None:
    model, optim, trainer = get(cfg, "model"), get(cfg, "optim"), get(cfg, "trainer")
    if model["cell"] not in ("lstm", "gru"):
        raise ConfigError("model.cell", f"must be 'lstm' or 'gru', got {model['cell']!r}")
    for key, section in (("model.hidden_size", model["hidden_size"]), ("model.num_layers", model["num_layers"]),
                         ("optim.batch_size", optim["batch_size"]), ("trainer.max_steps", trainer["max_steps"]),
                         ("trainer.steps_per_epoch", trainer["steps_per_epoch"])):
        if not isinstance(section, int) or section < 1:
            raise ConfigError(key, f"must be a positive integer, got {section!r}")
    if not optim["lr"] > 0:
        raise ConfigError("optim.lr", f"must be positive, got {optim['lr']!r}")


def build(cfg: dict, task: str):
    """The (LightningDataModule, LightningModule) pair for a task."""
    _check(cfg)
    paths, optim, trainer, seed = get(cfg, "paths"), get(cfg, "optim"), get(cfg, "trainer"), get(cfg, "seed")
    if task == "predictor":
        pred = get(cfg, "predictor")
        name = get(cfg, "prediction_dataset.name")
        data = PredictionData(Path(paths["resampled"]) / f"{name}.npz", Path(paths["splits"]) / f"{name}.json",
                              pred["observed"], pred["predicted"], optim["batch_size"], trainer["steps_per_epoch"],
                              trainer["val_stride"], seed)
        data.setup()
        return data, PredictorTask(data.joints, get(cfg, "model"), pred, optim, data.joint_names, data.fps)
    noise = NoiseConfig.from_dict(get(cfg, "noise"))
    smoother = smoother_settings(cfg, task)
    for key, allowed in (("fusion", FUSIONS), ("loss", tuple(LOSSES)), ("use_masks", (True, False, "auto"))):
        if smoother[key] not in allowed:
            raise ConfigError(f"smoother.{key}", f"must be one of {list(allowed)}, got {smoother[key]!r}")
    mix = noise_mix(get(cfg, "noise"), smoother["training_mix"]) if smoother["fresh_noise"] else None
    if smoother["use_masks"] == "auto":
        smoother["use_masks"] = any(n.masks_frames for _, n in mix) if mix else noise.masks_frames
    data = SmoothingData(Path(paths["noisy"]), mix, smoother["window"], optim["batch_size"],
                         trainer["steps_per_epoch"], trainer["val_stride"], seed, smoother.get("augment"))
    data.setup()
    skeleton = None
    if data.mean_offsets is not None:
        skeleton = {"parents": data.parents,
                    "offsets_m": (np.asarray(data.mean_offsets) * float(get(cfg, "dataset").get("unit_mm", 1.0)) / 1000).tolist()}
    return data, SmootherTask(data.joints, get(cfg, "model"), smoother, optim, data.joint_names, data.fps, skeleton)


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


# The code that decides what a training run learns (models, geometry, data served to them): a run
# resumes only if it is unchanged, so that a code change never continues (or keeps) old weights.
# training.py itself is left out: it wires the config and logs, and changes to its logging must
# not cost a retraining.
WEIGHT_CODE = ("models", "geometry", "data/windows.py", "data/datamodules.py", "data/noise.py")


def _code_digest() -> str:
    package = Path(__file__).parent
    digest = hashlib.sha256()
    for entry in WEIGHT_CODE:
        path = package / entry
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            digest.update(file.relative_to(package).as_posix().encode() + b"\0" + file.read_bytes())
    return digest.hexdigest()


def _fingerprint(cfg: dict, task: str) -> str:
    parts = task_config(cfg, task)
    parts["trainer"] = {k: v for k, v in parts["trainer"].items() if k not in ("max_minutes", "threads")}
    parts["code"] = _code_digest()
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:16]


def _resume_checkpoint(out_dir: Path, fingerprint: str) -> str | None:
    """last.ckpt of an interrupted run with the same configuration and code, else None (and a
    clean folder, so that no checkpoint of another configuration survives)."""
    marker = out_dir / "fingerprint.txt"
    last = out_dir / "last.ckpt"
    if marker.is_file() and marker.read_text().strip() == fingerprint and last.is_file():
        log.info("resuming from %s", last)
        return str(last)
    if out_dir.exists():
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True)
    marker.write_text(fingerprint + "\n")
    return None


def run_tags(cfg: dict, task: str) -> dict[str, str]:
    """The tags of every training run: commit, task, profile and, under `dvc exp run`, the
    experiment's name."""
    tags = {"git_commit": git_commit(), "task": task, "profile": get(cfg, "trainer.profile")}
    if os.environ.get("DVC_EXP_NAME"):
        tags["dvc_experiment"] = os.environ["DVC_EXP_NAME"]
    return tags


def train(cfg: dict, task: str, out_dir: Path, report_path: Path | None = None, run_id: str | None = None) -> dict:
    """Train ``task`` ('predictor' or 'smoother'); returns (and writes) the training report.
    The run is logged to a new MLflow run in the experiment named after the task, or to the
    existing run ``run_id`` (a sweep job's, created with its tags beforehand)."""
    from motionrnn.tracking import artifact_location, open_client

    trainer_cfg, mlflow_cfg = get(cfg, "trainer"), get(cfg, "mlflow")
    pl.seed_everything(get(cfg, "seed"), workers=True, verbose=False)
    data, module = build(cfg, task)
    out_dir = Path(out_dir)
    resume = _resume_checkpoint(out_dir, _fingerprint(cfg, task))

    open_client(mlflow_cfg["tracking_uri"])  # creates a new SQLite store safely before the logger uses it
    logger = MLFlowLogger(experiment_name=task, tracking_uri=mlflow_cfg["tracking_uri"],
                          artifact_location=artifact_location(mlflow_cfg),
                          tags=None if run_id else run_tags(cfg, task), run_id=run_id)
    logger.log_hyperparams(flatten(task_config(cfg, task)))
    checkpoint = ModelCheckpoint(dirpath=out_dir, filename="best", monitor="val_loss", mode="min",
                                 enable_version_counter=False)
    # The newest state at every validation, whether or not it improved: what a resumed run needs.
    latest = ModelCheckpoint(dirpath=out_dir, filename="last", monitor=None, save_top_k=1,
                             every_n_epochs=trainer_cfg["val_every_n_epochs"], enable_version_counter=False)
    stopping = EarlyStopping(monitor="val_loss", mode="min", patience=trainer_cfg["early_stopping_patience"],
                             check_on_train_epoch_end=False)
    max_minutes = trainer_cfg.get("max_minutes")
    trainer = pl.Trainer(
        max_steps=trainer_cfg["max_steps"], max_epochs=-1,
        max_time={"minutes": max_minutes} if max_minutes else None,
        accelerator=trainer_cfg["accelerator"], devices=trainer_cfg["devices"], strategy=trainer_cfg["strategy"],
        gradient_clip_val=get(cfg, "optim.grad_clip"), deterministic=True, logger=logger,
        callbacks=[checkpoint, latest, stopping], check_val_every_n_epoch=trainer_cfg["val_every_n_epochs"],
        log_every_n_steps=trainer_cfg["log_every_n_steps"], num_sanity_val_steps=0,
        enable_progress_bar=trainer_cfg["progress_bar"], enable_model_summary=False,
    )
    started = time.perf_counter()
    try:
        trainer.fit(module, datamodule=data, ckpt_path=resume)
    except FloatingPointError as exc:
        logger.finalize("failed")
        raise UserError(f"{task}: {exc}; the run is marked failed in MLflow and no checkpoint of it is kept "
                        "beyond the last finite one (try a lower optim.lr)") from None
    wall = time.perf_counter() - started
    frames_per_step = data.batch_size * (data.observed + data.predicted if task == "predictor" else data.window)
    best = checkpoint.best_model_score
    report = {
        "task": task, "profile": trainer_cfg["profile"], "steps": int(trainer.global_step),
        "epochs": int(trainer.current_epoch), "wall_s": round(wall, 1),
        "frames_per_s": round(trainer.global_step * trainer.world_size * frames_per_step / max(wall, 1e-9), 1),
        "best_val_loss": float(best) if best is not None else None,
        "parameters": int(sum(p.numel() for p in module.parameters())),
        "mlflow_run_id": logger.run_id,
    }
    if trainer.is_global_zero:
        logger.log_metrics({"best_val_loss": report["best_val_loss"] or float("nan"), "wall_s": wall})
        if report_path is not None:
            from motionrnn.io.files import atomic_output

            with atomic_output(report_path) as tmp:
                tmp.write_text(json.dumps(report, indent=2) + "\n")
    return report
