"""The smoother's LightningModule: its losses and logging around the torch model."""

from __future__ import annotations

import torch

from motionrnn.models.losses import LOSSES, PoseLoss, quaternion_l1
from motionrnn.models.smoother import Smoother
from motionrnn.models.tasks import Task


class SmootherTask(Task):
    """``joint_names`` and ``fps`` describe the training data, for inference on new files;
    ``skeleton`` ({"parents", "offsets_m"}: the training data's mean skeleton, in metres) serves
    the position and acceleration terms of the loss (``smoother.position_weight``,
    ``smoother.acceleration_weight``)."""

    def __init__(self, joints: int, model: dict, smoother: dict, optim: dict,
                 joint_names: list[str] | None = None, fps: float | None = None, skeleton: dict | None = None):
        super().__init__(optim)
        self.save_hyperparameters()
        self.model = Smoother(joints=joints, hidden_size=model["hidden_size"], num_layers=model["num_layers"],
                              cell=model["cell"], fusion=smoother["fusion"], features=smoother["features"],
                              bidirectional=smoother["bidirectional"], use_masks=smoother["use_masks"],
                              taps=tuple(smoother["taps"]), base=smoother["base"], base_params=smoother["base_params"],
                              fps=fps)
        self.train_loss = LOSSES[smoother["loss"]]
        weights = (smoother["position_weight"], smoother["acceleration_weight"])
        self.pose_loss = None
        if any(w > 0 for w in weights):
            if skeleton is None:
                raise ValueError("position or acceleration loss terms need the training data's skeleton")
            self.pose_loss = PoseLoss(torch.tensor(skeleton["offsets_m"]), skeleton["parents"], *weights)

    def _estimate(self, batch):
        out, _ = self.model(batch["view_a"], batch["view_b"], batch["valid_a"], batch["valid_b"])
        return out

    def _loss(self, rotation_loss, estimate, batch):
        """``rotation_loss`` plus the pose terms, over the real frames of the batch. Only a batch
        holding a padded window (of a motion shorter than the window) takes the masked path:
        without one, the loss is computed exactly as before masks existed."""
        frames = None if batch["frames"].all() else batch["frames"]
        loss = rotation_loss(estimate, batch["target"], frames)
        if self.pose_loss is not None:
            loss = loss + self.pose_loss(estimate, batch["target"], frames)
        return loss

    def training_step(self, batch, batch_idx):
        loss = self._loss(self.train_loss, self._estimate(batch), batch)
        self._log_train(loss, batch["target"].shape[0] * batch["target"].shape[1])
        return loss

    def validation_step(self, batch, batch_idx):
        # Checkpoints are chosen on the paper's Eq. 1 plus the pose terms of the training loss,
        # whatever the rotation term: what the user sees counts in the choice too.
        loss = self._loss(quaternion_l1, self._estimate(batch), batch)
        self.log("val_loss", loss, on_epoch=True, prog_bar=True, batch_size=batch["target"].shape[0], sync_dist=True)
