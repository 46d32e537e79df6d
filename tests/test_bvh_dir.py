"""Your own BVH folder (`dataset=bvh_dir`, `joints: auto`): the smoothing pipeline end to end on
generated files, and the trained smoother used on one of them with `motionrnn smooth`."""

import json
import os

import numpy as np
import pytest

from motionrnn.cli import main
from motionrnn.geometry.quaternion import from_expmap
from motionrnn.inference import synthetic_recording
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.io.store import load_store
from motionrnn.motion import Motion, Skeleton
from motionrnn.pipeline.settings import parse
from motionrnn.pipeline.training import train
from tests.fixtures import prepare_pipeline

MOVING = ["root", "spine", "head", "arm", "hand"]


def studio_motion(rng) -> Motion:
    """Seven joints; "twist" (between spine and head) and the leaf "finger" never move."""
    skeleton = Skeleton(["root", "spine", "twist", "head", "arm", "hand", "finger"], [-1, 0, 1, 2, 1, 4, 5],
                        [[0, 0, 0], [0, 1.0, 0], [0, 0.2, 0], [0, 0.5, 0.1], [0.4, 0.2, 0], [0.3, 0, 0], [0.1, 0, 0]])
    t = np.linspace(0, 4, 120)[:, None, None]
    rotations = from_expmap(rng.normal(size=(1, 7, 3)) * np.sin(2 * np.pi * t) * 0.8)
    rotations[:, 2] = from_expmap(np.array([0.0, 0.3, 0.0]))  # static, not the identity
    rotations[:, 6] = from_expmap(np.array([0.005, 0.0, 0.0]))  # static (0.3 degrees), below the threshold
    return Motion("studio", skeleton, rotations, np.zeros((120, 3)), 30.0)


@pytest.mark.slow
def test_bvh_dir_with_auto_joints_runs_the_smoothing_pipeline_end_to_end(tmp_path, capsys):
    from motionrnn.pipeline.stages import evaluate_smoother

    rng = np.random.default_rng(0)
    folder = tmp_path / "raw" / "toy"
    cfg = prepare_pipeline(tmp_path, rng, studio_motion(rng), ["dataset=bvh_dir", f"dataset.root={folder}"],
                           composed_dataset=True)
    assert cfg["dataset"]["name"] == "bvh_dir" and cfg["dataset"]["joints"] == "auto"
    assert cfg["dataset"]["root"] == str(folder) and cfg["dataset"]["split"]["seed"] == 0
    motions, _ = load_store(tmp_path / "data" / "resampled" / "bvh_dir.npz")
    assert list(motions[0].skeleton.names) == MOVING and len(motions) == 6
    assert motions[0].metadata["fold_max_offset_error"] < 1e-6  # static joints fold exactly

    train(parse(cfg), "smoother", tmp_path / "models" / "smoother", tmp_path / "reports" / "train" / "smoother.json")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        evaluate_smoother.main()
    finally:
        os.chdir(cwd)
    metrics = json.loads((tmp_path / "reports" / "smoothing" / "metrics.json").read_text())
    assert {"noisy_a", "view_mean", cfg["model"]["cell"]} <= set(metrics["methods"])
    assert (tmp_path / "reports" / "smoothing" / "table.md").is_file()

    clean = read_bvh(folder / "t0.bvh")
    for seed in (1, 2):
        write_bvh(synthetic_recording(clean, seed), tmp_path / f"view{seed}.bvh")
    out = tmp_path / "smoothed.bvh"
    main(["smooth", str(tmp_path / "view1.bvh"), str(tmp_path / "view2.bvh"), "-o", str(out),
          "--checkpoint", str(tmp_path / "models" / "smoother" / "best.ckpt")])
    smoothed = read_bvh(out)
    assert smoothed.skeleton.same_topology(clean.skeleton) and smoothed.num_frames == clean.num_frames
