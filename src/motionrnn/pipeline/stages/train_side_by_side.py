"""DVC stage `train_predictors`: several trainings at once, each in its own process with an equal
share of trainer.threads (at least one):
`python -m motionrnn.pipeline.stages.train_side_by_side "TASK [--name NAME] [KEY=VALUE ...]" ...`,
each quoted job the arguments of stages.train. A job's own trainer.threads=N wins over its share.

Why: the predictor's small recurrent step uses a second core poorly (two threads run it about
1.4x as fast as one), so two trainings with one thread each finish the pair in about a fifth less
time than one after the other with two. The predictor's weights are bit-identical at one and two
threads (tests/test_training.py checks it), so its results do not depend on which way it ran."""

from __future__ import annotations

import argparse
import shlex
import sys

from motionrnn.errors import UserError
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.side_by_side import run_side_by_side
from motionrnn.pipeline.stages import run_stage, train


def commands(jobs: list[str], threads: int) -> dict[str, list[str]]:
    """name -> argv of each job, its overrides checked against params.yaml before anything starts."""
    out: dict[str, list[str]] = {}
    share = max(1, threads // max(len(jobs), 1))
    for job in jobs:
        args = train.parse_args(shlex.split(job), prog=f"job '{job}'")
        load_settings(overrides=args.overrides)  # a bad key fails here, with both jobs unstarted
        if args.name in out:
            raise UserError(f"two jobs train {args.name!r}: give each its own --name")
        out[args.name] = [sys.executable, "-m", train.__name__, args.task, "--name", args.name,
                          f"trainer.threads={share}", *args.overrides]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("jobs", nargs="+", metavar='"TASK [--name NAME] [KEY=VALUE ...]"')
    args = parser.parse_args()
    run_side_by_side(commands(args.jobs, load_settings().trainer.threads))


if __name__ == "__main__":
    run_stage(main)
