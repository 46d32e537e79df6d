"""The ablation report of a sweep, read back from MLflow: reports/ablation/<sweep>.md and
<sweep>.png. `python -m motionrnn.pipeline.stages.ablation --sweep NAME`; the DVC stage
ablation_noise_cell runs it after its sweep."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from motionrnn.pipeline.config import load_settings
from motionrnn.errors import UserError
from motionrnn.pipeline.ablation import jobs_from_runs, markdown_report, plot_ablation, prediction_cells, sweep_order
from motionrnn.io.files import write_text
from motionrnn.pipeline.stages import run_stage
from motionrnn.pipeline.tracking import open_client, sweep_runs


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sweep", required=True, help="the sweep's experiment.name, e.g. noise_cell")
    parser.add_argument("--tracking-uri", help="MLflow store (default: params.yaml's mlflow.tracking_uri)")
    parser.add_argument("--cells", type=Path, help="also write the predictor's Table 3 cells over the sweep's "
                                                   "finished jobs (mean ± std, e.g. over seeds) to this file")
    args = parser.parse_args(argv)
    settings = load_settings()
    uri = args.tracking_uri or settings.mlflow.tracking_uri
    experiment = settings.mlflow.sweep_experiment
    parent, runs = sweep_runs(open_client(uri), experiment, args.sweep)
    if parent is None:
        raise UserError(f"no sweep '{args.sweep}' in MLflow experiment '{experiment}' at {uri} "
                        f"(run `python -m motionrnn.pipeline.experiment -m +sweep={args.sweep}` first)")
    jobs = jobs_from_runs(runs)
    finished = sum(j.status == "FINISHED" for j in jobs)
    started = time.strftime("%Y-%m-%d %H:%M", time.localtime(parent.info.start_time / 1000))
    header = [f"MLflow experiment `{experiment}`, parent run `{parent.info.run_id}` started {started} "
              f"(git {parent.data.tags.get('git_commit', 'unknown')[:10]}): {len(jobs)} jobs, {finished} finished, "
              f"{len(jobs) - finished} not.",
              f"Command-line overrides: `{parent.data.tags.get('overrides') or 'none'}`.", ""]
    out = Path(settings.paths.reports) / "ablation"
    order = sweep_order(parent.data.params)  # rows and figure in the order the sweep lists its values
    plot_ablation(jobs, out / f"{args.sweep}.png", order)
    write_text(out / f"{args.sweep}.md", markdown_report(args.sweep, jobs, header, f"{args.sweep}.png", order))
    if args.cells:
        finished = [r for r in runs if r.info.status == "FINISHED" and r.data.tags.get("task") == "predictor"]
        cells = {r.data.tags.get("cell") for r in finished}
        if len(cells) != 1:
            raise UserError(f"--cells: the sweep's finished predictor jobs must share one cell type, got {sorted(cells)}")
        title = [f"# Table 3 cells over the jobs of sweep `{args.sweep}` (S5, Euler-angle error)", "", *header[:2],
                 f"Jobs: {', '.join(r.data.tags.get('overrides', '') for r in finished)}."]
        write_text(args.cells, prediction_cells([r.data.metrics for r in finished], cells.pop(), title))


if __name__ == "__main__":
    run_stage(main)
