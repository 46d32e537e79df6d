"""Evaluate a trained model from the files a configuration names, and write its reports: the work
of the evaluate_* stages, shared with the experiment app's sweep jobs."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from motionrnn.config import get
from motionrnn.data.noise import NoiseConfig, synthesize_set
from motionrnn.evaluation.smoothing import (CLASSICAL, FIXED, choose_parameters, dead_view_limitation, evaluate_set,
                                            markdown_table, plot_frames, plot_l1_distribution, plot_per_motion_l1,
                                            rows_csv, summarize)
from motionrnn.inference import smooth_views
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.io.views import load_noisy_set
from motionrnn.models.tasks import SmootherTask
from motionrnn.tracking import flat_metrics


def load_smoother(path: Path):
    """A function (view A, view B) -> estimate over a whole motion, from a checkpoint."""
    model = SmootherTask.load_from_checkpoint(path, map_location="cpu").model.eval()
    return lambda a, b: smooth_views(model, a.rotations, b.rotations, a.valid, b.valid)


def evaluate_smoother(cfg: dict) -> tuple[Path, dict[str, float]]:
    """Every method on the whole test motions of paths.noisy, under its noise and with renormalised
    views, plus the one-dead-view case, for paths.models/smoother/best.ckpt; written to
    paths.reports/smoothing. Returns that folder and the flat metrics."""
    dataset, seed = get(cfg, "dataset"), get(cfg, "seed")
    noise = NoiseConfig.from_dict(get(cfg, "noise"))
    motions, _ = load_store(Path(get(cfg, "paths.resampled")) / f"{dataset['name']}.npz")
    skeletons = {m.name: m.skeleton for m in motions}
    fps = motions[0].fps
    unit_mm = float(dataset.get("unit_mm", 1.0))
    noisy = Path(get(cfg, "paths.noisy"))
    test, _ = load_noisy_set(noisy / "test.npz")
    validation, _ = load_noisy_set(noisy / "validation.npz")
    learned = get(cfg, "model.cell")
    smoother = load_smoother(Path(get(cfg, "paths.models")) / "smoother" / "best.ckpt")
    out = Path(get(cfg, "paths.reports")) / "smoothing"

    def methods_for(validation_set):
        chosen = choose_parameters(validation_set, fps)
        methods = {name: (lambda a, b, f=f: f(a, b, fps)) for name, f in FIXED.items()}
        for name, (method, _) in CLASSICAL.items():
            methods[name] = lambda a, b, m=method, p=chosen[name]: m(a, b, fps, **p)
        methods[learned] = smoother
        return methods, chosen

    report = {}
    methods, chosen = methods_for(validation)
    rows, estimates = evaluate_set(test, methods, skeletons, unit_mm)
    summary = summarize(rows)
    write_text(out / "per_motion.csv", rows_csv(rows))
    write_text(out / "metrics.json", json.dumps(summary, indent=2) + "\n")
    report["paper noise"] = (summary, chosen)

    unit = replace(noise, renormalize=True)
    test_unit = synthesize_set(test.names, test.clean, unit, seed)
    val_unit = synthesize_set(validation.names, validation.clean, unit, seed)
    methods_unit, chosen_unit = methods_for(val_unit)
    rows_unit, _ = evaluate_set(test_unit, methods_unit, skeletons, unit_mm)
    summary_unit = summarize(rows_unit)
    write_text(out / "metrics_renormalized.json", json.dumps(summary_unit, indent=2) + "\n")
    report["same noise, renormalised views"] = (summary_unit, chosen_unit)

    limitation = dead_view_limitation(test, smoother, seed, learned)
    write_text(out / "limitation.json", json.dumps(limitation, indent=2) + "\n")

    text = [f"# Smoothing on the test split of {dataset['name']} ({len(test)} whole motions)\n"]
    for title, (summary_i, chosen_i) in report.items():
        text += [f"\n## {title}\n\n", markdown_table(summary_i),
                 "\nClassical parameters chosen on the validation split: "
                 + "; ".join(f"{k} {v}" for k, v in chosen_i.items()) + "\n"]
    text += ["\n## One view dead (the paper's stated limitation)\n\n",
             "| case | view A L1 | smoother L1 | ratio |\n|---|---|---|---|\n"]
    text += [f"| {case} | {v['view_a_l1']:.3f} | {v[f'{learned}_l1']:.3f} | {v['ratio']:.2f} |\n" for case, v in limitation.items()]
    write_text(out / "table.md", "".join(text))

    plot_per_motion_l1(rows, learned, out / "per_motion_l1.png")
    plot_l1_distribution(rows, learned, out / "l1_distribution.png")
    first = test.names[0]
    a, b = test.views[0]
    plot_frames(test.clean[0], a, b, estimates[(first, learned)], skeletons[first], out / "frames.png",
                f"{first}: ground truth, views A and B, {learned} estimate")
    metrics = {**flat_metrics(summary, "test"), **flat_metrics(summary_unit, "test_renormalized"),
               **flat_metrics(limitation, "test_dead_view")}
    return out, metrics
