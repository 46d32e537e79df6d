"""The ingest and resample stages, run as DVC runs them, on tiny datasets."""

import json
import subprocess
import sys

import numpy as np

import pytest
import yaml

from tests.fixtures import bvh_config, h36m_config, write_bvh_tree, write_h36m_tree


def params(tmp_path, resample=None, noise=None, subjects=("S1", "S5")):
    """The pipeline's configuration (conf/ composed) on the tiny datasets under ``tmp_path``."""
    from motionrnn.pipeline.config import compose
    from tests.conftest import ROOT

    h36m = dict(h36m_config(tmp_path / "raw" / "h36m", subjects=subjects),
                split={"by": "subject", "validation": ["S11"], "test": ["S5"]})
    toy = dict(bvh_config(tmp_path / "raw" / "toy", joints=["root", "spine", "head"]),
               split={"by": "fraction", "train": 0.6, "validation": 0.2, "test": 0.2})
    cfg = compose(["trainer=smoke"], conf_dir=ROOT / "conf")
    return dict(cfg, prediction_dataset=h36m, dataset=toy, extra_datasets={}, noise={**cfg["noise"], **(noise or {})},
                paths=dict(cfg["paths"], raw="raw", test_root="raw"),
                resample=resample or {"fps": 25, "min_frames": 60})


def run(module, cwd):
    return subprocess.run([sys.executable, "-m", module], cwd=cwd, capture_output=True, text=True)


def test_ingest_then_resample_writes_stores_and_summary(tmp_path, rng, chain_motion):
    write_h36m_tree(tmp_path / "raw" / "h36m", rng, {"S1/walking_1": 200, "S1/walking_2": 121, "S5/walking_1": 150})
    write_bvh_tree(tmp_path / "raw" / "toy", chain_motion, {"long": 300, "short": 100}, fps=60)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params(tmp_path)))
    for module in ("motionrnn.pipeline.stages.ingest", "motionrnn.pipeline.stages.resample"):
        done = run(module, tmp_path)
        assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "reports/data/summary.json").read_text())
    assert summary["h36m"]["motions"] == 3 and summary["h36m"]["fps"] == 25
    assert summary["h36m"]["frames"] == 100 + 61 + 75  # even frames of 200, 121 and 150
    assert summary["h36m"]["missing_files"] == ["S5/walking_2"]
    # 100 frames at 60 fps last 1.65 s: 42 frames at 25 fps, under the 60-frame minimum.
    assert summary["toy"]["motions"] == 1 and summary["toy"]["dropped_short"] == 1
    assert summary["toy"]["dropped_short_names"] == ["short"] and summary["toy"]["joints"] == 3
    assert summary["toy"]["duration_s"] == round(125 / 25, 3)  # floor(299 / 60 * 25) + 1 = 125 frames


def test_nonsense_parameter_is_one_line_exit_2_and_writes_nothing(tmp_path, rng, chain_motion):
    write_h36m_tree(tmp_path / "raw" / "h36m", rng, {"S1/walking_1": 200})
    write_bvh_tree(tmp_path / "raw" / "toy", chain_motion, {"long": 300}, fps=60)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params(tmp_path, {"fps": -5, "min_frames": 60})))
    for stage in ("ingest", "resample"):  # every stage checks the whole configuration before any work
        done = run(f"motionrnn.pipeline.stages.{stage}", tmp_path)
        assert done.returncode == 2
        assert "resample.fps" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "reports").exists() and not (tmp_path / "data/resampled").exists()


def test_missing_dataset_folder_is_a_clear_error(tmp_path):
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params(tmp_path)))
    done = run("motionrnn.pipeline.stages.ingest", tmp_path)
    assert done.returncode == 2
    assert "h36m" in done.stderr and "does not exist" in done.stderr and "Traceback" not in done.stderr


def prepare_noise_inputs(tmp_path, rng, chain_motion, noise):
    write_h36m_tree(tmp_path / "raw" / "h36m", rng, {f"{s}/walking_1": 130 for s in ("S1", "S5", "S11")})
    write_bvh_tree(tmp_path / "raw" / "toy", chain_motion, {f"t{i}": 200 + 10 * i for i in range(5)}, fps=50)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params(tmp_path, noise=noise, subjects=("S1", "S5", "S11"))))
    for module in ("motionrnn.pipeline.stages.ingest", "motionrnn.pipeline.stages.resample"):
        assert run(module, tmp_path).returncode == 0


@pytest.mark.slow
def test_synthesize_noise_writes_splits_views_and_report(tmp_path, rng, chain_motion):
    from motionrnn.io.views import load_noisy_set

    prepare_noise_inputs(tmp_path, rng, chain_motion, {"p": 0.05})
    done = run("motionrnn.pipeline.stages.synthesize_noise", tmp_path)
    assert done.returncode == 0, done.stderr
    splits = json.loads((tmp_path / "data/splits/toy.json").read_text())
    assert [len(splits[s]) for s in ("train", "validation", "test")] == [3, 1, 1]
    assert json.loads((tmp_path / "data/splits/h36m.json").read_text())["test"] == ["S5/walking_1"]
    test_set, info = load_noisy_set(tmp_path / "data/noisy/test.npz")
    assert test_set.names == splits["test"]
    skeleton = {k: info.pop(k) for k in ("parents", "mean_offsets")}  # the training loss's skeleton
    assert info == {"dataset": "toy", "split": "test", "joint_names": ["root", "spine", "head"], "fps": 25.0}
    assert skeleton["parents"] == [-1, 0, 1] and np.array(skeleton["mean_offsets"]).shape == (3, 3)
    report = json.loads((tmp_path / "reports/data/noise.json").read_text())
    assert report["noise"]["p"] == 0.05 and set(report["train"]) == {"a", "b"}
    assert abs(report["train"]["a"]["lost_rate"] - 0.05) < 0.03
    assert (tmp_path / "reports/data/noise_example.png").read_bytes()[:4] == b"\x89PNG"
    again = run("motionrnn.pipeline.stages.synthesize_noise", tmp_path)  # same seed, same bytes
    assert again.returncode == 0
    assert load_noisy_set(tmp_path / "data/noisy/test.npz")[0].views[0][0].rotations.tobytes() == \
        test_set.views[0][0].rotations.tobytes()


def test_synthesize_noise_rejects_bad_noise_before_any_work(tmp_path, rng, chain_motion):
    prepare_noise_inputs(tmp_path, rng, chain_motion, {"p": 0.01})
    cfg = yaml.safe_load((tmp_path / "params.yaml").read_text())
    cfg["noise"]["p"] = 1.5
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(cfg))
    done = run("motionrnn.pipeline.stages.synthesize_noise", tmp_path)
    assert done.returncode == 2 and "noise.p" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "data/noisy").exists() and not (tmp_path / "data/splits").exists()
