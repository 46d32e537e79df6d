"""reports/README.md: the index of the current results, written by the report_index stage from the
files the evaluation stages wrote (no number in it typed by hand): the headline tables, what each
model cost to train, and where every report and figure is."""

from __future__ import annotations

import json
from pathlib import Path

from motionrnn.evaluation.smoothing import METRICS
from motionrnn.io.files import write_text
from motionrnn.markdown import table_lines

HORIZONS = ("80", "160", "320", "400")
LABELS = {"l1": "L1", "geodesic_deg": "geodesic (deg)", "mpjpe_mm": "MPJPE (mm)", "accel_error": "accel. (mm/frame²)"}


def _json(path: Path):
    return json.loads(path.read_text()) if path.is_file() else None


def prediction_section(reports: Path) -> list[str]:
    table = reports / "prediction" / "table.md"
    if not table.is_file():
        return []
    lines = ["## Prediction (Human3.6M, S5, Euler-angle error)", "",
             "The paper's Table 3 (reported rows, with their sources) beside the rows this pipeline measured "
             "([prediction/table.md](prediction/table.md); all 15 actions: "
             "[prediction/all_actions.md](prediction/all_actions.md)):", ""]
    lines += [line for line in table.read_text().splitlines() if line.startswith("|")]
    long_runs = reports / "prediction" / "long" / "README.md"
    if long_runs.is_file():
        lines += ["", "The predictor trained longer than `make repro` allows (by hand): "
                      "[prediction/long/README.md](prediction/long/README.md)."]
    return lines + ["", "![error against horizon](prediction/error_vs_horizon.png)", ""]


def smoothing_section(reports: Path) -> list[str]:
    forms = {"the paper's noise": _json(reports / "smoothing" / "metrics.json"),
             "realistic noise": _json(reports / "smoothing" / "metrics_realistic.json")}
    if not all(forms.values()):
        return []
    lines = ["## Smoothing, the paper's protocol (CMU at 25 fps, test performers)", "",
             "The learned smoothers against the best classical method of each column (every method's full row, the "
             "paired bootstrap intervals and the bias floor: [smoothing/table.md](smoothing/table.md)):", ""]
    rows = []
    for form, metrics in forms.items():
        methods = metrics["methods"]
        learned = list(metrics["comparisons"])
        for name in learned:
            rows.append([form, f"{name} (learned)", *(f"{methods[name][m]:#.3g}" for m in METRICS)])
        rivals = [min((n for n in methods if n not in learned and not n.startswith(("noisy", "view"))),
                      key=lambda n: methods[n][m]) for m in METRICS]
        rows.append([form, "best classical", *(f"{methods[r][m]:#.3g} ({r})" for r, m in zip(rivals, METRICS))])
    lines += table_lines(["noise", "method", *(LABELS[m] for m in METRICS)], rows)
    return lines + ["", "![per motion L1](smoothing/per_motion_l1.png)", ""]


def rates_section(reports: Path) -> list[str]:
    results = _json(reports / "smoothing_rates" / "metrics.json")
    if not results:
        return []
    shown = ("geodesic_deg", "mpjpe_mm", "accel_error")
    lines = ["## Smoothing at the files' own frame rates (what `motionrnn smooth` gives)", "",
             "`motionrnn smooth` with no options (the self-tuning smoother) against the best of the tuned three-line "
             "filter and the fixed-parameter RTS smoother, per cell and metric: relative difference of the means "
             "(negative: the default is better) ([smoothing_rates/table.md](smoothing_rates/table.md), "
             "with the intervals and the learned smoother):", ""]
    rows = []
    for cell, facts in results.items():
        for form, result in facts["forms"].items():
            comps = result["default_vs_best_baseline"]
            ok = all(comps[m]["mean_x"] <= comps[m]["mean_y"] for m in shown)
            rows.append([cell, form, *(f"{comps[m]['relative']:+.1%} ({comps[m]['rival']})" for m in shown),
                         "yes" if ok else "no"])
    lines += table_lines(["cell", "noise", *(LABELS[m] for m in shown), "at or below on all three"], rows)
    learned = [(cell, form, name, v) for cell, facts in results.items() for form, result in facts["forms"].items()
               for name, v in result.get("learned_vs_default", {}).items() if name.startswith("refiner")]
    if learned:
        lines += ["", "The refiner (`motionrnn smooth --learned`) against the self-tuning smoother it starts from "
                      "(relative difference of the means; scale: its calibrated correction at the cell's rate, 0 "
                      "where validation kept the self-tuning estimate):", ""]
        rows = []
        for cell, form, name, v in learned:
            scale = results[cell].get("refiner_scales", {}).get(name)
            rows.append([cell, form, name, "-" if scale is None else f"{scale:g}",
                         *(f"{v[m]['relative']:+.1%}" for m in shown)])
        lines += table_lines(["cell", "noise", "model", "scale", *(LABELS[m] for m in shown)], rows)
    return lines + ["", "![rate sweep](smoothing_rates/rate_sweep.png)", ""]


def costs_section(reports: Path) -> list[str]:
    trained = sorted((reports / "train").glob("*.json"))
    rows = [(p.stem, json.loads(p.read_text())) for p in trained]
    rows = [(name, r) for name, r in rows if "wall_s" in r]
    if not rows:
        return []
    lines = ["## What training cost (this machine, `make repro`)", ""]
    lines += table_lines(["model", "profile", "steps", "minutes", "parameters", "best validation loss"],
                         [[name, f"{r['profile']}", f"{r['steps']}", _minutes(r), f"{r['parameters']:,}",
                           "-" if r["best_val_loss"] is None else format(r["best_val_loss"], ".6g")] for name, r in rows])
    if {"predictor", "predictor_gru"} <= {name for name, _ in rows}:
        lines += ["", "The two predictors train at the same time (dvc.yaml's `train_predictors`, one thread each): "
                  "their minutes overlap."]
    return lines + [""]


def _minutes(report: dict) -> str:
    """The run's training wall time over all its attempts where the report has it (total_wall_s),
    else its last attempt's; a resumed run says so."""
    attempt = report.get("attempt_steps", report["steps"])
    if "total_wall_s" in report:
        minutes = f"{report['total_wall_s'] / 60:.1f}"
        return minutes if attempt == report["steps"] else f"{minutes} (resumed: the last attempt ran {attempt} steps)"
    minutes = f"{report['wall_s'] / 60:.1f}"
    return minutes if attempt == report["steps"] else f"{minutes} (the last {attempt} steps, resumed)"


def write_index(reports: Path) -> Path:
    lines = ["# Current results", "",
             "Written by `dvc repro` (stage `report_index`) from the reports below; every number here is one the "
             "pipeline computed. Published numbers are labelled *reported*, with their source.", ""]
    for section in (prediction_section, smoothing_section, rates_section, costs_section):
        lines += section(reports)
    lines += ["## Every report", "",
              "- `data/`: the datasets after resampling (`summary.json`) and the noise drawn (`noise.json`, "
              "`noise_example.png`)",
              "- `prediction/`: Table 3, all actions, error against horizon; `prediction/long/`: the longer runs",
              "- `smoothing/`: the paper's protocol at 25 fps, both noise forms, the dead-view case, the classical "
              "parameters chosen (`parameters.json`); `smoothing_h36m/`: the smoother on Human3.6M (by hand)",
              "- `smoothing_rates/`: the files' own rates and other skeletons",
              "- `ablation/`: the sweeps (`noise_cell` is a pipeline stage; the others were run by hand)",
              "- `benchmarks/`: speed, memory and thread measurements (`benchmarks/*.py`, run by hand)",
              "- `train/`: one report per trained model", ""]
    path = reports / "README.md"
    write_text(path, "\n".join(lines))
    return path
