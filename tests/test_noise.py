import numpy as np
import pytest

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import motion_rng, synthesize_pair, synthesize_set, synthesize_view
from motionrnn.errors import ConfigError
from tests.conftest import random_quaternions

PAPER = NoiseConfig()


def only(**kwargs) -> NoiseConfig:
    """A config with every noise component off except those given."""
    off = dict(bias_mean=0.0, bias_std=0.0, imprecision_mean=0.0, imprecision_std=0.0, p=0.0)
    return NoiseConfig(**{**off, **kwargs})


@pytest.fixture
def clean(rng):
    return random_quaternions(rng, (400, 10))


def test_lost_rate_and_values_match_p_and_theta_l(clean):
    view = synthesize_view(clean, only(p=0.05), np.random.default_rng(1))
    assert view.lost.shape == (400, 10)
    assert abs(view.lost.mean() - 0.05) < 0.01  # 4000 cells: 3 standard errors is 0.01
    diff = (view.rotations - clean)[view.lost]
    assert abs(diff.std() - view.scales["lost"]) < 0.1 and abs(view.scales["lost"] - 1.0) < 0.05
    assert np.allclose(view.rotations[~view.lost], clean[~view.lost])  # nothing else is touched


def test_component_granularity_loses_single_components(clean):
    view = synthesize_view(clean, only(p=0.05, lost_granularity="component"), np.random.default_rng(2))
    changed = ~np.isclose(view.rotations, clean)
    per_cell = changed.sum(axis=-1)[view.lost]
    assert (per_cell < 4).mean() > 0.9  # mostly one component of a joint, not all four


def test_bias_is_constant_over_frames_and_differs_between_motions(clean):
    cfg = only(bias_mean=0.005, bias_std=0.002)
    a = synthesize_view(clean, cfg, motion_rng(0, "walk"))
    b = synthesize_view(clean, cfg, motion_rng(0, "run"))
    bias_a, bias_b = a.rotations - clean, b.rotations - clean
    assert np.allclose(bias_a, bias_a[:1]) and not np.allclose(bias_a[0], bias_b[0])
    assert abs(bias_a.std() - a.scales["bias"]) < 0.25 * a.scales["bias"]


def test_scales_are_drawn_per_motion_around_their_means():
    scales = [synthesize_view(np.tile([1.0, 0, 0, 0], (2, 1, 1)), PAPER, motion_rng(0, str(i))).scales
              for i in range(2000)]
    for key, mean, std in (("bias", 0.005, 0.002), ("imprecision", 0.005, 0.002), ("lost", 1.0, 0.01)):
        values = np.array([s[key] for s in scales])
        assert abs(values.mean() - mean) < 3 * std / np.sqrt(2000) + 1e-4
        assert abs(values.std() - std) < 0.1 * std


def test_imprecision_is_white_by_default_and_ar1_when_asked(clean):
    white = synthesize_view(clean, only(imprecision_mean=0.01), np.random.default_rng(3))
    ar = synthesize_view(clean, only(imprecision_mean=0.01, ar_coefficient=0.8), np.random.default_rng(3))
    for view, rho in ((white, 0.0), (ar, 0.8)):
        noise = (view.rotations - clean).reshape(400, -1)
        lag1 = np.mean([np.corrcoef(noise[1:, k], noise[:-1, k])[0, 1] for k in range(noise.shape[1])])
        assert abs(lag1 - rho) < 0.06
        assert abs(noise.std() - view.scales["imprecision"]) < 0.2 * view.scales["imprecision"]


def test_burst_loss_has_the_configured_rate_and_run_length(rng):
    clean = random_quaternions(rng, (5000, 8))
    view = synthesize_view(clean, only(p=0.05, burst_mean_length=6.0), np.random.default_rng(4))
    assert abs(view.lost.mean() - 0.05) < 0.015
    runs = []
    for j in range(8):
        padded = np.concatenate([[0], view.lost[:, j].astype(int), [0]])
        starts, ends = np.nonzero(np.diff(padded) == 1)[0], np.nonzero(np.diff(padded) == -1)[0]
        runs += list(ends - starts)
    assert 4.5 < np.mean(runs) < 7.5  # overlapping bursts merge, so a little above 6 is expected


def test_dead_views_are_pure_noise_or_missing(clean):
    for mode in ("noise", "missing"):
        cfg = NoiseConfig(dead_view_fraction=1.0, dead_view_mode=mode)
        a, b = synthesize_pair(clean, cfg, np.random.default_rng(5))
        dead, live = (a, b) if a.dead else (b, a)
        assert dead.dead and not live.dead
        assert np.abs(live.rotations - clean).mean() < 0.1
        if mode == "noise":
            assert abs(np.corrcoef(dead.rotations.ravel(), clean.ravel())[0, 1]) < 0.05
            assert dead.valid.all()
        else:
            assert not dead.valid.any() and np.all(dead.rotations == 0)


def test_dead_view_fraction_over_motions(clean):
    cfg = NoiseConfig(dead_view_fraction=0.3)
    data = synthesize_set([f"m{i}" for i in range(400)], [clean[:5]] * 400, cfg, seed=0)
    dead = np.mean([a.dead or b.dead for a, b in data.views])
    assert abs(dead - 0.3) < 0.08


def test_dropped_frames_are_masked_and_zeroed(clean):
    view = synthesize_view(clean, only(dropped_frame_p=0.1), np.random.default_rng(6))
    assert abs((~view.valid).mean() - 0.1) < 0.04
    assert np.all(view.rotations[~view.valid] == 0) and np.allclose(view.rotations[view.valid], clean[view.valid])


def test_renormalize_gives_unit_quaternions(clean):
    view = synthesize_view(clean, NoiseConfig(renormalize=True), np.random.default_rng(7))
    assert np.allclose(np.linalg.norm(view.rotations, axis=-1), 1.0)


def test_views_are_independent_and_seeds_reproduce(clean):
    a, b = synthesize_pair(clean, PAPER, motion_rng(0, "walk"))
    assert abs(np.corrcoef((a.rotations - clean).ravel(), (b.rotations - clean).ravel())[0, 1]) < 0.05
    again = synthesize_set(["walk"], [clean], PAPER, seed=0).views[0]
    assert np.array_equal(again[0].rotations, a.rotations) and np.array_equal(again[1].lost, b.lost)
    other_seed = synthesize_set(["walk"], [clean], PAPER, seed=1).views[0]
    other_epoch = synthesize_set(["walk"], [clean], PAPER, seed=0, epoch=1).views[0]
    assert not np.allclose(other_seed[0].rotations, a.rotations)
    assert not np.allclose(other_epoch[0].rotations, a.rotations)


@pytest.mark.parametrize(
    "key, value, message",
    [("p", -0.1, "probability"), ("p", 1.5, "probability"), ("bias_std", -0.002, "negative"),
     ("lost_mean", -1.0, "negative"), ("jitter", 0.1, "unknown noise component"), ("p", "often", "number"),
     ("lost_granularity", "frame", "joint"), ("ar_coefficient", 1.0, "AR"), ("dead_view_mode", "zero", "missing"),
     ("renormalize", "yes", "true or false"), ("burst_mean_length", 0.5, "at least 1")],
)
def test_bad_noise_config_names_the_key(key, value, message):
    with pytest.raises(ConfigError, match=message) as info:
        NoiseConfig.from_dict({key: value})
    assert info.value.key == f"noise.{key}"


def test_paper_config_file_matches_the_paper():
    from motionrnn.pipeline.config import compose
    from tests.conftest import ROOT

    cfg = NoiseConfig.from_dict(compose(conf_dir=ROOT / "conf")["noise"])
    assert (cfg.bias_mean, cfg.bias_std, cfg.imprecision_mean, cfg.imprecision_std) == (0.005, 0.002, 0.005, 0.002)
    assert (cfg.lost_mean, cfg.lost_std, cfg.p, cfg.renormalize) == (1.0, 0.01, 0.01, False)
    webcam = NoiseConfig.from_dict(compose(["noise=webcam"], conf_dir=ROOT / "conf")["noise"])
    assert webcam.renormalize and webcam.burst_mean_length > 1 and webcam.p == 0.01


def test_noise_mix_overrides_the_noise_and_names_bad_entries():
    from motionrnn.data.noise_config import noise_mix

    base = NoiseConfig().to_dict()
    mix = noise_mix(base, [{"weight": 2}, {"weight": 1, "renormalize": True}])
    assert [w for w, _ in mix] == [2.0, 1.0] and mix[1][1].renormalize and not mix[0][1].renormalize
    with pytest.raises(ConfigError, match=r"smoother.training_mix\[1\].weight"):
        noise_mix(base, [{"weight": 1}, {"renormalize": True}])
    with pytest.raises(ConfigError, match=r"smoother.training_mix\[0\].dead_view_mode"):
        noise_mix(base, [{"weight": 1, "dead_view_mode": "zombie"}])
    with pytest.raises(ConfigError, match="training_mix"):
        noise_mix(base, [])
    assert NoiseConfig(dropped_frame_p=0.1).masks_frames and not NoiseConfig(dead_view_fraction=1.0).masks_frames
