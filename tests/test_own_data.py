"""A user's own BVH folders and nothing else (no data/raw at all): the documented command
`make own-data BVH=... TEST=... FPS=...` trains and evaluates the smoother (smoke profile) in a temporary
copy of the repository, `motionrnn smooth` uses the trained checkpoint, and a new file in the
folder makes `dvc status` report `ingest` changed."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motionrnn.geometry.quaternion import from_expmap
from motionrnn.inference import synthetic_recording
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.motion import Motion, Skeleton
from tests.conftest import ROOT
from tests.fixtures import write_bvh_tree


def take(rng) -> Motion:
    skeleton = Skeleton(["Hips", "Spine", "Head", "LeftArm", "LeftHand"], [-1, 0, 1, 1, 3],
                        [[0, 0, 0], [0, 10.0, 0], [0, 5.0, 1.0], [4.0, 2.0, 0], [3.0, 0, 0]])
    t = np.linspace(0, 4, 120)[:, None, None]
    rotations = from_expmap(rng.normal(size=(1, 5, 3)) * np.sin(2 * np.pi * t) * 0.8)
    return Motion("take", skeleton, rotations, np.zeros((120, 3)), 30.0)


def copy_repository(target: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for name in filter(None, files.split("\0")):
        if (ROOT / name).is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, target / name)


@pytest.mark.slow
def test_own_bvh_folder_trains_evaluates_and_smooths_with_the_documented_command(tmp_path):
    rng = np.random.default_rng(0)
    motion = take(rng)
    takes, held_out = tmp_path / "my takes", tmp_path / "held out"   # a space in the path, as users have
    write_bvh_tree(takes, motion, {f"take{i}": 150 + 10 * i for i in range(5)}, fps=30)
    write_bvh_tree(held_out, motion, {"final_a": 140, "final_b": 170}, fps=30)
    repo = tmp_path / "repo"
    copy_repository(repo)
    assert not (repo / "data" / "raw").exists()
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               OMP_NUM_THREADS="1")

    def run(*cmd):
        done = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, f"{' '.join(cmd)}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        return done.stdout

    run("git", "init", "-q")
    # `-o setup`: the test's interpreter is the environment; make must not build a .venv
    run("make", "-o", "setup", "own-data", f"BVH={takes}", f"TEST={held_out}", "PROFILE=smoke", "FPS=30")

    summary = json.loads((repo / "reports/data/summary.json").read_text())
    assert list(summary) == ["bvh_dir"] and summary["bvh_dir"]["motions"] == 7
    assert summary["bvh_dir"]["test_motions"] == ["final_a", "final_b"]
    splits = json.loads((repo / "data/splits/bvh_dir.json").read_text())
    assert splits["test"] == ["final_a", "final_b"] and not set(splits["train"]) & set(splits["test"])
    assert "Test motions: final_a, final_b." in (repo / "reports/smoothing/table.md").read_text()
    assert json.loads((repo / "reports/train/predictor.json").read_text())["skipped"]
    assert "skipped" in (repo / "reports/prediction/table.md").read_text()
    assert json.loads((repo / "reports/train/smoother.json").read_text())["profile"] == "smoke"
    assert "up to date" in run("dvc", "status", "evaluate_smoother", "evaluate_predictor")

    clean = read_bvh(held_out / "final_a.bvh")
    for seed in (1, 2):
        write_bvh(synthetic_recording(clean, seed), tmp_path / f"view{seed}.bvh")
    printed = run(sys.executable, "-m", "motionrnn.cli", "smooth", str(tmp_path / "view1.bvh"),
                  str(tmp_path / "view2.bvh"), "-o", str(tmp_path / "smoothed.bvh"), "--checkpoint",
                  "models/smoother/best.ckpt")
    assert "at its 30 fps" in printed  # FPS=30: trained at the takes' own rate, no resampling round trip
    smoothed = read_bvh(tmp_path / "smoothed.bvh")
    assert smoothed.skeleton.same_topology(clean.skeleton) and smoothed.num_frames == clean.num_frames

    write_bvh_tree(takes, motion, {"take_new": 160}, fps=30)
    status = run("dvc", "status", "ingest")
    assert "ingest:" in status and "modified:" in status
