"""Augmentation of clean training windows for content a model has not seen: left/right mirroring,
speed change and a random heading, for any skeleton whose rest pose is BVH-like (every joint's
frame aligned with the world at the identity rotation, so that the rest offsets define the pose)."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from motionrnn.geometry.kinematics import forward_kinematics
from motionrnn.geometry.quaternion import from_axis_angle, qmul, slerp

# Side tokens, each as (pattern, replacement) for left -> right: Left/Right, L_/R_ (CC_Base_L_Hand),
# .L/.R and _l/_r (Blender), lfemur/rfemur (CMU ASF); and the same for right -> left.
_TO_RIGHT = [(r"Left", "Right"), (r"left", "right"), (r"LEFT", "RIGHT"),
             (r"(?<![A-Za-z])L(?=[_.\-: ]|[A-Z]|$)", "R"), (r"(?<=[_.\-: ])l(?=[_.\-: ]|$)", "r"), (r"^l(?=[a-z])", "r")]
_TO_LEFT = [(r"Right", "Left"), (r"right", "left"), (r"RIGHT", "LEFT"),
            (r"(?<![A-Za-z])R(?=[_.\-: ]|[A-Z]|$)", "L"), (r"(?<=[_.\-: ])r(?=[_.\-: ]|$)", "l"), (r"^r(?=[a-z])", "l")]


def _counterpart(name: str) -> list[str]:
    """Names the mirror joint of ``name`` could have (every side token swapped, one at a time)."""
    return [re.sub(pattern, replacement, name, count=1)
            for pattern, replacement in _TO_RIGHT + _TO_LEFT if re.search(pattern, name)]


@dataclass(frozen=True)
class Symmetry:
    """How to mirror a skeleton: the joint that takes each joint's rotation, the lateral axis
    (0, 1, 2 for x, y, z) and the vertical axis of the rest pose."""

    swap: np.ndarray
    lateral: int
    up: int


def find_symmetry(names: list[str], offsets: np.ndarray, parents: np.ndarray, tolerance: float = 0.1) -> Symmetry | None:
    """Pair the joints by their names' side tokens and check that the rest pose is mirror
    symmetric across the plane normal to one axis; None when no pair is found or the pose is not
    symmetric within ``tolerance`` (relative to the skeleton's size), since mirroring would then
    teach wrong poses."""
    index = {n: i for i, n in enumerate(names)}
    swap = np.arange(len(names))
    for i, name in enumerate(names):
        match = next((index[c] for c in _counterpart(name) if c in index and c != name), None)
        if match is not None:
            swap[i] = match
    paired = np.flatnonzero(swap != np.arange(len(names)))
    if len(paired) == 0 or not np.array_equal(swap[swap], np.arange(len(names))):
        return None
    rest = forward_kinematics(np.tile([1.0, 0, 0, 0], (1, len(names), 1)), np.zeros((1, 3)), offsets, parents)[0]
    size = max(float(np.ptp(rest, axis=0).max()), 1e-9)
    lateral = int(np.argmax(np.abs(rest[paired] - rest[swap[paired]]).mean(axis=0)))
    mirrored = rest[swap].copy()
    mirrored[:, lateral] = 2 * rest[0, lateral] - mirrored[:, lateral]
    if np.abs(mirrored - rest).max() > tolerance * size:
        return None
    others = [axis for axis in range(3) if axis != lateral]
    up = max(others, key=lambda axis: np.ptp(rest[:, axis]))
    return Symmetry(swap, lateral, up)


def mirror(rotations: np.ndarray, symmetry: Symmetry) -> np.ndarray:
    """Left/right mirror image of local rotations (..., J, 4): reflecting a rotation across the
    plane normal to the lateral axis keeps w and the lateral component and negates the other two;
    each joint then takes its counterpart's rotation."""
    signs = -np.ones(4)
    signs[0] = signs[1 + symmetry.lateral] = 1.0
    return (rotations * signs)[..., symmetry.swap, :]


def time_warp(motion: np.ndarray, start: int, length: int, speed: float) -> np.ndarray:
    """``length`` frames of ``motion`` (T, J, 4) from ``start`` played at ``speed`` (SLERP
    between frames); the speed is lowered where the motion would end first."""
    last = len(motion) - 1
    speed = min(speed, (last - start) / max(length - 1, 1))
    times = start + np.arange(length) * speed
    lo = np.minimum(np.floor(times).astype(int), last)
    hi = np.minimum(lo + 1, last)
    return slerp(motion[lo], motion[hi], (times - lo)[:, None])


def random_heading(rotations: np.ndarray, up: int, rng: np.random.Generator) -> np.ndarray:
    """The window turned about the vertical axis by a uniform random angle (the root's rotation)."""
    axis = np.zeros(3)
    axis[up] = 1.0
    turn = from_axis_angle(axis, rng.uniform(-np.pi, np.pi))
    out = rotations.copy()
    out[:, 0] = qmul(turn, rotations[:, 0])
    return out


@dataclass(frozen=True)
class Augmentation:
    """Per window: mirrored with probability ``mirror_p`` (when the skeleton allows it), played at
    a speed drawn log-uniformly in ``speed`` (1 for none), turned to a random heading if ``heading``."""

    mirror_p: float = 0.0
    speed: tuple[float, float] = (1.0, 1.0)
    heading: bool = False
    symmetry: Symmetry | None = None

    @property
    def active(self) -> bool:
        return (self.mirror_p > 0 and self.symmetry is not None) or self.speed != (1.0, 1.0) or self.heading

    def window(self, motion: np.ndarray, start: int, length: int, rng: np.random.Generator) -> np.ndarray:
        low, high = self.speed
        speed = float(np.exp(rng.uniform(np.log(low), np.log(high)))) if high > low else low
        clip = time_warp(motion, start, length, speed) if speed != 1.0 else motion[start : start + length]
        if self.symmetry is not None and rng.random() < self.mirror_p:
            clip = mirror(clip, self.symmetry)
        if self.heading and self.symmetry is not None:
            clip = random_heading(clip, self.symmetry.up, rng)
        return clip
