"""`motionrnn smooth` as a user runs it, on the pipeline's CMU test performances.

For each test motion of the pipeline's split (data/splits/<dataset>.json), its original BVH file
(every joint, the file's own frame rate) gets two synthetic recordings (as `motionrnn noisy`, seeds
1 and 2: the paper's noise or, with `--noise webcam`, conf/noise/webcam.yaml; renormalised, as a
BVH file holds them), which are smoothed by the
trained models (models/smoother, offline, and models/smoother_online, online: their joints by the
model, the others by the self-tuning estimate) and by `motionrnn smooth`'s default, the self-tuning
smoother (every joint, at the file's own rate, offline and `--online`). Each result is scored against the file (`motionrnn score`) on every joint and on the
model's joints. Run by hand after `make repro`:

    python benchmarks/user_workflow.py [--noise webcam] --output reports/benchmarks/user_workflow.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np
from classical_baselines import noise_configs  # benchmarks/: the paper's and the webcam noise

from motionrnn.inference import smooth_motions_classical, synthetic_recording
from motionrnn.learned import load_checkpoint, smooth_motions
from motionrnn.io.readers import read_motion
from motionrnn.markdown import table
from motionrnn.scoring import score

ROOT = Path(__file__).resolve().parents[1]
METRICS = ("l1", "geodesic_deg", "mpjpe_mm", "accel_error")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="cmu_iclone")
    parser.add_argument("--root", type=Path, default=ROOT / "data/raw/cmu/iclone")
    parser.add_argument("--unit-mm", type=float, default=10.0)
    parser.add_argument("--noise", choices=("paper", "webcam"), default="paper")
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    # a BVH file holds every frame (and synthetic_recording never makes a recording dead)
    noise = dataclasses.replace(noise_configs()[args.noise], dropped_frame_p=0.0)
    names = json.loads((ROOT / "data/splits" / f"{args.dataset}.json").read_text())["test"]
    offline = load_checkpoint(ROOT / "models/smoother/best.ckpt", "smoother")
    online = load_checkpoint(ROOT / "models/smoother_online/best.ckpt", "smoother")
    runs = {
        "view A": lambda a, b: a,
        "learned offline": lambda a, b: smooth_motions(offline, a, b).motion,
        "learned online": lambda a, b: smooth_motions(online, a, b, online=True).motion,
        "self-tuning (default)": lambda a, b: smooth_motions_classical(a, b).motion,
        "self-tuning --online": lambda a, b: smooth_motions_classical(a, b, online=True).motion,
    }
    scores = {(run, part): [] for run in runs for part in ("all", "model")}
    for name in names:
        truth = read_motion(args.root / f"{name}.bvh")
        a, b = synthetic_recording(truth, 1, noise), synthetic_recording(truth, 2, noise)
        for run, smooth in runs.items():
            estimate = smooth(a, b)
            for part, joints in (("all", None), ("model", offline.joint_names)):
                scores[(run, part)].append(score(estimate, truth, joints, args.unit_mm))
    frames = sum(read_motion(args.root / f"{n}.bvh").num_frames for n in names)
    text = [f"# `motionrnn smooth` on the {len(names)} test performances of {args.dataset} ({frames} frames at the "
            f"files' rate), {args.noise} noise\n\n", __doc__.split("\n\n")[1].replace("\n", " ").split(" Run by hand")[0] + "\n"]
    for part, title in (("all", "every joint of the file"), ("model", f"the model's {len(offline.joint_names)} joints")):
        rows = []
        for run in runs:
            means = [np.mean([s[m] for s in scores[(run, part)]]) for m in METRICS]
            rows.append([run, f"{means[0]:.3f}", f"{means[1]:.2f}", f"{means[2]:.2f}", f"{means[3]:.2f}"])
        text += [f"\n## {title}\n\n", table(["method", "L1 (Eq. 1)", "geodesic (deg)", "MPJPE (mm)",
                                               "acceleration error (mm/frame²)"], rows)]
    print("".join(text))
    if args.output:
        args.output.write_text("".join(text) + "\nWritten by `python benchmarks/user_workflow.py`.\n")


if __name__ == "__main__":
    main()
