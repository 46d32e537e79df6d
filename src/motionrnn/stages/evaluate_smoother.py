"""DVC stage `evaluate_smoother`: every method on the whole test motions of the smoother's
dataset, under the paper's noise and with renormalised views, plus the one-dead-view case."""

from __future__ import annotations

import torch

from motionrnn.config import load_params
from motionrnn.evaluation.smoothing_report import evaluate_smoother
from motionrnn.settings import parse
from motionrnn.stages import run_stage
from motionrnn.tracking import log_evaluation


def main() -> None:
    settings = parse(load_params())
    cfg = settings.raw
    torch.set_num_threads(settings.trainer.threads)
    out, metrics = evaluate_smoother(cfg)
    log_evaluation(cfg, "smoother", metrics, out)


if __name__ == "__main__":
    run_stage(main)
