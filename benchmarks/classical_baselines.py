"""Classical smoothing baselines on real motions under the paper's and the webcam noise.

Reads the shared CMU iclone BVH files (data/raw/cmu/iclone), keeps the 23 joints of
conf/dataset/cmu_iclone.yaml, resamples to 25 fps and crops each motion to at most
--max-frames. The first --validation motions (sorted by name, every third file) tune each
method's parameters separately per metric; the next --test motions are scored. Per noise form a
markdown table: each metric of each method with the parameters tuned on that metric. Run by
hand: `python benchmarks/classical_baselines.py [--validation 5] [--test 10] [--output FILE]`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_set
from motionrnn.data.resample import resample
from motionrnn.evaluation.smoothing import CLASSICAL, FIXED, METRICS, choose_parameters, evaluate_set
from motionrnn.io.bvh import read_bvh
from motionrnn.markdown import table
from motionrnn.motion import select_joints

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("median_mean_savgol", "norm_gate", "norm_gate_savgol", "kalman_rts", "kalman_forward", "one_euro")


def noise_configs() -> dict[str, NoiseConfig]:
    paper = yaml.safe_load((ROOT / "conf/noise/paper.yaml").read_text())
    webcam = {k: v for k, v in yaml.safe_load((ROOT / "conf/noise/webcam.yaml").read_text()).items() if k != "defaults"}
    return {"paper": NoiseConfig.from_dict(paper), "webcam": NoiseConfig.from_dict({**paper, **webcam})}


def load(count: int, max_frames: int):
    dataset = yaml.safe_load((ROOT / "conf/dataset/cmu_iclone.yaml").read_text())
    files = sorted((ROOT / "data/raw/cmu/iclone").glob("*.bvh"))[::3][:count]
    motions = [resample(select_joints(read_bvh(path), dataset["joints"]), 25.0) for path in files]
    return motions, float(dataset["unit_mm"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--validation", type=int, default=5)
    parser.add_argument("--test", type=int, default=10)
    parser.add_argument("--max-frames", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    motions, unit_mm = load(args.validation + args.test, args.max_frames)
    skeletons = {m.name: m.skeleton for m in motions}
    clips = [(m.name, m.rotations[:args.max_frames]) for m in motions]
    val, test = clips[:args.validation], clips[args.validation:]
    text = [f"# Classical baselines: {len(test)} CMU iclone test motions, parameters tuned per metric on "
            f"{len(val)} others (at most {args.max_frames} frames at 25 fps each)\n"]
    for noise_name, cfg in noise_configs().items():
        val_set = synthesize_set(*map(list, zip(*val)), cfg, args.seed)
        test_set = synthesize_set(*map(list, zip(*test)), cfg, args.seed)
        chosen = choose_parameters(val_set, 25.0, metric=METRICS, skeletons=skeletons, unit_mm=unit_mm)
        runs = {"view_mean": lambda a, b: FIXED["view_mean"](a, b, 25.0)}
        for name in METHODS:  # one run per distinct parameter set
            for params in {str(chosen[m][name]): chosen[m][name] for m in METRICS}.values():
                runs[(name, str(params))] = lambda a, b, f=CLASSICAL[name][0], p=params: f(a, b, 25.0, **p)
        rows, _ = evaluate_set(test_set, runs, skeletons, unit_mm)
        mean = lambda run, metric: float(np.mean([r[metric] for r in rows if r["method"] == run]))
        scores = {"view_mean": {k: mean("view_mean", k) for k in METRICS}}
        scores.update({n: {k: mean((n, str(chosen[k][n])), k) for k in METRICS} for n in METHODS})
        text += [f"\n## {noise_name} noise\n\n",
                 table(["method", "L1", "geodesic (deg)", "MPJPE (mm)", "accel error"],
                       [[n, f"{s['l1']:.3f}", f"{s['geodesic_deg']:.2f}", f"{s['mpjpe_mm']:.1f}",
                         f"{s['accel_error']:.2f}"] for n, s in scores.items()])]
        text += ["\nParameters (tuned on l1 / geodesic / MPJPE / accel):\n"]
        text += [f"- {n}: " + " / ".join(str(chosen[m][n]) for m in METRICS) + "\n" for n in METHODS]
        print("".join(text), flush=True)
    if args.output:
        args.output.write_text("".join(text))


if __name__ == "__main__":
    main()
