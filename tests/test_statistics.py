import numpy as np
import pytest

from motionrnn.io.views import NoisySet, NoisyView
from motionrnn.evaluation import smoothing
from motionrnn.evaluation.statistics import comparison_table, mean_std, paired_bootstrap, paired_comparison
from motionrnn.geometry.quaternion import from_axis_angle, qmul
from motionrnn.motion import Skeleton


def test_bootstrap_interval_holds_the_true_mean_difference(rng):
    a = rng.normal(1.0, 1.0, size=40)
    b = a - 0.3 + rng.normal(0, 0.5, size=40)  # a - b: mean 0.3, item noise
    result = paired_bootstrap(a, b, n=4000)
    assert result["low"] < 0.3 < result["high"] and result["low"] < result["mean_difference"] < result["high"]
    assert np.isclose(result["mean_difference"], np.mean(a - b))


def test_bootstrap_excludes_zero_only_for_a_clear_difference(rng):
    a = rng.normal(size=30)
    assert paired_bootstrap(a + 1.0 + rng.normal(0, 0.1, 30), a)["excludes_zero"]
    assert not paired_bootstrap(a + rng.normal(0, 0.1, 30), a)["excludes_zero"]
    with pytest.raises(ValueError):
        paired_bootstrap([1.0, 2.0], [1.0])


def test_paired_comparison_pairs_by_motion_and_writes_a_table():
    rows = [{"motion": f"m{i}", "method": method, "l1": base + i, "geodesic_deg": 1.0, "mpjpe_mm": 2.0, "accel_error": 3.0}
            for i in range(6) for method, base in (("lstm", 0.0), ("kalman_rts", 0.5))]
    rows.append({"motion": "only_lstm", "method": "lstm", "l1": 100.0, "geodesic_deg": 1.0, "mpjpe_mm": 2.0, "accel_error": 3.0})
    comparison = paired_comparison(rows, "lstm", "kalman_rts", n=500)
    assert comparison["l1"]["items"] == 6  # the unpaired motion is left out
    assert np.isclose(comparison["l1"]["mean_difference"], -0.5) and comparison["l1"]["excludes_zero"]
    assert not comparison["mpjpe_mm"]["excludes_zero"]
    table = comparison_table(comparison, "lstm", "kalman_rts")
    assert table.count("\n") == 2 + 4 and "| l1 | 2.5 | 3 | -0.5 |" in table


def test_mean_std_uses_the_sample_std():
    out = mean_std([{"l1": 1.0, "mpjpe_mm": 10.0}, {"l1": 3.0, "mpjpe_mm": 10.0}])
    assert out["l1"] == {"mean": 2.0, "std": pytest.approx(np.sqrt(2.0))} and out["mpjpe_mm"]["std"] == 0.0
    assert np.isnan(mean_std([{"l1": 1.0}])["l1"]["std"])


def test_choose_parameters_tunes_on_the_metric_asked_for(monkeypatch):
    """A root error that L1 barely sees moves every joint; a larger leaf error moves none."""
    frames = 20
    skeleton = Skeleton(["root", "arm", "hand"], [-1, 0, 1], [[0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
    clean = np.tile([1.0, 0.0, 0.0, 0.0], (frames, 3, 1))
    turn = lambda deg: from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(deg))
    root_error, leaf_error = clean.copy(), clean.copy()
    root_error[:, 0] = qmul(turn(5.0), clean[:, 0])
    leaf_error[:, 2] = qmul(turn(20.0), clean[:, 2])
    estimates = {"root": root_error, "leaf": leaf_error}
    monkeypatch.setattr(smoothing, "CLASSICAL", {"toy": (lambda a, b, fps, which: estimates[which], {"which": ["root", "leaf"]})})
    view = NoisyView(clean, np.zeros((frames, 3), bool), np.ones(frames, bool), {})
    data = NoisySet(["m"], [clean], [(view, view)])
    assert smoothing.choose_parameters(data, 25.0) == {"toy": {"which": "root"}}  # the default: L1
    skeletons = {"m": skeleton}
    assert smoothing.choose_parameters(data, 25.0, metric="mpjpe_mm", skeletons=skeletons) == {"toy": {"which": "leaf"}}
    both = smoothing.choose_parameters(data, 25.0, metric=("l1", "mpjpe_mm"), skeletons=skeletons)
    assert both == {"l1": {"toy": {"which": "root"}}, "mpjpe_mm": {"toy": {"which": "leaf"}}}
    with pytest.raises(ValueError, match="skeleton"):
        smoothing.choose_parameters(data, 25.0, metric="mpjpe_mm")
