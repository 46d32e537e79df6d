"""`motionrnn smooth`'s default (the self-tuning smoother) under conditions the pipeline's own
evaluation does not cover: noise forms that are not the paper's, two recordings of uneven
quality, frame rates from 24 to 240 fps, every joint of three skeletons, and one recording
instead of two.

Each clean take (the shared raw files, resampled with the pipeline's SLERP to each rate) gets two
synthetic recordings (`motionrnn noisy`: seeds 1 and 2, renormalised as a BVH file holds them), or
one for the one-view rows. The reference is the issue's three-line filter at fixed settings (per
view a 3-frame median, the sign-aligned mean of the views, Savitzky-Golay window 5 order 2), the
untuned filter a user could write instead. Scores by `motionrnn score` on every joint, the mean
over the takes (the first 30 s of each).

Run by hand (it needs the raw data under data/raw):

    python benchmarks/unseen_conditions.py --output reports/benchmarks/unseen_conditions.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.resample import resample
from motionrnn.evaluation.rates import three_line
from motionrnn.inference import smooth_motions_classical, synthetic_recording
from motionrnn.io.readers import read_motion
from motionrnn.markdown import table_lines
from motionrnn.scoring import score

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "data" / "raw"
METRICS = ("geodesic_deg", "mpjpe_mm", "accel_error")

# (skeleton, unit_mm, files): every joint of each file, as a user's file holds them
TAKES = [
    ("cmu_bvh (31 joints)", 56.444, ["cmu/bvh/01_01.bvh"]),
    ("cmu_iclone (99 joints)", 10.0, ["cmu/iclone/006_04.bvh", "cmu/iclone/006_10.bvh", "cmu/iclone/001_08.bvh"]),
    ("h36m (32 joints)", 1.0, ["h36m/S5/walking_1.txt.gz", "h36m/S5/eating_2.txt.gz"]),
]
RATES = (24.0, 60.0, 120.0, 240.0)
PAPER = NoiseConfig(renormalize=True)
NOISES = {
    # the paper's model, for reference
    "paper": PAPER,
    # four times the paper's imprecision, no lost tracking
    "large white": dataclasses.replace(PAPER, imprecision_mean=0.02, imprecision_std=0.005, p=0.0),
    # slow jitter: strongly correlated over frames (it looks like motion within one view)
    "slow jitter": dataclasses.replace(PAPER, ar_coefficient=0.95, p=0.0),
    # long losses: runs of 20 frames on average, 2% of frames
    "long bursts": dataclasses.replace(PAPER, p=0.02, burst_mean_length=20.0),
    # every component lost independently, more often
    "component spikes": dataclasses.replace(PAPER, p=0.05, lost_granularity="component"),
    # uneven recordings: view A with a quarter of the paper's imprecision, view B four times it
    # (a recording 16 times noisier than the other); the one-view row is the cleaner one alone
    "uneven views": (dataclasses.replace(PAPER, imprecision_mean=0.00125, imprecision_std=0.0005),
                     dataclasses.replace(PAPER, imprecision_mean=0.02, imprecision_std=0.008)),
}
ONE_VIEW = ("paper", "uneven views")  # the noise forms also smoothed from view A alone
MAX_SECONDS = 30.0  # of each take, to keep the run short


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    rows = []
    started = time.perf_counter()
    for skeleton, unit_mm, files in TAKES:
        for rate in RATES:
            clean = []
            for name in files:
                motion = read_motion(RAW / name)
                motion = motion.with_frames(motion.rotations[: int(MAX_SECONDS * motion.fps)],
                                            motion.root_positions[: int(MAX_SECONDS * motion.fps)], motion.fps)
                clean.append(resample(motion, rate))
            for noise_name, noise in NOISES.items():
                noise_a, noise_b = noise if isinstance(noise, tuple) else (noise, noise)
                for views in (2, 1):
                    if views == 1 and noise_name not in ONE_VIEW:
                        continue
                    scores = {"self-tuning": [], "three-line": []}
                    line_filter = three_line(5, 2)  # the reference, untuned
                    for truth in clean:
                        a = synthetic_recording(truth, 1, noise_a)
                        b = synthetic_recording(truth, 2, noise_b) if views == 2 else None
                        smoothed = smooth_motions_classical(a, b).motion
                        line = line_filter(a.rotations, (a if b is None else b).rotations, True, b is not None, truth.fps, None)
                        line = truth.with_frames(line, a.root_positions, truth.fps)
                        scores["self-tuning"].append(score(smoothed, truth, None, unit_mm))
                        scores["three-line"].append(score(line, truth, None, unit_mm))
                    row = {"skeleton": skeleton, "fps": rate, "noise": noise_name, "views": views, "takes": len(clean)}
                    for method, per_take in scores.items():
                        row[method] = {m: float(np.mean([s[m] for s in per_take])) for m in METRICS}
                    rows.append(row)
                    print(json.dumps(row), flush=True)
    seconds = time.perf_counter() - started
    if args.output:
        write_report(args.output, rows, seconds)


def write_report(output: Path, rows: list[dict], seconds: float) -> None:
    output.parent.mkdir(parents=True, exist_ok=True)
    output.with_suffix(".json").write_text(json.dumps({"rows": rows, "seconds": round(seconds, 1)}, indent=1) + "\n")
    head = ["skeleton", "fps", "noise", "views"] + [f"{m} (self-tuning / three-line)" for m in
                                                       ("geodesic deg", "MPJPE mm", "accel. mm/frame²")]
    about, method = __doc__.split("\n\n")[:2]
    lines = ["# `motionrnn smooth` under unseen conditions", "", about, "", method, ""]
    worse, body = 0, []
    for row in rows:
        cells = []
        for m in METRICS:
            ours, line = row["self-tuning"][m], row["three-line"][m]
            worse += ours > line
            cells.append(f"{'**' if ours <= line else ''}{ours:.3g}{'**' if ours <= line else ''} / {line:.3g}")
        body.append([row["skeleton"], f"{row['fps']:g}", row["noise"], f"{row['views']}", *cells])
    lines += table_lines(head, body)
    lines += ["", (f"Bold: the self-tuning smoother at or below the three-line filter. Cells where it is above: "
                   f"{worse} of {len(rows) * len(METRICS)}. Computed in {seconds:.0f} s.")]
    output.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
