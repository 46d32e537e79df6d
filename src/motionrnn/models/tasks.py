"""The predictor's LightningModule, and what both tasks' modules share: the optimiser, its schedule
and the logging around the torch models (the smoother's module: models/smoother_task.py)."""

from __future__ import annotations

import time

import pytorch_lightning as pl
import torch

from motionrnn.models.losses import quaternion_l1
from motionrnn.models.predictor import Predictor


class Task(pl.LightningModule):
    """Adam with gradient clipping (set on the Trainer), the learning rate decayed per epoch, the
    loss checked for NaN, and throughput logged in frames per second."""

    def __init__(self, optim: dict):
        super().__init__()
        self.optim = optim
        self._step_started = None

    def configure_optimizers(self):
        optimizer = torch.optim.Adam(self.parameters(), lr=self.optim["lr"])
        scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma=self.optim["lr_decay"])
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "epoch"}}

    def on_train_batch_start(self, batch, batch_idx):
        self._step_started = time.perf_counter()

    def _log_train(self, loss: torch.Tensor, frames: int) -> None:
        if not torch.isfinite(loss):
            raise FloatingPointError(f"training loss became {loss.item()} at step {self.global_step}")
        self.log("train_loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=frames)
        if self._step_started is not None:
            self.log("frames_per_s", frames / max(time.perf_counter() - self._step_started, 1e-9),
                     on_step=True, on_epoch=False)


class PredictorTask(Task):
    """``joint_names`` and ``fps`` describe the training data, for inference on new files."""

    def __init__(self, joints: int, model: dict, predictor: dict, optim: dict,
                 joint_names: list[str] | None = None, fps: float | None = None):
        super().__init__(optim)
        self.save_hyperparameters()
        self.model = Predictor(joints, model["hidden_size"], model["num_layers"], model["cell"], predictor["velocity"])
        self.observed, self.predicted = predictor["observed"], predictor["predicted"]
        self.teacher_forcing = predictor["teacher_forcing"]["start"]

    def on_train_epoch_start(self):
        schedule = self.hparams.predictor["teacher_forcing"]
        self.teacher_forcing = schedule["start"] * schedule["decay"] ** self.current_epoch
        self.log("teacher_forcing", self.teacher_forcing)

    def training_step(self, batch, batch_idx):
        observed, future = batch["observed"], batch["future"]
        predictions = self.model(observed, self.predicted, future, self.teacher_forcing)
        if self.hparams.predictor["loss_on_observed"]:
            loss = quaternion_l1(predictions, torch.cat([observed[:, 1:], future], dim=1))
        else:  # QuaterNet's choice: only the frames after the observed ones count
            loss = quaternion_l1(predictions[:, observed.shape[1] - 1 :], future)
        self._log_train(loss, observed.shape[0] * (observed.shape[1] + future.shape[1]))
        return loss

    def validation_step(self, batch, batch_idx):
        # Checkpoints are chosen on the rollout from observed frames only, as in evaluation.
        future = self.model.predict(batch["observed"], self.predicted)
        self.log("val_loss", quaternion_l1(future, batch["future"]), on_epoch=True, prog_bar=True,
                 batch_size=batch["observed"].shape[0], sync_dist=True)
