"""Smoothing results: every method on whole test motions, four metrics, tables and figures."""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
from pathlib import Path
from typing import Callable

import numpy as np

from motionrnn.baselines import filters, kalman
from motionrnn.data.noise import synthesize_set
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.evaluation.metrics import geodesic_deg, l1_distance, motion_metrics, position_errors
from motionrnn.geometry.kinematics import forward_kinematics
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.io.views import NoisySet, NoisyView
from motionrnn.markdown import pyplot, save_figure
from motionrnn.motion import Skeleton
from motionrnn.render import draw_skeleton

# A method maps (view A, view B, fps, **params) to an estimate (T, J, 4).
Method = Callable[..., np.ndarray]


def _views(a: NoisyView, b: NoisyView):
    return a.rotations, b.rotations, a.valid, b.valid


# q: acceleration spectral density (components^2 / s^3); r: measurement noise (components);
# gate: Mahalanobis distance beyond which a view is dropped for a frame and joint; norm_tolerance:
# a view's |norm - 1| beyond which it is dropped. Wide on purpose: on CMU at 25 fps the best L1
# lies at q = 1000 (hardly any smoothing), the best acceleration error at q <= 10.
KALMAN_GRID = {"q": [1.0, 10.0, 100.0, 1000.0, 10000.0], "r": [0.005, 0.02, 0.05, 0.1], "gate": [3.0, 10.0, 20.0],
               "norm_tolerance": [0.03, 0.2]}

CLASSICAL: dict[str, tuple[Method, dict[str, list]]] = {
    "median_mean": (lambda a, b, fps, size: filters.fuse(filters.median(a.rotations, size), filters.median(b.rotations, size),
                                                         a.valid, b.valid), {"size": [3, 5, 7]}),
    "median_mean_savgol": (lambda a, b, fps, size, window: filters.savgol(
        filters.fuse(filters.median(a.rotations, size), filters.median(b.rotations, size), a.valid, b.valid), window),
        {"size": [3, 5], "window": [5, 9, 15]}),
    "hampel_mean_savgol": (lambda a, b, fps, size, window: filters.savgol(
        filters.fuse(filters.hampel(a.rotations, size), filters.hampel(b.rotations, size), a.valid, b.valid), window),
        {"size": [5, 9], "window": [5, 9, 15]}),
    "norm_gate": (lambda a, b, fps, tolerance: filters.norm_gate(*_views(a, b), tolerance), {"tolerance": [0.01, 0.03, 0.1]}),
    "one_euro": (lambda a, b, fps, min_cutoff, beta: filters.one_euro(filters.fuse(*_views(a, b)), fps, min_cutoff, beta),
                 {"min_cutoff": [0.5, 1.0, 3.0], "beta": [0.0, 0.5]}),
    "butterworth": (lambda a, b, fps, cutoff_hz: filters.butterworth(filters.fuse(*_views(a, b)), fps, cutoff_hz),
                    {"cutoff_hz": [2.0, 4.0, 8.0]}),
    "norm_gate_savgol": (lambda a, b, fps, tolerance, window: filters.savgol(filters.norm_gate(*_views(a, b), tolerance), window),
                         {"tolerance": [0.03, 0.1], "window": [5, 9, 15]}),
    "kalman_rts": (lambda a, b, fps, **p: kalman.kalman_rts(*_views(a, b), fps, **p), KALMAN_GRID),
    "kalman_forward": (lambda a, b, fps, **p: kalman.kalman_forward(*_views(a, b), fps, **p), KALMAN_GRID),
}

# The methods that read no future frame: they can run on a live stream.
CAUSAL = ("noisy_a", "noisy_b", "view_mean", "norm_gate", "one_euro", "kalman_forward")
METRICS = ("l1", "geodesic_deg", "mpjpe_mm", "accel_error")

FIXED: dict[str, Method] = {
    "noisy_a": lambda a, b, fps: a.rotations,
    "noisy_b": lambda a, b, fps: b.rotations,
    "view_mean": lambda a, b, fps: filters.fuse(*_views(a, b)),
}


def tuning_set(validation: NoisySet, train: NoisySet, max_frames: int) -> NoisySet:
    """The motions that classical parameters are chosen on: every validation motion, then training
    motions in order while the frames stay within ``max_frames``. A classical method learns nothing
    from the training motions; more motions make its choice less a chance of a few."""
    keep, frames = [], sum(len(c) for c in validation.clean)
    for i, clean in enumerate(train.clean):
        if frames + len(clean) > max_frames:
            break
        keep.append(i)
        frames += len(clean)
    return NoisySet(validation.names + [train.names[i] for i in keep], validation.clean + [train.clean[i] for i in keep],
                    validation.views + [train.views[i] for i in keep])


GRIDS = ("full", "small")


def search_grid(grid: dict[str, list], size: str) -> dict[str, list]:
    """A method's parameter grid: ``full``, or ``small``, the middle value of each parameter only
    (one point: smoke runs that check the wiring, not the tuning)."""
    if size not in GRIDS:
        raise ValueError(f"grid size must be one of {GRIDS}, got {size!r}")
    return grid if size == "full" else {k: [v[len(v) // 2]] for k, v in grid.items()}


def choose_parameters(tuning: NoisySet, fps: float, metric: str | tuple[str, ...] = "l1",
                      skeletons: dict[str, Skeleton] | None = None, unit_mm: float = 1.0,
                      methods: tuple[str, ...] | None = None, grid: str = "full") -> dict:
    """Per classical method (of ``methods``, default all), the point of its ``grid`` (search_grid)
    with the lowest mean of ``metric`` over the motions of ``tuning`` where it is defined
    (defined_mean): {method: params}. With a tuple of metrics, {metric: {method: params}}, each
    grid point run once per motion. The position metrics need ``skeletons`` (motion name ->
    Skeleton)."""
    metrics = (metric,) if isinstance(metric, str) else tuple(metric)
    unknown = [m for m in metrics if m not in METRICS]
    if unknown:
        raise ValueError(f"unknown metric(s) {unknown}; known: {list(METRICS)}")
    positions = any(m in ("mpjpe_mm", "accel_error") for m in metrics)
    if positions and (skeletons is None or any(n not in skeletons for n in tuning.names)):
        raise ValueError("the position metrics need a skeleton for every tuning motion")
    chosen = {m: {} for m in metrics}
    for name in methods or CLASSICAL:
        method, points = CLASSICAL[name]
        points = search_grid(points, grid)
        best = {m: (np.inf, None) for m in metrics}
        for values in itertools.product(*points.values()):
            params = dict(zip(points, values))
            scores = {m: [] for m in metrics}
            for motion, clean, (a, b) in zip(tuning.names, tuning.clean, tuning.views):
                est = method(a, b, fps, **params)
                values = {"l1": l1_distance(est, clean), "geodesic_deg": geodesic_deg(est, clean)}
                if positions:
                    values["mpjpe_mm"], values["accel_error"] = position_errors(est, clean, skeletons[motion], unit_mm)
                for m in metrics:
                    scores[m].append(values[m])
            for m in metrics:
                score = defined_mean(scores[m])
                # the first point where the metric is nowhere defined (only motions of < 3 frames)
                if score < best[m][0] or best[m][1] is None:
                    best[m] = (score, params)
        for m in metrics:
            chosen[m][name] = best[m][1]
    return chosen[metric] if isinstance(metric, str) else chosen


def evaluate_set(data: NoisySet, methods: dict[str, Callable], skeletons: dict[str, Skeleton], unit_mm: float,
                 per_metric: dict[tuple[str, str], Callable] | None = None):
    """Rows (motion, method, l1, geodesic_deg, mpjpe_mm, accel_error) and the estimates.
    ``per_metric`` maps (method, metric) to a function tuned for that metric: the method's value
    of each metric then comes from its own function (the L1 one's estimate is kept)."""
    rows, estimates = [], {}
    tuned: dict[str, dict[str, Callable]] = {}
    for (name, metric), run in (per_metric or {}).items():
        tuned.setdefault(name, {})[metric] = run
    for name, clean, (a, b) in zip(data.names, data.clean, data.views):
        skeleton = skeletons[name]
        for method, run in methods.items():
            est = run(a, b)
            estimates[(name, method)] = est
            rows.append({"motion": name, "method": method, **motion_metrics(est, clean, skeleton, unit_mm)})
        for method, runs in tuned.items():
            row = {"motion": name, "method": method}
            for metric, run in runs.items():
                est = run(a, b)
                row[metric] = motion_metrics(est, clean, skeleton, unit_mm)[metric]
                if metric == "l1":
                    estimates[(name, method)] = est
            rows.append(row)
    return rows, estimates


def bias_floor(data: NoisySet, noise: NoiseConfig, seed: int, skeletons: dict[str, Skeleton],
               unit_mm: float) -> dict[str, float]:
    """The metrics of the views' plain mean when the views carry ``noise``'s per-motion bias alone
    (no imprecision, lost tracking, dead views or dropped frames), on the clean motions of
    ``data``: the bias is constant over a motion, so a method that smooths over time alone does
    not go below this; only a prior on poses could."""
    bias = dataclasses.replace(noise, imprecision_mean=0.0, imprecision_std=0.0, p=0.0,
                               dead_view_fraction=0.0, dropped_frame_p=0.0)
    biased = synthesize_set(data.names, data.clean, bias, seed)
    rows, _ = evaluate_set(biased, {"bias_floor": lambda a, b: FIXED["view_mean"](a, b, 0.0)}, skeletons, unit_mm)
    return summarize(rows)["bias_floor"]


def imprecision_only(test: NoisySet, tuning: NoisySet, noise: NoiseConfig, seed: int, skeletons: dict[str, Skeleton],
                     unit_mm: float, fps: float, grid: str = "full") -> dict[str, dict[str, float]]:
    """What smoothing over time removes of the imprecision alone: the clean motions of ``test``
    with ``noise``'s imprecision only (no bias, lost tracking, dead views or dropped frames), and
    per metric the views' per-frame mean and the RTS smoother, its parameters chosen for that
    metric on ``tuning`` under the same imprecision. Where a motion changes more from frame to
    frame than its imprecision, a filter over time gains little on the per-frame mean."""
    jitter = dataclasses.replace(noise, bias_mean=0.0, bias_std=0.0, p=0.0, dead_view_fraction=0.0,
                                 dropped_frame_p=0.0)
    noisy, tuned_on = (synthesize_set(d.names, d.clean, jitter, seed) for d in (test, tuning))
    chosen = choose_parameters(tuned_on, fps, METRICS, skeletons, unit_mm, methods=("kalman_rts",), grid=grid)
    rts = CLASSICAL["kalman_rts"][0]
    per_metric = {("kalman_rts", m): (lambda a, b, p=chosen[m]["kalman_rts"]: rts(a, b, fps, **p)) for m in METRICS}
    rows, _ = evaluate_set(noisy, {"view_mean": lambda a, b: FIXED["view_mean"](a, b, fps)}, skeletons, unit_mm,
                           per_metric)
    return summarize(rows)


def defined_mean(values) -> float:
    """The mean over the motions where a metric is defined: NaN values (the acceleration error of a
    motion of fewer than 3 frames) are skipped; NaN where none is defined."""
    values = np.asarray(values, float)
    undefined = np.isnan(values)
    if not undefined.any():
        return float(np.mean(values))
    return float(np.mean(values[~undefined])) if not undefined.all() else float("nan")


def summarize(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Per method the mean of each metric over the motions where it is defined (defined_mean)."""
    out = {}
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method]
        out[method] = {k: round(defined_mean([r[k] for r in mine]), 5) for k in METRICS}
    return out


def rows_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def plot_per_motion_l1(rows: list[dict], estimate: str, path: Path) -> None:
    """As the paper's Fig. 5: per test motion the L1 of A, B and the estimate, motions ordered by
    the mean L1 of the two views."""
    plt = pyplot()
    value = {(r["motion"], r["method"]): r["l1"] for r in rows}
    motions = sorted({r["motion"] for r in rows}, key=lambda m: (value[(m, "noisy_a")] + value[(m, "noisy_b")]) / 2)
    x = np.arange(len(motions))
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(motions)), 4))
    for method, marker in (("noisy_a", "o"), ("noisy_b", "s"), (estimate, "^")):
        ax.plot(x, [value[(m, method)] for m in motions], marker=marker, label=method)
    ax.set_xticks(x, motions, rotation=60, fontsize=8)
    ax.set_ylabel("L1 distance to ground truth (Eq. 1)")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path)


def plot_l1_distribution(rows: list[dict], estimate: str, path: Path) -> None:
    """As the paper's Fig. 4: the distribution of per-motion L1 for A, B and the estimate."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    methods = ["noisy_a", "noisy_b", estimate]
    ax.boxplot([[r["l1"] for r in rows if r["method"] == m] for m in methods], tick_labels=methods)
    ax.set_ylabel("per-motion L1 distance (Eq. 1)")
    fig.tight_layout()
    save_figure(fig, path)


def plot_frames(clean: np.ndarray, a: NoisyView, b: NoisyView, estimate: np.ndarray, skeleton: Skeleton,
                path: Path, title: str, count: int = 15) -> None:
    """As the paper's Fig. 3: ``count`` frames drawn as skeletons (front view), rows ground truth /
    view A / view B / estimate; a red frame title marks lost tracking in that view."""
    plt = pyplot()
    frames = np.linspace(0, len(clean) - 1, count).astype(int)
    rows = [("ground truth", clean, None), ("view A", a.rotations, a.lost), ("view B", b.rotations, b.lost),
            ("estimate", estimate, None)]
    zeros = np.zeros((len(clean), 3))
    fig, axes = plt.subplots(len(rows), count, figsize=(1.2 * count, 1.6 * len(rows)))
    for r, (label, q, lost) in enumerate(rows):
        pos = forward_kinematics(qnormalize(q), zeros, skeleton.offsets, skeleton.parents)
        for c, t in enumerate(frames):
            ax = axes[r, c]
            draw_skeleton(ax, pos[t, :, :2], skeleton.parents)
            ax.set_aspect("equal")
            ax.axis("off")
            marked = lost is not None and lost[t].any()
            ax.set_title(f"{t}", fontsize=7, color="red" if marked else "black")
        axes[r, 0].text(-0.3, 0.5, label, transform=axes[r, 0].transAxes, rotation=90, va="center", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def with_dead_view_b(data: NoisySet, mode: str, seed: int) -> NoisySet:
    """The paper's limitation case: view A as it is, view B pure noise ('noise') or absent
    ('missing': zeros, frame mask false)."""
    rng = np.random.default_rng(seed)
    views = []
    for clean, (a, _) in zip(data.clean, data.views):
        frames, joints = clean.shape[:2]
        if mode == "noise":
            dead = NoisyView(rng.normal(size=clean.shape), np.ones((frames, joints), bool), np.ones(frames, bool), a.scales, True)
        else:
            dead = NoisyView(np.zeros_like(clean), np.zeros((frames, joints), bool), np.zeros(frames, bool), a.scales, True)
        views.append((a, dead))
    return NoisySet(data.names, data.clean, views)


def dead_view_limitation(data: NoisySet, smooth: Callable, seed: int, name: str) -> dict[str, dict[str, float]]:
    """The paper's limitation, measured: per case (view B pure noise, view B missing) the mean
    L1 over motions of view A alone and of ``smooth`` (keyed ``<name>_l1``), and their ratio."""
    out = {}
    for mode in ("noise", "missing"):
        dead = with_dead_view_b(data, mode, seed)
        own = round(float(np.mean([l1_distance(a.rotations, c) for c, (a, _) in zip(dead.clean, dead.views)])), 5)
        est = round(float(np.mean([l1_distance(smooth(a, b), c) for c, (a, b) in zip(dead.clean, dead.views)])), 5)
        out[f"view_b_{mode}"] = {"view_a_l1": own, f"{name}_l1": est, "ratio": round(est / own, 3)}
    return out
