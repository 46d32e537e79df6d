"""The refiner: a learned smoother for any skeleton and any frame rate, on top of the self-tuning
smoother. The same small temporal network runs on every joint (shared weights, so a skeleton it
never saw is just more joints), at the file's own frame rate, and outputs a correction of the
self-tuning estimate: estimate = base * exp(correction).

What a joint's network sees per frame is what stays meaningful on any joint of any skeleton: each
view's residual from the base (a rotation vector in the base's frame, raw and in units of the
view's noise as the self-tuning fit estimated it), which cells of each view are usable, the
base's angular velocity (rad/s), the fitted noise levels and bandwidth, and the frame rate; with
``context`` "parent", the parent joint's standardised residuals too. Not the joint's rotation
itself: rest poses differ from skeleton to skeleton, so a pose of one means nothing on another.

The last layer starts at zero: an untrained refiner returns the base exactly, and the training
(models/refiner_task.py) can only move it where validation supports it.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from motionrnn.baselines.self_tuning import NoiseReport, self_tuning_smooth
from motionrnn.faults import usable_cells
from motionrnn.geometry import quaternion as nq
from motionrnn.geometry.torch_quaternion import qmul, qnormalize

CONTEXTS = ("none", "parent")
RESIDUAL_SCALE = 0.02  # rad: the raw residuals and the correction in units of about a degree
SPEED_SCALE = 10.0     # rad/s
REFERENCE_FPS = 60.0
STANDARDISED_LIMIT = 10.0  # a lost-tracking spike is "far off": how far does not matter
OWN_FEATURES = 21  # 2 x 3 residuals raw and 2 x 3 standardised, 2 usable, 3 speed, 3 fitted, 1 rate


def feature_count(context: str) -> int:
    return OWN_FEATURES + (3 if context == "parent" else 0)


def _tangent(base: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The rotation from base to q in base's frame as a rotation vector (small-angle: twice the
    vector part of conj(base) * q, in the hemisphere of base)."""
    d = nq.qmul(nq.qconj(base), q)
    return 2.0 * np.where(d[..., :1] < 0, -d[..., 1:], d[..., 1:])


def _view_sigma(noise: NoiseReport) -> np.ndarray:
    """Each view's rotation noise (2, J) in radians (2 r), a view the fit did not use at the other's
    level (it is marked unusable anyway), neither at the joints' median."""
    sigma = 2.0 * np.asarray(noise.r, dtype=np.float64)
    sigma = np.where(np.isfinite(sigma), sigma, sigma[::-1])
    fallback = np.nanmedian(sigma) if np.isfinite(sigma).any() else RESIDUAL_SCALE
    return np.maximum(np.where(np.isfinite(sigma), sigma, fallback), 1e-4)


def refiner_inputs(view_a: np.ndarray, view_b: np.ndarray, usable_a: np.ndarray, usable_b: np.ndarray,
                   fps: float, base: np.ndarray, noise: NoiseReport, parents, context: str = "none") -> np.ndarray:
    """Per frame and joint (T, J, F) float32: what the network reads (module docstring). Views
    (T, J, 4) unit quaternions as a file holds them, ``usable_*`` (T, J) the cells that measure
    something (faults.usable_rotations), ``base`` and ``noise`` the self-tuning fit of them."""
    if context not in CONTEXTS:
        raise ValueError(f"context must be one of {CONTEXTS}, got {context!r}")
    frames, joints = base.shape[:2]
    sigma = _view_sigma(noise)
    parts = []
    standardised = []
    for view, usable, s in ((view_a, usable_a, sigma[0]), (view_b, usable_b, sigma[1])):
        residual = np.where(usable[..., None], _tangent(base, view), 0.0)
        parts.append(residual / RESIDUAL_SCALE)
        standardised.append(np.clip(residual / s[None, :, None], -STANDARDISED_LIMIT, STANDARDISED_LIMIT))
    parts += standardised
    parts.append(np.stack([usable_a, usable_b], axis=-1).astype(np.float64))
    if frames > 1:
        ahead, behind = np.r_[1:frames, frames - 1], np.r_[0, 0:frames - 1]
        speed = _tangent(base[behind], base[ahead]) * fps / (ahead - behind)[:, None, None]
    else:
        speed = np.zeros((frames, joints, 3))
    parts.append(speed / SPEED_SCALE)
    fitted = np.stack([np.log(sigma[0] / RESIDUAL_SCALE), np.log(sigma[1] / RESIDUAL_SCALE),
                       np.log(np.maximum(np.asarray(noise.cutoff_hz, np.float64), 1e-3) / fps)], axis=-1)
    parts.append(np.broadcast_to(fitted, (frames, joints, 3)))
    parts.append(np.full((frames, joints, 1), math.log2(fps / REFERENCE_FPS)))
    own = np.concatenate(parts, axis=-1)
    if context == "parent":
        parent = np.asarray(parents)
        # the parent's standardised residual sizes (the root: none); sizes, not vectors: the
        # parent's frame is not the joint's
        sizes = np.stack([np.linalg.norm(x, axis=-1) for x in standardised], axis=-1)
        theirs = np.where((parent >= 0)[None, :, None], sizes[:, np.maximum(parent, 0)], 0.0)
        own = np.concatenate([own, theirs, np.broadcast_to((parent >= 0)[None, :, None], (frames, joints, 1))],
                             axis=-1)
    return np.nan_to_num(own, nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)


def prepared(view_a: np.ndarray, view_b: np.ndarray, fps: float, parents, context: str = "none",
             present_a: bool = True, present_b: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(inputs, base) of two recordings (T, J, 4) of one motion: the self-tuning estimate of their
    usable cells (faults.usable_cells) and refiner_inputs over it."""
    usable = usable_cells(view_a, view_b, present_a, present_b)
    base, noise = self_tuning_smooth(view_a, view_b, *usable, fps)
    return refiner_inputs(view_a, view_b, *usable, fps, base, noise, parents, context), base


def expmap(c: torch.Tensor) -> torch.Tensor:
    """Unit quaternions (..., 4) of rotation vectors (..., 3); smooth at zero."""
    angle = torch.sqrt((c * c).sum(-1, keepdim=True) + 1e-20)
    # sin(angle / 2) / angle, through sinc so that it stays finite and differentiable at 0
    scale = 0.5 * torch.sinc(angle / (2 * math.pi))
    return torch.cat([torch.cos(angle / 2), scale * c], dim=-1)


def corrected(base: torch.Tensor, correction: torch.Tensor, scale: float = 1.0) -> torch.Tensor:
    """base * exp(scale * correction): ``correction`` (..., 3) in RESIDUAL_SCALE units."""
    return qnormalize(qmul(base, expmap(correction * (RESIDUAL_SCALE * scale))))


class Refiner(nn.Module):
    """Per joint, a stack of dilated 1-D convolutions over time (non-causal: offline), residual
    blocks of width ``hidden``; input (B, T, J, F), correction (B, T, J, 3). ``dilations`` set the
    receptive field: 1 + (kernel - 1) * sum(dilations) frames."""

    def __init__(self, hidden: int = 48, kernel: int = 3, dilations: tuple[int, ...] = (1, 2, 4, 8),
                 context: str = "none"):
        super().__init__()
        if context not in CONTEXTS:
            raise ValueError(f"context must be one of {CONTEXTS}, got {context!r}")
        if kernel < 1 or kernel % 2 == 0:
            raise ValueError(f"kernel must be an odd number of frames, got {kernel}")
        self.context, self.features = context, feature_count(context)
        self.inp = nn.Conv1d(self.features, hidden, 1)
        self.blocks = nn.ModuleList(nn.Conv1d(hidden, hidden, kernel, dilation=d, padding=d * (kernel - 1) // 2)
                                    for d in dilations)
        self.out = nn.Conv1d(hidden, 3, 1)
        with torch.no_grad():  # no correction yet: the refiner starts at the base
            self.out.weight.zero_()
            self.out.bias.zero_()

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        batch, time, joints, width = features.shape
        x = features.permute(0, 2, 3, 1).reshape(batch * joints, width, time)
        x = torch.relu(self.inp(x))
        for block in self.blocks:
            x = x + torch.relu(block(x))
        return self.out(x).reshape(batch, joints, 3, time).permute(0, 3, 1, 2)


def rotation_error(estimate: torch.Tensor, truth: torch.Tensor) -> torch.Tensor:
    """The rotation from truth to estimate (..., 3) as a small-angle rotation vector, sign-free."""
    d = qmul(torch.cat([truth[..., :1], -truth[..., 1:]], dim=-1), estimate)
    return 2.0 * torch.where(d[..., :1] < 0, -d[..., 1:], d[..., 1:])


@torch.no_grad()
def refine(model: Refiner, features: np.ndarray, base: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The refined estimate (T, J, 4) of one motion from its inputs (refiner_inputs) and base;
    ``scale`` multiplies the correction (the calibration chosen on validation; 0: the base)."""
    if scale == 0.0:
        return np.array(base, dtype=np.float64)
    correction = model(torch.as_tensor(features)[None])[0]
    out = corrected(torch.as_tensor(base, dtype=torch.float32), correction, scale).double().numpy()
    # in the base's sign, frame by frame: a user's file keeps its hemisphere
    return np.where(np.sum(out * base, axis=-1, keepdims=True) < 0, -out, out)
