"""The refiner's design choices, measured on its validation recordings: each variant is the
train_refiner stage with some keys changed (same data, seed and step budget), trained into a
scratch folder; the table gives per variant the calibrated validation loss (geodesic error
relative to the self-tuning base, averaged over the rates: what picks the checkpoint), the scale
its calibration chose per rate, and per validation cell the change of the three metrics users
judge at that scale and at the full correction (scale 1).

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

from motionrnn.markdown import table_lines

ROOT = Path(__file__).resolve().parents[1]
JUDGED = (("geodesic_deg", "geodesic"), ("mpjpe_mm", "MPJPE"), ("accel_error", "accel."))
# Each variant differs from the base design (hidden 48, dilations 1-8: 31 frames, no context)
# in what its name says; "acceleration weight 300" is conf/config.yaml's design.
VARIANTS = {
    "acceleration weight 30": ["refiner.acceleration_weight=30"],
    "acceleration weight 300": ["refiner.acceleration_weight=300"],
    "parent context": ["refiner.context=parent", "refiner.acceleration_weight=30"],
    "receptive field 63 frames": ["refiner.dilations=[1,2,4,8,16]", "refiner.acceleration_weight=30"],
}


def train(overrides: list[str], scratch: Path) -> dict:
    keys = [f"paths.models={scratch / 'models'}", f"paths.reports={scratch / 'reports'}",
            f"mlflow.tracking_uri=sqlite:///{scratch / 'mlflow.db'}"]
    subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.train_refiner", *keys, *overrides], cwd=ROOT,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.loads((scratch / "reports" / "train" / "refiner.json").read_text())


def change(values: dict | None, base: dict, metric: str) -> str:
    return "-" if values is None else f"{values[metric] / base[metric] - 1:+.1%}"


def report(results: dict[str, dict], seconds: float) -> str:
    lines = ["# The refiner's design choices", "", __doc__.split("\n\n")[0].replace("\n", " "), ""]
    rows = []
    for name, r in results.items():
        c = r["calibration"]
        scales = ", ".join(f"{f:g}: {s:g}" for f, s in zip(c["fps"], c["scale"]))
        rows.append([name, f"{r['best_val_loss']:.4f}", scales, f"{r['wall_s']:.0f}"])
    lines += table_lines(["variant", "validation loss", "scale per rate", "training s"], rows)
    lines += ["", "Per validation cell, relative to the self-tuning base (calibrated scale; full correction):", ""]
    rows = [[name, cell, f"{v['scale']:g}", *(change(v["refined"], v["base"], m) for m, _ in JUDGED),
             *(change(v["unscaled"], v["base"], m) for m, _ in JUDGED)]
            for name, r in results.items() for cell, v in r["calibration"]["cells"].items()]
    lines += table_lines(["variant", "cell", "scale", *(label for _, label in JUDGED),
                          *(f"{label} at 1" for _, label in JUDGED)], rows)
    lines += ["", f"Computed in {seconds:.0f} s.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path)
    parser.add_argument("--variants", nargs="*", choices=list(VARIANTS), default=list(VARIANTS))
    args = parser.parse_args()
    started, results = time.perf_counter(), {}
    for name in args.variants:
        with tempfile.TemporaryDirectory() as scratch:
            results[name] = train(VARIANTS[name], Path(scratch))
        print(f"{name}: {results[name]['best_val_loss']:.4f}", flush=True)
    text = report(results, time.perf_counter() - started)
    if args.output:
        args.output.write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
