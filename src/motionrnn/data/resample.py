"""Change a motion's frame rate."""

from __future__ import annotations

import numpy as np

from motionrnn.geometry.quaternion import make_continuous, slerp
from motionrnn.motion import Motion


def integer_step(source_fps: float, target_fps: float) -> int | None:
    """The frame step k when source_fps is an exact multiple k of target_fps, else None."""
    ratio = source_fps / target_fps
    k = round(ratio)
    return k if k >= 1 and abs(ratio - k) < 1e-6 else None


def resample(motion: Motion, fps: float) -> Motion:
    """Resample to ``fps``.

    An integer ratio keeps every k-th frame from frame 0 (50 -> 25 fps gives the even frames,
    as the standard Human3.6M protocol does). Any other ratio samples the new timestamps
    i / fps within the motion's span, SLERPing rotations and interpolating root positions
    linearly between the two neighbouring source frames.
    """
    if fps <= 0:
        raise ValueError(f"target fps must be positive, got {fps}")
    k = integer_step(motion.fps, fps)
    if k is not None:
        resampled = motion.take(slice(None, None, k))
        return resampled.with_frames(resampled.rotations, resampled.root_positions, float(fps))
    span = (motion.num_frames - 1) / motion.fps
    count = int(np.floor(span * fps + 1e-9)) + 1
    return sample_frames(motion, np.arange(count) * (motion.fps / fps), fps)


def sample_frames(motion: Motion, source_frames: np.ndarray, fps: float) -> Motion:
    """The motion at fractional frame positions (clamped to its last frame), SLERPing rotations
    and interpolating root positions and joint translations linearly between the two
    neighbouring frames."""
    source_frames = np.clip(np.asarray(source_frames, dtype=float), 0.0, motion.num_frames - 1)
    lower = np.floor(source_frames).astype(int)
    upper = np.minimum(lower + 1, motion.num_frames - 1)
    frac = source_frames - lower
    rotations = slerp(motion.rotations[lower], motion.rotations[upper], frac[:, None])
    def lerp(x: np.ndarray) -> np.ndarray:
        w = frac.reshape((-1,) + (1,) * (x.ndim - 1))
        return (1.0 - w) * x[lower] + w * x[upper]

    translations = None if motion.translations is None else lerp(motion.translations)
    return motion.with_frames(make_continuous(rotations, axis=0), lerp(motion.root_positions), float(fps), translations)
