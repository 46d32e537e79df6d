"""Torch twins of the numpy quaternion functions the models need (w, x, y, z; last axis)."""

from __future__ import annotations

import torch


def qmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a * b (apply b, then a), broadcasting over leading dimensions."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        dim=-1,
    )


def qnormalize(q: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    return q / q.norm(dim=-1, keepdim=True).clamp_min(eps)


def sign_free_l1(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Per quaternion (last axis), the L1 distance between a and the nearer of b and -b (q and -q
    are one rotation)."""
    return torch.minimum((a - b).abs().sum(-1), (a + b).abs().sum(-1))


def qrotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2 * torch.cross(u, v.expand_as(u), dim=-1)
    return v + w * t + torch.cross(u, t, dim=-1)


def forward_kinematics(rotations: torch.Tensor, offsets: torch.Tensor, parents: list[int]) -> torch.Tensor:
    """Root-relative joint positions (..., J, 3) from local unit quaternions (..., J, 4) and rest
    offsets (J, 3); parents precede their children (the root's offset is unused)."""
    world, positions = [], []
    for j, p in enumerate(parents):
        if p < 0:
            world.append(rotations[..., j, :])
            positions.append(torch.zeros_like(rotations[..., j, :3]))
        else:
            world.append(qmul(world[p], rotations[..., j, :]))
            positions.append(positions[p] + qrotate(world[p], offsets[j]))
    return torch.stack(positions, dim=-2)


def sign_aligned_mean(a: torch.Tensor, b: torch.Tensor, weight_a: torch.Tensor, weight_b: torch.Tensor) -> torch.Tensor:
    """Normalised weighted mean of two quaternion streams (..., J, 4), with b flipped per joint
    into a's hemisphere first where a counts (q and -q are one rotation). Weights (...,) mark
    usable frames; where both are zero the identity is returned."""
    wa, wb = weight_a[..., None, None].to(a.dtype), weight_b[..., None, None].to(a.dtype)
    b = torch.where(((a * b).sum(-1, keepdim=True) < 0) & (wa > 0), -b, b)
    mean = (wa * a + wb * b) / (wa + wb).clamp_min(1e-8)
    identity = torch.zeros_like(mean)
    identity[..., 0] = 1.0
    mean = torch.where((wa + wb) > 0, mean, identity)
    return qnormalize(mean)
