import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from motionrnn.baselines import filters
from motionrnn.baselines.kalman import KalmanStream, kalman_forward, kalman_rts

FPS = 25.0
PARAMS = {"q": 10.0, "r": 0.01, "gate": 4.0}


def clean_motion(rng, frames=300, joints=4):
    """Smooth rotations (w, x, y, z) from slowly varying rotation vectors, via scipy."""
    t = np.arange(frames)[:, None, None] / FPS
    rotvec = 0.6 * np.sin(2 * np.pi * rng.uniform(0.2, 0.6, (1, joints, 3)) * t + rng.uniform(0, 6, (1, joints, 3)))
    xyzw = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, joints, 4)
    q = np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)
    return q * rng.choice([-1.0, 1.0], size=(frames, joints, 1))  # any sign, not continuous


def noisy(rng, clean, std=0.01, spikes=0.0):
    view = clean + rng.normal(0, std, clean.shape)
    lost = rng.random(clean.shape[:2]) < spikes
    view[lost] += rng.normal(0, 1.0, (lost.sum(), 4))
    return view


def angle_deg(estimate, clean):
    return np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(estimate * clean, -1)), 0, 1)))


@pytest.fixture
def case(rng):
    clean = clean_motion(rng)
    return clean, noisy(rng, clean), noisy(rng, clean), np.ones(len(clean), bool)


def test_beats_the_plain_mean_of_the_views_and_returns_unit_quaternions_in_the_data_sign(case):
    clean, a, b, valid = case
    mean = angle_deg(filters.fuse(a, b, valid, valid), clean).mean()
    for smoother, bound in ((kalman_rts, 0.8 * mean), (kalman_forward, mean)):
        out = smoother(a, b, valid, valid, FPS, **PARAMS)
        assert out.shape == clean.shape and np.isfinite(out).all()
        assert np.allclose(np.linalg.norm(out, axis=-1), 1.0)
        assert (np.sum(out * clean, -1) > 0).all()  # in the sign of the views, as the data
        assert angle_deg(out, clean).mean() < bound


@pytest.mark.parametrize("smoother", [kalman_rts, kalman_forward])
@pytest.mark.parametrize("dead_first", [False, True])
def test_a_dead_view_costs_little_against_the_clean_view_alone(rng, case, smoother, dead_first):
    clean, a, _, valid = case
    dead = rng.normal(size=clean.shape)  # pure noise, unrelated to the motion
    alone = angle_deg(smoother(a, np.zeros_like(a), valid, ~valid, FPS, **PARAMS), clean)
    views = (dead, a) if dead_first else (a, dead)
    error = angle_deg(smoother(*views, valid, valid, FPS, **PARAMS), clean)
    # On its first frame a causal filter cannot know which view is dead: it starts from view A.
    first = 1 if smoother is kalman_forward else 0
    assert error[first:].mean() < 1.1 * alone[first:].mean()


@pytest.mark.parametrize("smoother", [kalman_rts, kalman_forward])
def test_the_gate_removes_lost_tracking_spikes(rng, smoother):
    clean = clean_motion(rng, frames=400)
    a, b = noisy(rng, clean, spikes=0.01), noisy(rng, clean, spikes=0.01)
    valid = np.ones(len(clean), bool)
    assert angle_deg(filters.fuse(a, b, valid, valid), clean).max() > 30  # the spikes are there
    assert angle_deg(smoother(a, b, valid, valid, FPS, **PARAMS), clean).max() < 5


def test_the_norm_gate_drops_non_unit_views_the_innovation_gate_would_take(case):
    clean, a, b, valid = case
    scaled, without = a.copy(), valid.copy()
    scaled[100:110] *= 1.1  # close to the prediction (within a wide innovation gate), not unit
    without[100:110] = False
    params = dict(PARAMS, gate=20.0)
    gated = kalman_rts(scaled, b, valid, valid, FPS, **params, norm_tolerance=0.03)
    assert np.allclose(gated, kalman_rts(a, b, without, valid, FPS, **params, norm_tolerance=0.03))
    assert not np.allclose(kalman_rts(scaled, b, valid, valid, FPS, **params), kalman_rts(a, b, without, valid, FPS, **params))


def test_missing_frames_are_bridged(case):
    clean, a, b, valid = case
    valid_a, valid_b = valid.copy(), valid.copy()
    valid_a[120:126] = valid_b[120:126] = False  # both views miss 6 frames
    valid_a[200:230] = False  # and one view misses more
    a = np.where(valid_a[:, None, None], a, 0.0)
    b = np.where(valid_b[:, None, None], b, 0.0)
    out = kalman_rts(a, b, valid_a, valid_b, FPS, **PARAMS)
    assert np.isfinite(out).all() and angle_deg(out, clean).max() < 5


def test_the_forward_filter_does_not_look_ahead(rng, case):
    clean, a, b, valid = case
    changed = a.copy()
    changed[150:] = rng.normal(size=changed[150:].shape)
    before = kalman_forward(a, b, valid, valid, FPS, **PARAMS)
    after = kalman_forward(changed, b, valid, valid, FPS, **PARAMS)
    assert np.allclose(before[:150], after[:150]) and not np.allclose(before[150:], after[150:])


def test_a_stream_fed_frame_by_frame_or_in_chunks_equals_the_whole_motion(rng, case):
    clean, a, b, valid = case
    a = noisy(rng, clean, spikes=0.05)  # lost tracking, so that the gate and restarts act
    valid_b = rng.random(len(clean)) > 0.1
    whole = kalman_forward(a, b, valid, valid_b, FPS, **PARAMS, norm_tolerance=0.2)
    by_frame = KalmanStream(FPS, **PARAMS, norm_tolerance=0.2)
    frames = np.stack([by_frame.step(a[t], b[t], valid[t], valid_b[t]) for t in range(len(a))])
    chunks = KalmanStream(FPS, **PARAMS, norm_tolerance=0.2)
    parts = [chunks.run(a[s], b[s], valid[s], valid_b[s]) for s in (slice(0, 7), slice(7, 150), slice(150, None))]
    assert np.array_equal(frames, whole) and np.array_equal(np.concatenate(parts), whole)
