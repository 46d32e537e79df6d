"""The refiner's design choices, measured on its validation recordings: each variant is the
train_refiner stage with some keys changed (same data and step budget), trained into a scratch
folder, for each seed asked; the design itself for more seeds, so that the spread over
initialisations shows which differences are real. Per run: the calibrated validation loss
(geodesic error relative to the self-tuning base, averaged over the rates: what picks the
checkpoint; 1 where the calibration keeps scale 0 at every rate), the scale kept per rate, and
how the full correction (scale 1) moves the three errors users judge over the validation cells.
Every cell of every run: the JSON beside the report.

    python benchmarks/refiner_design.py --output reports/benchmarks/refiner_design.md
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from motionrnn.markdown import table_lines

ROOT = Path(__file__).resolve().parents[1]
JUDGED = (("geodesic_deg", "geodesic"), ("mpjpe_mm", "MPJPE"), ("accel_error", "accel."))
# Each variant differs from the design (conf/config.yaml's refiner: hidden 48, dilations 1-8, 31
# frames, no context, acceleration weight 300) in what its name says.
DESIGN = "the design"
VARIANTS = {
    DESIGN: [],
    "acceleration weight 30": ["refiner.acceleration_weight=30"],
    "acceleration weight 3000": ["refiner.acceleration_weight=3000"],
    "parent context": ["refiner.context=parent"],
    "receptive field 63 frames": ["refiner.dilations=[1,2,4,8,16]"],
}


def train(overrides: list[str], scratch: Path) -> dict:
    keys = [f"paths.models={scratch / 'models'}", f"paths.reports={scratch / 'reports'}",
            f"mlflow.tracking_uri=sqlite:///{scratch / 'mlflow.db'}"]
    subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.train_refiner", *keys, *overrides], cwd=ROOT,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads((scratch / "reports" / "train" / "refiner.json").read_text())


def full_scale(run: dict) -> dict:
    """How the full correction moves each error over the run's validation cells: medians of the
    relative changes, and the cells where it is at or below the base on all three."""
    cells = [c for c in run["calibration"]["cells"].values() if c.get("unscaled")]
    change = [{m: c["unscaled"][m] / c["base"][m] - 1 for m, _ in JUDGED} for c in cells]
    return {"cells": len(cells), "all_three": sum(all(v[m] <= 0 for m, _ in JUDGED) for v in change),
            **{m: float(np.median([v[m] for v in change])) for m, _ in JUDGED}}


def report(results: dict[tuple[str, int], dict], seconds: float) -> str:
    lines = ["# The refiner's design choices", "", __doc__.split("\n\n")[0].replace("\n", " "), ""]
    rows = []
    for (name, seed), r in results.items():
        c, moved = r["calibration"], full_scale(r)
        scales = ", ".join(f"{f:g}: {s:g}" for f, s in zip(c["fps"], c["scale"]))
        rows.append([name, str(seed), f"{r['best_val_loss']:.4f}", scales,
                     *(f"{moved[m]:+.1%}" for m, _ in JUDGED), f"{moved['all_three']} of {moved['cells']}",
                     f"{r['wall_s']:.0f}"])
    lines += table_lines(["variant", "seed", "validation loss", "scale per rate",
                          *(f"{label} at 1 (median)" for _, label in JUDGED), "cells at or below on all three at 1",
                          "training s"], rows)
    lines += ["", f"Computed in {seconds:.0f} s.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path)
    parser.add_argument("--variants", nargs="*", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="every variant's seeds")
    parser.add_argument("--design-seeds", nargs="*", type=int, default=[1, 2],
                        help="more seeds of the design alone: the spread over initialisations")
    args = parser.parse_args()
    runs = [(name, seed) for name in args.variants for seed in args.seeds]
    runs += [(DESIGN, seed) for seed in args.design_seeds if (DESIGN, seed) not in runs]
    started, results = time.perf_counter(), {}
    for name, seed in runs:
        with tempfile.TemporaryDirectory() as scratch:
            results[(name, seed)] = train([*VARIANTS[name], f"seed={seed}"], Path(scratch))
        print(f"{name}, seed {seed}: {results[(name, seed)]['best_val_loss']:.4f}", flush=True)
    text = report(results, time.perf_counter() - started)
    if args.output:
        args.output.write_text(text, encoding="utf-8")
        args.output.with_suffix(".json").write_text(json.dumps(
            [{"variant": name, "seed": seed, "overrides": VARIANTS[name], **r} for (name, seed), r in results.items()],
            indent=1) + "\n", encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
