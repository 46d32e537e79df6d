"""DVC stage `evaluate_smoother`: every method on the whole test motions of the smoother's
dataset, under the paper's noise and with renormalised views, plus the one-dead-view case."""

from __future__ import annotations

import torch

from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.evaluate_smoothing import evaluate_smoother
from motionrnn.pipeline.stages import run_stage
from motionrnn.pipeline.tracking import log_evaluation


def main() -> None:
    settings = load_settings()
    torch.set_num_threads(settings.trainer.threads)
    out, metrics = evaluate_smoother(settings)
    log_evaluation(settings, "smoother", metrics, out)


if __name__ == "__main__":
    run_stage(main)
