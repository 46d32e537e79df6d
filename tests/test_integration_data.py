"""Checks on the real datasets under data/raw; skipped, with the reason, where they are absent."""

import numpy as np
import pytest

from motionrnn.pipeline.config import compose
from motionrnn.data.resample import resample
from motionrnn.io.asfamc import read_amc, read_asf
from motionrnn.io.bvh import read_bvh
from motionrnn.io.h36m import read_h36m_expmap
from tests.conftest import RAW, ROOT, requires_data
from tests.fixtures import ingest
from tests.fixtures import split as split_motions

pytestmark = pytest.mark.integration


def config(name):
    """A dataset config as the pipeline composes it, pointed at this checkout's data/raw."""
    cfg = compose([f"paths.raw={RAW}"], conf_dir=ROOT / "conf")
    return {**cfg["extra_datasets"], cfg["dataset"]["name"]: cfg["dataset"], "h36m": cfg["prediction_dataset"]}[name]


@requires_data("cmu", "bvh", "01_01.bvh")
def test_forward_kinematics_matches_fairmotion():
    # Not in the `test` extra: fairmotion 0.0.4 pins an ancient torch; `make setup` installs it
    # with --no-deps (pip install --no-deps fairmotion==0.0.4).
    fairmotion_bvh = pytest.importorskip("fairmotion.data.bvh", reason="needs fairmotion: pip install --no-deps "
                                         "fairmotion==0.0.4 (as `make setup` does)")

    path = RAW / "cmu" / "bvh" / "01_01.bvh"
    ours = read_bvh(path)
    theirs = fairmotion_bvh.load(str(path))
    assert [j.name for j in theirs.skel.joints] == list(ours.skeleton.names)
    expected = np.stack(
        [[pose.get_transform(j, local=False)[:3, 3] for j in range(len(ours.skeleton.names))] for pose in theirs.poses]
    )
    assert np.abs(ours.positions() - expected).max() < 1e-4


@requires_data("cmu", "asfamc", "01_01.amc")
def test_asf_amc_legs_match_the_bvh_conversion_of_the_same_trial():
    amc = read_amc(RAW / "cmu/asfamc/01_01.amc", read_asf(RAW / "cmu/asfamc/01.asf"), fps=120)
    bvh = read_bvh(RAW / "cmu/bvh/01_01.bvh")
    # The BVH conversion prepends one frame; its spine above the thorax differs from the ASF
    # by construction, so compare the root and the legs.
    pairs = {"root": "Hips", "lfemur": "LeftUpLeg", "ltibia": "LeftLeg", "lfoot": "LeftFoot", "ltoes": "LeftToeBase",
             "rfemur": "RightUpLeg", "rtibia": "RightLeg", "rfoot": "RightFoot", "thorax": "Spine1"}
    pa, pb = amc.positions(), bvh.positions()[1:]
    for a, b in pairs.items():
        diff = np.abs(pa[:, amc.skeleton.index(a)] - pb[:, bvh.skeleton.index(b)]).max()
        assert diff < 1e-3, (a, b, diff)


@requires_data("h36m")
def test_h36m_test_subject_ingests_with_its_missing_files_listed():
    cfg = dict(config("h36m"), subjects=["S5"])
    result = ingest(cfg)
    assert len(result.motions) == 24
    assert result.missing_files == ["S5/directions_1", "S5/discussion_1", "S5/discussion_2",
                                    "S5/sittingdown_1", "S5/waiting_1", "S5/waiting_2"]
    walking = next(m for m in result.motions if m.name == "S5/walking_1")
    raw = read_h36m_expmap(RAW / "h36m/S5/walking_1.txt.gz")
    # 50 -> 25 fps keeps the even frames of the file.
    down = resample(walking, 25)
    assert np.allclose(np.abs(np.sum(down.rotations * raw.rotations[::2], axis=-1)), 1.0)


@requires_data("cmu", "iclone")
def test_iclone_body_joints_fold_exactly_and_one_motion_is_too_short():
    result = ingest(config("cmu_iclone"))
    assert len(result.motions) == 49
    assert {m.skeleton.num_joints for m in result.motions} == {23}
    # Dropped bones (pelvis, scene root) are static: folding keeps kept joints in place.
    assert max(m.metadata["fold_max_offset_error"] for m in result.motions) < 1e-3
    lengths = {m.name: resample(m, 25).num_frames for m in result.motions}
    assert [name for name, n in lengths.items() if n < 60] == ["002_03"]
    # Files with and without the RL_BoneRoot scene root end up on the same body skeleton.
    with_scene_root = next(m for m in result.motions if m.name == "002_01")
    without = next(m for m in result.motions if m.name == "001_01")
    assert np.allclose(with_scene_root.skeleton.offsets[1:], without.skeleton.offsets[1:], atol=1e-3)
    assert abs(with_scene_root.root_positions[:, 1].mean() - without.root_positions[:, 1].mean()) < 30


@requires_data("cmu", "asfamc")
def test_cmu_asfamc_ingests_both_subjects():
    result = ingest(config("cmu_asfamc"))
    assert sorted(m.subject for m in result.motions) == ["1", "11"]
    assert all(m.fps == 120 for m in result.motions)
    assert result.motions[0].action.startswith("playground")


@requires_data("cmu", "iclone")
def test_paper_noise_on_the_iclone_training_split_has_the_paper_statistics():
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.evaluation.noise import noise_statistics

    cfg = config("cmu_iclone")
    motions = [resample(m, 25) for m in ingest(cfg).motions]
    motions = [m for m in motions if m.num_frames >= 60]
    train = set(split_motions(motions, cfg["split"], seed=0)["train"])
    chosen = [m for m in motions if m.name in train]
    noise = NoiseConfig.from_dict(compose(conf_dir=ROOT / "conf")["noise"])
    stats = noise_statistics(synthesize_set([m.name for m in chosen], [m.rotations for m in chosen], noise, seed=0))
    for view in stats.values():
        assert abs(view["lost_rate"] - noise.p) < 0.002  # ~1.6e5 (frame, joint) cells
        # 33 motions: the mean drawn scale is within 3 standard errors of the configured mean.
        assert abs(view["mean_theta_bias"] - noise.bias_mean) < 3 * noise.bias_std / np.sqrt(len(chosen))
        assert abs(view["mean_theta_imprecision"] - noise.imprecision_mean) < 3 * noise.imprecision_std / np.sqrt(len(chosen))
        assert abs(view["mean_theta_lost"] - noise.lost_mean) < 3 * noise.lost_std / np.sqrt(len(chosen))


@requires_data("h36m", "S5")
def test_zero_velocity_reproduces_the_published_errors():
    from motionrnn.evaluation.prediction import evaluate, zero_velocity
    from motionrnn.evaluation.prediction_report import read_reported

    published = read_reported(ROOT / compose(conf_dir=ROOT / "conf")["paths"]["paper_table3"]).row("Zero-velocity")
    cfg = dict(config("h36m"), subjects=["S5"], actions=["walking", "eating", "smoking", "discussion"])
    motions = [resample(m, 25) for m in ingest(cfg).motions]
    results, missing = evaluate(motions, {"zero_velocity": zero_velocity}, cfg["actions"])
    assert missing == ["discussion"]
    compared = [(a, ms) for a, ms in published.cells if a != "discussion"]
    assert len(compared) == 12
    for action, ms in compared:
        measured = results["zero_velocity"][action][str(ms)]
        assert abs(measured - published.cells[(action, ms)]) <= 0.005, (action, ms, measured)
