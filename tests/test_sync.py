"""The time offset between two recordings (sync.time_offset), on motions built in code."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from motionrnn.geometry.quaternion import qnormalize
from motionrnn.sync import time_offset

FPS = 60.0


def motion(rng, frames=900, joints=6):
    """Rotations (w, x, y, z) of a motion that never repeats: sums of sines of unrelated frequencies."""
    t = np.arange(frames)[:, None, None] / FPS
    rotvec = sum(0.4 * np.sin(2 * np.pi * rng.uniform(0.1, 1.5, (1, joints, 3)) * t + rng.uniform(0, 6, (1, joints, 3)))
                 for _ in range(3))
    xyzw = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, joints, 4)
    return np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)


def recording(rng, clean, std=0.01, lost=0.0):
    """clean + white noise, a fraction ``lost`` of the cells random rotations, in a random sign per cell."""
    noisy = qnormalize(clean + rng.normal(0, std, clean.shape))
    cells = rng.random(clean.shape[:2]) < lost
    noisy[cells] = qnormalize(rng.normal(size=(cells.sum(), 4)))
    return noisy * rng.choice([-1.0, 1.0], size=clean.shape[:2] + (1,))


def delayed(rng, clean, lag, **noise):
    """A recording of ``clean`` in which frame t + lag shows clean[t] (it started ``lag`` frames
    earlier; negative: later)."""
    view = recording(rng, clean, **noise)
    return np.concatenate([recording(rng, motion(rng, lag, clean.shape[1])), view]) if lag > 0 else view[-lag:]


@pytest.mark.parametrize("lag", [0, 3, -11, 40, 250])
def test_the_lag_between_two_recordings_is_found(rng, lag):
    clean = motion(rng)
    a = recording(rng, clean)
    assert time_offset(a, delayed(rng, clean, lag), FPS) == lag
    assert time_offset(delayed(rng, clean, lag), a, FPS) == -lag


def test_lost_tracking_does_not_hide_the_lag(rng):
    clean = motion(rng)
    a, b = recording(rng, clean, lost=0.2), delayed(rng, clean, 17, lost=0.2)
    assert time_offset(a, b, FPS) == 17


def test_a_still_pose_or_too_few_frames_give_no_lag(rng):
    still = np.repeat(motion(rng, 1), 600, axis=0)
    assert time_offset(recording(rng, still), recording(rng, still), FPS) == 0
    clean = motion(rng, 2)
    assert time_offset(recording(rng, clean), recording(rng, clean), FPS) == 0


def test_the_search_stops_at_max_seconds(rng):
    clean = motion(rng, 1500)
    a, b = recording(rng, clean), delayed(rng, clean, 300)
    assert time_offset(a, b, FPS) == 300
    assert time_offset(a, b, FPS, max_seconds=2.0) == 0  # 5 s: beyond the search, and no lag is clearly better
