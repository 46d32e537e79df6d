"""DVC stages `train_predictor` and `train_smoother`: `python -m motionrnn.stages.train TASK`."""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from motionrnn.config import load_params
from motionrnn.settings import TASKS, parse
from motionrnn.stages import run_stage
from motionrnn.training import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("task", choices=TASKS)
    args = parser.parse_args()
    settings = parse(load_params())
    torch.set_num_threads(settings.trainer.threads)
    train(settings, args.task, Path(settings.paths.models) / args.task,
          Path(settings.paths.reports) / "train" / f"{args.task}.json")


if __name__ == "__main__":
    run_stage(main)
