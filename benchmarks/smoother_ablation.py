"""Which design choice of the learned smoother buys what: train cumulative variants, from the
paper's form to the default, for the same step budget, and evaluate each on the test split.

Run by hand after `dvc repro synthesize_noise` (it reads data/noisy and data/resampled):

    python benchmarks/smoother_ablation.py --steps 500 --output reports/smoothing/ablation.md

Each variant is the composed configuration (conf/) with the overrides listed in the report;
models and MLflow runs go to a temporary folder. The classical rows are read from the pipeline's
reports/smoothing/metrics*.json (same test split and noise, parameters chosen on validation).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from motionrnn.config import compose, get
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.data.noise import synthesize_set
from motionrnn.evaluation.metrics import l1_distance
from motionrnn.evaluation.smoothing import dead_view_limitation, evaluate_set, geodesic_deg, summarize
from motionrnn.geometry.quaternion import sign_aligned_mean
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.io.views import load_noisy_set
from motionrnn.evaluation.smoothing_report import load_smoother
from motionrnn.settings import parse
from motionrnn.training import train

PAPER = ["smoother.fusion=none", "smoother.features=false", "smoother.loss=l1", "smoother.fresh_noise=false"]
# Cumulative: each variant adds one choice to the one before it; the last is the default.
VARIANTS = {
    "paper form": PAPER,
    "+ residual on the views' mean": [*PAPER[1:], "smoother.fusion=mean"],
    "+ fresh noise every window": ["smoother.fusion=mean", "smoother.features=false", "smoother.loss=l1",
                                   "smoother.training_mix=[{weight:1}]"],
    "+ dead, missing, dropped and unit views in the mix": ["smoother.fusion=mean", "smoother.features=false",
                                                           "smoother.loss=l1"],
    "+ reliability inputs": ["smoother.fusion=mean", "smoother.loss=l1"],
    "+ learned gate over the views": ["smoother.loss=l1"],
    "+ sign-invariant loss (the default)": [],
}


def evaluate(smooth, test, seed: int, noise: NoiseConfig, skeletons, unit_mm: float) -> dict:
    unit_test = synthesize_set(test.names, test.clean, replace(noise, renormalize=True), seed)
    out = {}
    for key, data in (("paper", test), ("renormalized", unit_test)):
        s = summarize(evaluate_set(data, {"m": smooth}, skeletons, unit_mm)[0])["m"]
        out[f"{key}_l1"], out[f"{key}_geodesic_deg"] = s["l1"], s["geodesic_deg"]
    for case, values in dead_view_limitation(test, smooth, seed, "smoother").items():
        out[f"dead_{case.removeprefix('view_b_')}_ratio"] = values["ratio"]
    return out


def references(test, noise: NoiseConfig, seed: int) -> dict[str, float]:
    """Reference points of the noise itself: the mean of the views with the lost-tracking spikes
    removed (an oracle that knows where they are), and the mean of the views' biases alone
    (what no filter that averages the views gets below)."""
    oracle = [l1_distance(sign_aligned_mean(a.rotations, b.rotations, ~a.lost, ~b.lost), c)
              for c, (a, b) in zip(test.clean, test.views)]
    bias_only = synthesize_set(test.names, test.clean, replace(noise, imprecision_mean=0.0, imprecision_std=0.0, p=0.0), seed)
    floor = [l1_distance(sign_aligned_mean(a.rotations, b.rotations, a.valid, b.valid), c)
             for c, (a, b) in zip(bias_only.clean, bias_only.views)]
    geo = [geodesic_deg(sign_aligned_mean(a.rotations, b.rotations, ~a.lost, ~b.lost), c)
           for c, (a, b) in zip(test.clean, test.views)]
    return {"oracle_l1": float(np.mean(oracle)), "oracle_geodesic_deg": float(np.mean(geo)),
            "bias_floor_l1": float(np.mean(floor))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS), help="names from VARIANTS (default: all)")
    parser.add_argument("--output", type=Path, default=Path("reports/smoothing/ablation.md"))
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--report-only", action="store_true",
                        help="rewrite the table from the .json beside --output (e.g. after evaluate_smoother ran again)")
    args = parser.parse_args()
    json_path = args.output.with_suffix(".json")
    if args.report_only:
        saved = json.loads(json_path.read_text())
        write_text(args.output, markdown(saved["variants"], saved["references"], args.steps))
        return
    torch.set_num_threads(args.threads)
    base = compose()
    noise = NoiseConfig.from_dict(get(base, "noise"))
    seed = get(base, "seed")
    noisy = Path(get(base, "paths.noisy"))
    test, _ = load_noisy_set(noisy / "test.npz")
    dataset = get(base, "dataset")
    motions, _ = load_store(Path(get(base, "paths.resampled")) / f"{dataset['name']}.npz")
    skeletons = {m.name: m.skeleton for m in motions}
    unit_mm = float(dataset.get("unit_mm", 1.0))
    results = {}
    if json_path.is_file():  # keep variants measured by an earlier call with the same budget
        results = {k: v for k, v in json.loads(json_path.read_text()).get("variants", {}).items()
                   if v["steps_budget"] == args.steps}
    refs = references(test, noise, seed)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.variants:
            overrides = VARIANTS[name]
            cfg = compose([*overrides, f"trainer.max_steps={args.steps}", "trainer.max_minutes=null",
                           f"trainer.threads={args.threads}",
                           f"mlflow.tracking_uri=sqlite:///{tmp}/mlflow.db", f"mlflow.artifact_location={tmp}/artifacts"])
            started = time.perf_counter()
            report = train(parse(cfg), "smoother", Path(tmp) / "model")
            smooth = load_smoother(Path(tmp) / "model" / "best.ckpt")
            results[name] = {"overrides": overrides, "steps_budget": args.steps, "steps": report["steps"],
                             "wall_s": round(time.perf_counter() - started, 1), "best_val_l1": report["best_val_loss"],
                             **evaluate(smooth, test, seed, noise, skeletons, unit_mm)}
            print(name, json.dumps(results[name]), flush=True)
            write_text(json_path, json.dumps({"variants": results, "references": refs}, indent=2) + "\n")
    write_text(args.output, markdown(results, refs, args.steps))


def markdown(results: dict, refs: dict, steps: int) -> str:
    classical = {}
    for key, file in (("paper", "metrics.json"), ("renormalized", "metrics_renormalized.json")):
        path = Path("reports/smoothing") / file
        if path.is_file():
            summary = json.loads(path.read_text())
            best = min((m for m in summary if m not in ("noisy_a", "noisy_b", "lstm", "gru")), key=lambda m: summary[m]["l1"])
            classical[key] = (best, summary[best])
    lines = [
        "# Smoother ablation: what each design choice buys\n",
        f"Cumulative variants, each trained for {steps} steps (cpu profile otherwise), evaluated on the test split. "
        "L1 is the paper's Eq. 1; geodesic in degrees; the dead-view ratios are the smoother's L1 over view A's own "
        "L1 when view B is pure noise or missing (the target is at most 1.1). Written by "
        "`benchmarks/smoother_ablation.py`; overrides in ablation.json.\n",
        "| variant | paper L1 | paper geodesic | unit-views L1 | unit-views geodesic | dead B (noise) | dead B (missing) | train s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        lines.append(f"| {name} | {r['paper_l1']:.3f} | {r['paper_geodesic_deg']:.2f} | {r['renormalized_l1']:.3f} | "
                     f"{r['renormalized_geodesic_deg']:.2f} | {r['dead_noise_ratio']:.2f} | {r['dead_missing_ratio']:.2f} | "
                     f"{r['wall_s']:.0f} |")
    for key, (method, m) in classical.items():
        lines.append(f"\nBest classical method on {'the paper noise' if key == 'paper' else 'unit views'} "
                     f"(from reports/smoothing, chosen on validation): {method}, L1 {m['l1']:.3f}, geodesic {m['geodesic_deg']:.2f}.")
    lines.append(f"\nReferences from the noise itself (test split, paper noise): mean of the views with the lost-tracking "
                 f"spikes removed by an oracle: L1 {refs['oracle_l1']:.3f}, geodesic {refs['oracle_geodesic_deg']:.2f}; "
                 f"mean of the views' biases alone (the floor of any averaging filter): L1 {refs['bias_floor_l1']:.3f}.\n")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
