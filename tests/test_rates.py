"""evaluation/rates.py: recordings as files hold them, the methods, scoring and the tuned filter."""

import numpy as np

from motionrnn.data.capture import as_file, at_rate
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.evaluation import rates
from motionrnn.evaluation.metrics import l1_distance


def white_recordings(motion, imprecision: float, seed: int) -> rates.Recordings:
    """Two recordings of ``motion`` with white imprecision alone (no bias, no lost tracking)."""
    noise = NoiseConfig(bias_mean=0.0, bias_std=0.0, imprecision_mean=imprecision, imprecision_std=0.0, p=0.0,
                        renormalize=True)
    return rates.recordings(["chain"], [motion.rotations], noise, seed=seed)


def test_a_view_as_a_file_holds_the_last_pose_where_frames_are_lost():
    q = np.zeros((5, 1, 4))
    q[:, 0, 0] = [1, 2, 3, 4, 5]  # not unit: as_file normalises
    q[:, 0, 1] = 1.0
    held, present = as_file(q, np.array([False, True, False, True, False]))
    assert present
    # frame 0 takes the first held frame; 2 holds 1; 4 holds 3
    np.testing.assert_allclose(held[:, 0, 0] / held[:, 0, 1], [2, 2, 2, 4, 4])
    np.testing.assert_allclose(np.linalg.norm(held, axis=-1), 1.0)
    assert as_file(q, np.zeros(5, bool))[1] is False


def test_the_l1_is_of_the_rotations_whatever_sign_a_method_writes(chain_motion):
    truth = chain_motion.rotations
    flipped = truth.copy()
    flipped[10:20, 2] *= -1  # the same rotations in the other sign on some cells
    data = rates.Recordings(["chain"], [truth], [(truth, truth)], [(True, True)])
    row, = rates.score(data, lambda a, b, pa, pb, fps, skel: flipped, 30.0, {"chain": chain_motion.skeleton}, 1.0, "m")
    assert l1_distance(flipped, truth) > 0.5  # the quaternions differ ...
    assert row["l1"] < 1e-12 and row["geodesic_deg"] < 1e-5  # ... the rotations do not


def test_recordings_are_drawn_once_per_seed_and_every_method_reduces_the_noise(chain_motion):
    first, again = white_recordings(chain_motion, 0.02, seed=3), white_recordings(chain_motion, 0.02, seed=3)
    np.testing.assert_array_equal(first.views[0][0], again.views[0][0])
    skeletons = {"chain": chain_motion.skeleton}
    raw, = rates.score(first, lambda a, b, pa, pb, fps, skel: a, 30.0, skeletons, 1.0, "view A")
    methods = {"three_line": rates.three_line(9, 2), "self_tuning": rates.self_tuning,
               "fixed_rts": rates.fixed_rts({"q": 100.0, "r": 0.02, "gate": 3.0})}
    for name, method in methods.items():
        row, = rates.score(first, method, 30.0, skeletons, 1.0, name)
        assert row["geodesic_deg"] < raw["geodesic_deg"], name


def test_the_three_line_filter_is_tuned_per_metric_on_the_validation_recordings(chain_motion):
    truth = chain_motion.rotations
    data = white_recordings(chain_motion, 0.03, seed=0)
    skeletons = {"chain": chain_motion.skeleton}
    choice = rates.tune_three_line(data, 30.0, skeletons, 1.0)
    assert set(choice) >= {"geodesic_deg", "mpjpe_mm", "accel_error"}
    grid = [(w, o) for w in rates.SAVGOL_WINDOWS for o in rates.SAVGOL_ORDERS if w <= len(truth)]
    for metric, point in choice.items():
        best = rates.score(data, rates.three_line(*point), 30.0, skeletons, 1.0, "")[0][metric]
        assert all(best <= rates.score(data, rates.three_line(*p), 30.0, skeletons, 1.0, "")[0][metric] + 1e-12
                   for p in grid)


def test_a_cell_above_the_files_rate_samples_a_smooth_motion_not_slerp_kinks():
    from motionrnn.data.resample import resample
    from motionrnn.geometry.quaternion import from_expmap
    from motionrnn.motion import Motion, Skeleton

    def rotations(fps, seconds=2.0):
        t = np.arange(int(seconds * fps) + 1)[:, None, None] / fps
        return from_expmap(np.array([[[0.0, 0.0, 1.0]]]) * np.sin(2 * np.pi * 0.7 * t))

    skeleton = Skeleton(["root"], [-1], [[0.0, 0.0, 0.0]])
    source = Motion("m", skeleton, rotations(30.0), np.zeros((61, 3)), 30.0)
    truth = rotations(120.0)
    spline, slerp = at_rate(source, 120.0), resample(source, 120.0)
    assert spline.fps == 120.0 and spline.num_frames == len(truth) == slerp.num_frames
    angle = lambda q: 2 * np.arctan2(q[:, 0, 3], q[:, 0, 0])  # noqa: E731  (about z)
    accel = lambda q: np.abs(np.diff(angle(q), 2)).mean()  # noqa: E731
    error = lambda q: np.abs(np.diff(angle(q) - angle(truth), 2)).mean()  # noqa: E731
    assert error(spline.rotations) < 0.05 * error(slerp.rotations)  # SLERP's kinks at every source frame
    assert error(slerp.rotations) > 0.1 * accel(truth)
    taken = at_rate(Motion("m", skeleton, rotations(120.0), np.zeros((241, 3)), 120.0), 30.0)
    np.testing.assert_array_equal(taken.rotations, rotations(120.0)[::4])  # an integer ratio keeps frames


def test_the_bias_floor_recordings_carry_the_same_bias_and_nothing_else(chain_motion):
    from motionrnn.data.noise import synthesize_set

    truth = np.repeat(chain_motion.rotations, 25, axis=0)  # 1000 frames: the imprecision averages out
    noise = NoiseConfig(bias_mean=0.02, bias_std=0.0, imprecision_mean=0.01, imprecision_std=0.0, p=0.0)
    full = synthesize_set(["chain"], [truth], noise, seed=4).views[0]
    biased = synthesize_set(["chain"], [truth], rates.bias_only(noise), seed=4).views[0]
    for f, b in zip(full, biased):
        bias = b.rotations - truth
        np.testing.assert_allclose(bias, bias[:1].repeat(len(truth), axis=0), atol=1e-12)  # constant: a bias
        assert np.abs(bias).mean() > 0.01
        rest = (f.rotations - truth - bias).mean(axis=0)  # the full draw: that bias plus zero-mean noise
        assert np.abs(rest).max() < 0.002
    floor = rates.views_mean(biased[0].rotations, biased[1].rotations, True, True, 30.0, chain_motion.skeleton)
    assert floor.shape == truth.shape


def test_the_shared_fits_give_the_self_tuning_row_and_fit_each_recording_once(chain_motion, monkeypatch):
    truth = chain_motion.rotations
    data = white_recordings(chain_motion, 0.02, seed=1)
    skeletons = {"chain": chain_motion.skeleton}
    alone, = rates.score(data, rates.self_tuning, 30.0, skeletons, 1.0, "self_tuning")
    calls = []
    fit = rates.self_tuning_smooth
    monkeypatch.setattr(rates, "self_tuning_smooth", lambda *a, **k: calls.append(1) or fit(*a, **k))
    fits = rates.Fits()
    shared, = rates.score(data, fits.self_tuning, 30.0, skeletons, 1.0, "self_tuning")
    (usable_a, usable_b), base, _ = fits(*data.views[0], *data.present[0], 30.0)
    assert shared == alone and len(calls) == 1  # the second use is the first's fit
    assert usable_a.shape == truth.shape[:2] and usable_b.shape == truth.shape[:2]
    fits.clear()
    fits(*data.views[0], *data.present[0], 30.0)
    assert len(calls) == 2


def test_the_refiner_at_scale_0_is_the_self_tuning_row_and_its_limits_are_rendered(chain_motion):
    import types

    from motionrnn.models.refiner import Refiner
    from motionrnn.pipeline.evaluate_rates import refiner_limits, refiner_method

    data = white_recordings(chain_motion, 0.02, seed=1)
    skeletons = {"chain": chain_motion.skeleton}
    cells = {"chain @ 30 fps, noise 0": {"fps": 30.0, "scale": 0.0,
                                         "base": {"geodesic_deg": 1.0, "mpjpe_mm": 2.0, "accel_error": 3.0},
                                         "unscaled": {"geodesic_deg": 0.9, "mpjpe_mm": 2.0, "accel_error": 3.3}}}
    calibration = {"fps": [30.0], "scale": [0.0], "cells": cells}
    refined = types.SimpleNamespace(model=Refiner(), calibration=calibration, scale_at=lambda fps: (0.0, 30.0))
    fits = rates.Fits()
    base, = rates.score(data, fits.self_tuning, 30.0, skeletons, 1.0, "self_tuning")
    refined_row, = rates.score(data, refiner_method(refined, fits), 30.0, skeletons, 1.0, "self_tuning")
    assert refined_row == base
    text = refiner_limits({"refiner": calibration})
    assert "| chain @ 30 fps, noise 0 | 0 | -10.0% | +0.0% | +10.0% |" in text
    assert "lowers the geodesic error in 1 of 1 cells" in text and "acceleration error in 0" in text
    assert "kept at no rate" in text
