"""DVC stage `evaluate_predictor`: the test subject's errors by the Martinez et al. protocol for
the zero-velocity baseline and every trained predictor evaluation.predictors names, beside the
paper's published rows, as tables, metrics and a figure; with `pipeline.predictor: false`, a note
in each of those files that the predictor was skipped."""

from __future__ import annotations

import json
from pathlib import Path

from motionrnn.io.files import write_text
from motionrnn.markdown import pyplot, save_figure
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.stages import run_stage

SKIPPED = "pipeline.predictor is false"  # as train_predictors' reports say (stages/train.py)


def write_skipped(out: Path) -> None:
    """Every output DVC expects, each saying that there was nothing to evaluate."""
    plt = pyplot()
    note = f"Predictor skipped: {SKIPPED} (setup=own_data); nothing was evaluated.\n"
    for name in ("table.md", "all_actions.md"):
        write_text(out / name, "# Motion prediction\n\n" + note)
    write_text(out / "table.csv", "# " + note)
    write_text(out / "metrics.json", json.dumps({"skipped": SKIPPED}, indent=2) + "\n")
    fig = plt.figure(figsize=(4, 1))
    fig.text(0.5, 0.5, "predictor skipped", ha="center", va="center")
    save_figure(fig, out / "error_vs_horizon.png", dpi="figure")


def main() -> None:
    settings = load_settings()
    if not settings.pipeline.predictor:
        write_skipped(Path(settings.paths.reports) / "prediction")
        return
    # Imported here: a skipped stage (setup=own_data) need not load torch, Lightning and MLflow.
    import torch

    from motionrnn.pipeline.evaluate_prediction import evaluate_predictor
    from motionrnn.pipeline.tracking import log_evaluation

    torch.set_num_threads(settings.trainer.threads)
    out, metrics = evaluate_predictor(settings)
    log_evaluation(settings, "predictor", metrics, out)


if __name__ == "__main__":
    run_stage(main)
