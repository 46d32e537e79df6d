"""`motionrnn score` on fixture BVH files."""

import json

import pytest

from motionrnn.cli import main
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.scoring import score
from tests.test_inference import noisy, recording


@pytest.fixture
def files(tmp_path):
    truth = recording()
    write_bvh(truth, tmp_path / "truth.bvh")
    write_bvh(noisy(truth, 1), tmp_path / "est.bvh")
    return tmp_path


def test_a_file_against_itself_scores_zero_and_noise_scores_more(files):
    truth = read_bvh(files / "truth.bvh")
    flipped = truth.with_frames(-truth.rotations, truth.root_positions, truth.fps)  # same rotations
    same = score(flipped, truth)
    assert same["l1"] < 1e-9 and same["mpjpe_mm"] < 1e-6 and same["accel_error"] < 1e-6
    noisy_score = score(read_bvh(files / "est.bvh"), truth)
    assert noisy_score["l1"] > 0.01 and noisy_score["geodesic_deg"] > 0.1 and noisy_score["mpjpe_mm"] > 0
    assert same["root_mm"] == 0 and same["root_accel_error"] == 0 and noisy_score["root_mm"] > 0


def test_the_roots_trajectory_is_scored_in_the_world_apart_from_the_root_relative_errors(files):
    truth = read_bvh(files / "truth.bvh")
    shifted = truth.with_frames(truth.rotations, truth.root_positions + [0.0, 0.0, 2.0], truth.fps)
    result = score(shifted, truth, unit_mm=10.0)
    assert result["root_mm"] == pytest.approx(20.0) and result["root_accel_error"] == pytest.approx(0.0, abs=1e-9)
    assert result["mpjpe_mm"] < 1e-6  # a shift of the whole body moves no joint relative to the root


def test_joints_restrict_the_score(files):
    est, truth = read_bvh(files / "est.bvh"), read_bvh(files / "truth.bvh")
    part = score(est, truth, ["root", "spine", "arm"])
    assert part["joints"] == 3 and part["l1"] < score(est, truth)["l1"]


def test_cli_prints_text_and_json(files, capsys):
    main(["score", str(files / "est.bvh"), str(files / "truth.bvh")])
    text = capsys.readouterr().out
    assert "L1 (Eq. 1)" in text and "MPJPE" in text and "acceleration error" in text
    main(["score", str(files / "est.bvh"), str(files / "truth.bvh"), "--json", "--unit-mm", "1000"])
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"l1", "geodesic_deg", "mpjpe_mm", "accel_error", "root_mm"} and result["unit_mm"] == 1000
    assert "root position" in text


def test_mismatches_are_one_line_errors_exit_2(files, capsys):
    truth = read_bvh(files / "truth.bvh")
    write_bvh(truth.take(slice(100)), files / "short.bvh")
    write_bvh(truth.with_frames(truth.rotations, truth.root_positions, 25.0), files / "slow.bvh")
    renamed = truth.with_frames(truth.rotations, truth.root_positions, truth.fps)
    renamed.skeleton = type(truth.skeleton)(["hips", *truth.skeleton.names[1:]], truth.skeleton.parents,
                                            truth.skeleton.offsets)
    renamed.metadata = {}
    write_bvh(renamed, files / "other.bvh")
    cases = {"short.bvh": "frames", "slow.bvh": "fps", "other.bvh": "different skeletons"}
    for name, says in cases.items():
        with pytest.raises(SystemExit) as code:
            main(["score", str(files / name), str(files / "truth.bvh")])
        err = capsys.readouterr().err
        assert code.value.code == 2 and says in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit):
        main(["score", str(files / "est.bvh"), str(files / "truth.bvh"), "--joints", "root,nope"])
    assert "nope" in capsys.readouterr().err


def test_positions_are_measured_from_the_first_joint_that_moves_not_a_still_scene_root():
    """A MotionBuilder-style file: a scene root that never moves, 4.5 m from the hips. A small
    rotation error of that root is not multiplied by its lever arm; on a file whose root moves,
    the root stays the reference."""
    import numpy as np

    from motionrnn.evaluation.metrics import position_errors, reference_joint
    from motionrnn.geometry.quaternion import from_expmap
    from motionrnn.motion import Motion, Skeleton

    rng = np.random.default_rng(0)
    skeleton = Skeleton(["scene", "hips", "spine", "head"], [-1, 0, 1, 2],
                        [[0, 0, 0], [0, 0, 450.0], [0, 10, 0], [0, 10, 0]])  # cm: the hips 4.5 m away
    frames = 50
    t = np.linspace(0, 1, frames)[:, None, None]
    moving = from_expmap(rng.normal(size=(1, 3, 3)) * np.sin(2 * np.pi * t) * 0.5)
    truth = np.concatenate([np.tile([1.0, 0, 0, 0], (frames, 1, 1)), moving], axis=1)
    assert reference_joint(truth, skeleton.parents) == 1
    off = truth.copy()
    off[:, 0] = from_expmap(np.tile([np.radians(2.3), 0, 0], (frames, 1)))  # the scene root 2.3 deg off
    mpjpe, _ = position_errors(off, truth, skeleton, unit_mm=10.0)
    assert mpjpe < 10.0  # 2.3 deg on the body's 20 cm, not on the 4.5 m lever arm (about 180 mm)
    # a root that moves is the reference: its own rotation error moves every joint
    assert reference_joint(truth[:, 1:], [-1, 0, 1]) == 0
    whole = Motion("m", skeleton, truth, np.zeros((frames, 3)), 30.0)
    assert score(whole.with_frames(off, whole.root_positions, 30.0), whole)["mpjpe_mm"] == pytest.approx(mpjpe)
