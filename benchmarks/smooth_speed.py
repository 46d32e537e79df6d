"""Smoothing speed of `motionrnn smooth` (the offline model) and `--online` (the causal model, one
frame per call), at the model sizes of the `cpu` and `paper` profiles, on one thread.

Times motionrnn.learned.smooth_motions (joint selection, resampling, the model, resampling
back, embedding into the hierarchy; file reading and writing excluded) on two synthetic 60 fps
recordings of a 23-joint skeleton, with randomly initialised smoothers: speed does not depend on
the weights. The designs and sizes are those the profile composes (conf/config.yaml, conf/trainer/):
`smoother` offline, `smoother` with `smoother.online` over it online; `--online-hidden N` times
the causal model at another size. Frames/s counts the model's frames (25 fps); each mode
runs ``--repeats`` times (the machine may be shared): the fields hold the median run, `*_best`
the fastest. Online also reports the stepper's time per frame (wall and process CPU time), the
torch module called frame by frame (what the stepper replaces; its first 500 frames) and the
matrix-vector products alone (the floor of any one-frame step) for comparison. Run by hand:
`python benchmarks/smooth_speed.py [--seconds S] [--repeats N] [--online-hidden N] [--output FILE]`.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # one thread for numpy's BLAS too (read when numpy loads)

import numpy as np
import torch

from motionrnn.pipeline.config import compose
from motionrnn.geometry.quaternion import from_expmap
from motionrnn.learned import Trained, model_frames, smooth_motions
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.models.streaming import StreamingSmoother
from motionrnn.motion import Motion, Skeleton
from motionrnn.pipeline.settings import as_dict, parse

JOINTS, INPUT_FPS, MODEL_FPS = 23, 60.0, 25.0
PROFILES = ("cpu", "paper")
DESIGN_KEYS = ("fusion", "taps", "features", "use_masks", "bidirectional", "base")
MODULE_FRAMES = 500   # frames of the torch module called one at a time (the slow reference)
PRODUCT_CALLS = 1000  # frames of matrix-vector products timed per run


def recording(seconds: float, seed: int) -> Motion:
    rng = np.random.default_rng(seed)
    frames = int(seconds * INPUT_FPS)
    parents = np.r_[-1, np.arange(JOINTS - 1)]  # a chain: the shape does not matter for speed
    skeleton = Skeleton([f"j{i}" for i in range(JOINTS)], parents, np.tile([0.0, 1.0, 0.0], (JOINTS, 1)))
    t = np.arange(frames)[:, None, None] / INPUT_FPS
    rotations = from_expmap(rng.normal(size=(1, JOINTS, 3)) * np.sin(t) + rng.normal(scale=0.01, size=(frames, JOINTS, 3)))
    return Motion(f"take{seed}", skeleton, rotations, np.zeros((frames, 3)), INPUT_FPS)


def trained_smoother(design: dict, hidden: int, skeleton: Skeleton) -> Trained:
    torch.manual_seed(0)
    bones = {"parents": skeleton.parents.tolist(), "offsets_m": skeleton.offsets.tolist()}  # for the pose loss
    task = SmootherTask(JOINTS, {"hidden_size": hidden, "num_layers": 2, "cell": "lstm"}, design,
                        {"lr": 1e-3, "lr_decay": 1.0}, list(skeleton.names), MODEL_FPS, bones)
    return Trained(task.model.eval(), list(skeleton.names), MODEL_FPS, Path("random"), dict(task.hparams))


def timed_runs(trained: Trained, a: Motion, b: Motion, online: bool, repeats: int) -> dict:
    runs = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = smooth_motions(trained, a, b, online=online)
        runs.append((result.model_frames / result.model_seconds, result.model_frames / (time.perf_counter() - started)))
    model, total = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
    return {"model_frames_per_s": round(model, 1), "end_to_end_frames_per_s": round(total, 1),
            "times_real_time": round(total / MODEL_FPS, 1),
            "model_frames_per_s_best": round(max(r[0] for r in runs), 1),
            "end_to_end_frames_per_s_best": round(max(r[1] for r in runs), 1)}


@torch.inference_mode()
def per_frame(trained: Trained, a: Motion, b: Motion, repeats: int) -> dict:
    """On the model's frames: the stepper alone, in wall and in process CPU time (on a shared
    machine the second leaves out the time the process waited for a core), interleaved with the
    matrix-vector products alone; then the torch module called one frame at a time."""
    part_a, part_b = model_frames(a, trained).rotations, model_frames(b, trained).rotations
    frames, valid = len(part_a), np.ones(len(part_a), dtype=bool)
    stepper = StreamingSmoother(trained.model)
    x_a, x_b, out = part_a.astype(stepper.dtype), part_b.astype(stepper.dtype), np.empty(part_a.shape, stepper.dtype)
    products = MatrixProducts(trained.model.net)
    steps, cpu, floor = [], [], []
    for _ in range(repeats):
        stepper.reset()
        started, started_cpu = time.perf_counter(), time.process_time()
        for t in range(frames):
            stepper.step(x_a[t], x_b[t], True, True, out=out[t])
        steps.append((time.perf_counter() - started) / frames)
        cpu.append((time.process_time() - started_cpu) / frames)
        floor.append(products.seconds_per_frame())
    module_frames = min(frames, MODULE_FRAMES)
    t_a, t_b = (torch.as_tensor(x, dtype=torch.float32)[None] for x in (part_a, part_b))
    mask = torch.as_tensor(valid)[None]
    started, state = time.perf_counter(), None
    for t in range(module_frames):
        _, state = trained.model(t_a[:, t : t + 1], t_b[:, t : t + 1], mask[:, t : t + 1], mask[:, t : t + 1], state)
    module = module_frames / (time.perf_counter() - started)

    def us(values, pick):
        return round(pick(values) * 1e6, 1)

    return {"stepper_us_per_frame": us(steps, statistics.median), "stepper_us_per_frame_best": us(steps, min),
            "stepper_cpu_us_per_frame": us(cpu, statistics.median), "stepper_cpu_us_per_frame_best": us(cpu, min),
            "module_frame_by_frame_frames_per_s": round(module, 1), "weights_mb": products.megabytes,
            "matrix_products_us_per_frame": us(floor, statistics.median),
            "matrix_products_us_per_frame_best": us(floor, min)}


class MatrixProducts:
    """The floor under any frame-by-frame step: the products of the recurrent layers and the
    decoder with one frame's vectors, on float32 matrices of the model's shapes. They read every
    weight once per frame: beyond a few MB that is memory traffic, not arithmetic."""

    def __init__(self, net):
        rng = np.random.default_rng(0)
        rnn = net.rnn
        shapes = [(getattr(rnn, f"weight_ih_l{k}").shape[0],
                   getattr(rnn, f"weight_ih_l{k}").shape[1] + getattr(rnn, f"weight_hh_l{k}").shape[1])
                  for k in range(rnn.num_layers)] + [tuple(net.decoder.weight.shape)]
        self.matrices = [rng.normal(size=s).astype(np.float32) for s in shapes]
        self.vectors = [rng.normal(size=s[1]).astype(np.float32) for s in shapes]
        self.outputs = [np.empty(s[0], np.float32) for s in shapes]
        self.megabytes = round(sum(m.nbytes for m in self.matrices) / 1e6, 2)

    def seconds_per_frame(self) -> float:
        started = time.perf_counter()
        for _ in range(PRODUCT_CALLS):
            for m, v, o in zip(self.matrices, self.vectors, self.outputs):
                np.dot(m, v, out=o)
        return (time.perf_counter() - started) / PRODUCT_CALLS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0, help="length of the recordings")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each mode (median and best reported)")
    parser.add_argument("--online-hidden", type=int, help="the causal model's hidden size (default: the profile's)")
    parser.add_argument("--output", type=Path, default=Path("reports/benchmarks/smooth_speed.json"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    a, b = recording(args.seconds, 1), recording(args.seconds, 2)
    results = {"threads": 1, "joints": JOINTS, "input_fps": INPUT_FPS, "model_fps": MODEL_FPS,
               "seconds_of_motion": args.seconds, "weights": "random initialisation", "repeats": args.repeats,
               "designs": {}, "sizes": {}}
    for profile in PROFILES:
        settings = parse(compose([f"trainer={profile}"]))
        row = {}
        for mode, task in (("offline", "smoother"), ("online", "smoother_online")):
            # Masks on: the training mix drops frames and views (use_masks: auto).
            design = {**as_dict(settings.smoother_for(task)), "use_masks": True}
            hidden = design.pop("hidden_size") or settings.model.hidden_size
            if mode == "online" and args.online_hidden:
                hidden = args.online_hidden
            results["designs"][mode] = {k: design.get(k) for k in DESIGN_KEYS}
            trained = trained_smoother(design, hidden, a.skeleton)
            row[mode] = {"hidden_size": hidden, **timed_runs(trained, a, b, mode == "online", args.repeats)}
            if mode == "online":
                row[mode].update(per_frame(trained, a, b, args.repeats))
        results["sizes"][profile] = row
        print(json.dumps({profile: row}))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
