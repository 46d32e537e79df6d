"""One training (DVC stages `train@smoother`, `train@smoother_online`, and each job of
`train_predictors`): `python -m motionrnn.pipeline.stages.train TASK [--name NAME] [KEY=VALUE ...]`.
The model goes to paths.models/NAME and its report to reports/train/NAME.json (NAME: the task by
default); each KEY=VALUE changes one key of params.yaml for this training only (e.g. model.cell=gru)."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import torch

from motionrnn.io.files import write_text
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.settings import TASKS
from motionrnn.pipeline.stages import run_stage
from motionrnn.pipeline.training import train

log = logging.getLogger("motionrnn.train")

SKIPPED = "pipeline.predictor is false"


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    """The command line's task, name (the task's by default) and overrides."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("task", choices=TASKS)
    parser.add_argument("--name", help="the model's folder under paths.models and its report's name (default: TASK)")
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="params.yaml keys changed for this run")
    args = parser.parse_intermixed_args(argv)
    args.name = args.name or args.task
    return args


def main() -> None:
    args = parse_args()
    settings = load_settings(overrides=args.overrides)
    name = args.name
    models = Path(settings.paths.models) / name
    report = Path(settings.paths.reports) / "train" / f"{name}.json"
    if args.task == "predictor" and not settings.pipeline.predictor:
        # DVC's outputs exist (the folder as it was, possibly empty) and the report says why
        models.mkdir(parents=True, exist_ok=True)
        write_text(report, json.dumps({"task": args.task, "skipped": SKIPPED}, indent=2) + "\n")
        log.info("predictor not trained: %s", SKIPPED)
        return
    torch.set_num_threads(settings.trainer.threads)
    train(settings, args.task, models, report)


if __name__ == "__main__":
    run_stage(main)
