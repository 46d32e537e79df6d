"""DVC stage `evaluate_predictor`: the test subject's errors by the Martinez et al. protocol for
the zero-velocity baseline and every trained predictor evaluation.predictors names, beside the
paper's published rows, as tables, metrics and a figure."""

from __future__ import annotations

import torch

from motionrnn.config import load_params
from motionrnn.evaluation.evaluate_prediction import evaluate_predictor
from motionrnn.settings import parse
from motionrnn.stages import run_stage
from motionrnn.tracking import log_evaluation


def main() -> None:
    settings = parse(load_params())
    cfg = settings.raw
    torch.set_num_threads(settings.trainer.threads)
    out, metrics = evaluate_predictor(cfg)
    log_evaluation(cfg, "predictor", metrics, out)


if __name__ == "__main__":
    run_stage(main)
