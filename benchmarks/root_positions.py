"""The root's trajectory as `motionrnn smooth` gives it: the self-tuning smoother of positions
(inference.smooth_positions) against what the command did before (the views' mean) and a
three-line filter of positions (per view a 3-frame median, the views' mean, Savitzky-Golay window
5 order 2), under position noise of several forms, on three skeletons at their own rate and at 24 fps.

Each clean take (the shared raw files, resampled with the pipeline's SLERP) gets two recordings
whose root positions carry noise scaled by the body's size s (inference.body_size, about 1.7 m):
a per-view bias of 0.005 s per axis and, by form, white noise of 0.005 s per axis ("white"), the
same with 1 % of the frames lost anywhere within 0.5 s ("white + lost"), 0.02 s ("large white"),
AR(0.95) jitter of 0.005 s ("slow jitter"), or runs of 20 frames (5 % of the frames) held at a
wrong place within 0.3 s ("long bursts"); "one view" is "white + lost" with the first recording
alone. Scores: the root's position error (mm) and acceleration error (mm/frame²) against the
clean take, the mean over the takes (the first 30 s of each); the rotations are not scored here.

Run by hand (it needs the raw data under data/raw):

    python benchmarks/root_positions.py --output reports/benchmarks/root_positions.md
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import median_filter
from scipy.signal import savgol_filter

from motionrnn.data.resample import resample
from motionrnn.inference import body_size, smooth_positions
from motionrnn.io.readers import read_motion
from motionrnn.markdown import table_lines

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "data" / "raw"
TAKES = [  # (skeleton, mm per file unit, files)
    ("cmu_bvh", 56.444, ["cmu/bvh/01_01.bvh"]),
    ("cmu_iclone", 10.0, ["cmu/iclone/006_04.bvh", "cmu/iclone/006_10.bvh", "cmu/iclone/001_08.bvh"]),
    ("h36m", 1.0, ["h36m/S5/walking_1.txt.gz", "h36m/S5/eating_2.txt.gz"]),
]
RATES = (None, 24.0)  # None: the file's own
FORMS = ("white", "white + lost", "large white", "slow jitter", "long bursts", "one view")
MAX_SECONDS = 30.0
METHODS = ("views' mean (before)", "three-line", "self-tuning")


def noisy_root(root: np.ndarray, size: float, form: str, seed: int) -> np.ndarray:
    """One recording's root trajectory (T, 3) under the noise ``form`` (module docstring)."""
    rng = np.random.default_rng(seed)
    frames = len(root)
    noise = rng.normal(0, 0.005 * size, 3) + np.zeros((frames, 3))
    if form == "slow jitter":
        white = rng.normal(0, 0.005 * size * np.sqrt(1 - 0.95**2), (frames, 3))
        jitter = np.zeros((frames, 3))
        jitter[0] = rng.normal(0, 0.005 * size, 3)
        for t in range(1, frames):
            jitter[t] = 0.95 * jitter[t - 1] + white[t]
        noise += jitter
    else:
        noise += rng.normal(0, (0.02 if form == "large white" else 0.005) * size, (frames, 3))
    out = root + noise
    if form in ("white + lost", "one view"):
        lost = rng.random(frames) < 0.01
        out[lost] = root[lost] + rng.uniform(-0.5 * size, 0.5 * size, (lost.sum(), 3))
    if form == "long bursts":
        starts = np.flatnonzero(rng.random(frames) < 0.05 / 20)
        for start in starts:
            out[start : start + 20] = root[start] + rng.uniform(-0.3 * size, 0.3 * size, 3)
    return out


def three_line(a: np.ndarray, b: np.ndarray | None) -> np.ndarray:
    views = [median_filter(v, size=(3, 1), mode="nearest") for v in (a, b) if v is not None]
    mean = sum(views) / len(views)
    return savgol_filter(mean, 5, 2, axis=0, mode="interp") if len(mean) >= 5 else mean


def errors(estimate: np.ndarray, truth: np.ndarray, unit_mm: float) -> dict[str, float]:
    accel = np.diff(estimate, 2, axis=0) - np.diff(truth, 2, axis=0)
    return {"root_mm": float(np.linalg.norm(estimate - truth, axis=-1).mean() * unit_mm),
            "accel": float(np.linalg.norm(accel, axis=-1).mean() * unit_mm)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    rows, started = [], time.perf_counter()
    for skeleton, unit_mm, files in TAKES:
        takes = [read_motion(RAW / name) for name in files]
        takes = [m.take(slice(int(MAX_SECONDS * m.fps))) for m in takes]
        for rate in RATES:
            clean = [m if rate in (None, m.fps) else resample(m, rate) for m in takes]
            for form in FORMS:
                scores = {method: [] for method in METHODS}
                for truth in clean:
                    size = body_size(truth)
                    roots = [noisy_root(truth.root_positions, size, form, seed) for seed in (1, 2)]
                    if form == "one view":
                        roots[1] = None
                    views = [None if r is None else truth.with_frames(truth.rotations, r, truth.fps) for r in roots]
                    estimates = {
                        "views' mean (before)": roots[0] if roots[1] is None else (roots[0] + roots[1]) / 2,
                        "three-line": three_line(*roots),
                        "self-tuning": smooth_positions(*views).root,
                    }
                    for method, estimate in estimates.items():
                        scores[method].append(errors(estimate, truth.root_positions, unit_mm))
                row = {"skeleton": skeleton, "fps": clean[0].fps, "noise": form, "takes": len(clean)}
                for method, per_take in scores.items():
                    row[method] = {k: float(np.mean([s[k] for s in per_take])) for k in ("root_mm", "accel")}
                rows.append(row)
                print(json.dumps(row), flush=True)
    seconds = time.perf_counter() - started
    if args.output:
        write_report(args.output, rows, seconds)


def write_report(output: Path, rows: list[dict], seconds: float) -> None:
    output.parent.mkdir(parents=True, exist_ok=True)
    output.with_suffix(".json").write_text(json.dumps({"rows": rows, "seconds": round(seconds, 1)}, indent=1) + "\n")
    about, method = __doc__.split("\n\n")[:2]
    head = ["skeleton", "fps", "noise"] + [f"{k} ({' / '.join(METHODS)})" for k in ("root error mm", "accel. mm/frame²")]
    lines = ["# The root's trajectory under position noise", "", about, "", method, ""]
    worse, body = 0, []
    for row in rows:
        cells = []
        for key in ("root_mm", "accel"):
            values = [row[m][key] for m in METHODS]
            worse += values[2] > min(values[:2])
            cells.append(" / ".join(f"**{v:.3g}**" if v == min(values) else f"{v:.3g}" for v in values))
        body.append([row["skeleton"], f"{row['fps']:g}", row["noise"], *cells])
    lines += table_lines(head, body)
    lines += ["", f"Bold: the lowest of the three. Cells where the self-tuning smoother is above the better of the "
                  f"other two: {worse} of {2 * len(rows)}. Computed in {seconds:.0f} s."]
    output.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
