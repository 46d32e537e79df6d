"""Takes shorter than the smoother's training window: one padded, masked window each, losses over
their real frames only, evaluation summaries that skip undefined (NaN) acceleration errors, and a
BVH folder of takes down to 2 frames at 25 fps through the pipeline. Datasets of long motions
only must give exactly what they gave before."""

import json
import os

import numpy as np
import pytest
import torch

from motionrnn.data.augment import Augmentation, Symmetry
from motionrnn.data.noise import synthesize_pair, synthesize_set
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.windows import SmoothingWindows, window_index
from motionrnn.evaluation.smoothing import METRICS, choose_parameters, summarize
from motionrnn.evaluation.statistics import paired_comparison
from motionrnn.geometry.quaternion import from_expmap
from motionrnn.geometry.torch_quaternion import forward_kinematics, qnormalize, sign_free_l1
from motionrnn.io.views import NoisySet
from motionrnn.models.losses import PoseLoss, quaternion_l1, sign_invariant_l1
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.motion import Motion, Skeleton
from tests.conftest import random_quaternions
from tests.fixtures import write_bvh_tree

PARENTS = [-1, 0, 1]
OFFSETS = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.5, 0.0]]


def test_the_window_index_of_long_motions_is_unchanged():
    lengths = [30, 35, 31, 64]
    for stride in (1, 7):
        before = [[m, s] for m, n in enumerate(lengths) for s in range(0, n - 30 + 1, stride)]  # the old index
        assert window_index(lengths, 30, stride, short=True).tolist() == before
        assert window_index(lengths, 30, stride).tolist() == before
    # a short motion gives one window from frame 0, in its place; the predictor's index drops it
    assert window_index([31, 5, 30], 30, short=True).tolist() == [[0, 0], [0, 1], [1, 0], [2, 0]]
    assert window_index([31, 5, 30], 30).tolist() == [[0, 0], [0, 1], [2, 0]]


def test_long_motions_serve_the_windows_they_served_before(rng):
    clean = [random_quaternions(rng, (30, 3)), random_quaternions(rng, (34, 3))]
    data = synthesize_set(["a", "b"], clean, NoiseConfig(), seed=0)
    mix = [(1.0, NoiseConfig()), (1.0, NoiseConfig(dropped_frame_p=0.2))]
    ds = SmoothingWindows(data, length=30, mix=mix, seed=3)
    for draw, window in ((0, 0), (5, 3), (9, 5)):
        motion, start = ds.index[window]
        item = ds[(draw, window)]
        generator = np.random.default_rng([3, draw])  # as before: (seed, draw), mix choice, then the views
        noise = mix[generator.choice(2, p=[0.5, 0.5])][1]
        a, b = synthesize_pair(clean[motion][start : start + 30], noise, generator)
        assert torch.equal(item["view_a"], torch.as_tensor(a.rotations, dtype=torch.float32))
        assert torch.equal(item["valid_b"], torch.as_tensor(b.valid))
        assert item["frames"].shape == (30,) and item["frames"].all()


def _short_item_checks(item, frames: int, length: int):
    assert item["frames"].tolist() == [True] * frames + [False] * (length - frames)
    for key in ("view_a", "view_b", "target", "valid_a", "valid_b"):
        assert item[key].shape[0] == length and not item[key][frames:].any()  # zero, invalid padding


def test_a_short_motion_gives_one_padded_window_with_its_mask(rng):
    clean = [random_quaternions(rng, (5, 3)), random_quaternions(rng, (40, 3))]
    data = synthesize_set(["short", "long"], clean, NoiseConfig(), seed=0)
    stored = SmoothingWindows(data, length=30)
    assert stored.index.tolist() == [[0, 0]] + [[1, s] for s in range(11)]
    item = stored[0]
    _short_item_checks(item, 5, 30)
    assert torch.equal(item["target"][:5], torch.as_tensor(clean[0], dtype=torch.float32))
    assert torch.equal(item["view_a"][:5], torch.as_tensor(data.views[0][0].rotations, dtype=torch.float32))
    assert torch.equal(item["valid_a"][:5], torch.as_tensor(data.views[0][0].valid))

    symmetry = Symmetry(swap=np.array([0, 2, 1]), lateral=0, up=1)
    fresh = SmoothingWindows(data, length=30, mix=[(1.0, NoiseConfig(dropped_frame_p=0.3))], seed=0,
                             augment=Augmentation(0.5, (0.8, 1.25), True, symmetry))
    for draw in range(5):
        item = fresh[(draw, 0)]
        _short_item_checks(item, 5, 30)
        assert torch.isfinite(item["view_a"]).all() and (item["valid_a"][:5] | item["valid_b"][:5]).any()


def _batch(rng, lengths, window=30, joints=3):
    """Estimates, targets and real-frame masks of padded windows of the given real lengths."""
    prediction = torch.as_tensor(random_quaternions(rng, (len(lengths), window, joints)), dtype=torch.float64)
    target = torch.as_tensor(random_quaternions(rng, (len(lengths), window, joints)), dtype=torch.float64)
    frames = torch.arange(window)[None] < torch.tensor(lengths)[:, None]
    return prediction, target, frames


def test_the_masked_losses_are_the_losses_of_the_real_frames_alone(rng):
    pose = PoseLoss(torch.tensor(OFFSETS), PARENTS, 1.0, 2.0)
    prediction, target, frames = _batch(rng, [5])
    real = prediction[:, :5], target[:, :5]
    for loss in (quaternion_l1, sign_invariant_l1, pose):
        assert torch.allclose(loss(prediction, target, frames), loss(*real), rtol=1e-12)
    # several windows: the mean over all their real frames (and all their triples of real frames)
    prediction, target, frames = _batch(rng, [30, 5, 2])
    parts = [(prediction[i : i + 1, :n], target[i : i + 1, :n]) for i, n in enumerate([30, 5, 2])]
    l1 = torch.cat([(p - t).abs().sum((-2, -1)).flatten() for p, t in parts]).mean()
    assert torch.allclose(quaternion_l1(prediction, target, frames), l1, rtol=1e-12)
    terms = pose.terms(prediction, target, frames)
    accel = [pose.terms(p, t)["acceleration"] * (len(p[0]) - 2) for p, t in parts[:2]]  # 2 frames: no triple
    assert torch.allclose(terms["acceleration"], sum(accel) / (28 + 3), rtol=1e-12)
    # windows of fewer than 3 frames only: no acceleration term, and nothing undefined
    prediction, target, frames = _batch(rng, [2, 1])
    assert pose.terms(prediction, target, frames)["acceleration"] == 0


def _task(window=30, joints=3):
    torch.manual_seed(0)
    smoother = {"window": window, "fusion": "gate", "features": True, "loss": "sign_invariant", "bidirectional": True,
                "use_masks": True, "taps": [-1, 0, 1], "base": "none", "base_params": None, "position_weight": 1.0,
                "acceleration_weight": 2.0}
    skeleton = {"parents": PARENTS, "offsets_m": OFFSETS}
    return SmootherTask(joints, {"hidden_size": 8, "num_layers": 1, "cell": "lstm"}, smoother,
                        {"lr": 1e-3, "lr_decay": 1.0}, skeleton=skeleton).double()


def test_a_batch_without_padding_takes_the_old_loss_bit_for_bit(rng):
    task = _task()
    prediction, target, frames = _batch(rng, [30, 30])
    prediction.requires_grad_(True)
    batch = {"target": target, "frames": frames}
    loss = task._loss(task.train_loss, prediction, batch)
    (grad,) = torch.autograd.grad(loss, prediction)

    # the loss as it was written before windows were masked, operation for operation (the order
    # of the operations decides the order in which the gradients are summed)
    rotation = sign_free_l1(prediction, target).sum(-1).mean()
    offsets = torch.tensor(OFFSETS).to(prediction)
    p_est = forward_kinematics(qnormalize(prediction), offsets, PARENTS)
    p_gt = forward_kinematics(target, offsets, PARENTS)
    position = (p_est - p_gt).norm(dim=-1).sum(-1).mean()
    accel = (p_est.diff(n=2, dim=-3) - p_gt.diff(n=2, dim=-3)).norm(dim=-1).sum(-1).mean()
    old = rotation + (1.0 * position + 2.0 * accel)
    (old_grad,) = torch.autograd.grad(old, prediction)
    assert torch.equal(loss, old) and torch.equal(grad, old_grad)
    old_val = (prediction - target).abs().sum(dim=(-2, -1)).mean() + task.pose_loss(prediction, target)
    assert torch.equal(task._loss(quaternion_l1, prediction, batch), old_val)


@pytest.mark.filterwarnings(r"ignore:You are trying to `self.log\(\)`")
def test_training_and_validation_steps_count_the_real_frames_of_short_windows(rng):
    clean = [random_quaternions(rng, (5, 3)), random_quaternions(rng, (30, 3))]
    windows = SmoothingWindows(synthesize_set(["short", "long"], clean, NoiseConfig(), seed=0), length=30)
    batch = {k: torch.stack([windows[i][k] for i in range(2)]) for k in windows[0]}
    batch = {k: v.double() if v.is_floating_point() else v for k, v in batch.items()}
    task = _task()
    estimate = task._estimate(batch)
    masked = task._loss(task.train_loss, estimate, batch)
    short, long = (slice(0, 1), slice(None, 5)), (slice(1, 2), slice(None))
    rotation = torch.cat([sign_free_l1(estimate[w], batch["target"][w]).sum(-1).flatten() for w in (short, long)]).mean()
    positions = [task.pose_loss.terms(estimate[w], batch["target"][w]) for w in (short, long)]
    pose = ((5 * positions[0]["position"] + 30 * positions[1]["position"]) / 35
            + 2.0 * (3 * positions[0]["acceleration"] + 28 * positions[1]["acceleration"]) / 31)
    assert torch.allclose(masked, rotation + pose, rtol=1e-10)
    assert torch.isfinite(task.training_step(batch, 0))
    task.validation_step(batch, 0)


def _rows(accel_short=float("nan")):
    rows = []
    for i, motion in enumerate(["m0", "m1", "short", "m3"]):
        for method, shift in (("lstm", 0.0), ("kalman_rts", 0.25)):
            accel = accel_short if motion == "short" else 1.0 + i + shift
            rows.append({"motion": motion, "method": method, "l1": 0.1 * i + shift, "geodesic_deg": 2.0 + i,
                         "mpjpe_mm": 3.0 + shift, "accel_error": accel})
    return rows


def test_summaries_and_comparisons_skip_undefined_acceleration_errors():
    rows = _rows()
    summary = summarize(rows)
    assert summary["lstm"]["accel_error"] == round(np.mean([1.0, 2.0, 4.0]), 5)
    assert summary["lstm"]["l1"] == round(np.mean([0.0, 0.1, 0.2, 0.3]), 5)  # defined everywhere: every motion
    # nothing undefined: exactly the plain mean
    full = _rows(accel_short=3.0)
    assert summarize(full)["kalman_rts"] == {k: round(float(np.mean([r[k] for r in full if r["method"] == "kalman_rts"])), 5)
                                             for k in METRICS}
    comparison = paired_comparison(rows, "lstm", "kalman_rts", n=500)
    without = paired_comparison([r for r in rows if r["motion"] != "short"], "lstm", "kalman_rts", n=500)
    assert comparison["accel_error"] == without["accel_error"] and comparison["accel_error"]["items"] == 3
    assert comparison["l1"]["items"] == 4
    nowhere = paired_comparison([r for r in rows if r["motion"] == "short"], "lstm", "kalman_rts", n=500)
    assert nowhere["accel_error"]["items"] == 0 and np.isnan(nowhere["accel_error"]["mean_difference"])


def test_classical_tuning_skips_motions_without_an_acceleration_error(rng):
    skeleton = Skeleton(["root", "spine", "head"], PARENTS, OFFSETS)
    clean = [qnormalize(torch.as_tensor(random_quaternions(rng, (n, 3)))).numpy() for n in (40, 2)]
    data = synthesize_set(["long", "short"], clean, NoiseConfig(), seed=0)
    skeletons = {"long": skeleton, "short": skeleton}
    methods = ("butterworth", "kalman_rts")
    chosen = choose_parameters(data, 25.0, METRICS, skeletons, methods=methods)
    long_only = NoisySet(data.names[:1], data.clean[:1], data.views[:1])
    assert chosen["accel_error"] == choose_parameters(long_only, 25.0, "accel_error", skeletons, methods=methods)
    nowhere = NoisySet(data.names[1:], data.clean[1:], data.views[1:])
    assert all(p is not None for p in choose_parameters(nowhere, 25.0, "accel_error", skeletons, methods=methods).values())


def _take() -> Motion:
    rng = np.random.default_rng(1)
    skeleton = Skeleton(["Hips", "Spine", "Head", "LeftArm", "LeftHand", "RightArm", "RightHand"],
                        [-1, 0, 1, 1, 3, 1, 5],
                        [[0, 0, 0], [0, 10.0, 0], [0, 5.0, 1.0], [4.0, 2.0, 0], [3.0, 0, 0], [-4.0, 2.0, 0], [-3.0, 0, 0]])
    t = np.linspace(0, 4, 300)[:, None, None]
    rotations = from_expmap(rng.normal(size=(1, 7, 3)) * np.sin(2 * np.pi * t) * 0.8)
    return Motion("take", skeleton, rotations, np.zeros((300, 3)), 60.0)


@pytest.mark.slow
def test_a_folder_of_short_takes_keeps_every_take_of_10_frames_and_trains_and_evaluates(tmp_path):
    from motionrnn.io.store import load_store
    from motionrnn.io.views import load_noisy_set
    from motionrnn.pipeline.settings import parse
    from motionrnn.pipeline.stages import evaluate_smoother
    from motionrnn.pipeline.training import build, train
    from tests.fixtures import prepare_pipeline

    folder = tmp_path / "takes"
    lengths = (2, 5, 12, 300)
    for fps in (60, 120):
        write_bvh_tree(folder, _take(), {f"f{fps}_n{n}": n for n in lengths}, fps=fps)
    split = ["dataset.split.train=0.6", "dataset.split.validation=0.2", "dataset.split.test=0.2"]  # of 5 takes
    cfg = prepare_pipeline(tmp_path, np.random.default_rng(0), _take(),
                           ["dataset=bvh_dir", f"dataset.root={folder}", *split], composed_dataset=True)
    # frames at 25 fps: floor((n - 1) / fps * 25) + 1; kept from 2 (conf/dataset/bvh_dir.yaml)
    expected = {"f60_n5": 2, "f60_n12": 5, "f60_n300": 125, "f120_n12": 3, "f120_n300": 63}
    motions, _ = load_store(tmp_path / "data" / "resampled" / "bvh_dir.npz")
    assert {m.name: m.num_frames for m in motions} == expected
    summary = json.loads((tmp_path / "reports" / "data" / "summary.json").read_text())["bvh_dir"]
    assert summary["dropped_short_frames"] == {"f60_n2": 1, "f120_n2": 1, "f120_n5": 1}

    settings = parse(cfg)
    data, _ = build(settings, "smoother")
    train_set, _ = load_noisy_set(tmp_path / "data" / "noisy" / "train.npz")
    assert min(map(len, train_set.clean)) < 30  # padded windows are trained on
    assert len(data.train) == sum(max(len(c) - 30 + 1, 1) for c in train_set.clean)  # one window per short take
    train(settings, "smoother", tmp_path / "models" / "smoother", tmp_path / "reports" / "train" / "smoother.json")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        evaluate_smoother.main()
    finally:
        os.chdir(cwd)
    metrics = json.loads((tmp_path / "reports" / "smoothing" / "metrics.json").read_text())
    lstm = metrics["methods"][cfg["model"]["cell"]]
    assert all(np.isfinite(lstm[m]) for m in ("l1", "geodesic_deg", "mpjpe_mm"))
    test_set, _ = load_noisy_set(tmp_path / "data" / "noisy" / "test.npz")
    assert np.isfinite(lstm["accel_error"]) == any(len(c) >= 3 for c in test_set.clean)  # NaN: defined for none
    assert (tmp_path / "reports" / "smoothing" / "table.md").is_file()
