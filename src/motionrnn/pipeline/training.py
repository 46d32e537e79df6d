"""Train one task end to end from a composed configuration: data, model, Lightning trainer,
MLflow run, checkpoints and a training report."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import random
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from pytorch_lightning.callbacks import Callback, EarlyStopping, ModelCheckpoint
from pytorch_lightning.loggers import MLFlowLogger

from motionrnn.pipeline.codedeps import import_closure
from motionrnn.data.datamodules import PredictionData, SmoothingData
from motionrnn.data.noise_config import noise_mix
from motionrnn.errors import UserError
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.models.tasks import PredictorTask
from motionrnn.pipeline.settings import SMOOTHERS, Settings, as_dict

log = logging.getLogger(__name__)

REFINERS = ("refiner", "refiner_held_out")  # trained by pipeline/stages/train_refiner.py


def flatten(cfg: dict, prefix: str = "") -> dict[str, object]:
    out = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        out.update(flatten(value, f"{name}.") if isinstance(value, dict) else {name: value})
    return out


def task_config(settings: Settings, task: str) -> dict:
    """The parts of the configuration that determine a task's trained weights."""
    if task in REFINERS:  # the held-out refiner: the same settings, one dataset fewer
        known = {ds.name: ds for ds in settings.datasets()}
        trained_on = [n for n in settings.refiner.datasets if task == "refiner" or n != settings.refiner.held_out]
        return {"seed": settings.seed, "trainer": as_dict(settings.trainer), "refiner": as_dict(settings.refiner),
                "noise": as_dict(settings.noise), "lr_decay": settings.optim.lr_decay,
                "grad_clip": settings.optim.grad_clip,
                "datasets": {n: as_dict(known[n]) for n in trained_on if n in known}}
    parts = {"seed": settings.seed, "model": as_dict(settings.model), "optim": as_dict(settings.optim),
             "trainer": as_dict(settings.trainer)}
    if task == "predictor":
        parts["predictor"] = as_dict(settings.predictor)
        parts["dataset"] = settings.prediction_dataset.name
    else:
        parts["smoother"] = _smoother_dict(settings, task)
        parts["dataset"] = settings.dataset.name
        parts["unit_mm"] = settings.dataset.unit_mm
        parts["noise"] = as_dict(settings.noise)
    return parts


def _smoother_dict(settings: Settings, task: str) -> dict:
    """The settings of one of the smoother's models as the mapping its checkpoint stores."""
    out = as_dict(settings.smoother_for(task))
    out.pop("online")
    return out


def build(settings: Settings, task: str):
    """The (LightningDataModule, LightningModule) pair for a task."""
    paths, optim, trainer, seed = settings.paths, settings.optim, settings.trainer, settings.seed
    model = as_dict(settings.model)
    loading = {"batch_size": optim.batch_size, "steps_per_epoch": trainer.steps_per_epoch,
               "val_stride": trainer.val_stride, "seed": seed, "num_workers": trainer.num_workers}
    if task == "predictor":
        pred, name = settings.predictor, settings.prediction_dataset.name
        data = PredictionData(Path(paths.resampled) / f"{name}.npz", Path(paths.splits) / f"{name}.json",
                              pred.observed, pred.predicted, mirror=pred.mirror, **loading)
        data.setup()
        return data, PredictorTask(data.joints, model, as_dict(pred), as_dict(optim), data.joint_names, data.fps)
    # The tasks keep plain mappings: they are saved in checkpoints, which inference reads back.
    if task not in SMOOTHERS:
        raise UserError(f"unknown task {task!r}")
    smoother = _smoother_dict(settings, task)
    model["hidden_size"] = smoother.pop("hidden_size") or model["hidden_size"]
    mix = noise_mix(settings.noise.to_dict(), smoother["training_mix"]) if smoother["fresh_noise"] else None
    if smoother["use_masks"] == "auto":
        smoother["use_masks"] = any(n.masks_frames for _, n in mix) if mix else settings.noise.masks_frames
    data = SmoothingData(Path(paths.noisy), mix, smoother["window"], augment=smoother["augment"], **loading)
    data.setup()
    skeleton = None
    if data.mean_offsets is not None:  # the pose terms of the loss use the training data's mean skeleton, in metres
        metres = settings.dataset.unit_mm / 1000
        skeleton = {"parents": data.parents, "offsets_m": (np.asarray(data.mean_offsets) * metres).tolist()}
    return data, SmootherTask(data.joints, model, smoother, as_dict(optim), data.joint_names, data.fps, skeleton)


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


# The modules that decide what each task learns (its model and losses, the data served to it);
# a task's fingerprint covers every file they import, so that a code change never continues (or
# keeps) old weights, and a change to one task's model does not restart another's run (the
# predictor's long runs span sessions). training.py itself is left out: it wires the config and
# logs, and changes to its logging must not cost a retraining.
WEIGHT_MODULES = {"predictor": ("motionrnn.models.tasks", "motionrnn.data.datamodules"),
                  **{task: ("motionrnn.models.smoother_task", "motionrnn.data.datamodules") for task in SMOOTHERS},
                  # the refiner's calibration chooses its checkpoint: part of what it is
                  **{task: ("motionrnn.models.refiner_task", "motionrnn.data.refiner_data",
                            "motionrnn.evaluation.refiner_calibration") for task in REFINERS}}
# Trainer keys that change how a run goes, not what it learns.
_NOT_WEIGHTS = ("max_minutes", "threads", "num_workers", "log_every_n_steps", "progress_bar", "progress_every_s",
                "snapshot_every_n_steps")


def weight_code(task: str) -> list[Path]:
    return import_closure(*WEIGHT_MODULES[task])


def _code_digest(task: str) -> str:
    package = Path(__file__).parents[1]
    digest = hashlib.sha256()
    for file in weight_code(task):
        digest.update(file.as_posix().encode() + b"\0" + (package / file).read_bytes())
    return digest.hexdigest()


def _fingerprint(settings: Settings, task: str) -> str:
    parts = task_config(settings, task)
    parts["trainer"] = {k: v for k, v in parts["trainer"].items() if k not in _NOT_WEIGHTS}
    parts["code"] = _code_digest(task)
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:16]


def _loadable(checkpoint: Path) -> bool:
    try:
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
    except Exception as exc:  # truncated, text, random bytes: whatever torch makes of it
        log.warning("%s cannot be read (%s: %s)", checkpoint, type(exc).__name__, str(exc)[:200])
        return False
    return isinstance(state, dict) and "state_dict" in state and "global_step" in state


def _recorded_best(path: Path) -> float | None:
    """The best validation loss that the checkpoint at ``path`` records (its ModelCheckpoint's
    state), or None. Lightning restores it into a resumed run only when the run's folder is the
    one the checkpoint was written in (not in a clone of the work tree)."""
    if not path.is_file():
        return None
    state = torch.load(path, map_location="cpu", weights_only=False).get("callbacks", {})
    scores = [v.get("best_model_score") for k, v in state.items()
              if k.startswith("ModelCheckpoint") and v.get("monitor") == "val_loss"]
    return float(scores[0]) if scores and scores[0] is not None else None


def _resume_checkpoint(out_dir: Path, fingerprint: str) -> str | None:
    """The checkpoint an interrupted run with the same configuration and code resumes from:
    last.ckpt, else (unreadable) best.ckpt, else None: a fresh start in a clean folder, so that no
    checkpoint of another configuration survives."""
    marker = out_dir / "fingerprint.txt"
    if marker.is_file() and marker.read_text().strip() == fingerprint:
        for name in ("last.ckpt", "best.ckpt"):
            if (out_dir / name).is_file():
                if _loadable(out_dir / name):
                    log.info("resuming from %s", out_dir / name)
                    return str(out_dir / name)
                log.warning("not resuming from %s: %s", out_dir / name,
                            "trying best.ckpt" if name == "last.ckpt" else "starting afresh")
    if out_dir.exists():
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True)
    marker.write_text(fingerprint + "\n")
    return None


def run_name(settings: Settings, task: str) -> str:
    """What a run is, at a glance in the MLflow UI, told apart from the others of its task: task,
    profile, cell, dataset and start time, e.g. smoother-cpu-lstm-cmu_iclone-1217-1305."""
    dataset = settings.prediction_dataset if task == "predictor" else settings.dataset
    cell = "tcn" if task in REFINERS else settings.model.cell  # the refiner: temporal convolutions
    return f"{task}-{settings.trainer.profile}-{cell}-{dataset.name}-{time.strftime('%m%d-%H%M')}"


def run_tags(settings: Settings, task: str) -> dict[str, str]:
    """The tags of every training run: commit, task, profile, the process behind it (see
    tracking.close_stale_runs) and, under `dvc exp run`, the experiment's name."""
    from motionrnn.pipeline.tracking import process_tags

    tags = {"git_commit": git_commit(), "task": task, "profile": settings.trainer.profile, **process_tags()}
    if os.environ.get("DVC_EXP_NAME"):
        tags["dvc_experiment"] = os.environ["DVC_EXP_NAME"]
    return tags


def _duration(seconds: float) -> str:
    minutes, s = divmod(int(seconds), 60)
    return f"{minutes // 60}h{minutes % 60:02d}m" if minutes >= 60 else f"{minutes}m{s:02d}s"


class Progress(Callback):
    """Where this attempt started (a resumed run counts only its own steps), and, when
    ``log_lines``, one line on the log about every ``every_s`` seconds: step, losses, elapsed and
    estimated time left (for a log file, where a progress bar would be noise)."""

    def __init__(self, max_steps: int, max_minutes: float | None, every_s: float, log_lines: bool):
        self.max_steps, self.max_s = max_steps, max_minutes * 60 if max_minutes else None
        self.every_s, self.log_lines = every_s, log_lines
        self.start_step: int | None = None
        self._started = self._last = 0.0

    def on_train_start(self, trainer, pl_module):
        self.start_step = trainer.global_step
        self._started = self._last = time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        now = time.perf_counter()
        if not self.log_lines or not trainer.is_global_zero or now - self._last < self.every_s:
            return
        self._last = now
        step, elapsed = trainer.global_step, now - self._started
        left = (self.max_steps - step) * elapsed / max(step - self.start_step, 1)
        if self.max_s is not None:
            left = min(left, max(self.max_s - elapsed, 0.0))
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if k in ("train_loss_step", "val_loss")}
        losses = "  ".join(f"{k.removesuffix('_step')} {v:.5f}" for k, v in sorted(metrics.items()))
        log.info("step %d/%d  %s  elapsed %s  left ~%s", step, self.max_steps, losses, _duration(elapsed),
                 _duration(left))


class RandomState(Callback):
    """What a checkpoint holds beside the weights, the optimiser and Lightning's loops, so that a
    run resumed from it goes on bit for bit as if it had never stopped: the training sampler's
    generator and epoch count (which windows come next), and the global random states that draw
    teacher forcing and dropout (torch's; numpy's and Python's, which no model draws from today,
    so that one that does is covered). Captured when a checkpoint is written, restored when a
    run resumes from one; a checkpoint written before this existed resumes as before."""

    def __init__(self, data: pl.LightningDataModule):
        self.data = data  # its sampler is read when needed: Lightning sets the data up again in fit
        self._restored: dict | None = None

    def state_dict(self) -> dict:
        # numpy's key array as a tensor: Lightning reads checkpoints with torch's weights-only loader
        kind, keys, *rest = np.random.get_state()
        return {"sampler": self.data.train_dataloader().sampler.state_dict(), "torch": torch.get_rng_state(),
                "numpy": [kind, torch.from_numpy(keys.astype(np.int64)), *rest], "python": random.getstate()}

    def load_state_dict(self, state: dict) -> None:
        self._restored = state

    def on_train_start(self, trainer, pl_module) -> None:
        # Applied here, not on loading: between the two, a resumed fit draws from torch's generator
        # once more than an uninterrupted one does between its checkpoint and its next epoch.
        state, self._restored = self._restored, None
        if state is None:
            return
        self.data.train_dataloader().sampler.load_state_dict(state["sampler"])
        torch.set_rng_state(state["torch"])
        kind, keys, *rest = state["numpy"]
        np.random.set_state((kind, keys.numpy().astype(np.uint32), *rest))
        random.setstate(state["python"])


class Clock(Callback):
    """Training wall time over every attempt of a run: the seconds before this attempt travel in
    the checkpoint (a run that spans sessions reports its whole cost)."""

    def __init__(self):
        self.before, self._started = 0.0, None

    def on_train_start(self, trainer, pl_module):
        self._started = time.perf_counter()

    def total_s(self) -> float:
        return self.before + (time.perf_counter() - self._started if self._started is not None else 0.0)

    def state_dict(self) -> dict:
        return {"wall_s": self.total_s()}

    def load_state_dict(self, state: dict) -> None:
        self.before = float(state["wall_s"])


class Snapshots(Callback):
    """The weights every ``every`` steps under ``folder`` (``step<N>.ckpt``, without the optimiser:
    what an evaluation needs) and one line per snapshot in ``folder/snapshots.jsonl`` with its step
    and the training wall time up to it (``clock``: earlier attempts of a resumed run included)."""

    def __init__(self, every: int, folder: Path, clock: Clock):
        self.every, self.folder, self.clock = every, Path(folder), clock

    def on_train_start(self, trainer, pl_module):
        log_file = self.folder / "snapshots.jsonl"
        if log_file.is_file():  # a resumed run: the snapshots after its checkpoint are taken again
            earlier = [json.loads(line) for line in log_file.read_text().splitlines() if line.strip()]
            log_file.write_text("".join(json.dumps(e) + "\n" for e in earlier if e["step"] <= trainer.global_step))

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        step = trainer.global_step
        if step % self.every or not trainer.is_global_zero:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        trainer.save_checkpoint(self.folder / f"step{step}.ckpt", weights_only=True)
        with open(self.folder / "snapshots.jsonl", "a", encoding="utf-8") as f:
            f.write(json.dumps({"step": step, "wall_s": round(self.clock.total_s(), 1),
                                "checkpoint": f"step{step}.ckpt"}) + "\n")


def train(settings: Settings, task: str, out_dir: Path, report_path: Path | None = None,
          run_id: str | None = None, built=None, extra_callbacks=()) -> dict:
    """Train ``task`` ('predictor', 'smoother' or 'smoother_online'); returns (and writes) the training report.
    The run is logged to a new MLflow run in the experiment named after the task, or to the
    existing run ``run_id`` (a sweep job's, created with its tags beforehand). Another task
    (the refiner's: pipeline/refiner_training.py) brings its (data, module) pair as ``built`` and
    its own callbacks."""
    import sys

    from motionrnn.pipeline.tracking import close_stale_runs, experiment_id, open_client

    trainer_cfg = settings.trainer
    pl.seed_everything(settings.seed, workers=True, verbose=False)
    data, module = built or build(settings, task)
    out_dir = Path(out_dir)
    resume = _resume_checkpoint(out_dir, _fingerprint(settings, task))

    client = open_client(settings.mlflow.tracking_uri)  # creates a new SQLite store safely before the logger uses it
    if run_id is None:
        close_stale_runs(client, experiment_id(client, task, settings.mlflow))
    logger = MLFlowLogger(experiment_name=task, tracking_uri=settings.mlflow.tracking_uri,
                          artifact_location=None, run_name=None if run_id else run_name(settings, task),
                          tags=None if run_id else run_tags(settings, task), run_id=run_id)
    logger.log_hyperparams(flatten(task_config(settings, task)))
    checkpoint = ModelCheckpoint(dirpath=out_dir, filename="best", monitor="val_loss", mode="min",
                                 enable_version_counter=False)
    # The newest state at every validation, whether or not it improved: what a resumed run needs.
    latest = ModelCheckpoint(dirpath=out_dir, filename="last", monitor=None, save_top_k=1,
                             every_n_epochs=trainer_cfg.val_every_n_epochs, enable_version_counter=False)
    stopping = EarlyStopping(monitor="val_loss", mode="min", patience=trainer_cfg.early_stopping_patience,
                             check_on_train_epoch_end=False)
    bar = sys.stderr.isatty() if trainer_cfg.progress_bar == "auto" else trainer_cfg.progress_bar
    max_steps = trainer_cfg.max_steps
    if task in SMOOTHERS and trainer_cfg.smoother_max_steps is not None:
        max_steps = trainer_cfg.smoother_max_steps
    if task in REFINERS:
        max_steps = settings.refiner.max_steps
    progress = Progress(max_steps, trainer_cfg.max_minutes, trainer_cfg.progress_every_s, not bar)
    clock = Clock()
    callbacks = [checkpoint, latest, stopping, progress, RandomState(data), clock]
    callbacks += list(extra_callbacks)
    if trainer_cfg.snapshot_every_n_steps:
        callbacks.append(Snapshots(trainer_cfg.snapshot_every_n_steps, out_dir / "snapshots", clock))
    trainer = pl.Trainer(
        max_steps=max_steps, max_epochs=-1,
        max_time={"minutes": trainer_cfg.max_minutes} if trainer_cfg.max_minutes else None,
        accelerator=trainer_cfg.accelerator, devices=trainer_cfg.devices, strategy=trainer_cfg.strategy,
        gradient_clip_val=settings.optim.grad_clip, deterministic=trainer_cfg.deterministic, logger=logger,
        callbacks=callbacks, check_val_every_n_epoch=trainer_cfg.val_every_n_epochs,
        log_every_n_steps=trainer_cfg.log_every_n_steps, num_sanity_val_steps=0,
        enable_progress_bar=bar, enable_model_summary=False,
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
    # This attempt's steps only: a resumed run's earlier steps took earlier time.
    attempt_steps = trainer.global_step - (progress.start_step if progress.start_step is not None else trainer.global_step)
    best = checkpoint.best_model_score
    if best is None:  # an attempt without a validation, or a checkpoint written in another folder
        best = _recorded_best(out_dir / "best.ckpt")
    report = {
        "task": task, "profile": trainer_cfg.profile, "steps": int(trainer.global_step),
        "attempt_steps": int(attempt_steps), "epochs": int(trainer.current_epoch), "wall_s": round(wall, 1),
        "total_wall_s": round(clock.total_s(), 1),
        "frames_per_s": round(attempt_steps * trainer.world_size * frames_per_step / max(wall, 1e-9), 1),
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
