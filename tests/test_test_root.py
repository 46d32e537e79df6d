"""dataset.test_root: a second folder whose motions are the test split, never trained on."""

import json

import pytest
import yaml

from motionrnn.errors import ConfigError, UserError
from tests.fixtures import bvh_config, ingest, write_bvh_tree
from tests.fixtures import split as split_motions
from tests.test_stages import params as stage_params

FRACTIONS = {"by": "fraction", "train": 0.6, "validation": 0.2, "test": 0.2}


def test_test_root_motions_are_the_test_split_and_the_rest_splits_by_renormalised_fractions(tmp_path, chain_motion):
    write_bvh_tree(tmp_path / "takes", chain_motion, {f"t{i}": 80 for i in range(8)}, fps=30)
    write_bvh_tree(tmp_path / "held", chain_motion, {"h0": 80, "h1": 90}, fps=30)
    cfg = dict(bvh_config(tmp_path / "takes", joints="auto"), test_root=str(tmp_path / "held"))
    result = ingest(cfg)
    assert result.test_motions == ["h0", "h1"] and len(result.motions) == 10
    assert result.info()["test_root"] == str(tmp_path / "held")
    assert len({m.skeleton.num_joints for m in result.motions}) == 1  # auto joints over both folders
    split = split_motions(result.motions, FRACTIONS, seed=0, test=result.test_motions)
    assert split["test"] == ["h0", "h1"]
    # train 0.6 : validation 0.2 over the 8 others -> 6 : 2
    assert len(split["train"]) == 6 and len(split["validation"]) == 2
    assert not set(split["train"]) & {"h0", "h1"}
    # by subject: the validation subjects' motions, every other one of root in train
    for m in result.motions:
        m.subject = "A" if m.name in ("t0", "t1") else "B"
    by_subject = split_motions(result.motions, {"by": "subject", "validation": ["A"], "test": ["B"]}, 0,
                               test=result.test_motions)
    assert by_subject == {"train": [f"t{i}" for i in range(2, 8)], "validation": ["t0", "t1"], "test": ["h0", "h1"]}
    # test_motions not among the motions (dropped as too short) leave the test split empty: an error
    with pytest.raises(ConfigError, match="test split empty"):
        split_motions(result.motions[:8], FRACTIONS, seed=0, test=["gone"])


def test_test_root_names_must_not_repeat_root_names_and_must_exist(tmp_path, chain_motion):
    write_bvh_tree(tmp_path / "takes", chain_motion, {"a": 80, "b": 80, "c": 80}, fps=30)
    write_bvh_tree(tmp_path / "held", chain_motion, {"b": 80}, fps=30)
    with pytest.raises(UserError, match="are both motion 'b'"):
        ingest(dict(bvh_config(tmp_path / "takes"), test_root=str(tmp_path / "held")))
    with pytest.raises(UserError, match="'test_root'"):
        ingest(dict(bvh_config(tmp_path / "takes"), test_root=str(tmp_path / "nowhere")))
    with pytest.raises(ConfigError, match="'toy.root': must be set"):
        ingest(dict(bvh_config(tmp_path / "takes"), root="???"))


def test_summary_lists_the_tested_motions(tmp_path, chain_motion):
    import subprocess
    import sys

    write_bvh_tree(tmp_path / "takes", chain_motion, {f"t{i}": 300 for i in range(4)}, fps=60)
    write_bvh_tree(tmp_path / "held", chain_motion, {"h_long": 300, "h_short": 60}, fps=60)
    ds = dict(bvh_config(tmp_path / "takes"), test_root=str(tmp_path / "held"))
    params = dict(stage_params(tmp_path), prediction_dataset=ds, dataset=ds, extra_datasets=None)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    for module in ("motionrnn.pipeline.stages.ingest", "motionrnn.pipeline.stages.resample"):
        done = subprocess.run([sys.executable, "-m", module], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / params["paths"]["reports"] / "data/summary.json").read_text())["toy"]
    assert summary["test_root"] == str(tmp_path / "held")
    assert summary["test_motions"] == ["h_long"] and summary["dropped_short_names"] == ["h_short"]
