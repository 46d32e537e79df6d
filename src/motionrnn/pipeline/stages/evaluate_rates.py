"""DVC stage `evaluate_rates`: smoothing at the files' own frame rates (reports/smoothing_rates):
`motionrnn smooth`'s default against the tuned three-line filter, the fixed-parameter RTS
smoother and the learned smoother, on the smoother's dataset at several rates and on the other
shared skeletons at theirs."""

from __future__ import annotations

import torch

from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.evaluate_rates import evaluate_rates
from motionrnn.pipeline.stages import run_stage


def main() -> None:
    settings = load_settings()
    torch.set_num_threads(settings.trainer.threads)
    evaluate_rates(settings)


if __name__ == "__main__":
    run_stage(main)
