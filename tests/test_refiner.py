"""The refiner: a network shared by every joint over the self-tuning estimate (models/refiner.py),
its calibration against that base (pipeline/refiner_training.py), and `motionrnn smooth
--learned` with it on a skeleton it never saw."""

import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from motionrnn.data.refiner_data import Example, split_of
from motionrnn.geometry.quaternion import from_expmap, qmul
from motionrnn.models.refiner import (RESIDUAL_SCALE, Refiner, corrected, expmap, feature_count, prepared, refine,
                                      refiner_inputs)
from motionrnn.motion import Motion, Skeleton
from motionrnn.evaluation.refiner_calibration import TIE_WEIGHT, calibrate
from motionrnn.evaluation.metrics import motion_metrics
from tests.conftest import ROOT, random_quaternions


def views(rng, frames=90, joints=4, noise=0.01):
    t = np.linspace(0, 3, frames)[:, None, None]
    clean = from_expmap(rng.normal(size=(1, joints, 3)) * np.sin(2 * np.pi * 0.7 * t) * 0.6)
    noisy = [clean + rng.normal(0, noise, clean.shape) for _ in range(2)]
    return clean, [v / np.linalg.norm(v, axis=-1, keepdims=True) for v in noisy]


def test_expmap_is_scipys_rotation_vector():
    rng = np.random.default_rng(1)
    vectors = np.concatenate([rng.normal(size=(20, 3)), np.zeros((1, 3)), 1e-9 * np.ones((1, 3))])
    q = expmap(torch.as_tensor(vectors)).numpy()
    expected = Rotation.from_rotvec(vectors).as_quat()[:, [3, 0, 1, 2]]  # scipy: x, y, z, w
    np.testing.assert_allclose(q, expected, atol=1e-12)


def test_an_untrained_refiner_returns_its_base_and_scale_zero_returns_it_exactly(rng):
    clean, (a, b) = views(rng)
    inputs, base = prepared(a, b, 30.0, [-1, 0, 1, 1])
    model = Refiner(hidden=8)
    np.testing.assert_allclose(refine(model, inputs, base), base, atol=1e-6)
    assert np.array_equal(refine(model, inputs, base, scale=0.0), base)


def test_one_model_runs_on_skeletons_of_any_size_and_each_joint_alone(rng):
    model = Refiner(hidden=8)
    with torch.no_grad():
        model.out.weight.normal_()
    small, large = (torch.as_tensor(rng.normal(size=(1, 40, j, feature_count("none"))), dtype=torch.float32)
                    for j in (3, 11))
    assert model(small).shape == (1, 40, 3, 3) and model(large).shape == (1, 40, 11, 3)
    # shared weights, no mixing of joints: a joint's correction is the same whatever the others are
    alone = model(large[:, :, 4:5])
    torch.testing.assert_close(alone[:, :, 0], model(large)[:, :, 4], atol=1e-5, rtol=1e-5)


def test_the_inputs_hold_each_views_residual_in_the_bases_frame(rng):
    base = random_quaternions(rng, (10, 3))
    offset = rng.normal(0, 0.01, size=(10, 3, 3))
    view = qmul(base, from_expmap(offset))
    noise = type("Noise", (), {"r": np.full((2, 3), 0.005), "cutoff_hz": np.full(3, 2.0)})()
    usable = np.ones((10, 3), bool)
    inputs = refiner_inputs(view, -view, usable, usable, 30.0, base, noise, [-1, 0, 1])
    np.testing.assert_allclose(inputs[..., 0:3] * RESIDUAL_SCALE, offset, atol=1e-6)   # view A
    np.testing.assert_allclose(inputs[..., 3:6] * RESIDUAL_SCALE, offset, atol=1e-6)   # -q is q
    np.testing.assert_allclose(inputs[..., 6:9], offset / 0.01, atol=1e-3)             # in units of 2 r
    lost = usable.copy()
    lost[4, 1] = False
    assert np.all(refiner_inputs(view, view, lost, usable, 30.0, base, noise, [-1, 0, 1])[4, 1, 0:3] == 0)
    assert inputs.shape[-1] == feature_count("none")
    assert refiner_inputs(view, view, usable, usable, 30.0, base, noise, [-1, 0, 1], "parent").shape[-1] == \
        feature_count("parent")


def _example(rng, name, fps):
    clean, (a, b) = views(rng, frames=60, joints=3, noise=0.02)
    skeleton = Skeleton(["r", "s", "h"], [-1, 0, 1], [[0, 0, 0], [0, 1.0, 0], [0, 1.0, 0]])
    inputs, base = prepared(a, b, fps, skeleton.parents)
    return Example(name, "toy", fps, inputs, base.astype(np.float32), clean.astype(np.float32), skeleton, 1000.0)


def test_the_calibration_keeps_a_correction_that_helps_and_drops_one_that_hurts(rng):
    examples = [_example(rng, f"m{i}", fps) for i in range(2) for fps in (30.0, 60.0)]
    base_metrics = {i: motion_metrics(e.base.astype(np.float64), e.clean.astype(np.float64), e.skeleton, 1000.0)
                    for i, e in enumerate(examples)}
    corrections = {}
    for i, e in enumerate(examples):
        # at 30 fps the correction that undoes half the base's error; at 60 fps noise
        error = Rotation.from_quat(e.base[..., [1, 2, 3, 0]].reshape(-1, 4)).inv() * \
            Rotation.from_quat(e.clean[..., [1, 2, 3, 0]].reshape(-1, 4))
        good = error.as_rotvec().reshape(e.base.shape[:2] + (3,)) / RESIDUAL_SCALE / 2
        bad = rng.normal(0, 2.0, size=good.shape)
        corrections[i] = torch.as_tensor(good if e.fps == 30.0 else bad, dtype=torch.float32)
    calibration = calibrate(examples, corrections, [0.0, 0.5, 1.0, 2.0], base_metrics)
    scales = dict(zip(calibration["fps"], calibration["scale"]))
    assert scales == {30.0: 2.0, 60.0: 0.0}  # twice half the error is all of it; noise: none of it
    cell = calibration["cells"]["toy @ 30 fps"]
    assert cell["refined"]["geodesic_deg"] < 0.1 * cell["base"]["geodesic_deg"]
    assert calibration["cells"]["toy @ 60 fps"]["refined"] == calibration["cells"]["toy @ 60 fps"]["base"]
    assert calibration["relative_geodesic"] < 1.0
    worst = [max(c["unscaled"][m] / c["base"][m] for m in ("geodesic_deg", "mpjpe_mm", "accel_error")) - 1
             for c in calibration["cells"].values()]  # "unscaled": scale 1
    assert calibration["shortfall"] != 0  # of the largest scale tried (2), where noise is far from qualifying
    assert calibration["val_loss"] == pytest.approx(calibration["relative_geodesic"]
                                                    + TIE_WEIGHT * calibration["shortfall"])


def test_checkpoints_the_calibration_cannot_tell_apart_are_ranked_by_how_near_the_full_correction_is(rng):
    """Scale 0 at every rate (a loss of 1 each): the correction nearer to qualifying on all three
    errors gives the lower val_loss, so that the checkpoint is not simply the first."""
    examples = [_example(rng, "m", 30.0)]
    base_metrics = {0: motion_metrics(examples[0].base.astype(np.float64), examples[0].clean.astype(np.float64),
                                      examples[0].skeleton, 1000.0)}
    losses = []
    for size in (3.0, 1.0):  # jitter the base: both too much to qualify, the second less
        correction = torch.as_tensor(rng.normal(0, size, size=examples[0].base.shape[:2] + (3,)), dtype=torch.float32)
        calibration = calibrate(examples, {0: correction}, [0.0, 1.0], base_metrics)
        assert calibration["scale"] == [0.0] and calibration["relative_geodesic"] == 1.0
        losses.append(calibration["val_loss"])
    assert losses[1] < losses[0] and all(1.0 < loss < 1.0 + 100 * TIE_WEIGHT for loss in losses)


def test_a_dataset_without_a_split_trains_on_even_chunks_and_validates_on_odd_ones(tmp_path, chain_motion):
    long = chain_motion.take(np.arange(40).repeat(10))  # 400 frames at 30 fps: chunks of 120
    long.name = "long"
    train = split_of([long], tmp_path / "none.json", "train")
    validation = split_of([long], tmp_path / "none.json", "validation")
    assert [m.name for m in train] == ["long[0:120]", "long[240:360]"]
    assert [m.name for m in validation] == ["long[120:240]", "long[360:400]"]


@pytest.fixture(scope="module")
def trained_refiner(smoke_pipeline):
    """The train_refiner stage on the smoke pipeline's data (its toy skeleton and Human3.6M's)."""
    root, cfg = smoke_pipeline
    overrides = ["refiner.max_steps=12", "trainer.val_every_n_epochs=2"]
    done = subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.train_refiner", *overrides], cwd=root,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return root


def test_the_refiner_stage_trains_validates_against_its_base_and_reports_its_calibration(trained_refiner):
    report = json.loads((trained_refiner / "reports" / "train" / "refiner.json").read_text())
    assert report["task"] == "refiner" and report["steps"] == 12
    calibration = report["calibration"]
    assert calibration["fps"] and len(calibration["scale"]) == len(calibration["fps"])
    assert report["best_val_loss"] == pytest.approx(calibration["val_loss"])
    for cell in calibration["cells"].values():  # never worse than the base on validation
        assert all(cell["refined"][m] <= cell["base"][m] for m in ("geodesic_deg", "mpjpe_mm", "accel_error"))


def test_smooth_learned_uses_the_refiner_on_a_skeleton_it_never_saw(trained_refiner, tmp_path):
    from motionrnn.inference import synthetic_recording
    from motionrnn.io.bvh import read_bvh, write_bvh

    rng = np.random.default_rng(3)
    names = ["Hips", "Spine", "Neck", "Head", "LArm", "LHand", "RArm", "RHand"]
    skeleton = Skeleton(names, [-1, 0, 1, 2, 1, 4, 1, 6], rng.normal(size=(8, 3)))
    t = np.linspace(0, 4, 240)[:, None, None]
    clean = Motion("unseen", skeleton, from_expmap(rng.normal(size=(1, 8, 3)) * np.sin(2 * np.pi * t) * 0.5),
                   np.zeros((240, 3)), 60.0)
    for seed in (1, 2):
        write_bvh(synthetic_recording(clean, seed), tmp_path / f"view{seed}.bvh")
    out = tmp_path / "smoothed.bvh"
    done = subprocess.run([sys.executable, "-m", "motionrnn.cli", "smooth", str(tmp_path / "view1.bvh"),
                           str(tmp_path / "view2.bvh"), "-o", str(out), "--checkpoint",
                           str(trained_refiner / "models" / "refiner" / "best.ckpt"), "--report",
                           str(tmp_path / "report.json")], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads((tmp_path / "report.json").read_text())
    smoothed = read_bvh(out)
    assert list(smoothed.skeleton.names) == names and smoothed.num_frames == 240 and smoothed.fps == 60.0
    if report["method"] == "refiner":
        assert "the refiner" in done.stdout and "every joint" in done.stdout
    else:  # calibrated to 0 at 60 fps: the self-tuning estimate, and a note saying so
        assert report["method"] == "self-tuning" and "no better than the self-tuning smoother" in done.stderr
    online = subprocess.run([sys.executable, "-m", "motionrnn.cli", "smooth", str(tmp_path / "view1.bvh"),
                             str(tmp_path / "view2.bvh"), "-o", str(tmp_path / "o.bvh"), "--online", "--checkpoint",
                             str(trained_refiner / "models" / "refiner" / "best.ckpt")], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert online.returncode == 2 and "offline" in online.stderr and not (tmp_path / "o.bvh").exists()


def test_corrected_applies_the_correction_in_the_bases_frame(rng):
    base = torch.as_tensor(random_quaternions(rng, (5, 2)))
    c = torch.as_tensor(rng.normal(size=(5, 2, 3)))
    expected = qmul(base.numpy(), from_expmap(c.numpy() * RESIDUAL_SCALE * 0.5))
    got = corrected(base, c, 0.5).numpy()
    np.testing.assert_allclose(np.abs(np.sum(got * expected, axis=-1)), 1.0, atol=1e-12)


def test_the_refiner_stage_trains_the_same_weights_twice(trained_refiner, tmp_path):
    """Seeded before its model is built: a second run (another folder) gives every weight again."""
    again = tmp_path / "models"
    done = subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.train_refiner", "refiner.max_steps=12",
                           "trainer.val_every_n_epochs=2", f"paths.models={again}",
                           f"paths.reports={tmp_path / 'reports'}"], cwd=trained_refiner,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    first = torch.load(trained_refiner / "models" / "refiner" / "last.ckpt", map_location="cpu", weights_only=False)
    second = torch.load(again / "refiner" / "last.ckpt", map_location="cpu", weights_only=False)
    assert first["global_step"] == second["global_step"] > 0
    assert all(torch.equal(first["state_dict"][k], second["state_dict"][k]) for k in first["state_dict"])
