"""The smoother's evaluation from the files a configuration names: every method on the whole test
motions under the paper's noise and a realistic one, the learned models against the best
classical methods with paired bootstrap intervals, the dead-view case, tables and figures. The
work of the evaluate_smoother stage, shared with the experiment app's sweep jobs."""

from __future__ import annotations

import json
from pathlib import Path

from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_set
from motionrnn.evaluation.smoothing import (CAUSAL, CLASSICAL, FIXED, METRICS, bias_floor, choose_parameters,
                                            dead_view_limitation, evaluate_set, imprecision_only,
                                            tuning_set, plot_frames, plot_l1_distribution,
                                            plot_per_motion_l1, rows_csv, summarize)
from motionrnn.evaluation.statistics import paired_comparison
from motionrnn.learned import smooth_views
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.io.views import load_noisy_set
from motionrnn.markdown import table
from motionrnn.models.smoother_task import SmootherTask
from motionrnn.pipeline.settings import SMOOTHERS, Settings
from motionrnn.pipeline.tracking import flat_metrics

METRIC_LABELS = {"l1": "L1 (Eq. 1)", "geodesic_deg": "geodesic (deg)", "mpjpe_mm": "MPJPE (mm)",
                 "accel_error": "acceleration error (mm/frame²)"}


def load_smoother(path: Path):
    """A function (view A, view B) -> estimate over a whole motion, from a checkpoint."""
    model = SmootherTask.load_from_checkpoint(path, map_location="cpu").model.eval()
    return lambda a, b: smooth_views(model, a.rotations, b.rotations, a.valid, b.valid)


def learned_methods(settings: Settings) -> dict[str, tuple[str, object]]:
    """The trained smoothers found under paths.models: method name -> (task, smooth function).
    The offline model is named after its cell (``lstm``), the causal one ``<cell>_online``."""
    cell, models = settings.model.cell, Path(settings.paths.models)
    names = {"smoother": cell, "smoother_online": f"{cell}_online"}
    return {names[task]: (task, load_smoother(models / task / "best.ckpt"))
            for task in SMOOTHERS if (models / task / "best.ckpt").is_file()}


def best_classical(summary: dict, metric: str, causal_only: bool) -> str:
    """The classical method with the lowest mean ``metric`` (among the causal ones if asked)."""
    pool = [m for m in CLASSICAL if not causal_only or m in CAUSAL]
    return min(pool, key=lambda m: summary[m][metric])


def summary_table(summary: dict, learned: list[str]) -> str:
    rows = []
    for method, values in sorted(summary.items(), key=lambda kv: kv[1]["l1"]):
        kind = "learned" if method in learned else "view" if method in FIXED else "classical"
        kind += ", causal" if method in CAUSAL or method.endswith("_online") else ", offline"
        if method in learned:
            method = f"**{method}**"
        rows.append([method, kind, *(f"{values[m]:.3f}" if m == "l1" else f"{values[m]:.2f}" for m in METRICS)])
    return table(["method", "kind", *(METRIC_LABELS[m] for m in METRICS)], rows)


def _values(values: dict) -> str:
    return ", ".join(f"{METRIC_LABELS[m]} {values[m]:.3f}" if m == "l1" else f"{METRIC_LABELS[m]} {values[m]:.2f}"
                     for m in METRICS)


def floor_line(floor: dict) -> str:
    return ("Floor of smoothing over time alone: the views' plain mean when they carry this noise's per-motion "
            f"bias only (no imprecision, lost tracking, dead views or dropped frames): {_values(floor)}. "
            "The bias is constant over a motion: only a prior on poses removes it.\n")


def imprecision_line(jitter: dict) -> str:
    mean, rts = jitter["view_mean"], jitter["kalman_rts"]
    return ("What smoothing over time removes of this noise's imprecision alone (no bias, lost tracking, dead views "
            f"or dropped frames): the views' per-frame mean {_values(mean)}; the RTS smoother (parameters chosen on "
            f"the tuning motions per metric under this imprecision) {_values(rts)}, i.e. "
            + ", ".join(f"{rts[m] / mean[m] - 1:+.0%}" for m in METRICS) + " on the four metrics.\n")


def _comparisons(rows: list[dict], summary: dict, learned: dict, seed: int) -> list[dict]:
    """Per learned model and metric: the paired difference to the best classical method on that
    metric (the best causal one for the online model), per test motion, with a bootstrap interval."""
    out = []
    for name, (task, _) in learned.items():
        causal = task == "smoother_online"
        for metric in METRICS:
            rival = best_classical(summary, metric, causal)
            stats = paired_comparison(rows, name, rival, metrics=(metric,), seed=seed)[metric]
            out.append({"model": name, "rival": rival, "metric": metric, **stats})
    return out


def _by_model(comparisons: list[dict]) -> dict:
    """{model: {metric: comparison}}: the layout `dvc metrics show` reads."""
    out: dict = {}
    for c in comparisons:
        out.setdefault(c["model"], {})[c["metric"]] = {k: v for k, v in c.items() if k not in ("model", "metric")}
    return out


def comparison_table(comparisons: list[dict]) -> str:
    header = ["learned", "metric", "best classical on it", "learned mean", "classical mean",
              "mean difference [95% interval]", "relative", "interval excludes 0"]
    return table(header, [[c["model"], c["metric"], c["rival"], f"{c['mean_x']:.4g}", f"{c['mean_y']:.4g}",
                           f"{c['mean_difference']:+.4g} [{c['low']:+.4g}, {c['high']:+.4g}]", f"{c['relative']:+.1%}",
                           "yes" if c["excludes_zero"] else "no"] for c in comparisons])


def limitation_table(limitation: dict) -> str:
    """Per learned model and dead-view case: view A's L1, the model's and their ratio."""
    return table(["model", "case", "view A L1", "smoother L1", "ratio"],
                 [[name, case, f"{v['view_a_l1']:.3f}", f"{v[f'{name}_l1']:.3f}", f"{v['ratio']:.2f}"]
                  for name, cases in limitation.items() for case, v in cases.items()])


def evaluate_smoother(settings: Settings) -> tuple[Path, dict[str, float]]:
    """Every method on the whole test motions under the paper's noise (the views of
    synthesize_noise) and the realistic noise (``evaluation.realistic_noise``, drawn here with the
    same seed), classical parameters chosen on the validation and training motions (``tuning_set``)
    under the same noise, for the trained smoothers under paths.models; written to paths.reports/smoothing. Returns that folder
    and the flat metrics."""
    dataset, seed, search = settings.dataset, settings.seed, settings.evaluation.tuning
    realistic, paper = settings.evaluation.realistic_noise, settings.noise
    motions, _ = load_store(Path(settings.paths.resampled) / f"{dataset.name}.npz")
    skeletons = {m.name: m.skeleton for m in motions}
    fps, unit_mm = motions[0].fps, dataset.unit_mm
    noisy = Path(settings.paths.noisy)
    test, _ = load_noisy_set(noisy / "test.npz")
    tuning = tuning_set(*(load_noisy_set(noisy / f"{split}.npz")[0] for split in ("validation", "train")),
                        search.max_frames)
    learned = learned_methods(settings)
    out = Path(settings.paths.reports) / "smoothing"
    forms = {
        "paper": ("the paper's noise", test, tuning, paper),
        "realistic": ("realistic noise (" + ", ".join(f"{k} {v}" for k, v in realistic.to_dict().items()
                                                       if v != getattr(NoiseConfig(), k)) + ")",
                      synthesize_set(test.names, test.clean, realistic, seed),
                      synthesize_set(tuning.names, tuning.clean, realistic, seed), realistic),
    }
    text = [f"# Smoothing on the test split of {dataset.name} ({len(test)} whole motions)\n\n"
            f"Test motions: {', '.join(test.names)}.\n\n"
            f"Classical parameters are chosen on the validation motions and training motions ({len(tuning)} motions, "
            f"at most {search.max_frames} frames; a classical method learns nothing from them) under the same noise, separately for each metric: each column shows a method with the parameters that minimise that column's metric. The learned "
            "models are one checkpoint each (chosen on validation). Paired differences are learned minus the best "
            "classical method on that metric (the best causal one for the online model), per test motion; the "
            "interval is a 95% percentile bootstrap of their mean over motions.\n"]
    metrics, csv_rows, parameters = {}, [], {}
    first_estimates = None
    with_classical = settings.evaluation.classical
    for key, (title, test_set, tuned_on, noise) in forms.items():
        chosen = choose_parameters(tuned_on, fps, METRICS, skeletons, unit_mm, grid=search.grid) if with_classical else {}
        methods = {name: (lambda a, b, f=f: f(a, b, fps)) for name, f in FIXED.items()}
        per_metric = {}
        for name, (method, _) in CLASSICAL.items() if with_classical else ():
            for metric in METRICS:
                per_metric[(name, metric)] = lambda a, b, m=method, p=chosen[metric][name]: m(a, b, fps, **p)
        for name, (_, smooth) in learned.items():
            methods[name] = smooth
        rows, estimates = evaluate_set(test_set, methods, skeletons, unit_mm, per_metric)
        summary, floor = summarize(rows), bias_floor(test_set, noise, seed, skeletons, unit_mm)
        limits = {"bias_floor": floor}
        if with_classical:
            limits["imprecision_only"] = imprecision_only(test_set, tuned_on, noise, seed, skeletons, unit_mm, fps,
                                                          search.grid)
        comparisons = _comparisons(rows, summary, learned, seed) if with_classical else []
        for r in rows:
            csv_rows.append({"noise": key, **r})
        write_text(out / f"metrics_{key}.json" if key != "paper" else out / "metrics.json",
                   json.dumps({"methods": summary, **limits, "comparisons": _by_model(comparisons)}, indent=2) + "\n")
        parameters[key] = chosen
        text += [f"\n## {title}\n\n", summary_table(summary, list(learned)), "\n", floor_line(floor)]
        if with_classical:
            text += ["\n", imprecision_line(limits["imprecision_only"]), "\n", comparison_table(comparisons),
                     "\nParameters chosen per metric: "
                     + "; ".join(f"{metric}: " + ", ".join(f"{k} {v}" for k, v in chosen[metric].items())
                                 for metric in METRICS) + "\n"]
        metrics.update(flat_metrics({**summary, **limits}, f"test_{key}" if key != "paper" else "test"))
        if key == "paper":
            first_estimates, paper_rows = estimates, rows

    limitation = {name: dead_view_limitation(test, smooth, seed, name) for name, (_, smooth) in learned.items()}
    write_text(out / "limitation.json", json.dumps(limitation, indent=2) + "\n")
    # what the classical methods were tuned to, per noise form and metric: what other stages read
    write_text(out / "parameters.json", json.dumps(parameters, indent=2) + "\n")
    write_text(out / "per_motion.csv", rows_csv(csv_rows))
    text += ["\n## One view dead (the paper's stated limitation), paper noise\n\n", limitation_table(limitation)]
    write_text(out / "table.md", "".join(text))
    metrics.update(flat_metrics(limitation, "test_dead_view"))

    headline = next(iter(learned), "view_mean")
    plot_per_motion_l1(paper_rows, headline, out / "per_motion_l1.png")
    plot_l1_distribution(paper_rows, headline, out / "l1_distribution.png")
    a, b = test.views[0]
    plot_frames(test.clean[0], a, b, first_estimates[(test.names[0], headline)], skeletons[test.names[0]],
                out / "frames.png", f"{test.names[0]}: ground truth, views A and B, {headline} estimate")
    return out, metrics

