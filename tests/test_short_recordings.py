"""Short recordings: a dataset's own minimum length, and every dropped file listed with its length."""

import json

import yaml

from tests.fixtures import write_bvh_tree, write_h36m_tree
from tests.test_stages import params, run


def test_dropped_files_are_listed_with_their_lengths_and_summarised_on_stderr(tmp_path, rng, chain_motion):
    write_h36m_tree(tmp_path / "raw" / "h36m", rng, {"S1/walking_1": 200, "S5/walking_1": 150})
    write_bvh_tree(tmp_path / "raw" / "toy", chain_motion, {"long": 300, "short": 100, "tiny": 40}, fps=60)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params(tmp_path)))
    assert run("motionrnn.pipeline.stages.ingest", tmp_path).returncode == 0
    done = run("motionrnn.pipeline.stages.resample", tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "reports/data/summary.json").read_text())["toy"]
    assert summary["dropped_short_frames"] == {"short": 42, "tiny": 17} and summary["min_frames"] == 60
    assert "toy: dropped 2 of 3 motions shorter than 60 frames" in done.stderr


def test_a_dataset_min_frames_overrides_the_default_for_that_dataset_only(tmp_path, rng, chain_motion):
    write_h36m_tree(tmp_path / "raw" / "h36m", rng, {"S1/walking_1": 200, "S1/walking_2": 100})
    write_bvh_tree(tmp_path / "raw" / "toy", chain_motion, {"long": 300, "short": 100}, fps=60)
    cfg = params(tmp_path)
    cfg["dataset"]["min_frames"] = 30
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(cfg))
    assert run("motionrnn.pipeline.stages.ingest", tmp_path).returncode == 0
    assert run("motionrnn.pipeline.stages.resample", tmp_path).returncode == 0
    summary = json.loads((tmp_path / "reports/data/summary.json").read_text())
    assert summary["toy"]["motions"] == 2 and summary["toy"]["min_frames"] == 30
    assert summary["h36m"]["dropped_short_frames"] == {"S1/walking_2": 50}
    cfg["dataset"]["min_frames"] = 0
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(cfg))
    done = run("motionrnn.pipeline.stages.resample", tmp_path)
    assert done.returncode == 2 and "dataset.min_frames" in done.stderr
