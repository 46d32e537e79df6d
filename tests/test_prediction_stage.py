"""The evaluate_predictor stage on smoke-trained checkpoints: every configured predictor a row
beside the published ones, config errors named by key, and none of the smoother's code loaded."""

import json

import pytest

from motionrnn.errors import ConfigError
from motionrnn.pipeline.codedeps import import_closure
from motionrnn.pipeline.settings import parse
from motionrnn.pipeline.training import train
from tests.conftest import ROOT

COMMITTED_TABLE = ROOT / "conf" / "reported" / "table3.csv"
SHARED_TABLE = ROOT.parent / "shared" / "paper" / "table3.csv"


@pytest.fixture(scope="module")
def trained(smoke_pipeline):
    """The fixture pipeline with an LSTM and a GRU predictor trained (smoke profile) and the
    committed published table."""
    root, cfg = smoke_pipeline
    cfg = json.loads(json.dumps(cfg))
    cfg["paths"]["paper_table3"] = str(COMMITTED_TABLE)
    train(parse(cfg), "predictor", root / "models" / "predictor")
    gru = json.loads(json.dumps(cfg))
    gru["model"]["cell"] = "gru"
    train(parse(gru), "predictor", root / "models" / "predictor_gru")
    return root, cfg


def run_stage(root, cfg, monkeypatch):
    import yaml

    from motionrnn.pipeline.stages import evaluate_predictor

    (root / "params.yaml").write_text(yaml.safe_dump(cfg))
    monkeypatch.chdir(root)
    evaluate_predictor.main()
    return root / "reports" / "prediction"


@pytest.mark.slow  # the fixture trains two predictors
def test_the_default_stage_writes_the_published_rows_beside_the_lstm_and_the_gru(trained, monkeypatch):
    root, cfg = trained
    out = run_stage(root, cfg, monkeypatch)
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics) == ["zero_velocity", "lstm", "gru"] and set(metrics["lstm"]) == {"walking"}
    assert set(metrics["lstm"]["walking"]) == {"80", "160", "320", "400", "560", "1000"}
    table = (out / "table.md").read_text()
    published = [line.split(",")[0] for line in COMMITTED_TABLE.read_text().splitlines()[1:]]
    for method in published:
        assert f"| {method} | reported |" in table
    assert "| lstm | measured | this pipeline |" in table and "| gru | measured | this pipeline |" in table
    assert "| n/a |" in table  # the fixture holds walking only
    assert "cells at or below Our model" in table and "of 4 |" in table  # walking's four cells
    assert "average of 1 actions" in (out / "all_actions.md").read_text()
    assert (out / "error_vs_horizon.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow  # the fixture trains two predictors
def test_only_the_configured_predictors_are_rows(trained, monkeypatch):
    root, cfg = trained
    cfg = json.loads(json.dumps(cfg))
    cfg["evaluation"]["predictors"] = ["predictor_gru"]
    out = run_stage(root, cfg, monkeypatch)
    assert list(json.loads((out / "metrics.json").read_text())) == ["zero_velocity", "gru"]
    table = (out / "table.md").read_text()
    assert "| lstm | measured |" not in table and "| gru | measured |" in table


@pytest.mark.slow
@pytest.mark.parametrize("key, value, message", [
    ("evaluation.predictors", ["predictor", "nowhere"], "nowhere/best.ckpt: no such checkpoint"),
    ("evaluation.predictors", ["predictor", "predictor"], "a second predictor named 'lstm'"),
    ("evaluation.compare_with", ["Our model", "Nobody"], "'Nobody' is not a method"),
    ("paths.paper_table3", "missing.csv", "missing.csv: no such file"),
])
def test_a_bad_evaluation_setting_names_its_key(trained, key, value, message):
    from motionrnn.pipeline.evaluate_prediction import evaluate_predictor

    root, cfg = trained
    cfg = json.loads(json.dumps(cfg))
    section, name = key.split(".")
    cfg[section][name] = value
    cfg["paths"]["reports"] = str(root / "reports_bad")
    with pytest.raises(ConfigError, match=message) as info:
        evaluate_predictor(parse(cfg))
    assert info.value.key == key
    assert not (root / "reports_bad").exists()  # nothing half-written


@pytest.mark.slow
def test_the_stage_module_imports_none_of_the_smoother_stack():
    # Its static import closure (imports inside functions included), as dvc.yaml's code deps are.
    loaded = ["motionrnn." + ".".join(path.with_suffix("").parts).removesuffix(".__init__")
              for path in import_closure("motionrnn.pipeline.stages.evaluate_predictor")]
    assert "motionrnn.pipeline.evaluate_prediction" in loaded
    smoother_stack = ("motionrnn.inference", "motionrnn.baselines", "motionrnn.data.noise", "motionrnn.io.views",
                      "motionrnn.evaluation.smoothing", "motionrnn.evaluation.noise", "motionrnn.pipeline.evaluate_smoothing",
                      "motionrnn.render")
    assert [m for m in loaded if m in smoother_stack or m.startswith(tuple(f"{s}." for s in smoother_stack))] == []


@pytest.mark.skipif(not SHARED_TABLE.is_file(), reason=f"no transcription at {SHARED_TABLE}")
def test_the_committed_table_is_the_shared_transcription():
    assert COMMITTED_TABLE.read_bytes() == SHARED_TABLE.read_bytes()
