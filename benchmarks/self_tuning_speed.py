"""Speed of the self-tuning smoother (`motionrnn smooth`'s default), fitting included: frames per
second of process time and of wall time, on one 23-joint CMU take at its own 60 fps (repeated to
at least --frames frames), two recordings with the paper's noise as a file holds them. Its
quality at every rate is the pipeline's evaluate_rates stage (reports/smoothing_rates/).

Run by hand: `python benchmarks/self_tuning_speed.py [--frames N] [--output FILE]`; it needs the
ingested store (`dvc repro ingest`)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from motionrnn.baselines.self_tuning import self_tuning_smooth
from motionrnn.evaluation.rates import recordings
from motionrnn.io.store import load_store
from motionrnn.pipeline.config import load_settings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000, help="frames of the timed file (at least)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs; the best is reported")
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    settings = load_settings()
    motions, _ = load_store(Path(settings.paths.ingested) / f"{settings.dataset.name}.npz")
    take = max(motions, key=lambda m: m.num_frames)
    clean = take.rotations[np.arange(max(args.frames, take.num_frames)) % take.num_frames]
    data = recordings([take.name], [clean], dataclasses.replace(settings.noise, renormalize=True), settings.seed)
    a, b = data.views[0]
    valid = np.ones(len(a), bool)
    self_tuning_smooth(a[:200], b[:200], valid[:200], valid[:200], take.fps)  # compiled before timing
    runs = []
    for _ in range(args.repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        self_tuning_smooth(a, b, valid, valid, take.fps)
        runs.append((time.process_time() - cpu, time.perf_counter() - wall))
    cpu, wall = min(r[0] for r in runs), min(r[1] for r in runs)
    result = {"take": take.name, "joints": int(a.shape[1]), "fps": take.fps, "frames": int(len(a)),
              "frames_per_s_process": round(len(a) / cpu), "frames_per_s_wall": round(len(a) / wall),
              "repeats": args.repeats, "measured": time.strftime("%Y-%m-%d %H:%M")}
    print(json.dumps(result))
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
