"""The spread over training seeds of a smoother sweep's models, measured on the pipeline's own
test views.

A sweep job draws the views of every split with its own seed, so the report of a seed sweep
(reports/ablation/<sweep>.md) mixes two spreads: the training's and the test views'. Here each
finished job's offline smoother is evaluated again on the views of the pipeline's configuration
(params.yaml: its seed's draws in paths.noisy, the realistic form drawn with that seed), the
views of `reports/smoothing/`: what remains is the spread of the training seeds alone, beside the
best classical method on the same views. Run by hand after the sweep and `dvc repro`:

    python -m motionrnn.pipeline.seed_spread --sweep smoother_seeds --output reports/smoothing/seeds.md
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from motionrnn.errors import UserError
from motionrnn.evaluation.smoothing import METRICS
from motionrnn.io.files import write_text
from motionrnn.markdown import table_lines
from motionrnn.pipeline.ablation import mean_spread, parse_overrides
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.settings import Settings
from motionrnn.pipeline.tracking import open_client, sweep_runs

FORMS = {"test": "paper noise", "test_realistic": "realistic noise"}
DEAD_VIEW = ("view_b_noise", "view_b_missing")


def job_metrics(settings: Settings, models: Path) -> dict[str, float]:
    """evaluate_smoother's flat metrics of the offline smoother in ``models`` on the views that
    ``settings`` names (the classical methods left out)."""
    from motionrnn.pipeline.evaluate_smoothing import evaluate_smoother

    if not (models / "smoother" / "best.ckpt").is_file():
        raise UserError(f"{models / 'smoother' / 'best.ckpt'}: no such checkpoint (did the job finish?)")
    with tempfile.TemporaryDirectory() as scratch:
        _, metrics = evaluate_smoother(replace(settings, paths=replace(settings.paths, models=str(models), reports=scratch),
                                               evaluation=replace(settings.evaluation, classical=False)))
    return metrics


def best_classical_rows(reports: Path) -> dict[str, dict[str, tuple[str, float]]]:
    """Per noise form and metric, the best classical method of reports/smoothing/metrics*.json
    (the pipeline's evaluation of the same views) and its value; left out where that file is
    missing or was written without the classical methods."""
    from motionrnn.evaluation.smoothing import CLASSICAL
    from motionrnn.pipeline.evaluate_smoothing import best_classical

    out = {}
    for form, name in (("test", "metrics.json"), ("test_realistic", "metrics_realistic.json")):
        path = reports / "smoothing" / name
        methods = json.loads(path.read_text())["methods"] if path.is_file() else {}
        if all(m in methods for m in CLASSICAL):
            out[form] = {metric: (best, methods[best][metric])
                         for metric in METRICS for best in [best_classical(methods, metric, causal_only=False)]}
    return out


def spread_table(cell: str, per_seed: dict[str, dict[str, float]], reference: dict) -> list[str]:
    """Markdown rows: per noise form and metric, each seed's value, mean ± sample std and the best
    classical method on the same views; then the dead-view ratios."""
    seeds = list(per_seed)
    rows = []

    def row(label, metric, key, rival=""):
        values = [per_seed[s][key] for s in seeds]
        mean, spread = mean_spread(values)
        rows.append([label, metric, *(f"{v:.4g}" for v in values), f"{mean:.4g} ± {spread:.2g}", rival])

    for form, label in FORMS.items():
        for metric in METRICS:
            best = reference.get(form, {}).get(metric)
            row(label, metric, f"{form}/{cell}/{metric}", f"{best[0]} {best[1]:.4g}" if best else "")
    for case in DEAD_VIEW:
        row("paper noise", f"dead view ratio ({case})", f"test_dead_view/{cell}/{case}/ratio")
    return table_lines(["noise", "metric", *(f"seed {s}" for s in seeds), "mean ± std", "best classical"], rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sweep", required=True, help="the seed sweep's experiment.name, e.g. smoother_seeds")
    parser.add_argument("--output", type=Path, required=True, help="the markdown report to write")
    args = parser.parse_args(argv)
    settings = load_settings()
    experiment, uri = settings.mlflow.sweep_experiment, settings.mlflow.tracking_uri
    parent, runs = sweep_runs(open_client(uri), experiment, args.sweep)
    finished = [r for r in runs if r.info.status == "FINISHED" and r.data.tags.get("task") == "smoother"]
    if parent is None or not finished:
        raise UserError(f"no finished smoother jobs of sweep '{args.sweep}' in MLflow experiment '{experiment}' at {uri}")
    cells = {r.data.tags.get("cell") for r in finished}
    if len(cells) != 1:
        raise UserError(f"the sweep's finished jobs must share one cell type, got {sorted(cells)}")
    cell = cells.pop()
    per_seed = {}
    for run in finished:
        seed = parse_overrides(run.data.tags.get("overrides", "")).get("seed", run.info.run_id[:8])
        per_seed[seed] = job_metrics(settings, Path(run.data.tags["job_dir"]) / "models")
    per_seed = dict(sorted(per_seed.items(), key=lambda kv: (0, int(kv[0]), "") if kv[0].isdigit() else (1, 0, kv[0])))
    started = time.strftime("%Y-%m-%d %H:%M", time.localtime(parent.info.start_time / 1000))
    name = settings.dataset.name
    test_names = json.loads((Path(settings.paths.splits) / f"{name}.json").read_text())["test"]
    lines = [f"# The offline smoother over training seeds ({name}, {len(test_names)} test motions)", "",
             f"Sweep `{args.sweep}`: MLflow experiment `{experiment}`, parent run `{parent.info.run_id}` started "
             f"{started} (git {parent.data.tags.get('git_commit', 'unknown')[:10]}), "
             f"overrides `{parent.data.tags.get('overrides') or 'none'}`.", "",
             f"Each job's best checkpoint evaluated on the test views of `reports/smoothing/` (params.yaml, seed "
             f"{settings.seed}): the seeds differ in the training alone (initial weights, training windows and "
             "their noise draws). Best classical: the best classical method of `reports/smoothing/metrics*.json` on "
             "that metric, on the same views.", "", *spread_table(cell, per_seed, best_classical_rows(
                 Path(settings.paths.reports)))]
    lines += ["", f"Written by `python -m motionrnn.pipeline.seed_spread --sweep {args.sweep}` "
              f"({len(per_seed)} jobs)."]
    write_text(args.output, "\n".join(lines) + "\n")


if __name__ == "__main__":
    from motionrnn.pipeline.stages import run_stage

    run_stage(main)
