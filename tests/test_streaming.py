"""The streaming stepper against the Smoother module it is read from."""

import numpy as np
import pytest
import torch

from motionrnn.learned import smooth_views
from motionrnn.models.smoother import Smoother
from motionrnn.models.streaming import StreamingSmoother
from tests.conftest import random_quaternions

JOINTS, FRAMES = 4, 200


def random_smoother(dtype=torch.float64, **design) -> Smoother:
    """Every weight drawn at a scale where the gate's weights vary from frame to frame."""
    torch.manual_seed(0)
    model = Smoother(JOINTS, hidden_size=12, **design).to(dtype).eval()
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0.0, 0.4)
    return model


def capture(rng, frames=FRAMES):
    """Two noisy views of a slow motion, with lost tracking (arbitrary values, still marked valid)
    and missing frames (zeros, masked; some missing in both views at once)."""
    base = random_quaternions(rng, (1, JOINTS)) + 0.05 * np.cumsum(rng.normal(size=(frames, JOINTS, 4)), axis=0)
    views = [base + 0.02 * rng.normal(size=base.shape) for _ in range(2)]
    for view in views:
        lost = rng.random((frames, JOINTS)) < 0.05
        view[lost] = rng.normal(scale=1.5, size=(lost.sum(), 4))
    valid = [rng.random(frames) > 0.15 for _ in range(2)]
    valid[0][40:43] = valid[1][41:44] = False
    for view, held in zip(views, valid):
        view[~held] = 0.0
    return views[0], views[1], valid[0], valid[1]


def whole_motion(model, a, b, va, vb):
    dtype = next(model.parameters()).dtype
    with torch.no_grad():
        out, _ = model(torch.as_tensor(a, dtype=dtype)[None], torch.as_tensor(b, dtype=dtype)[None],
                       torch.as_tensor(va)[None], torch.as_tensor(vb)[None])
    return out[0].numpy()


def streamed(stepper, a, b, va, vb):
    return np.stack([stepper.step(a[t], b[t], va[t], vb[t]) for t in range(len(a))])


DESIGNS = {
    "gate": {},
    "gate_masks": {"use_masks": True},
    "gate_three_taps": {"use_masks": True, "taps": (0, -1, -2)},
    "gate_gap_tap": {"taps": (-2, 0), "num_layers": 3},
    "gate_gru": {"use_masks": True, "cell": "gru"},
    "gate_no_features": {"features": False, "num_layers": 1},
    "mean": {"fusion": "mean", "use_masks": True},
    "mean_gru_no_features": {"fusion": "mean", "features": False, "cell": "gru"},
    "none": {"fusion": "none"},
    "gate_kalman_bases": {"use_masks": True, "base": "kalman_forward", "fps": 25.0,
                          "base_params": [{"q": 10.0, "r": 0.02, "gate": 5.0, "norm_tolerance": 0.2},
                                          {"q": 100.0, "r": 0.05, "gate": 3.0}]},
}


@pytest.mark.parametrize("name", DESIGNS)
def test_stepper_equals_the_whole_motion_pass(rng, name):
    model = random_smoother(**DESIGNS[name])
    a, b, va, vb = capture(rng)
    expected = whole_motion(model, a, b, va, vb)
    assert np.abs(expected).max() > 0.1  # a real output, not zeros on both sides
    assert np.allclose(streamed(StreamingSmoother(model), a, b, va, vb), expected, atol=1e-10)


def test_stepper_in_float32_matches_to_float_tolerance(rng):
    model = random_smoother(torch.float32, use_masks=True, taps=(0, -1, -2))
    a, b, va, vb = capture(rng)
    out = streamed(StreamingSmoother(model), a, b, va, vb)
    assert out.dtype == np.float32
    assert np.allclose(out, whole_motion(model, a, b, va, vb), atol=1e-5)


def test_a_frame_depends_on_earlier_frames_only_and_reset_starts_over(rng):
    model = random_smoother(use_masks=True, taps=(0, -1, -2))
    a, b, va, vb = capture(rng)
    other = capture(np.random.default_rng(1))
    changed = [np.concatenate([x[:100], y[100:]]) for x, y in zip((a, b, va, vb), other)]
    stepper = StreamingSmoother(model)
    first = streamed(stepper, a, b, va, vb)
    stepper.reset()
    second = streamed(stepper, *changed)
    assert np.array_equal(first[:100], second[:100])
    assert not np.allclose(first[100:], second[100:])
    stepper.reset()
    assert np.array_equal(streamed(stepper, a, b, va, vb), first)


def test_stepper_refuses_a_bidirectional_model():
    with pytest.raises(ValueError, match="frame by frame"):
        StreamingSmoother(Smoother(JOINTS, hidden_size=8, bidirectional=True, taps=(-1, 0, 1)))


def test_online_smoothing_equals_the_offline_pass(rng):
    model = random_smoother(torch.float32, use_masks=True)
    a, b, va, vb = capture(rng)
    online = smooth_views(model, a, b, va, vb, online=True)
    assert online.dtype == np.float64 and online.shape == a.shape
    assert np.allclose(online, smooth_views(model, a, b, va, vb), atol=1e-5)
