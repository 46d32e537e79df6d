"""The evaluate_rates stage's work: smoothing at the files' own frame rates (evaluation/rates.py)
on every cell the configuration names (the smoother's dataset at each rate of
``evaluation.rates.fps``; the datasets of ``evaluation.rates.datasets`` at their own rates),
under the paper's noise and the realistic one; `motionrnn smooth`'s default (the self-tuning
smoother) against the best of the tuned three-line filter and the fixed-parameter RTS smoother
per cell and metric, with paired bootstrap intervals over the cell's test motions."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Callable

import numpy as np

from motionrnn.data.capture import at_rate
from motionrnn.data.resample import resample, sample_frames
from motionrnn.errors import UserError
from motionrnn.evaluation import rates
from motionrnn.evaluation.smoothing import METRICS, rows_csv, summarize
from motionrnn.evaluation.statistics import paired_comparison
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.markdown import pyplot, save_figure, table_lines
from motionrnn.motion import Motion
from motionrnn.data.dataset_config import DatasetConfig
from motionrnn.pipeline.settings import Settings

BASELINES = ("three_line", "fixed_rts")
DEFAULT = "self_tuning"  # what `motionrnn smooth` uses with no options
FLOOR = "bias_floor"  # the views' mean of recordings with their bias alone: a floor, not a method
LABELS = {"geodesic_deg": "geodesic (deg)", "mpjpe_mm": "MPJPE (mm)", "accel_error": "accel. (mm/frame²)",
          "l1": "L1"}
SHOWN = ("geodesic_deg", "mpjpe_mm", "accel_error")  # the done-when metrics; L1 is in the JSON


@dataclasses.dataclass
class Cell:
    dataset: DatasetConfig
    fps: float | None  # None: the dataset's own rate

    def name(self, native: float) -> str:
        return f"{self.dataset.name} @ {self.fps or native:g} fps" + (" (own rate)" if self.fps in (None, native) else "")


def split_names(settings: Settings, ds: DatasetConfig, motions: list[Motion], chunk_s: float) -> dict[str, list[Motion]]:
    """The cell's validation and test motions: the pipeline's split of the dataset where
    synthesize_noise wrote one; else each motion cut into chunks of ``chunk_s`` seconds, the
    chunks alternately validation and test (a dataset of one long take)."""
    path = Path(settings.paths.splits) / f"{ds.name}.json"
    if path.is_file():
        split = json.loads(path.read_text())
        by_name = {m.name: m for m in motions}
        return {s: [by_name[n] for n in split[s] if n in by_name] for s in ("validation", "test")}
    out = {"validation": [], "test": []}
    for motion in motions:
        size = max(3, int(round(chunk_s * motion.fps)))
        for i, start in enumerate(range(0, motion.num_frames - 2, size)):
            chunk = motion.take(slice(start, start + size))
            chunk.name = f"{motion.name}[{start}:{start + chunk.num_frames}]"
            out["validation" if i % 2 == 0 else "test"].append(chunk)
    return out


def within(motions: list[Motion], max_frames: int) -> list[Motion]:
    """Whole motions in order while their frames stay within ``max_frames`` (at least one)."""
    kept, frames = [], 0
    for motion in motions:
        if kept and frames + motion.num_frames > max_frames:
            break
        kept.append(motion)
        frames += motion.num_frames
    return kept


def learned_method(trained, online: bool = False) -> rates.Method:
    """A trained smoother (learned.Trained) as a Method: at its own rate, the recordings resampled
    to it and the estimate sampled back at the cell's frames; ``online``: stepped one frame at a
    time with carried state (the causal model)."""
    from motionrnn.learned import smooth_views

    def run(a, b, present_a, present_b, fps, skeleton):
        views = [resample(Motion("view", skeleton, v, np.zeros((len(v), 3)), fps), trained.fps) for v in (a, b)]
        frames = views[0].num_frames
        estimate = smooth_views(trained.model, views[0].rotations, views[1].rotations, np.full(frames, present_a),
                                np.full(frames, present_b), online=online)
        at_model = views[0].with_frames(qnormalize(estimate), np.zeros((frames, 3)), trained.fps)
        return sample_frames(at_model, np.arange(len(a)) * trained.fps / fps, fps).rotations

    return run


def refiner_method(refined, fits: rates.Fits) -> rates.Method:
    """The refiner (refining.Refined) as `motionrnn smooth --learned` runs it: at the cell's rate,
    over the self-tuning estimate of the usable cells (from ``fits``, shared with the
    self_tuning row), its correction at the calibrated scale."""
    from motionrnn.models.refiner import refine, refiner_inputs

    def run(a, b, present_a, present_b, fps, skeleton):
        scale, _ = refined.scale_at(fps)
        usable, base, noise = fits(a, b, present_a, present_b, fps)
        if scale == 0.0:  # the base as it is: no inputs to build
            return np.array(base, dtype=np.float64)
        inputs = refiner_inputs(a, b, *usable, fps, base, noise, skeleton.parents, refined.model.context)
        return refine(refined.model, inputs, base, scale)

    return run


@dataclasses.dataclass
class Learned:
    """A learned smoother of the rate evaluation: its Method made from the cell's shared
    self-tuning fits, the joints it needs (None: any skeleton) and the one dataset whose cells it
    is for (None: every cell its joints allow)."""

    method: Callable[[rates.Fits], rates.Method]
    joints: list[str] | None = None
    dataset: str | None = None
    refined: object | None = None  # a refiner's refining.Refined: its calibrated scale per rate

    def applies(self, dataset: str, names: list[str]) -> bool:
        return self.joints in (None, names) and self.dataset in (None, dataset)


def learned_smoothers(settings: Settings) -> dict[str, Learned]:
    """The learned smoothers under paths.models: the offline whole-pose model (named by its cell,
    learned_method), the refiner (`refiner`, refiner_method) and, on the cells of the dataset it
    was trained without, the held-out refiner (`refiner_without_<dataset>`)."""
    from motionrnn.learned import load_checkpoint
    from motionrnn.refining import load_refiner

    models, out = Path(settings.paths.models), {}
    if (models / "smoother" / "best.ckpt").is_file():
        trained = load_checkpoint(models / "smoother" / "best.ckpt", "smoother")
        out[settings.model.cell] = Learned(lambda fits: learned_method(trained), trained.joint_names)
    if (models / "refiner" / "best.ckpt").is_file():
        refined = load_refiner(models / "refiner" / "best.ckpt")
        out["refiner"] = Learned(lambda fits, refined=refined: refiner_method(refined, fits), refined=refined)
    held_out = settings.refiner.held_out
    if held_out and (models / "refiner_held_out" / "best.ckpt").is_file():
        refined = load_refiner(models / "refiner_held_out" / "best.ckpt")
        out[f"refiner_without_{held_out}"] = Learned(lambda fits, refined=refined: refiner_method(refined, fits),
                                                     dataset=held_out, refined=refined)
    return out


def evaluate_cell(test: rates.Recordings, validation: rates.Recordings, fps: float, skeletons: dict, unit_mm: float,
                  fixed: dict, learned: dict[str, Learned], seed: int, biased: rates.Recordings) -> tuple[list[dict], dict]:
    """Rows of every method on the test recordings, and the cell's facts: the three-line filter's
    choices and the comparisons of the default against the best baseline, and of each learned
    smoother against the default, per metric; ``biased``: the test motions' recordings with
    their bias alone, whose views' mean is the bias floor (row ``bias_floor``)."""
    fits = rates.Fits()  # one self-tuning fit per test recording, for its row and the refiners'
    choice = rates.tune_three_line(validation, fps, skeletons, unit_mm)
    rows = []
    by_point = {point: rates.score(test, rates.three_line(*point), fps, skeletons, unit_mm, "three_line")
                for point in dict.fromkeys(choice.values())}
    for i, motion in enumerate(test.names):  # each metric from the filter chosen for it
        rows.append({"motion": motion, "method": "three_line", **{m: by_point[choice[m]][i][m] for m in METRICS}})
    rows += rates.score(test, rates.fixed_rts(fixed), fps, skeletons, unit_mm, "fixed_rts")
    rows += rates.score(test, fits.self_tuning, fps, skeletons, unit_mm, DEFAULT)
    for name, model in learned.items():
        rows += rates.score(test, model.method(fits), fps, skeletons, unit_mm, name)
    fits.clear()
    rows += rates.score(biased, rates.views_mean, fps, skeletons, unit_mm, FLOOR)
    summary = summarize(rows)
    comparisons = {}
    for metric in METRICS:
        rival = min(BASELINES, key=lambda m: summary[m][metric])
        comparisons[metric] = {"rival": rival,
                               **paired_comparison(rows, DEFAULT, rival, metrics=(metric,), seed=seed)[metric]}
    versus = {name: {m: paired_comparison(rows, name, DEFAULT, metrics=(m,), seed=seed)[m] for m in METRICS}
              for name in learned}
    return rows, {"methods": summary, "three_line": {m: {"window": w, "order": o} for m, (w, o) in choice.items()},
                  "default_vs_best_baseline": comparisons, "learned_vs_default": versus}


def evaluate_rates(settings: Settings) -> tuple[Path, dict]:
    """Every cell under both noise forms; writes paths.reports/smoothing_rates and returns that
    folder and its metrics."""
    config = settings.evaluation.rates
    parameters = Path(settings.paths.reports) / "smoothing" / "parameters.json"
    if not parameters.is_file():
        raise UserError(f"{parameters}: no such file (the fixed RTS parameters: run `dvc repro evaluate_smoother`)")
    fixed = json.loads(parameters.read_text())["realistic"]["l1"]["kalman_rts"]
    known = {ds.name: ds for ds in settings.datasets()}
    missing = [name for name in config.datasets if name not in known]
    if missing:
        raise UserError(f"evaluation.rates.datasets: {missing} are not configured datasets ({sorted(known)})")
    cells = [Cell(settings.dataset, float(fps)) for fps in config.fps] + [Cell(known[n], None) for n in config.datasets]
    forms = {"paper": dataclasses.replace(settings.noise, renormalize=True),
             "realistic": dataclasses.replace(settings.evaluation.realistic_noise, renormalize=True)}
    learned_all = learned_smoothers(settings)
    results, csv_rows = {}, []
    for cell in cells:
        motions, _ = load_store(Path(settings.paths.ingested) / f"{cell.dataset.name}.npz")
        native = motions[0].fps
        fps = cell.fps or native
        clips = [m if fps == m.fps else at_rate(m, fps) for m in motions]
        split = split_names(settings, cell.dataset, clips, config.chunk_seconds)
        test, validation = within(split["test"], config.max_frames), within(split["validation"], config.max_frames)
        skeletons = {m.name: m.skeleton for m in test + validation}
        names = list(motions[0].skeleton.names)
        applying = {k: m for k, m in learned_all.items() if m.applies(cell.dataset.name, names)}
        key = cell.name(native)
        results[key] = {"dataset": cell.dataset.name, "fps": fps, "own_rate": fps == native, "joints": len(names),
                        "test_motions": len(test), "test_frames": sum(m.num_frames for m in test),
                        "validation_motions": len(validation), "forms": {},
                        "refiner_scales": {k: m.refined.scale_at(fps)[0] for k, m in applying.items() if m.refined}}
        for form, noise in forms.items():
            draw = lambda ms, form=noise: rates.recordings([m.name for m in ms], [m.rotations for m in ms], form,  # noqa: E731
                                                           settings.seed)
            rows, facts = evaluate_cell(draw(test), draw(validation), fps, skeletons, cell.dataset.unit_mm, fixed,
                                        applying, settings.seed, draw(test, rates.bias_only(noise)))
            results[key]["forms"][form] = facts
            csv_rows += [{"cell": key, "noise": form, **r} for r in rows]
    out = Path(settings.paths.reports) / "smoothing_rates"
    write_text(out / "metrics.json", json.dumps(results, indent=2) + "\n")
    write_text(out / "per_motion.csv", rows_csv(csv_rows))
    calibrations = {name: m.refined.calibration for name, m in learned_all.items() if m.refined}
    write_text(out / "table.md", report(results, fixed, config) + refiner_limits(calibrations))
    plot_rate_sweep(results, settings.dataset.name, out / "rate_sweep.png")
    return out, results


def _cell_text(c: dict) -> str:
    return f"{c['mean_x']:.3g} vs {c['mean_y']:.3g} ({c['relative']:+.1%} [{c['low']:+.3g}, {c['high']:+.3g}])"


def report(results: dict, fixed: dict, config) -> str:
    lines = ["# Smoothing at the files' own frame rates", "",
             "Each cell: a dataset at one frame rate (every k-th frame for an integer ratio, else a cubic spline "
             "through the takes' frames: SLERP between frames would leave kinks that count as acceleration); two "
             "recordings of each test motion drawn with the noise form, "
             "as files hold them (unit quaternions, a dropped frame holding the last pose), every method at the "
             "cell's rate. `self_tuning` is what `motionrnn smooth` does with no options (its noise levels estimated "
             "from each file); `three_line`: 3-frame median per view, the views' mean, Savitzky-Golay, its window and "
             "order chosen on the cell's validation motions for each metric; `fixed_rts`: the RTS smoother with the "
             f"parameters the 25 fps evaluation chose for L1 under the realistic noise ({', '.join(f'{k} {v}' for k, v in fixed.items())}; "
             "r scaled by sqrt(fps / 25)), what `--classical` used to be; `refiner`: what `motionrnn smooth --learned` "
             "does, on every skeleton at the cell's rate (the self-tuning estimate corrected by a network shared by "
             "every joint, at the scale its calibration chose on validation for the nearest trained rate: 0 leaves the "
             "estimate as it is); `refiner_without_<dataset>`, on that dataset's cells: the refiner trained without it "
             "(what a user's unseen skeleton and performers get); the paper's whole-pose model (named by its cell) where the skeleton is its own, at "
             "its own rate (the recordings resampled to it and back). `bias_floor` is no method: the views' mean of the "
             "test motions' recordings with their per-motion bias alone (the same draws): the bias is constant over a "
             "motion, so no smoothing over time goes below it, only a prior on poses could. Test and validation motions: the "
             f"pipeline's split (one long take: chunks of {config.chunk_seconds:g} s, alternately), at most "
             f"{config.max_frames} frames each. L1: of each estimate in the truth's sign, frame by frame and joint by "
             "joint (q and -q are one rotation).", ""]
    for form in ("paper", "realistic"):
        rows = []
        for key, cell in results.items():
            facts = cell["forms"][form]
            for method, values in facts["methods"].items():
                best = [method != FLOOR and values[m] <= min(v[m] for n, v in facts["methods"].items()
                                                             if n in (*BASELINES, DEFAULT)) for m in SHOWN]
                shown = [f"**{values[m]:.3g}**" if b else f"{values[m]:.3g}" for m, b in zip(SHOWN, best)]
                rows.append([key, str(cell["test_motions"]), method, *shown])
        lines += [f"## {'the paper' if form == 'paper' else 'realistic'} noise", "",
                  *table_lines(["cell", "test motions", "method", *(LABELS[m] for m in SHOWN)], rows)]
        rows = []
        for key, cell in results.items():
            comps = cell["forms"][form]["default_vs_best_baseline"]
            ok = all(comps[m]["mean_x"] <= comps[m]["mean_y"] for m in SHOWN)
            rows.append([key, *(f"{comps[m]['rival']}: {_cell_text(comps[m])}" for m in SHOWN), "yes" if ok else "no"])
        lines += ["", "`self_tuning` against the best baseline of each cell and metric (mean vs mean, relative "
                      "difference and the 95% bootstrap interval of the paired mean difference over the test motions):", "",
                  *table_lines(["cell", *(LABELS[m] for m in SHOWN), "at or below on all three"], rows)]
        learned = [(key, name, v) for key, cell in results.items()
                   for name, v in cell["forms"][form]["learned_vs_default"].items()]
        if learned:
            rows = []
            for key, name, v in learned:
                methods = results[key]["forms"][form]["methods"]
                gap = methods[DEFAULT]["geodesic_deg"] - methods[FLOOR]["geodesic_deg"]
                closed = f"{(methods[DEFAULT]['geodesic_deg'] - methods[name]['geodesic_deg']) / gap:+.1%}" if gap > 0 \
                    else "- (no gap)"
                scale = results[key]["refiner_scales"].get(name)
                rows.append([key, name, "-" if scale is None else f"{scale:g}",
                             *(_cell_text(v[m]) for m in (*SHOWN, "l1")), closed])
            lines += ["", "Learned smoothers against `self_tuning` (learned vs self-tuning), and the share of the "
                          "geodesic gap between `self_tuning` and the bias floor that each closes; `scale`: the "
                          "refiner's correction scale at the cell's rate, as its calibration chose it on validation "
                          "(0: the refiner was not at or below its base on all three errors there, and returns the "
                          "self-tuning estimate as it is):", "",
                      *table_lines(["cell", "model", "scale", *(LABELS[m] for m in (*SHOWN, "l1")),
                                    "of the gap to the floor"], rows)]
        lines.append("")
    lines += ["The three-line filter's (window, order) per cell and metric, and every number above: `metrics.json`; "
              "per motion: `per_motion.csv`; the rate sweep: `rate_sweep.png`.", ""]
    return "\n".join(lines)


def refiner_limits(calibrations: dict[str, dict]) -> str:
    """What keeps each refiner's correction from use: per validation cell of its calibration
    (evaluation.refiner_calibration.calibrate), the change of each error at full scale against the base, the
    scale kept, and a summary of how the errors move."""
    lines = []
    for name, calibration in calibrations.items():
        cells = sorted(calibration["cells"].items(), key=lambda kv: (kv[1]["fps"], kv[0]))
        change = {cell: {m: c["unscaled"][m] / c["base"][m] - 1 for m in SHOWN} for cell, c in cells if c.get("unscaled")}
        if not change:
            continue
        rows = [[cell, f"{c['scale']:g}", *(f"{change[cell][m]:+.1%}" for m in SHOWN)] for cell, c in cells
                if cell in change]
        lines += [f"## What limits `{name}` (its validation)", "",
                  "Its correction at full scale against its base, the self-tuning estimate, in every validation cell "
                  "(a dataset at a rate under one noise model of `refiner.training_mix`: 0 the paper's, 1 the "
                  "webcam-like one), from the last calibration of its checkpoint; per rate the calibration keeps the "
                  "scale with the lowest geodesic error among those at or below the base on all three errors in "
                  "every cell of that rate:", "",
                  *table_lines(["validation cell", "scale kept", *(f"{LABELS[m]} at full scale" for m in SHOWN)], rows)]
        n = len(change)
        lower = {m: sum(v[m] < 0 for v in change.values()) for m in SHOWN}
        every = sum(all(v[m] <= 0 for m in SHOWN) for v in change.values())
        used = [f"{f:g} fps (scale {k:g})" for f, k in zip(calibration["fps"], calibration["scale"]) if k > 0]
        geodesic = [v["geodesic_deg"] for v in change.values()]
        accel = [v["accel_error"] for v in change.values()]
        lines += ["", f"At full scale the correction lowers the geodesic error in {lower['geodesic_deg']} of {n} cells "
                      f"(median {np.median(geodesic):+.1%}, at best {min(geodesic):+.1%}), the MPJPE in "
                      f"{lower['mpjpe_mm']}, and the acceleration error in {lower['accel_error']} (median "
                      f"{np.median(accel):+.1%}, at worst {max(accel):+.1%}); it is at or below its base on all three "
                      f"in {every} of {n}. A scale other than 0 is kept at "
                      f"{', '.join(used) if used else 'no rate'}. Where the geodesic gain comes with more jitter, the "
                      "correction trades one error for the other as a lighter smoothing would; the learned rows above "
                      "give, per test cell, the share of the gap to the bias floor that it closes.", ""]
    return "\n".join(lines)


def plot_rate_sweep(results: dict, dataset: str, path: Path) -> None:
    """The smoother's dataset at each rate: one panel per noise form and metric, a line per method."""
    plt = pyplot()
    sweep = sorted((c["fps"], c) for c in results.values() if c["dataset"] == dataset)
    if not sweep:
        return
    fig, axes = plt.subplots(2, len(SHOWN), figsize=(4 * len(SHOWN), 6.5), squeeze=False)
    for row, form in enumerate(("paper", "realistic")):
        methods = list(sweep[0][1]["forms"][form]["methods"])
        for col, metric in enumerate(SHOWN):
            ax = axes[row, col]
            for method in methods:
                ax.plot([f for f, _ in sweep], [c["forms"][form]["methods"][method][metric] for _, c in sweep],
                        marker="o", label=method)
            ax.set_xscale("log")
            ax.set_xticks([f for f, _ in sweep], [f"{f:g}" for f, _ in sweep])
            ax.set_title(f"{form} noise: {LABELS[metric]}", fontsize=9)
            ax.set_xlabel("frame rate (fps)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{dataset}: test motions at each frame rate", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
