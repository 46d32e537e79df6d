"""DVC stages `train_predictor` and `train_smoother`: `python -m motionrnn.stages.train TASK`."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import torch

from motionrnn.config import get, load_params
from motionrnn.io.files import write_text
from motionrnn.stages import run_stage
from motionrnn.training import TASKS, train

log = logging.getLogger("motionrnn.train")

SKIPPED = "pipeline.predictor is false"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("task", choices=TASKS)
    args = parser.parse_args()
    cfg = load_params()
    models, report = Path(get(cfg, "paths.models")) / args.task, Path(get(cfg, "paths.reports")) / "train" / f"{args.task}.json"
    if args.task == "predictor" and not get(cfg, "pipeline.predictor"):
        # DVC's outputs exist (the folder as it was, possibly empty) and the report says why
        models.mkdir(parents=True, exist_ok=True)
        write_text(report, json.dumps({"task": args.task, "skipped": SKIPPED}, indent=2) + "\n")
        log.info("predictor not trained: %s", SKIPPED)
        return
    torch.set_num_threads(get(cfg, "trainer.threads"))
    train(cfg, args.task, models, report)


if __name__ == "__main__":
    run_stage(main)
