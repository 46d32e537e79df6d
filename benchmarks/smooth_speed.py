"""Smoothing speed of `motionrnn smooth`, offline and `--online`, for the `cpu` and `paper` model
sizes on one thread.

Times motionrnn.inference.smooth_motions (joint selection, resampling, the model, resampling
back, embedding into the hierarchy; file reading and writing excluded) on two synthetic 60 fps
recordings of a 23-joint skeleton, with randomly initialised smoothers: speed does not depend on
the weights. Frames/s counts the model's frames (25 fps). Run by hand:
`python benchmarks/smooth_speed.py [--seconds S] [--output FILE]`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from motionrnn.config import compose
from motionrnn.geometry.quaternion import from_expmap
from motionrnn.inference import Trained, smooth_motions
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.motion import Motion, Skeleton

JOINTS, INPUT_FPS, MODEL_FPS = 23, 60.0, 25.0
SIZES = {"cpu": 256, "paper": 1000}


def recording(seconds: float, seed: int) -> Motion:
    rng = np.random.default_rng(seed)
    frames = int(seconds * INPUT_FPS)
    parents = np.r_[-1, np.arange(JOINTS - 1)]  # a chain: the shape does not matter for speed
    skeleton = Skeleton([f"j{i}" for i in range(JOINTS)], parents, np.tile([0.0, 1.0, 0.0], (JOINTS, 1)))
    t = np.arange(frames)[:, None, None] / INPUT_FPS
    rotations = from_expmap(rng.normal(size=(1, JOINTS, 3)) * np.sin(t) + rng.normal(scale=0.01, size=(frames, JOINTS, 3)))
    return Motion(f"take{seed}", skeleton, rotations, np.zeros((frames, 3)), INPUT_FPS)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0, help="length of the recordings")
    parser.add_argument("--output", type=Path, default=Path("reports/benchmarks/smooth_speed.json"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    a, b = recording(args.seconds, 1), recording(args.seconds, 2)
    results = {"threads": 1, "joints": JOINTS, "input_fps": INPUT_FPS, "model_fps": MODEL_FPS,
               "seconds_of_motion": args.seconds, "weights": "random initialisation", "sizes": {}}
    # The default smoother design (conf/config.yaml), masks on as its training mix drops frames.
    design = {**compose()["smoother"], "use_masks": True}
    for size, hidden in SIZES.items():
        torch.manual_seed(0)
        task = SmootherTask(JOINTS, {"hidden_size": hidden, "num_layers": 2, "cell": "lstm"}, design,
                            {"lr": 1e-3, "lr_decay": 1.0}, list(a.skeleton.names), MODEL_FPS)
        trained = Trained(task.model.eval(), list(a.skeleton.names), MODEL_FPS, Path("random"), dict(task.hparams))
        row = {"hidden_size": hidden}
        for mode, online in (("offline", False), ("online", True)):
            started = time.perf_counter()
            result = smooth_motions(trained, a, b, online=online)
            total = time.perf_counter() - started
            row[mode] = {"model_frames_per_s": round(result.model_frames / result.model_seconds, 1),
                         "end_to_end_frames_per_s": round(result.model_frames / total, 1),
                         "times_real_time": round(result.model_frames / total / MODEL_FPS, 1)}
        results["sizes"][size] = row
        print(json.dumps({size: row}))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
