"""Training losses."""

from __future__ import annotations

import torch

from motionrnn.geometry.torch_quaternion import forward_kinematics, qnormalize, sign_free_l1


def _mean(values: torch.Tensor, frames: torch.Tensor | None) -> torch.Tensor:
    """The mean of per-frame values (..., T) over all frames, or over the frames true in ``frames``
    (the real frames of padded windows; none selected: 0)."""
    if frames is None:
        return values.mean()
    return values[frames].sum() / frames.sum().clamp_min(1)


def quaternion_l1(prediction: torch.Tensor, target: torch.Tensor, frames: torch.Tensor | None = None) -> torch.Tensor:
    """The paper's Eq. 1: the L1 distance between quaternions (..., T, J, 4), summed over joints
    and components, averaged over time (and batch), or over the true ``frames`` (..., T). No
    normalisation term."""
    return _mean((prediction - target).abs().sum(dim=(-2, -1)), frames)


def sign_invariant_l1(prediction: torch.Tensor, target: torch.Tensor, frames: torch.Tensor | None = None) -> torch.Tensor:
    """Eq. 1 with each joint's quaternion compared with the nearer of target and -target (both
    are the same rotation), so that a correct rotation of the other sign costs nothing."""
    return _mean(sign_free_l1(prediction, target).sum(-1), frames)


LOSSES = {"l1": quaternion_l1, "sign_invariant": sign_invariant_l1}


class PoseLoss:
    """What an animator sees, on windows (B, T, J, 4): the root-relative joint positions by
    forward kinematics of a skeleton (offsets in metres), as the mean over frames of the summed
    per-joint distance, and the same for their acceleration (second differences in time), each
    with its weight. Both vanish with zero weights, and then cost nothing. With ``frames`` (B, T),
    only real frames count: positions at them, accelerations of three real frames in a row."""

    def __init__(self, offsets_m: torch.Tensor, parents: list[int], position_weight: float,
                 acceleration_weight: float):
        self.offsets, self.parents = offsets_m, list(parents)
        self.position_weight, self.acceleration_weight = float(position_weight), float(acceleration_weight)

    @property
    def active(self) -> bool:
        return self.position_weight > 0 or self.acceleration_weight > 0

    def terms(self, prediction: torch.Tensor, target: torch.Tensor,
              frames: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        offsets = self.offsets.to(prediction)
        p_est = forward_kinematics(qnormalize(prediction), offsets, self.parents)
        p_gt = forward_kinematics(target, offsets, self.parents)
        triples = None if frames is None else frames[..., :-2] & frames[..., 1:-1] & frames[..., 2:]
        position = _mean((p_est - p_gt).norm(dim=-1).sum(-1), frames)
        accel = _mean((p_est.diff(n=2, dim=-3) - p_gt.diff(n=2, dim=-3)).norm(dim=-1).sum(-1), triples)
        return {"position": position, "acceleration": accel}

    def __call__(self, prediction: torch.Tensor, target: torch.Tensor,
                 frames: torch.Tensor | None = None) -> torch.Tensor:
        terms = self.terms(prediction, target, frames)
        return self.position_weight * terms["position"] + self.acceleration_weight * terms["acceleration"]
