import numpy as np
from scipy.spatial.transform import Rotation

from motionrnn.evaluation.h36m_protocol import (euler_error, euler_vector, horizon_frame, quaternion_to_martinez_euler,
                                                rotmat_to_martinez_euler, window_starts)
from motionrnn.evaluation.prediction import evaluate, zero_velocity
from motionrnn.geometry.quaternion import from_expmap
from motionrnn.motion import Motion
from motionrnn.io.h36m import H36M_SKELETON
from tests.conftest import random_quaternions


def test_quaternion_path_agrees_with_the_expmap_rotmat_path(rng):
    e = rng.normal(size=(500, 3)) * 1.2
    via_matrix = rotmat_to_martinez_euler(Rotation.from_rotvec(e).as_matrix())
    via_quaternion = quaternion_to_martinez_euler(from_expmap(e))
    assert np.allclose(via_matrix, via_quaternion, atol=1e-9)
    # Martinez's rotmat2euler on a plain rotation about x: E1 = -angle.
    assert np.allclose(rotmat_to_martinez_euler(Rotation.from_euler("x", 0.3).as_matrix()), [-0.3, 0, 0])


def test_horizons_are_future_frames_at_25_fps():
    assert [horizon_frame(ms) for ms in (80, 160, 320, 400, 560, 1000)] == [1, 3, 7, 9, 13, 24]


def test_window_starts_alternate_and_fit():
    starts = window_starts(400, 300)
    assert [s for s, _ in starts] == [1, 2] * 4
    assert all(16 <= start < (400 if sub == 1 else 300) - 150 for sub, start in starts)
    assert window_starts(400, 300) == starts  # a fresh generator each time


def test_euler_error_ignores_global_and_constant_dimensions(rng):
    truth = random_quaternions(rng, (10, 32))
    truth[:, 5] = [1, 0, 0, 0]  # a constant joint: ignored
    pred = truth.copy()
    pred[:, 0] = random_quaternions(rng, (10,))  # the root rotation: ignored
    assert np.allclose(euler_error(pred, truth), 0.0)
    assert np.all(euler_vector(truth)[:, :6] == 0)
    pred[:, 7] = random_quaternions(rng, (10,))
    assert np.all(euler_error(pred, truth) > 0)


def test_evaluate_skips_actions_with_a_missing_subsequence(rng):
    motions = [Motion(f"S5/walking_{k}", H36M_SKELETON, random_quaternions(rng, (300, 32)), np.zeros((300, 3)), 25.0,
                      subject="S5", action="walking") for k in (1, 2)]
    motions.append(Motion("S5/eating_1", H36M_SKELETON, random_quaternions(rng, (300, 32)), np.zeros((300, 3)), 25.0,
                          subject="S5", action="eating"))
    results, missing = evaluate(motions, {"zero_velocity": zero_velocity}, ["walking", "eating"])
    assert missing == ["eating"] and set(results["zero_velocity"]) == {"walking"}
