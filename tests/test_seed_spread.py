"""The seed-spread report's table, from made-up metrics (the evaluation itself is tested elsewhere)."""

import json

from motionrnn.pipeline.seed_spread import best_classical_rows, spread_table
from motionrnn.evaluation.smoothing import CLASSICAL, METRICS


def metrics(offset: float) -> dict[str, float]:
    out = {f"{form}/lstm/{m}": 1.0 + offset for form in ("test", "test_realistic") for m in METRICS}
    out.update({f"test_dead_view/lstm/{case}/ratio": 0.5 + offset for case in ("view_b_noise", "view_b_missing")})
    return out


def test_one_row_per_noise_form_and_metric_with_mean_spread_and_the_classical_rival(tmp_path):
    (tmp_path / "smoothing").mkdir()
    methods = {name: {m: 3.0 for m in METRICS} for name in CLASSICAL}
    methods["kalman_rts"] = {m: 2.0 for m in METRICS}
    methods["view_mean"] = {m: 0.1 for m in METRICS}  # a view, not a classical method
    (tmp_path / "smoothing" / "metrics.json").write_text(json.dumps({"methods": methods}))
    reference = best_classical_rows(tmp_path)
    assert reference["test"]["l1"] == ("kalman_rts", 2.0) and "test_realistic" not in reference
    views_only = {"methods": {"view_mean": methods["view_mean"]}}
    (tmp_path / "smoothing" / "metrics_realistic.json").write_text(json.dumps(views_only))
    assert "test_realistic" not in best_classical_rows(tmp_path)  # written without the classical methods
    lines = spread_table("lstm", {"0": metrics(-0.1), "1": metrics(0.1)}, reference)
    rows = lines[2:]
    assert len(rows) == 2 * len(METRICS) + 2
    assert rows[0] == "| paper noise | l1 | 0.9 | 1.1 | 1 ± 0.14 | kalman_rts 2 |"
    assert rows[len(METRICS)].startswith("| realistic noise | l1 |") and rows[len(METRICS)].endswith("|  |")
    assert rows[-1].startswith("| paper noise | dead view ratio (view_b_missing) | 0.4 | 0.6 | 0.5 ± 0.14 |")
