"""DVC stages `train_predictor` and `train_smoother`: `python -m motionrnn.stages.train TASK`."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import torch

from motionrnn.config import load_params
from motionrnn.io.files import write_text
from motionrnn.settings import TASKS, parse
from motionrnn.stages import run_stage
from motionrnn.training import train

log = logging.getLogger("motionrnn.train")

SKIPPED = "pipeline.predictor is false"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("task", choices=TASKS)
    args = parser.parse_args()
    settings = parse(load_params())
    models = Path(settings.paths.models) / args.task
    report = Path(settings.paths.reports) / "train" / f"{args.task}.json"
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
