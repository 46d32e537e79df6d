import numpy as np
import torch

from motionrnn.baselines import filters
from motionrnn.evaluation.metrics import geodesic_deg, position_errors
from motionrnn.geometry import torch_quaternion as TQ
from motionrnn.geometry.quaternion import from_axis_angle, qnormalize, sign_aligned_mean, slerp
from motionrnn.motion import Skeleton


def smooth_motion(frames=80, joints=3):
    t = np.linspace(0, 1, frames)[:, None]
    axis = np.array([0.0, 0.0, 1.0])
    return np.stack([from_axis_angle(axis, 1.5 * np.sin(2 * np.pi * t[:, 0] + j)) for j in range(joints)], axis=1)


def test_numpy_sign_aligned_mean_matches_the_torch_twin(rng):
    a, b = qnormalize(rng.normal(size=(6, 2, 4))), qnormalize(rng.normal(size=(6, 2, 4)))
    wa, wb = rng.uniform(size=6) > 0.3, rng.uniform(size=6) > 0.3
    ours = sign_aligned_mean(a, b, wa, wb)
    twin = TQ.sign_aligned_mean(torch.as_tensor(a), torch.as_tensor(b), torch.as_tensor(wa), torch.as_tensor(wb))
    assert np.allclose(ours, twin.numpy())


def test_median_and_hampel_remove_a_spike_and_keep_the_rest():
    clean = smooth_motion()
    spiky = clean.copy()
    spiky[40, 1] += [0.0, 2.0, -1.0, 0.5]
    for out in (filters.median(spiky, 3), filters.hampel(spiky, 7)):
        assert np.abs(out[40, 1] - clean[40, 1]).max() < 0.05
        assert np.abs(out - clean).max() < 0.1
    assert np.abs(filters.hampel(clean, 7) - clean).max() < 0.02  # a smooth signal is barely touched


def test_low_pass_filters_reduce_white_noise(rng):
    clean = smooth_motion(200)
    noisy = clean + rng.normal(scale=0.02, size=clean.shape)
    base = np.abs(noisy - clean).mean()
    for out in (filters.savgol(noisy, 9), filters.butterworth(noisy, 25.0, 4.0), filters.one_euro(noisy, 25.0, 1.0, 0.5)):
        assert np.abs(out - clean).mean() < base


def test_one_euro_and_norm_gate_are_causal(rng):
    a = qnormalize(rng.normal(size=(30, 2, 4)))
    b = qnormalize(rng.normal(size=(30, 2, 4)))
    valid = np.ones(30, bool)
    changed = a.copy()
    changed[20:] = qnormalize(rng.normal(size=(10, 2, 4)))
    assert np.allclose(filters.one_euro(a, 25, 1, 0.5)[:20], filters.one_euro(changed, 25, 1, 0.5)[:20])
    assert np.allclose(filters.norm_gate(a, b, valid, valid, 0.03)[:20], filters.norm_gate(changed, b, valid, valid, 0.03)[:20])


def test_norm_gate_drops_non_unit_views_and_holds_when_both_are_lost():
    clean = smooth_motion(10, 1)
    a, b = clean.copy(), clean.copy()
    a[3] *= 1.8  # lost in A: the gate uses B
    a[6] *= 1.8
    b[6] *= 0.2  # lost in both: hold frame 5
    out = filters.norm_gate(a, b, np.ones(10, bool), np.ones(10, bool), 0.03)
    assert np.allclose(out[3], clean[3]) and np.allclose(np.abs(np.sum(out[6] * clean[5], -1)), 1.0)


def test_fuse_skips_dropped_frames():
    clean = smooth_motion(10, 2)
    b = np.zeros_like(clean)
    valid_b = np.zeros(10, bool)
    assert np.allclose(filters.fuse(clean, b, np.ones(10, bool), valid_b), clean)


def test_geodesic_and_position_errors():
    truth = smooth_motion(20, 2)
    turn = from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(10.0))
    from motionrnn.geometry.quaternion import qmul

    rotated = qmul(truth, turn)
    assert abs(geodesic_deg(rotated, truth) - 10.0) < 1e-6
    assert abs(geodesic_deg(-truth, truth)) < 1e-6  # sign-invariant
    skeleton = Skeleton(["a", "b"], [-1, 0], [[0, 0, 0], [0, 1.0, 0]])
    assert np.allclose(position_errors(truth, truth, skeleton, 10.0), 0.0, atol=1e-9)
    mpjpe, _ = position_errors(slerp(truth, rotated, 1.0), truth, skeleton, 10.0)
    assert mpjpe > 0


def test_dead_view_limitation_compares_the_smoother_with_view_a_alone(rng):
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.evaluation.smoothing import dead_view_limitation

    clean = [qnormalize(rng.normal(size=(40, 3, 4)))]
    data = synthesize_set(["m"], clean, NoiseConfig(), seed=0)
    a = data.views[0][0].rotations
    perfect = dead_view_limitation(data, lambda va, vb: clean[0], seed=0, name="oracle")
    assert perfect["view_b_noise"]["oracle_l1"] == 0 and perfect["view_b_missing"]["ratio"] == 0
    assert perfect["view_b_noise"]["view_a_l1"] > 0
    follows_a = dead_view_limitation(data, lambda va, vb: va.rotations, seed=0, name="a")
    assert follows_a["view_b_noise"]["ratio"] == follows_a["view_b_missing"]["ratio"] == 1.0
    averages = dead_view_limitation(data, lambda va, vb: (a + vb.rotations) / 2, seed=0, name="mean")
    assert averages["view_b_noise"]["ratio"] > 2  # averaging in a pure-noise view is far worse than A


def test_bias_floor_is_the_error_of_the_bias_alone(rng):
    import dataclasses

    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.evaluation.metrics import l1_distance
    from motionrnn.evaluation.smoothing import bias_floor

    clean = [smooth_motion(60, 3), smooth_motion(50, 3)]
    skeletons = {n: Skeleton(["a", "b", "c"], np.array([-1, 0, 1]), np.eye(3)) for n in ("m0", "m1")}
    noise = NoiseConfig(dead_view_fraction=0.5, dropped_frame_p=0.1)
    data = synthesize_set(["m0", "m1"], clean, noise, seed=0)
    floor = bias_floor(data, noise, 0, skeletons, 1.0)
    full_mean = np.mean([l1_distance(filters.fuse(a.rotations, b.rotations, a.valid, b.valid), c)
                         for (a, b), c in zip(data.views, clean)])
    assert 0 < floor["l1"] < full_mean  # imprecision, lost tracking, dead views and drops add error
    assert floor["mpjpe_mm"] > 0
    unbiased = bias_floor(data, dataclasses.replace(noise, bias_mean=0.0, bias_std=0.0), 0, skeletons, 1.0)
    assert unbiased["l1"] < 1e-6 and unbiased["mpjpe_mm"] < 1e-4  # no bias: the views are the motion


def test_imprecision_only_measures_what_smoothing_over_time_removes(rng, monkeypatch):
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.evaluation import smoothing

    grid = {"q": [1.0, 1e6], "r": [0.02], "gate": [20.0], "norm_tolerance": [None]}  # smooth hard, or hardly
    monkeypatch.setitem(smoothing.CLASSICAL, "kalman_rts", (smoothing.CLASSICAL["kalman_rts"][0], grid))
    skeletons = {n: Skeleton(["a", "b", "c"], np.array([-1, 0, 1]), np.eye(3)) for n in ("slow", "jerky", "tune")}
    slow = smooth_motion(200, 3)
    jerky = qnormalize(slow + rng.normal(scale=0.3, size=slow.shape))  # a new pose every frame: nothing to smooth
    noise = NoiseConfig(imprecision_mean=0.02, imprecision_std=0.0, p=0.3, bias_mean=0.05, dead_view_fraction=0.5,
                        dropped_frame_p=0.2)
    out = {}
    for name, clean in (("slow", slow), ("jerky", jerky)):
        test, tuning = synthesize_set([name], [clean], noise, 0), synthesize_set(["tune"], [clean], noise, 1)
        out[name] = smoothing.imprecision_only(test, tuning, noise, 0, skeletons, 1.0, 25.0)
    for metric in ("geodesic_deg", "mpjpe_mm"):
        assert out["slow"]["kalman_rts"][metric] < 0.6 * out["slow"]["view_mean"][metric]  # smooth: much removed
        # jerky: the tuning chose hardly any smoothing, which gains little
        assert out["jerky"]["kalman_rts"][metric] > 0.9 * out["jerky"]["view_mean"][metric]
    # bias, lost tracking, dead views and drops play no part
    plain = NoiseConfig(imprecision_mean=0.02, imprecision_std=0.0, p=0.0, bias_mean=0.0, bias_std=0.0)
    same = smoothing.imprecision_only(synthesize_set(["slow"], [slow], plain, 0), synthesize_set(["tune"], [slow], plain, 1),
                                      plain, 0, skeletons, 1.0, 25.0)
    assert same == out["slow"]


def test_tuning_set_is_validation_then_training_motions_within_the_frame_budget():
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.evaluation.smoothing import tuning_set

    def motions(names, frames):
        return synthesize_set(names, [smooth_motion(n, 2) for n in frames], NoiseConfig(), 0)

    validation, train = motions(["v0"], [30]), motions(["t0", "t1", "t2"], [20, 40, 10])
    assert tuning_set(validation, train, 1000).names == ["v0", "t0", "t1", "t2"]
    capped = tuning_set(validation, train, 60)
    assert capped.names == ["v0", "t0"]  # t1 would pass the budget: training motions stop there, in order
    assert capped.clean[1] is train.clean[0] and capped.views[1] is train.views[0]
    assert tuning_set(validation, train, 10).names == ["v0"]  # the validation motions always count
