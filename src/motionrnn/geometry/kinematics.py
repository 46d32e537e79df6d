"""Forward kinematics on a joint tree whose parents precede their children."""

from __future__ import annotations

import numpy as np

from motionrnn.geometry.quaternion import qmul, qrotate


def global_rotations(rotations: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Local joint rotations (..., J, 4) to rotations in the world frame."""
    out = np.empty_like(rotations, dtype=float)
    for j, p in enumerate(parents):
        out[..., j, :] = rotations[..., j, :] if p < 0 else qmul(out[..., p, :], rotations[..., j, :])
    return out


def forward_kinematics(
    rotations: np.ndarray,
    root_positions: np.ndarray,
    offsets: np.ndarray,
    parents: np.ndarray,
    translations: np.ndarray | None = None,
) -> np.ndarray:
    """World positions (T, J, 3) of every joint.

    rotations (T, J, 4) are local unit quaternions, root_positions (T, 3) the root joint's world
    position, offsets (J, 3) each joint's rest offset from its parent (the root's is unused);
    translations (T, J, 3), when given, replace the offsets frame by frame.
    """
    local = offsets if translations is None else translations
    world_rot = global_rotations(rotations, parents)
    positions = np.empty(rotations.shape[:-1] + (3,))
    for j, p in enumerate(parents):
        if p < 0:
            positions[..., j, :] = root_positions
        else:
            positions[..., j, :] = positions[..., p, :] + qrotate(world_rot[..., p, :], local[..., j, :])
    return positions
