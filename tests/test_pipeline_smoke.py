"""The whole DVC pipeline, smoke profile, in a temporary copy of the repository: a stage that
breaks cannot land."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import RAW, ROOT, requires_data

pytestmark = [pytest.mark.integration, pytest.mark.slow]


@requires_data("h36m")
@requires_data("cmu", "iclone")
def test_smoke_profile_dvc_repro_of_the_whole_pipeline(tmp_path):
    copy = tmp_path / "repo"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for name in filter(None, files.split("\0")):
        target = copy / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if (ROOT / name).is_file():
            shutil.copy2(ROOT / name, target)
    (copy / "data").mkdir(exist_ok=True)
    (copy / "data" / "raw").symlink_to(RAW.resolve())
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")

    def run(*cmd):
        done = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=1200)
        assert done.returncode == 0, f"{' '.join(cmd)}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        return done.stdout

    run("git", "init", "-q")
    run(sys.executable, "-m", "motionrnn.pipeline.config", "trainer=smoke", "ablation.trainer=smoke")
    run("dvc", "repro", "--force")
    assert "up to date" in run("dvc", "status")  # a second run would do nothing
    summary = json.loads((copy / "reports/data/summary.json").read_text())
    assert summary["h36m"]["motions"] == 189 and summary["cmu_iclone"]["motions"] == 48
    for report in ("reports/prediction/metrics.json", "reports/smoothing/metrics.json", "reports/train/predictor.json",
                   "reports/train/smoother.json", "reports/smoothing/frames.png", "reports/ablation/noise_cell.png"):
        assert (copy / report).is_file(), report
    assert json.loads((copy / "reports/train/smoother.json").read_text())["profile"] == "smoke"
    assert "lstm" in run("dvc", "metrics", "show")
    ablation = (copy / "reports/ablation/noise_cell.md").read_text()
    assert "2 jobs, 2 finished" in ablation and "| smoother | gru | 1 |" in ablation  # the smoke profile: one level
