"""Live smoothing: what each frame of latency buys. The self-tuning smoother as a fixed-lag smoother
(each output frame from the frames up to N after it; N = 0 is the causal filter) against the
offline self-tuning smoother (the whole file), a tuned One Euro filter and the learned online
model, on the rate evaluation's cells (`evaluate_rates`): the CMU iclone test motions of the
pipeline's split at 30, 60 and 120 fps, two recordings of each drawn with the paper's and with the
realistic noise, exactly as the evaluate_rates stage draws them (params.yaml's seed and noise
settings, `max_frames` per cell).

Methods: `offline` is `motionrnn smooth`'s default (RTS over the whole file); `lag N` is
`self_tuning_smooth(online=True, lag=N)` (its parameters fitted on the first ONLINE_FIT_SECONDS
of each recording, or on all of it when it is shorter); `one_euro` is baselines/filters.one_euro (the 25 fps evaluation's) on the
two recordings fused per frame (filters.fuse), d_cutoff 1 Hz, its (min_cutoff, beta) chosen per
cell on the validation motions by the geodesic error, one setting for all three metrics;
`one_euro_per_metric` takes each metric from the setting chosen for it (as evaluate_rates tunes the
three-line filter): a bound that no one filter reaches (the acceleration error alone picks the most
sluggish filter of the grid), shown beside it and compared in the JSON only; `learned_online` is
the causal learned smoother (`--online-checkpoint`) run one frame at a time with carried state at
its own rate, the recordings resampled to it and the estimate sampled back at the cell's frames
(evaluate_rates' code for the learned smoother, with online=True).

Scores: rates.score (geodesic error, MPJPE and acceleration error by forward kinematics, L1 in the
JSON), the mean over the test motions; comparisons: the paired bootstrap (statistics.paired_comparison,
95 %, 10000 resamples) of each lag's per-motion errors against the offline smoother, the One Euro
filter and the learned online model. The per-frame cost: SelfTuningStream pushed one frame at a
time on the longest 60 fps test motion, then finished; one thread, the median of a few repeats.

    python benchmarks/live_lag.py --fps 30 --max-motions 2 --no-cost
    nice -n 5 python benchmarks/live_lag.py --output reports/benchmarks/live_lag.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread: the per-frame cost is a live capture's on one core

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from motionrnn.baselines import filters  # noqa: E402
from motionrnn.baselines.self_tuning import ONLINE_FIT_SECONDS, SelfTuningStream, self_tuning_smooth  # noqa: E402
from motionrnn.data.capture import at_rate  # noqa: E402
from motionrnn.evaluation import rates  # noqa: E402
from motionrnn.evaluation.smoothing import METRICS, defined_mean, summarize  # noqa: E402
from motionrnn.faults import usable_cells  # noqa: E402
from motionrnn.evaluation.statistics import paired_comparison  # noqa: E402
from motionrnn.io.store import load_store  # noqa: E402
from motionrnn.markdown import table_lines  # noqa: E402
from motionrnn.motion import Motion  # noqa: E402
from motionrnn.pipeline.config import load_settings  # noqa: E402
from motionrnn.pipeline.evaluate_rates import LABELS, SHOWN, split_names, within  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATASET = "cmu_iclone"
RATES = (30.0, 60.0, 120.0)
LAGS = (0, 1, 2, 4, 8, 16)
FORMS = ("paper", "realistic")
# The One Euro grid: min_cutoff (Hz) log-spaced over 0.1..25 (five a decade; above 10 Hz for the
# paper's noise, whose spikes the filter smears: there the least smoothing is best), beta (Hz per
# quaternion component per second) 0 and log-spaced over 0.001..1; d_cutoff 1 Hz, the paper's suggestion.
MIN_CUTOFFS = tuple(float(f"{c:.4g}") for c in np.geomspace(0.1, 10 ** 1.4, 13))
BETAS = (0.0, *(float(f"{b:.4g}") for b in np.geomspace(1e-3, 1.0, 7)))
D_CUTOFF = 1.0
TARGET, TARGET_MS = 0.15, 100.0  # the goal: within 15 % of offline at lags of 100 ms or less
COST_FPS, COST_LAGS = 60.0, (0, 4, 16)
BOOTSTRAP = 10000
OFFLINE, ONE_EURO, ONE_EURO_PER_METRIC, LEARNED = "offline", "one_euro", "one_euro_per_metric", "learned_online"
RIVALS = (OFFLINE, ONE_EURO, LEARNED)
TUNED_BY = "geodesic_deg"  # the One Euro filter's one setting per cell: the lowest validation geodesic error


def lag_name(lag: int) -> str:
    return f"lag {lag}"


def fixed_lag(lag: int) -> rates.Method:
    """The self-tuning smoother, online with ``lag`` frames of latency (0: the causal filter)."""
    def run(a, b, present_a, present_b, fps, skeleton):  # the recordings screened as the offline row's
        return self_tuning_smooth(a, b, *usable_cells(a, b, present_a, present_b), fps, online=True, lag=lag)[0]
    return run


def one_euro(min_cutoff: float, beta: float) -> rates.Method:
    def run(a, b, present_a, present_b, fps, skeleton):
        fused = filters.fuse(a, b, np.full(len(a), present_a), np.full(len(b), present_b))
        return filters.one_euro(fused, fps, min_cutoff, beta, D_CUTOFF)
    return run


def tune_one_euro(validation: rates.Recordings, fps: float, skeletons: dict, unit_mm: float,
                  grid: list[tuple[float, float]]) -> tuple[dict, dict]:
    """Per metric the (min_cutoff, beta) with the lowest mean on the validation recordings, and
    every grid point's means."""
    means = {}
    for point in grid:
        rows = rates.score(validation, one_euro(*point), fps, skeletons, unit_mm, ONE_EURO)
        means[point] = {m: defined_mean([r[m] for r in rows]) for m in METRICS}
    return {m: min(grid, key=lambda p: means[p][m]) for m in METRICS}, means


def learned_online(path: Path) -> tuple[list[str], float, rates.Method]:
    """The causal learned smoother of a checkpoint as a Method (evaluate_rates.learned_method,
    online): its joints, its rate and the method."""
    import torch

    from motionrnn.learned import load_checkpoint
    from motionrnn.pipeline.evaluate_rates import learned_method

    torch.set_num_threads(1)
    trained = load_checkpoint(path, "smoother")
    return trained.joint_names, trained.fps, learned_method(trained, online=True)


def cell_motions(settings, fps: float, max_motions: int | None) -> tuple[list[Motion], list[Motion]]:
    """The cell's test and validation motions at ``fps``, as evaluate_rates chooses them."""
    config = settings.evaluation.rates
    dataset = {ds.name: ds for ds in settings.datasets()}[DATASET]
    motions, _ = load_store(Path(settings.paths.ingested) / f"{DATASET}.npz")
    clips = [m if fps == m.fps else at_rate(m, fps) for m in motions]
    split = split_names(settings, dataset, clips, config.chunk_seconds)
    test, validation = within(split["test"], config.max_frames), within(split["validation"], config.max_frames)
    if max_motions:
        test, validation = test[:max_motions], validation[:max_motions]
    return test, validation


def noise_forms(settings) -> dict:
    """The two noise forms of evaluate_rates: the paper's and the realistic one, as files hold them."""
    return {"paper": dataclasses.replace(settings.noise, renormalize=True),
            "realistic": dataclasses.replace(settings.evaluation.realistic_noise, renormalize=True)}


def evaluate(test: rates.Recordings, validation: rates.Recordings, fps: float, skeletons: dict, unit_mm: float,
             lags: tuple[int, ...], grid: list, learned: rates.Method | None, bootstrap: int, seed: int) -> tuple[list, dict]:
    rows = rates.score(test, rates.self_tuning, fps, skeletons, unit_mm, OFFLINE)
    for lag in lags:
        rows += rates.score(test, fixed_lag(lag), fps, skeletons, unit_mm, lag_name(lag))
    choice, grid_means = tune_one_euro(validation, fps, skeletons, unit_mm, grid)
    by_point = {p: rates.score(test, one_euro(*p), fps, skeletons, unit_mm, ONE_EURO) for p in dict.fromkeys(choice.values())}
    rows += by_point[choice[TUNED_BY]]  # one filter, every metric
    for i, motion in enumerate(test.names):  # each metric from the filter chosen for it: a bound, no one filter
        rows.append({"motion": motion, "method": ONE_EURO_PER_METRIC, **{m: by_point[choice[m]][i][m] for m in METRICS}})
    if learned is not None:
        rows += rates.score(test, learned, fps, skeletons, unit_mm, LEARNED)
    present = {r["method"] for r in rows}
    comparisons = {lag_name(lag): {rival: paired_comparison(rows, lag_name(lag), rival, seed=seed, n=bootstrap)
                                   for rival in (*RIVALS, ONE_EURO_PER_METRIC) if rival in present} for lag in lags}
    cutoffs, betas = sorted({p[0] for p in grid}), sorted({p[1] for p in grid})
    edge = lambda p: p[0] in (cutoffs[0], cutoffs[-1]) or p[1] == betas[-1]  # noqa: E731
    return rows, {"methods": summarize(rows),
                  "one_euro": {m: {"min_cutoff": p[0], "beta": p[1], "on_grid_edge": edge(p)}
                               for m, p in choice.items()},
                  "one_euro_grid": [{"min_cutoff": p[0], "beta": p[1], **v} for p, v in grid_means.items()],
                  "comparisons": comparisons}


def stream_cost(motion: Motion, recording: rates.Recordings, lag: int, repeats: int) -> dict:
    """SelfTuningStream on one recording pair, one push per frame then finish: per frame on
    average (everything, the fit included), per push after the fit (median, 99th percentile), the
    push that fits, and finish; the median of ``repeats`` runs. Checks the frames against
    self_tuning_smooth's."""
    (a, b), (present_a, present_b) = recording.views[0], recording.present[0]
    runs = []
    for _ in range(repeats + 1):  # the first run warms up (numba's cache, memory)
        stream, out, pushes, first_out = SelfTuningStream(motion.fps, lag), [], [], None
        started = time.perf_counter()
        for t in range(len(a)):
            tick = time.perf_counter()
            ready = stream.push(a[t], b[t], present_a, present_b)
            pushes.append(time.perf_counter() - tick)
            if ready and first_out is None:
                first_out = t  # the push that fitted the parameters: nothing comes out before it
            out += ready
        tick = time.perf_counter()
        out += stream.finish()
        finish = time.perf_counter() - tick
        total = time.perf_counter() - started
        runs.append((total, np.array(pushes), finish, np.array(out), first_out))
    batch = fixed_lag(lag)(a, b, present_a, present_b, motion.fps, motion.skeleton)
    runs = runs[1:]
    fit_at = runs[0][4]
    if fit_at is None:  # a recording shorter than the fit's span: fitted at finish
        return {"lag": lag, "frames": len(a), "fit_frame": None, "repeats": repeats,
                "us_per_frame": float(np.median([r[0] for r in runs]) / len(a) * 1e6),
                "us_per_push_after_fit_median": None, "us_per_push_after_fit_p99": None, "fit_push_ms": None,
                "finish_ms": float(np.median([r[2] for r in runs]) * 1e3),
                "max_abs_difference_from_batch": float(np.abs(runs[0][3] - batch).max())}
    after = [r[1][fit_at + 1:] for r in runs]
    return {"lag": lag, "frames": len(a), "fit_frame": fit_at,
            "us_per_frame": float(np.median([t for t, *_ in runs]) / len(a) * 1e6),
            "us_per_push_after_fit_median": float(np.median([np.median(p) for p in after]) * 1e6) if len(after[0]) else None,
            "us_per_push_after_fit_p99": float(np.median([np.quantile(p, 0.99) for p in after]) * 1e6) if len(after[0]) else None,
            "fit_push_ms": float(np.median([r[1][fit_at] for r in runs]) * 1e3),
            "finish_ms": float(np.median([r[2] for r in runs]) * 1e3),
            "max_abs_difference_from_batch": float(np.abs(runs[0][3] - batch).max()), "repeats": repeats}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, help="the markdown report; the JSON goes beside it")
    parser.add_argument("--fps", type=float, nargs="+", default=list(RATES))
    parser.add_argument("--noise", nargs="+", choices=FORMS, default=list(FORMS))
    parser.add_argument("--lags", type=int, nargs="+", default=list(LAGS))
    parser.add_argument("--max-motions", type=int, help="at most this many test and validation motions per cell (a quick try)")
    parser.add_argument("--grid", choices=("full", "small"), default="full",
                        help="the One Euro tuning grid: full, or every other point of each axis")
    parser.add_argument("--online-checkpoint", type=Path, default=ROOT / "models" / "smoother_online" / "best.ckpt")
    parser.add_argument("--bootstrap", type=int, default=BOOTSTRAP, help="bootstrap resamples")
    parser.add_argument("--cost-repeats", type=int, default=5)
    parser.add_argument("--no-cost", action="store_true", help="leave out the per-frame cost")
    args = parser.parse_args()
    if any(lag < 0 for lag in args.lags):
        parser.error("--lags must be >= 0")
    started, load = time.perf_counter(), os.getloadavg()[0]
    settings = load_settings(ROOT / "params.yaml")
    step = 1 if args.grid == "full" else 2
    grid = list(itertools.product(MIN_CUTOFFS[::step], BETAS[::step]))
    notes, learned, learned_fps = [], None, None
    if args.online_checkpoint.is_file():
        joints, learned_fps, learned = learned_online(args.online_checkpoint)
        names = list(load_store(Path(settings.paths.ingested) / f"{DATASET}.npz")[0][0].skeleton.names)
        if joints != names:
            notes.append(f"`{args.online_checkpoint}` was trained on other joints than {DATASET}'s: no learned row.")
            learned = None
    else:
        notes.append(f"`{args.online_checkpoint.relative_to(ROOT) if args.online_checkpoint.is_relative_to(ROOT) else args.online_checkpoint}`"
                     " does not exist (train it with `dvc repro train@smoother_online`): the learned online model is left out.")
    forms = {k: v for k, v in noise_forms(settings).items() if k in args.noise}
    unit_mm = {ds.name: ds for ds in settings.datasets()}[DATASET].unit_mm
    results, per_motion = {}, []
    for fps in args.fps:
        test, validation = cell_motions(settings, fps, args.max_motions)
        skeletons = {m.name: m.skeleton for m in test + validation}
        key = f"{fps:g} fps"
        results[key] = {"fps": fps, "test_motions": len(test), "test_frames": sum(m.num_frames for m in test),
                        "test_motions_within_fit": sum(m.num_frames <= round(ONLINE_FIT_SECONDS * fps) for m in test),
                        "validation_motions": len(validation), "forms": {}}
        for form, noise in forms.items():
            tick = time.perf_counter()
            draw = lambda ms: rates.recordings([m.name for m in ms], [m.rotations for m in ms], noise, settings.seed)  # noqa: E731
            rows, facts = evaluate(draw(test), draw(validation), fps, skeletons, unit_mm, tuple(args.lags), grid,
                                   learned, args.bootstrap, settings.seed)
            facts["seconds"] = round(time.perf_counter() - tick, 1)
            results[key]["forms"][form] = facts
            per_motion += [{"cell": key, "noise": form, **r} for r in rows]
            print(f"{key}, {form} noise: {facts['seconds']:.0f} s", file=sys.stderr, flush=True)
    cost = None
    if not args.no_cost:
        test, _ = cell_motions(settings, COST_FPS, args.max_motions)
        motion = max(test, key=lambda m: m.num_frames)
        recording = rates.recordings([motion.name], [motion.rotations], forms[next(iter(forms))], settings.seed)
        cost = {"motion": motion.name, "noise": next(iter(forms)), "fps": COST_FPS,
                "rows": [stream_cost(motion, recording, lag, args.cost_repeats) for lag in COST_LAGS]}
    seconds = time.perf_counter() - started
    command = "python benchmarks/live_lag.py" + ("" if len(sys.argv) < 2 else " " + shlex.join(sys.argv[1:]))
    facts = {"command": command, "seconds": round(seconds, 1), "cores": os.cpu_count(),
             "load_average": [round(load, 2), round(os.getloadavg()[0], 2)], "dataset": DATASET, "lags": args.lags,
             "learned_checkpoint": str(args.online_checkpoint) if learned is not None else None,
             "learned_fps": learned_fps, "notes": notes,
             "one_euro_grid": {"min_cutoff": list(MIN_CUTOFFS[::step]), "beta": list(BETAS[::step]), "d_cutoff": D_CUTOFF},
             "target": {"relative": TARGET, "max_latency_ms": TARGET_MS}, "cells": results, "cost": cost}
    text = report(facts)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text)
        args.output.with_suffix(".json").write_text(json.dumps({**facts, "per_motion": per_motion}, indent=1) + "\n")
    print(text)


def _percent(c: dict) -> str:
    """The relative difference of the means and the bootstrap interval as a share of the rival's mean."""
    if not c["items"]:
        return "n/a"
    return f"{c['relative']:+.1%} [{c['low'] / c['mean_y']:+.1%}, {c['high'] / c['mean_y']:+.1%}]"


def _latency(lag: int, fps: float) -> float:
    return 1000.0 * lag / fps


def verdicts(facts: dict) -> list[str]:
    """The summary lines: which lags are within the target of offline on all three metrics, and
    where the fixed-lag smoother is at or below the One Euro filter and the learned online model."""
    lines = []
    for form in ("paper", "realistic"):
        for key, cell in facts["cells"].items():
            if form not in cell["forms"]:
                continue
            comps = cell["forms"][form]["comparisons"]
            within_target = [lag for lag in facts["lags"] if all(comps[lag_name(lag)][OFFLINE][m]["relative"] <= TARGET for m in SHOWN)]
            surely = [lag for lag in within_target
                      if all(comps[lag_name(lag)][OFFLINE][m]["high"] / comps[lag_name(lag)][OFFLINE][m]["mean_y"] <= TARGET for m in SHOWN)]
            fast = [lag for lag in facts["lags"] if _latency(lag, cell["fps"]) <= TARGET_MS]
            met = [lag for lag in fast if lag in within_target]
            parts = [f"**{key}, {form} noise**: within {TARGET:.0%} of offline on all three metrics (means): lags "
                     f"{_lags(within_target, cell['fps'])}; with the whole 95 % interval within {TARGET:.0%}: "
                     f"{_lags(surely, cell['fps'])}; of the lags of {TARGET_MS:g} ms or less ({_lags(fast, cell['fps'])}), "
                     f"{'all meet' if met == fast else 'these meet'} the target{'' if met == fast else ': ' + _lags(met, cell['fps'])}."]
            for rival, label in ((ONE_EURO, "the tuned One Euro filter"), (LEARNED, "the learned online model")):
                if not any(rival in comps[lag_name(lag)] for lag in facts["lags"]):
                    continue
                below = [lag for lag in facts["lags"] if all(comps[lag_name(lag)][rival][m]["mean_x"] <= comps[lag_name(lag)][rival][m]["mean_y"] for m in SHOWN)]
                sure = [lag for lag in below if all(comps[lag_name(lag)][rival][m]["high"] < 0 for m in SHOWN)]
                parts.append(f"At or below {label} on all three metrics: lags {_lags(below, cell['fps'])} "
                             f"(significantly below on all three: {_lags(sure, cell['fps'])}).")
            lines.append("- " + " ".join(parts))
    return lines


def _lags(lags: list[int], fps: float) -> str:
    return ", ".join(f"{lag} ({_latency(lag, fps):.0f} ms)" for lag in lags) if lags else "none"


def report(facts: dict) -> str:
    about = __doc__.split("\n\n")
    lines = ["# Live smoothing: latency against error", "", *(x for p in about[:3] for x in (p, "")),
             f"Command: `{facts['command']}` ({facts['seconds']:.0f} s on one thread, on a machine of {facts['cores']} cores "
             f"with a load average of {facts['load_average'][0]:g} at the start and {facts['load_average'][1]:g} at the end: "
             "other jobs shared it, so the times are upper bounds). Lags in frames of the cell's rate "
             f"(latency = lag / fps). The online parameters are fitted on the first {ONLINE_FIT_SECONDS:g} s of each "
             "recording (all of it when shorter, as " + ", ".join(f"{c['test_motions_within_fit']} of {c['test_motions']} "
             f"test motions at {k}" for k, c in facts["cells"].items()) + " are: there the online filter's parameters have "
             "seen the whole recording, and a stream returns nothing until it ends). The One Euro "
             "grid: min_cutoff " + ", ".join(f"{c:g}" for c in facts["one_euro_grid"]["min_cutoff"]) + " Hz; beta "
             + ", ".join(f"{b:g}" for b in facts["one_euro_grid"]["beta"]) + f"; d_cutoff {D_CUTOFF:g} Hz.", ""]
    lines += [f"Note: {n}" for n in facts["notes"]] + ([""] if facts["notes"] else [])
    if facts["learned_fps"]:
        lines += [f"The learned online model runs at {facts['learned_fps']:g} fps: the round trip through its rate "
                  "(SLERP between neighbouring frames each way) lets an output frame depend on input up to one model "
                  f"frame plus one cell frame after it (at most {1000 / facts['learned_fps']:.0f} ms + 1 frame), so "
                  "it is not strictly causal at the cell's rate.", ""]
    lines += ["## Summary", "", *verdicts(facts), ""]
    for form in ("paper", "realistic"):
        cells = [(k, c) for k, c in facts["cells"].items() if form in c["forms"]]
        if not cells:
            continue
        lines += [f"## {'The paper' if form == 'paper' else 'Realistic'} noise", ""]
        for key, cell in cells:
            f = cell["forms"][form]
            rows = []
            for method, values in f["methods"].items():
                if method.startswith("lag "):
                    lag = int(method.split()[1])
                    latency = f"{lag} frames ({_latency(lag, cell['fps']):.0f} ms)" + (", causal" if lag == 0 else "")
                else:
                    latency = {OFFLINE: "whole file", ONE_EURO: "0 (causal)", ONE_EURO_PER_METRIC: "0 (causal)",
                               LEARNED: "0 at its rate (see above)"}[method]
                rows.append([method, latency, *(f"{values[m]:.4g}" for m in SHOWN)])
            lines += [f"### {key}: {cell['test_motions']} test motions ({cell['test_frames']} frames), "
                      f"{cell['validation_motions']} validation", "",
                      *table_lines(["method", "latency", *(LABELS[m] for m in SHOWN)], rows)]
            oe = f["one_euro"]
            lines += ["", f"One Euro (min_cutoff Hz, beta) chosen on the validation motions for each metric ({ONE_EURO}: "
                      f"the {LABELS[TUNED_BY]} choice for all three): " + "; ".join(
                f"{LABELS[m]} ({oe[m]['min_cutoff']:g}, {oe[m]['beta']:g}){' (grid edge)' if oe[m]['on_grid_edge'] else ''}"
                for m in SHOWN) + ".", ""]
            rivals = [r for r in RIVALS if any(r in c for c in f["comparisons"].values())]
            lines += ["Each lag against each rival: relative difference of the means, (lag - rival) / rival, and the 95 % "
                      "bootstrap interval of the paired mean difference as a share of the rival's mean over all the test motions "
                      "(it can pass -100 % where a few motions carry most of the rival's error):", "",
                      *table_lines(["lag", "rival", *(LABELS[m] for m in SHOWN)],
                                   [[name, rival, *(_percent(comps[rival][m]) for m in SHOWN)]
                                    for name, comps in f["comparisons"].items() for rival in rivals])]
            lines.append("")
    if facts["cost"]:
        c = facts["cost"]
        lines += ["## Per-frame cost of `SelfTuningStream`", "",
                  f"One push per frame, then finish, on {c['motion']} ({c['rows'][0]['frames']} frames at {c['fps']:g} fps, "
                  f"{c['noise']} noise), one thread, the median of {c['rows'][0]['repeats']} runs (after one to warm up). "
                  + (f"The parameters are fitted at the push of frame {c['rows'][0]['fit_frame']} (the first "
                     f"{ONLINE_FIT_SECONDS:g} s); frames come out from then on, `lag` frames after they went in."
                     if c["rows"][0]["fit_frame"] is not None else
                     f"The recording is shorter than {ONLINE_FIT_SECONDS:g} s: the parameters are fitted at finish, "
                     "which returns every frame.") + " The last column: the stream's frames against "
                  "`self_tuning_smooth(online=True, lag=lag)` on the whole recording.", ""]
        rows = []
        for r in c["rows"]:
            after = (f"{r['us_per_push_after_fit_median']:.0f} / {r['us_per_push_after_fit_p99']:.0f}"
                     if r["us_per_push_after_fit_median"] is not None else "n/a")
            fit = "n/a" if r["fit_push_ms"] is None else f"{r['fit_push_ms']:.1f}"
            rows.append([str(r["lag"]), f"{r['us_per_frame']:.0f}", after, fit, f"{r['finish_ms']:.2f}",
                         f"{r['max_abs_difference_from_batch']:.1e}"])
        lines += table_lines(["lag", "µs per frame (all, fit included)", "µs per push after the fit (median / 99th pct.)",
                              "fit push (ms)", "finish (ms)", "max. difference from the batch call"], rows)
        lines.append("")
    lines += ["Every number above and the per-motion rows: the JSON beside this file.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
