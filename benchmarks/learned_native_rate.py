"""The learned offline smoother trained at the data's own rate (CMU iclone at 60 fps) against the
self-tuning smoother and the pipeline's smoother (trained at the paper's 25 fps, run through a
25 fps round trip), on the rate evaluation's cells (`evaluate_rates`: the CMU test performers at
24, 30, 60 and 120 fps, the paper's and the realistic noise).

The 60 fps model is the pipeline's smoother with one key changed (`resample.fps=60`), trained by
hand in a scratch worktree with the cpu profile (the same step budget and 30-frame window: half a
second at 60 fps, 1.2 s at 25); its base is the pipeline's (the self-tuning smoother, fitted to each
training window and to each whole recording it smooths). At 60 fps it runs on the file's frames as they are; at the other rates it
is resampled to 60 and back, as the 25 fps model is to 25. The rows of the 25 fps model and of the
self-tuning smoother are the committed `reports/smoothing_rates/metrics.json`; this run
recomputes the cells with the 60 fps model, same recordings and seeds.

    git worktree add --detach /tmp/n60 HEAD && cd /tmp/n60 && ln -s "$(realpath ../shared/datasets)" data/raw
    python -m motionrnn.pipeline.config resample.fps=60 && dvc repro train@smoother
    cd - && python benchmarks/learned_native_rate.py --models /tmp/n60/models --output reports/benchmarks/learned_native_rate.md
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from motionrnn.markdown import table_lines
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.evaluate_rates import evaluate_rates

ROOT = Path(__file__).resolve().parents[1]
METRICS = (("geodesic_deg", "geodesic deg"), ("mpjpe_mm", "MPJPE mm"), ("accel_error", "accel. mm/frame²"), ("l1", "L1"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=Path, required=True, help="the folder holding smoother/best.ckpt at 60 fps")
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    committed = json.loads((ROOT / "reports/smoothing_rates/metrics.json").read_text())
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        (Path(scratch) / "smoothing").mkdir()
        shutil.copy(ROOT / "reports/smoothing/parameters.json", Path(scratch) / "smoothing")
        settings = load_settings(ROOT / "params.yaml", [f"paths.models={args.models}", f"paths.reports={scratch}"])
        _, native = evaluate_rates(settings)
    seconds = time.perf_counter() - started
    cell = settings.model.cell
    lines = ["# The learned smoother trained at the data's own rate", "", *__doc__.split("\n\n")[:2], "",
             "Per cell: mean over the test motions; the last column, the 60 fps model against the self-tuning "
             "smoother (relative difference of the means and the 95% bootstrap interval of the paired difference).", ""]
    rows = []
    for form in ("paper", "realistic"):
        lines += [f"## {form} noise", ""]
        cells = []
        for key, facts in native.items():
            if cell not in facts["forms"][form]["methods"]:
                continue
            ours, theirs = facts["forms"][form], committed[key]["forms"][form]
            for metric, label in METRICS:
                versus = ours["learned_vs_default"][cell][metric]
                values = (ours["methods"]["self_tuning"][metric], theirs["methods"][cell][metric], ours["methods"][cell][metric])
                rows.append({"cell": key, "noise": form, "metric": metric, "self_tuning": values[0],
                             "learned_25": values[1], "learned_60": values[2], "versus": versus})
                cells.append([key, label, f"{values[0]:.3g}", f"{values[1]:.3g}", f"{values[2]:.3g}",
                              f"{versus['relative']:+.1%} [{versus['low']:+.3g}, {versus['high']:+.3g}]"])
        lines += table_lines(["cell", "metric", "self-tuning", "learned, 25 fps", "learned, 60 fps",
                              "60 fps vs self-tuning"], cells)
        lines.append("")
    lines.append(f"Computed in {seconds:.0f} s.")
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text("\n".join(lines) + "\n")
        args.output.with_suffix(".json").write_text(json.dumps({"rows": rows, "seconds": round(seconds, 1)}, indent=1) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
