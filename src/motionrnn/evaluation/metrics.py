"""Every error of an estimated motion against its ground truth: the paper's L1 (Eq. 1) and the
geodesic angle of the rotations; the joint position and acceleration errors by forward
kinematics. Pure numpy; the smoothing evaluation, `motionrnn score` and the benchmarks use these."""

from __future__ import annotations

import numpy as np

from motionrnn.geometry.kinematics import forward_kinematics, global_rotations
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.motion import Skeleton

# A joint whose world rotation stays within this of its first frame's does not move (a scene root).
STILL_DEGREES = 0.1


def l1_distance(estimate: np.ndarray, truth: np.ndarray, valid: np.ndarray | None = None) -> float:
    """The paper's Eq. 1 for one motion: per frame the sum over joints of the L1 norm of the
    quaternion difference, averaged over the (valid) frames."""
    per_frame = np.abs(estimate - truth).sum(axis=(-2, -1))
    if valid is not None:
        per_frame = per_frame[valid]
    return float(per_frame.mean()) if per_frame.size else float("nan")


def geodesic_deg(estimate: np.ndarray, truth: np.ndarray) -> float:
    """Mean rotation angle between estimate and truth, sign-invariant, in degrees."""
    dots = np.abs(np.sum(qnormalize(estimate) * qnormalize(truth), axis=-1))
    return float(np.degrees(2 * np.arccos(np.clip(dots, 0.0, 1.0))).mean())


def reference_joint(truth: np.ndarray, parents) -> int:
    """The joint positions are measured from: the first joint (parents come first) whose world
    rotation in ``truth`` (T, J, 4) moves. Usually the root; in files whose root is a fixed scene
    node metres from the hips (MotionBuilder's), the hips, so that a rotation error of that node
    is not multiplied by its lever arm. A motion where nothing moves is measured from the root."""
    world = global_rotations(qnormalize(truth), parents)
    turned = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(world * world[:1], axis=-1)), 0.0, 1.0)))
    moving = np.flatnonzero(turned.max(axis=0) > STILL_DEGREES)
    return int(moving[0]) if moving.size else 0


def position_errors(estimate: np.ndarray, truth: np.ndarray, skeleton: Skeleton, unit_mm: float) -> tuple[float, float]:
    """Mean per-joint position error and acceleration error in mm (per frame^2), of the joints'
    positions relative to the reference joint (reference_joint: the root, unless it stands still;
    the still joints before it, scene nodes, are not scored)."""
    zeros = np.zeros((len(truth), 3))
    p_est = forward_kinematics(qnormalize(estimate), zeros, skeleton.offsets, skeleton.parents) * unit_mm
    p_gt = forward_kinematics(truth, zeros, skeleton.offsets, skeleton.parents) * unit_mm
    reference = reference_joint(truth, skeleton.parents)
    if reference:  # the root's own position is zero in both: nothing to subtract
        p_est = p_est[:, reference:] - p_est[:, reference : reference + 1]
        p_gt = p_gt[:, reference:] - p_gt[:, reference : reference + 1]
    mpjpe = float(np.linalg.norm(p_est - p_gt, axis=-1).mean())
    accel = np.diff(p_est, 2, axis=0) - np.diff(p_gt, 2, axis=0)
    return mpjpe, float(np.linalg.norm(accel, axis=-1).mean()) if len(accel) else float("nan")


def motion_metrics(estimate: np.ndarray, truth: np.ndarray, skeleton: Skeleton, unit_mm: float) -> dict[str, float]:
    """The four metrics of one estimate of one motion."""
    mpjpe, accel = position_errors(estimate, truth, skeleton, unit_mm)
    return {"l1": l1_distance(estimate, truth), "geodesic_deg": geodesic_deg(estimate, truth), "mpjpe_mm": mpjpe,
            "accel_error": accel}
