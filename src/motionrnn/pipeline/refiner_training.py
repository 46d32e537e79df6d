"""The refiner's training wiring: its data and module from the configuration, and the validation
callback that calibrates each checkpoint against the base it starts from
(evaluation/refiner_calibration.py: the scale per rate, and the ``val_loss`` that picks the
checkpoint)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from pytorch_lightning.callbacks import Callback

from motionrnn.data.noise_config import noise_mix
from motionrnn.data.refiner_data import RefinerData, Source
from motionrnn.errors import ConfigError
from motionrnn.evaluation.metrics import motion_metrics
from motionrnn.evaluation.refiner_calibration import calibrate
from motionrnn.models.refiner_task import RefinerTask
from motionrnn.pipeline.settings import Settings, as_dict


def refiner_datasets(settings: Settings, held_out: bool = False) -> list[str]:
    """The datasets a refiner trains on: refiner.datasets, less refiner.held_out for the held-out
    refiner."""
    cfg = settings.refiner
    known = {ds.name for ds in settings.datasets()}
    missing = [n for n in cfg.datasets if n not in known]
    if missing:
        raise ConfigError("refiner.datasets", f"{missing} are not configured datasets ({sorted(known)})")
    if not held_out:
        return list(cfg.datasets)
    if cfg.held_out not in cfg.datasets:
        raise ConfigError("refiner.held_out", f"must be one of refiner.datasets {list(cfg.datasets)} to be held out, "
                                              f"got {cfg.held_out!r}")
    rest = [n for n in cfg.datasets if n != cfg.held_out]
    if not rest:
        raise ConfigError("refiner.held_out", "leaves no dataset to train on")
    return rest


def build_refiner(settings: Settings, held_out: bool = False) -> tuple[RefinerData, RefinerTask]:
    """The refiner's (data, module); ``held_out``: of the refiner without refiner.held_out."""
    cfg, paths = settings.refiner, settings.paths
    known = {ds.name: ds for ds in settings.datasets()}
    sources = [Source(n, Path(paths.ingested) / f"{n}.npz", Path(paths.splits) / f"{n}.json", known[n].unit_mm)
               for n in refiner_datasets(settings, held_out)]
    # as files hold them: unit quaternions whatever the noise model says
    mix = noise_mix({**settings.noise.to_dict(), "renormalize": True}, cfg.training_mix, "refiner.training_mix")
    data = RefinerData(sources, [float(r) for r in cfg.rates], mix, cfg.window, cfg.max_frames, cfg.validation_frames,
                       cfg.context, cfg.batch_size, settings.trainer.steps_per_epoch, settings.seed,
                       settings.trainer.num_workers)
    data.setup()
    return data, RefinerTask(as_dict(cfg), {"lr": cfg.lr, "lr_decay": settings.optim.lr_decay})


class AgainstBase(Callback):
    """Measures each validation against the base and logs ``val_loss`` (module docstring)."""

    def __init__(self, data: RefinerData, scales: list[float]):
        self.data, self.scales = data, sorted({0.0, *map(float, scales)})
        self._corrections: dict[int, torch.Tensor] = {}
        self._base: dict[int, dict] | None = None

    def on_validation_epoch_start(self, trainer, pl_module):
        self._corrections = {}

    def on_validation_batch_end(self, trainer, pl_module, outputs, batch, batch_idx, dataloader_idx=0):
        self._corrections[outputs["index"]] = outputs["correction"].detach().cpu()

    def on_validation_epoch_end(self, trainer, pl_module):
        examples = self.data.val.data
        if self._base is None:  # the base never changes: measured once
            self._base = {i: motion_metrics(e.base.astype(np.float64), e.clean.astype(np.float64), e.skeleton,
                                            e.unit_mm) for i, e in enumerate(examples)}
        calibration = calibrate(examples, self._corrections, self.scales, self._base)
        pl_module.calibration = calibration
        pl_module.log("val_loss", calibration["val_loss"], prog_bar=True)
        pl_module.log("val_shortfall", calibration["shortfall"])
        for fps, scale in zip(calibration["fps"], calibration["scale"]):
            pl_module.log(f"val_scale_{fps:g}fps", float(scale))
