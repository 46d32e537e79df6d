"""`motionrnn smooth` and `motionrnn predict` on fixture BVH files and checkpoints built in code."""

import numpy as np
import pytest
import pytorch_lightning as pl
import torch

from motionrnn.cli import main
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import motion_rng, synthesize_view
from motionrnn.errors import DataFormatError, UserError
from motionrnn.geometry.kinematics import global_rotations
from motionrnn.geometry.quaternion import from_expmap, qnormalize
from motionrnn.inference import smooth_motions_classical
from motionrnn.learned import load_checkpoint, smooth_motions, smooth_views
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.models.tasks import PredictorTask
from motionrnn.motion import Motion, Skeleton

MODEL = {"hidden_size": 16, "num_layers": 2, "cell": "lstm"}
OPTIM = {"lr": 1e-3, "lr_decay": 1.0}
MODEL_JOINTS = ["root", "spine", "head", "arm", "hand"]  # "twist" is not seen by the model


def recording(frames=150, fps=50.0, seed=0) -> Motion:
    """A slow motion on six joints, one of them ("twist") static but not the identity."""
    rng = np.random.default_rng(seed)
    skeleton = Skeleton(["root", "spine", "twist", "head", "arm", "hand"], [-1, 0, 1, 2, 1, 4],
                        [[0, 0, 0], [0, 1.0, 0], [0, 0.2, 0], [0, 0.5, 0.1], [0.4, 0.2, 0], [0.3, 0, 0]])
    t = np.arange(frames)[:, None, None] / fps
    rotations = from_expmap(rng.normal(size=(1, 6, 3)) * 0.6 * np.sin(2 * np.pi * t / 2.5 + rng.uniform(0, 6, (1, 6, 1))))
    rotations[:, 2] = from_expmap(np.array([0.0, 0.3, 0.0]))
    root = np.concatenate([t[:, 0] * 0.5, np.ones((frames, 1)), np.zeros((frames, 1))], axis=1)
    return Motion("take", skeleton, rotations, root, fps)


def noisy(motion: Motion, seed: int) -> Motion:
    """A recording with the paper's bias and imprecision but no lost tracking: the untrained
    smoother with `fusion: mean` averages the views, which removes Gaussian noise but not outliers."""
    view = synthesize_view(motion.rotations, NoiseConfig(p=0.0), motion_rng(seed, motion.name))
    jitter = np.random.default_rng(seed).normal(scale=0.01, size=motion.root_positions.shape)
    return motion.with_frames(qnormalize(view.rotations), motion.root_positions + jitter, motion.fps)


def save(task: pl.LightningModule, path):
    torch.save({"state_dict": task.state_dict(), "hyper_parameters": dict(task.hparams),
                "pytorch-lightning_version": pl.__version__}, path)
    return path


def smoother_checkpoint(path, joint_names=MODEL_JOINTS, fps=25.0):
    torch.manual_seed(0)
    smoother = {"window": 60, "fusion": "mean", "features": False, "loss": "l1", "bidirectional": False,
                "use_masks": False, "taps": [0, -1], "base": "none", "base_params": None, "position_weight": 0.0,
                "acceleration_weight": 0.0}
    return save(SmootherTask(len(joint_names or MODEL_JOINTS), MODEL, smoother, OPTIM, joint_names, fps), path)


@pytest.fixture
def files(tmp_path):
    truth = recording()
    paths = {}
    for name, motion in (("truth", truth), ("a", noisy(truth, 1)), ("b", noisy(truth, 2))):
        paths[name] = tmp_path / f"{name}.bvh"
        write_bvh(motion, paths[name])
    paths["ckpt"] = smoother_checkpoint(tmp_path / "smoother.ckpt")
    return paths


def position_error(motion: Motion, truth: Motion) -> float:
    """Mean root-relative joint position error over every joint of the hierarchy."""
    p, q = motion.positions(), truth.positions()
    return float(np.linalg.norm((p - p[:, :1]) - (q - q[:, :1]), axis=-1).mean())


def test_smooth_round_trip_keeps_the_hierarchy_and_beats_both_views(files, tmp_path, capsys):
    out = tmp_path / "clean.bvh"
    main(["smooth", str(files["a"]), str(files["b"]), "-o", str(out), "--checkpoint", str(files["ckpt"])])
    assert "150 frames at 50 fps" in capsys.readouterr().out
    smoothed, truth, a, b = (read_bvh(files[k]) if k != "out" else read_bvh(out) for k in ("out", "truth", "a", "b"))
    assert smoothed.skeleton.same_topology(a.skeleton) and smoothed.num_frames == a.num_frames == 150
    assert smoothed.fps == 50 and np.allclose(smoothed.skeleton.offsets, a.skeleton.offsets)
    error, error_a, error_b = (position_error(m, truth) for m in (smoothed, a, b))
    # Returning either view (or a broken fold / unfold) cannot pass: fusing two independent
    # views removes a good part of each one's noise.
    assert error < 0.85 * min(error_a, error_b), (error, error_a, error_b)
    # "twist", which the model does not see, gets the classical estimate of both views, not A's noise
    twist_error = [np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(m.rotations[:, 2] * truth.rotations[:, 2], -1)), 0, 1)))
                   .mean() for m in (smoothed, a)]
    assert twist_error[0] < 0.7 * twist_error[1], twist_error
    # the root's trajectory is smoothed too (whatever smooths the rotations): nearer than the views' mean
    root_error = [np.linalg.norm(root - truth.root_positions, axis=-1).mean()
                  for root in (smoothed.root_positions, (a.root_positions + b.root_positions) / 2)]
    assert root_error[0] < 0.7 * root_error[1], root_error


def test_classical_smoothing_needs_no_model_and_takes_any_skeleton_and_frame_rate(files, tmp_path, capsys):
    truth, a, b = (read_bvh(files[k]) for k in ("truth", "a", "b"))
    errors = {}
    for flags in ([], ["--online"]):
        out = tmp_path / f"classical{len(flags)}.bvh"
        main(["smooth", str(files["a"]), str(files["b"]), "-o", str(out), "--classical", *flags])
        printed = capsys.readouterr().out
        assert "150 frames at 50 fps" in printed and "self-tuning smoother on every joint" in printed
        assert ("causally" if flags else "offline") in printed
        smoothed = read_bvh(out)
        assert smoothed.skeleton.same_topology(a.skeleton) and smoothed.fps == 50 and smoothed.num_frames == 150
        errors[len(flags)] = position_error(smoothed, truth)
        assert errors[len(flags)] < 0.85 * min(position_error(a, truth), position_error(b, truth))
        twist = np.abs(np.sum(smoothed.rotations[:, 2] * a.rotations[:, 2], -1))
        assert not np.allclose(twist, 1.0, atol=1e-6)  # every joint is smoothed, "twist" (no model's) too
    assert errors[0] < errors[1]  # offline, the smoother reads the future too
    # (that online frames after its fitting span depend on no later frame: tests/test_self_tuning.py)
    with pytest.raises(SystemExit) as exit_info:
        main(["smooth", str(files["a"]), str(files["b"]), "-o", str(tmp_path / "x.bvh"), "--classical",
              "--checkpoint", str(files["ckpt"])])
    assert exit_info.value.code == 2 and "leave out --learned and --checkpoint" in capsys.readouterr().err


def test_smooth_with_no_options_is_the_self_tuning_smoother_and_reports_what_it_did(files, tmp_path, capsys):
    import json

    default, explicit = tmp_path / "default.bvh", tmp_path / "classical.bvh"
    main(["smooth", str(files["a"]), str(files["b"]), "-o", str(default), "--report", str(tmp_path / "r.json")])
    line = capsys.readouterr().out
    main(["smooth", str(files["a"]), str(files["b"]), "-o", str(explicit), "--classical"])
    assert read_bvh(default).rotations.tobytes() == read_bvh(explicit).rotations.tobytes()
    assert line.count("\n") == 1 and "self-tuning smoother" in line and "Hz" in line
    assert "noise A " in line and ", B " in line and "deg" in line  # each recording's noise
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["method"] == "self-tuning" and report["checkpoint"] is None
    assert [row["joint"] for row in report["self_tuning"]] == list(read_bvh(files["a"]).skeleton.names)
    assert all(row["views"] == "both" and row["noise_deg_a"] > 0 and row["noise_deg_b"] > 0 and row["cutoff_hz"] > 0
               for row in report["self_tuning"])
    # the root's jitter (0.01 units in each view) is measured from the views' disagreement
    [root] = report["positions"]
    assert root["column"] == "root" and root["views"] == "both" and 0.007 < root["noise_a"] < 0.013, root
    assert "root position: noise" in line


def test_positions_that_move_are_smoothed_and_those_that_stay_put_are_kept(tmp_path):
    """Translation channels of a joint other than the root (a stretching arm) are smoothed like the
    root's trajectory; a still root and translations that are their OFFSETs stay exactly as they are."""
    truth = recording()
    frames, joints = truth.num_frames, truth.skeleton.num_joints
    stretch = np.tile(truth.skeleton.offsets, (frames, 1, 1))
    stretch[:, 4, 0] += 0.1 * np.sin(np.arange(frames) / 10)  # "arm" slides along its bone
    still = np.tile([0.0, 1.0, 0.0], (frames, 1))
    truth = truth.with_frames(truth.rotations, still, truth.fps, stretch)
    views = []
    for seed in (1, 2):
        jitter = np.zeros((frames, joints, 3))
        jitter[:, 4] = np.random.default_rng(seed).normal(scale=0.01, size=(frames, 3))
        views.append(noisy(truth, seed).with_frames(noisy(truth, seed).rotations, still, truth.fps, stretch + jitter))
    result = smooth_motions_classical(*views)
    out = result.motion
    assert np.array_equal(out.root_positions, still)
    kept = [j for j in range(joints) if j != 4]
    assert np.array_equal(out.translations[:, kept], stretch[:, kept])
    errors = [np.linalg.norm(t[:, 4] - stretch[:, 4], axis=-1).mean()
              for t in (out.translations, (views[0].translations + views[1].translations) / 2)]
    assert errors[0] < 0.6 * errors[1], errors
    assert result.positions.names == ["arm"]


def test_a_recording_that_stays_in_place_leaves_the_trajectory_to_the_other():
    """An in-place recording (its root fixed) beside one with root motion: the trajectory is the
    moving view's, smoothed, not the mean of a moving and a still root."""
    truth = recording()
    moving = noisy(truth, 1)
    in_place = noisy(truth, 2)
    in_place = in_place.with_frames(in_place.rotations, np.tile(truth.root_positions[:1], (truth.num_frames, 1)), truth.fps)
    for a, b in ((moving, in_place), (in_place, moving)):
        result = smooth_motions_classical(a, b)
        errors = [np.linalg.norm(root - truth.root_positions, axis=-1).mean()
                  for root in (result.motion.root_positions, moving.root_positions)]
        assert errors[0] < 0.7 * errors[1], errors
        assert result.positions.noise.views == ("b" if a is in_place else "a",)


def test_one_recording_is_smoothed_alone(files, tmp_path, capsys):
    truth, a = read_bvh(files["truth"]), read_bvh(files["a"])
    main(["smooth", str(files["a"]), "-o", str(tmp_path / "one.bvh")])
    assert "from view A alone" in capsys.readouterr().out
    # one view keeps its bias (only a second view shows it): the gain is its imprecision alone
    assert position_error(read_bvh(tmp_path / "one.bvh"), truth) < 0.95 * position_error(a, truth)


def test_a_model_of_another_skeleton_falls_back_to_the_self_tuning_smoother_with_a_note(files, tmp_path, capsys):
    other = smoother_checkpoint(tmp_path / "o.ckpt", ["root", "spine", "head", "arm", "finger"])
    main(["smooth", str(files["a"]), str(files["b"]), "-o", str(tmp_path / "s.bvh"), "--checkpoint", str(other)])
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "note:" in captured.err and "1 of its 5 joints" in captured.err
    assert "self-tuning smoother on every joint" in captured.out


def test_a_model_of_every_joint_needs_no_classical_estimate(files, tmp_path, monkeypatch):
    import motionrnn.inference as inference

    a, b = read_bvh(files["a"]), read_bvh(files["b"])
    every = load_checkpoint(smoother_checkpoint(tmp_path / "all.ckpt", list(a.skeleton.names)), "smoother")
    monkeypatch.setattr(inference, "classical_estimate", lambda *args: pytest.fail("estimated joints nobody sees"))
    assert smooth_motions(every, a, b).motion.num_frames == 150


def test_online_equals_offline_for_the_causal_smoother(files):
    trained = load_checkpoint(files["ckpt"], "smoother")
    a, b = read_bvh(files["a"]), read_bvh(files["b"])
    offline, online = smooth_motions(trained, a, b), smooth_motions(trained, a, b, online=True)
    seen = [a.skeleton.names.index(n) for n in MODEL_JOINTS]
    world = [global_rotations(m.motion.rotations, a.skeleton.parents)[:, seen] for m in (offline, online)]
    assert np.allclose(np.abs(np.sum(world[0] * world[1], -1)), 1.0, atol=1e-6)  # the model's joints: same world rotations
    # the joint the model does not see: the RTS smoother offline, the causal Kalman filter online
    assert not np.allclose(offline.motion.rotations[:, 2], online.motion.rotations[:, 2], atol=1e-5)
    assert online.model_frames == 75  # 150 frames at 50 fps are 75 at the model's 25


def test_chunked_offline_pass_equals_one_pass(files):
    model = load_checkpoint(files["ckpt"], "smoother").model
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 2500, len(MODEL_JOINTS), 4))
    valid = np.ones(2500, bool)
    with torch.no_grad():
        whole, _ = model(*(torch.as_tensor(x, dtype=torch.float32)[None] for x in (a, b)),
                         torch.ones(1, 2500, dtype=torch.bool), torch.ones(1, 2500, dtype=torch.bool))
    assert np.allclose(smooth_views(model, a, b, valid, valid), whole[0].numpy(), atol=1e-5)


def test_views_on_different_skeletons_name_the_joints(files, tmp_path):
    b = read_bvh(files["b"])
    renamed = Motion("b", Skeleton(["root", "spine", "twist", "head", "arm", "wrist"], b.skeleton.parents,
                                   b.skeleton.offsets), b.rotations, b.root_positions, b.fps)
    write_bvh(renamed, tmp_path / "other.bvh")
    trained = load_checkpoint(files["ckpt"], "smoother")
    with pytest.raises(UserError, match=r"only in a: \['hand'\]; joints only in other: \['wrist'\]"):
        smooth_motions(trained, read_bvh(files["a"]), read_bvh(tmp_path / "other.bvh"))


def test_different_lengths_are_trimmed_to_the_shorter_with_a_warning(files, caplog):
    trained = load_checkpoint(files["ckpt"], "smoother")
    a, b = read_bvh(files["a"]), read_bvh(files["b"])
    short = b.with_frames(b.rotations[:120], b.root_positions[:120], b.fps)
    assert smooth_motions(trained, a, short).motion.num_frames == 120
    assert "trimmed to 120" in caplog.text


def test_a_view_at_another_rate_is_resampled_to_view_as_with_a_warning(files, caplog):
    trained = load_checkpoint(files["ckpt"], "smoother")
    a, b = read_bvh(files["a"]), read_bvh(files["b"])
    half = b.with_frames(b.rotations[::2], b.root_positions[::2], b.fps / 2)
    smoothed = smooth_motions(trained, a, half).motion
    assert smoothed.num_frames == 149 and smoothed.fps == a.fps  # the half-rate view ends a frame early
    assert f"at {b.fps / 2:g} fps: b resampled to {a.fps:g} fps" in caplog.text


def test_checkpoint_of_another_skeleton_or_without_joint_names_is_a_clear_error(files, tmp_path):
    other = load_checkpoint(smoother_checkpoint(tmp_path / "o.ckpt", ["root", "spine", "head", "arm", "finger"]),
                            "smoother")
    with pytest.raises(DataFormatError, match=r"lacks joints \['finger'\]"):
        smooth_motions(other, read_bvh(files["a"]), read_bvh(files["b"]))
    with pytest.raises(DataFormatError, match="does not record the joint names"):
        load_checkpoint(smoother_checkpoint(tmp_path / "old.ckpt", None, None), "smoother")
    with pytest.raises(UserError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "missing.ckpt", "smoother")


def test_cli_errors_are_one_line_exit_2(files, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["smooth", str(files["a"]), str(files["b"]), "-o", str(tmp_path / "x.txt"), "--checkpoint", str(files["ckpt"])])
    assert exit_info.value.code == 2 and "must end in .bvh" in capsys.readouterr().err
    assert not (tmp_path / "x.txt").exists()


def test_predict_writes_observed_plus_n_frames(files, tmp_path, capsys):
    torch.manual_seed(0)
    predictor = {"velocity": True, "observed": 50, "predicted": 10, "loss_on_observed": False,
                 "teacher_forcing": {"start": 1.0, "decay": 1.0}}
    ckpt = save(PredictorTask(len(MODEL_JOINTS), MODEL, predictor, OPTIM, MODEL_JOINTS, 25.0), tmp_path / "p.ckpt")
    out = tmp_path / "continued.bvh"
    main(["predict", str(files["truth"]), "--frames", "20", "-o", str(out), "--checkpoint", str(ckpt)])
    assert "75 observed + 20 predicted frames at 25 fps" in capsys.readouterr().out
    continued, truth = read_bvh(out), read_bvh(files["truth"])
    assert continued.num_frames == 75 + 20 and continued.fps == 25
    assert continued.skeleton.same_topology(truth.skeleton)
    assert np.allclose(np.abs(np.sum(continued.rotations[:75] * truth.rotations[::2], -1)), 1.0, atol=1e-5)
    assert np.allclose(continued.root_positions[75:], truth.root_positions[-2])  # held: the last observed frame


def test_a_recording_that_started_earlier_is_aligned_and_the_offset_reported(tmp_path, caplog, capsys):
    import json

    truth = recording(frames=300)
    b = noisy(truth, 2)
    before = noisy(recording(frames=12, seed=5), 3)  # 12 frames of something else before the take
    paths = {name: tmp_path / f"{name}.bvh" for name in ("truth", "a", "b", "aligned", "as_is", "forced")}
    write_bvh(truth, paths["truth"])
    write_bvh(noisy(truth, 1), paths["a"])
    write_bvh(b.with_frames(np.concatenate([before.rotations, b.rotations]),
                            np.concatenate([before.root_positions, b.root_positions]), b.fps), paths["b"])
    report = tmp_path / "r.json"
    main(["smooth", str(paths["a"]), str(paths["b"]), "-o", str(paths["aligned"]), "--report", str(report)])
    assert "b runs 12 frames (0.24 s) behind a: aligned" in caplog.text
    assert json.loads(report.read_text())["offset_frames"] == 12
    main(["smooth", str(paths["a"]), str(paths["b"]), "-o", str(paths["as_is"]), "--offset", "0"])
    aligned, as_is = read_bvh(paths["aligned"]), read_bvh(paths["as_is"])
    assert aligned.num_frames == as_is.num_frames == 300
    assert position_error(aligned, truth) < 0.5 * position_error(as_is, truth)
    # a given offset is taken as it is: view A's first 5 frames have no frame of B beside them
    main(["smooth", str(paths["a"]), str(paths["b"]), "-o", str(paths["forced"]), "--offset", "-5"])
    assert read_bvh(paths["forced"]).num_frames == 295
    capsys.readouterr()
    for bad in (["--offset", "400"], ["--offset", "x"]):
        with pytest.raises(SystemExit) as exit_info:
            main(["smooth", str(paths["a"]), str(paths["b"]), "-o", str(tmp_path / "bad.bvh"), *bad])
        assert exit_info.value.code == 2 and ("no frame that both" in capsys.readouterr().err or bad[1] == "x")
    with pytest.raises(SystemExit):
        main(["smooth", str(paths["a"]), "-o", str(tmp_path / "bad.bvh"), "--offset", "3"])
    assert "--offset pairs two recordings" in capsys.readouterr().err
    assert not (tmp_path / "bad.bvh").exists()


def test_a_long_slow_view_b_is_resampled_only_where_it_can_pair_with_a_short_fast_view_a(chain_motion, monkeypatch):
    import motionrnn.inference as inference
    from motionrnn.data.resample import resample

    fast = resample(chain_motion, 1000.0).take(slice(0, 3))  # 3 ms of A
    slow = chain_motion.with_frames(np.tile(chain_motion.rotations, (10, 1, 1)),
                                    np.tile(chain_motion.root_positions, (10, 1)), 1.0)  # 400 s of B
    resampled = []

    def recording(motion, fps):
        resampled.append(motion.num_frames)
        return resample(motion, fps)

    monkeypatch.setattr(inference, "resample", recording)
    a, b, _ = inference.paired_views(fast, slow, offset=0)
    assert a.num_frames == b.num_frames == 3
    assert resampled == [3]  # B's first 3 s (A's 3 ms and the 2-frame margin), not its 400 s: 400,000 frames at 1 kHz
    a, b, _ = inference.paired_views(fast, slow)  # the offset searched: B's first MAX_OFFSET_SECONDS too
    assert resampled[-1] <= inference.MAX_OFFSET_SECONDS + 3 and b.num_frames == 3
