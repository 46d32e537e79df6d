"""The self-tuning smoother (baselines.self_tuning) against the best of the tuned three-line filter
and today's fixed-parameter RTS (`motionrnn smooth --classical` before it), per frame rate, noise
form and shared skeleton.

Data: the CMU iclone takes (23 body joints of params.yaml, unit 10 mm; test subject 6, validation
subjects 1 and 3) resampled to 24, 30, 60 and 120 fps; the 31-joint cmu/bvh/01_01.bvh at 120 fps
(unit 56.444 mm) cut into 600-frame chunks, the even ones validation, the odd ones test; Human3.6M
at 50 fps (unit 1 mm; validation S11, test S5, the first --h36m-frames of each of --h36m-actions).
Two views per clean take (data.noise.synthesize_pair, seeded): the paper's noise and the webcam
noise (conf/noise), both renormalised as a BVH file holds them; the webcam's dropped frames and
dead views come with their masks.

Methods: the three-line filter (a 3-frame running median per view, the sign-aligned mean of the
views, Savitzky-Golay) with its window (5-31) and order (2, 3) tuned on the validation takes of
that dataset, rate and noise separately for each metric (each metric scored with its own best
parameters: a stronger reference than any one estimate); the fixed RTS (kalman_rts with q 100,
r 0.005 sqrt(fps / 25), gate 3, as inference.classical_estimate had); the self-tuning smoother
(nothing tuned on these data but its one constant Q_SCALE, chosen on the iclone validation takes).
A cell is met where the self-tuning value is at or below the lower of the two references.
Frames/s: process time of the self-tuning smoother (fitting included) over the cell's test
frames, one thread.

Run by hand: `python benchmarks/self_tuning_check.py [--output FILE] [--seed 0]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import os
import time
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_name, "1")  # one core (read when numpy and numba load)

import numpy as np
import yaml

from motionrnn.baselines import filters
from motionrnn.baselines.kalman import kalman_rts
from motionrnn.baselines.self_tuning import Q_SCALE, self_tuning_smooth
from motionrnn.data.noise import motion_rng, synthesize_pair
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.resample import resample
from motionrnn.evaluation.smoothing import geodesic_deg, position_errors
from motionrnn.io import read_motion
from motionrnn.motion import Motion, canonicalize, select_joints

ROOT = Path(__file__).resolve().parents[1]
WINDOWS, ORDERS = (5, 7, 9, 11, 15, 21, 31), (2, 3)
METRICS = ("geodesic (deg)", "MPJPE (mm)", "accel (mm/frame²)")
ICLONE_RATES = (24.0, 30.0, 60.0, 120.0)
CHUNK = 600
# Today's `--classical` before the self-tuning smoother (inference.classical_estimate at commit
# b4baca8): the RTS parameters tuned for L1 on CMU at 25 fps, r scaled to the file's rate.
FIXED_RTS, FIXED_FPS = {"q": 100.0, "r": 0.005, "gate": 3.0}, 25.0


@dataclasses.dataclass
class Dataset:
    name: str
    fps: float
    unit_mm: float
    validation: list[Motion]
    test: list[Motion]


def noise_forms() -> dict[str, NoiseConfig]:
    paper = yaml.safe_load((ROOT / "conf/noise/paper.yaml").read_text())
    webcam = {k: v for k, v in yaml.safe_load((ROOT / "conf/noise/webcam.yaml").read_text()).items() if k != "defaults"}
    return {"paper": NoiseConfig.from_dict({**paper, "renormalize": True}),
            "webcam": NoiseConfig.from_dict({**paper, **webcam})}


def iclone() -> list[Dataset]:
    joints = yaml.safe_load((ROOT / "params.yaml").read_text())["dataset"]["joints"]
    takes = {p.stem: canonicalize(select_joints(read_motion(p), joints))
             for p in sorted((ROOT / "data/raw/cmu/iclone").glob("*.bvh")) if p.stem[:3] in ("001", "003", "006")}
    out = []
    for fps in ICLONE_RATES:
        at = {name: canonicalize(resample(m, fps)) for name, m in takes.items()}
        out.append(Dataset(f"CMU iclone, 23 joints, {fps:g} fps", fps, 10.0,
                           [m for n, m in at.items() if n[:3] in ("001", "003")],
                           [m for n, m in at.items() if n[:3] == "006"]))
    return out


def cmu_bvh() -> Dataset:
    motion = canonicalize(read_motion(ROOT / "data/raw/cmu/bvh/01_01.bvh"))
    chunks = []
    for i, start in enumerate(range(0, motion.num_frames, CHUNK)):
        chunk = motion.take(slice(start, start + CHUNK))
        chunk.name = f"01_01_{i}"
        chunks.append(chunk)
    return Dataset(f"CMU 01_01, {motion.skeleton.num_joints} joints, {motion.fps:g} fps, {CHUNK}-frame chunks",
                   motion.fps, 56.444, chunks[::2], chunks[1::2])


def h36m(actions: list[str], frames: int) -> Dataset:
    def subject(name: str) -> list[Motion]:
        out = []
        for action in actions:
            path = ROOT / "data/raw/h36m" / name / f"{action}.txt.gz"
            if path.exists():
                motion = canonicalize(read_motion(path)).take(slice(frames))
                motion.name = f"{name}_{action}"
                out.append(motion)
        return out

    test = subject("S5")
    return Dataset(f"Human3.6M, {test[0].skeleton.num_joints} joints, 50 fps (S5, first {frames} frames of "
                   f"{len(test)} files)", 50.0, 1.0, subject("S11"), test)


def views(motions: list[Motion], cfg: NoiseConfig, seed: int):
    return [synthesize_pair(m.rotations, cfg, motion_rng(seed, m.name)) for m in motions]


def score(estimate: np.ndarray, motion: Motion, unit_mm: float) -> np.ndarray:
    mpjpe, accel = position_errors(estimate, motion.rotations, motion.skeleton, unit_mm)
    return np.array([geodesic_deg(estimate, motion.rotations), mpjpe, accel])


def three_line(a, b, window: int, order: int) -> np.ndarray:
    fused = filters.fuse(filters.median(a.rotations, 3), filters.median(b.rotations, 3), a.valid, b.valid)
    return filters.savgol(fused, window, order)


def fixed_rts(a, b, fps: float) -> np.ndarray:
    params = dict(FIXED_RTS, r=FIXED_RTS["r"] * np.sqrt(fps / FIXED_FPS))
    return kalman_rts(a.rotations, b.rotations, a.valid, b.valid, fps, **params)


def mean_score(run, motions, pairs, unit_mm) -> np.ndarray:
    return np.mean([score(run(a, b), m, unit_mm) for m, (a, b) in zip(motions, pairs)], axis=0)


def cell(data: Dataset, cfg: NoiseConfig, seed: int) -> dict:
    """The three methods on the test takes, the three-line filter tuned on the validation takes."""
    val_pairs, test_pairs = views(data.validation, cfg, seed), views(data.test, cfg, seed)
    grid = {(w, o): mean_score(lambda a, b, w=w, o=o: three_line(a, b, w, o), data.validation, val_pairs, data.unit_mm)
            for w, o in itertools.product(WINDOWS, ORDERS)}
    tuned = [min(grid, key=lambda p, i=i: grid[p][i]) for i in range(len(METRICS))]
    tl = np.array([mean_score(lambda a, b, p=p: three_line(a, b, *p), data.test, test_pairs, data.unit_mm)[i]
                   for i, p in enumerate(tuned)])
    fixed = mean_score(lambda a, b: fixed_rts(a, b, data.fps), data.test, test_pairs, data.unit_mm)
    scores, seconds = [], 0.0
    for m, (a, b) in zip(data.test, test_pairs):
        started = time.process_time()
        estimate, _ = self_tuning_smooth(a.rotations, b.rotations, a.valid, b.valid, data.fps)
        seconds += time.process_time() - started
        scores.append(score(estimate, m, data.unit_mm))
    frames = sum(m.num_frames for m in data.test)
    return {"three_line": tl, "tuned": tuned, "fixed": fixed, "self": np.mean(scores, axis=0),
            "fps": frames / seconds, "frames": frames, "dead": sum(a.dead or b.dead for a, b in test_pairs)}


def speed(data: Dataset, cfg: NoiseConfig, seed: int, frames: int = 10_000, repeats: int = 3) -> str:
    """Frames/s of one long file: the validation takes end to end, at least ``frames``."""
    motion = data.validation[0]
    rotations = np.concatenate([m.rotations for m in data.validation] * (1 + frames // sum(
        m.num_frames for m in data.validation)))
    long = dataclasses.replace(motion, rotations=rotations, root_positions=np.zeros((len(rotations), 3)))
    (a, b), = views([long], cfg, seed)
    self_tuning_smooth(a.rotations[:50], b.rotations[:50], a.valid[:50], b.valid[:50], data.fps)  # compiled
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        self_tuning_smooth(a.rotations, b.rotations, a.valid, b.valid, data.fps)
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    joints = rotations.shape[1]
    return (f"Speed, one {joints}-joint file of {len(rotations)} frames at {data.fps:g} fps (fitting included, "
            f"best of {repeats}): {len(rotations) / min(cpu):,.0f} frames/s of process time, "
            f"{len(rotations) / min(wall):,.0f} frames/s of wall time.\n")


def table(results: dict) -> str:
    lines = ["| data | noise | metric | three-line (tuned: window, order) | fixed RTS | self-tuning | target met |",
             "|---|---|---|---|---|---|---|"]
    for (data, noise), r in results.items():
        for i, metric in enumerate(METRICS):
            target = min(r["three_line"][i], r["fixed"][i])
            mine = r["self"][i]
            met = "yes" if mine <= target else f"no (+{100 * (mine / target - 1):.1f}%)"
            lines.append(f"| {data} | {noise} | {metric} | {r['three_line'][i]:.3f} ({r['tuned'][i][0]}, "
                         f"{r['tuned'][i][1]}) | {r['fixed'][i]:.3f} | **{mine:.3f}** | {met} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--h36m-actions", nargs="+", default=["walking_1", "eating_1", "smoking_1", "greeting_1",
                                                              "phoning_1", "posing_1"])
    parser.add_argument("--h36m-frames", type=int, default=1000)
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    forms = noise_forms()
    datasets = iclone() + [cmu_bvh(), h36m(args.h36m_actions, args.h36m_frames)]
    valid = np.ones(8, bool)
    self_tuning_smooth(datasets[0].test[0].rotations[:8], datasets[0].test[0].rotations[:8], valid, valid, 30.0)  # compiled
    results, notes = {}, []
    for data in datasets:
        for noise, cfg in forms.items():
            r = results[(data.name, noise)] = cell(data, cfg, args.seed)
            notes.append(f"- {data.name}, {noise}: {len(data.test)} test takes ({r['frames']} frames, {r['dead']} with "
                         f"a dead view), {len(data.validation)} validation; self-tuning {r['fps']:,.0f} frames/s")
            print(notes[-1], flush=True)
    met = sum(r["self"][i] <= min(r["three_line"][i], r["fixed"][i]) for r in results.values() for i in range(3))
    text = [f"# Self-tuning smoother check (seed {args.seed}, Q_SCALE {Q_SCALE})\n\n",
            __doc__.split("\n\n", 1)[1].split("\n\nRun by hand")[0] + "\n\n",
            f"Target met in {met} of {3 * len(results)} cells.\n\n", table(results), "\n", speed(datasets[2],
            forms["paper"], args.seed), "\n", "\n".join(notes), "\n"]
    print("".join(text))
    if args.output:
        args.output.write_text("".join(text) + "\nWritten by `python benchmarks/self_tuning_check.py`.\n")


if __name__ == "__main__":
    main()
