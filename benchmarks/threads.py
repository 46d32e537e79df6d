"""Two trainings side by side on one machine: each one's time per training step alone and beside
a second, for the thread settings a user may run with. Measures what `trainer.threads` and the
OpenMP wait policy cost when jobs share the cores (a sweep with n_jobs above 1, or a second job).

Each job is a separate process running the predictor's training step (the `cpu` model size, the
plain loop of benchmarks/train_throughput.py) on synthetic batches. Run by hand on an otherwise
idle machine: `python benchmarks/threads.py [--steps N] [--output FILE]`.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

# (label, trainer.threads, OpenMP environment): idle threads spin (OpenMP's default: busy-wait
# for a while), sleep at once (PASSIVE), or spin briefly then sleep (a low GOMP_SPINCOUNT).
OPTIONS = [("2 threads, OpenMP default (threads spin while waiting)", 2, {}),
           ("2 threads, OMP_WAIT_POLICY=PASSIVE", 2, {"OMP_WAIT_POLICY": "PASSIVE"}),
           ("2 threads, GOMP_SPINCOUNT=10000", 2, {"GOMP_SPINCOUNT": "10000"}),
           ("2 threads, GOMP_SPINCOUNT=100000", 2, {"GOMP_SPINCOUNT": "100000"}),
           ("1 thread", 1, {})]
OPENMP_KEYS = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")


def worker(threads: int, steps: int, warmup: int) -> None:
    """One job: time ``steps`` training steps after ``warmup``; prints seconds per step."""
    import torch

    sys.path.insert(0, str(Path(__file__).parent))
    from train_throughput import FixedBatches, plain_loop

    torch.set_num_threads(threads)
    print(json.dumps({"s_per_step": plain_loop(256, FixedBatches(steps + warmup), warmup)}), flush=True)


def run_jobs(count: int, threads: int, openmp: dict, steps: int) -> list[float]:
    env = {k: v for k, v in os.environ.items() if k not in OPENMP_KEYS} | openmp
    cmd = [sys.executable, __file__, "--worker", str(threads), "--steps", str(steps)]
    jobs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True) for _ in range(count)]
    out = [json.loads(job.communicate()[0].strip().splitlines()[-1])["s_per_step"] for job in jobs]
    if any(job.returncode for job in jobs):
        raise SystemExit("a worker failed")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20, help="steps timed per job, after 3 of warm-up")
    parser.add_argument("--output", type=Path)
    parser.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return worker(args.worker, args.steps, warmup=3)
    rows = []
    for label, threads, openmp in OPTIONS:
        alone = run_jobs(1, threads, openmp, args.steps)[0]
        pair = run_jobs(2, threads, openmp, args.steps)
        rows.append({"option": label, "threads": threads, "openmp": openmp, "alone_s_per_step": round(alone, 4),
                     "side_by_side_s_per_step": [round(p, 4) for p in pair],
                     "slowdown": round(max(pair) / alone, 2), "cpus": os.cpu_count()})
        print(json.dumps(rows[-1]), flush=True)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(json.dumps({"measured": time.strftime("%Y-%m-%d %H:%M"), "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
