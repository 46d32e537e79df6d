"""The refiner's calibration against the base it starts from, at every validation of its training.

Each whole validation recording is refined with its correction scaled by each of the scales
tried (0: the self-tuning estimate itself) and measured as users judge it (geodesic error, MPJPE,
acceleration error: evaluation/metrics.py). Per frame rate the scale kept is the one with the
lowest geodesic error among those at or below the base on all three metrics in every dataset
validated at that rate, under every noise model of refiner.training_mix alone; 0 (the base)
always qualifies, so the calibrated refiner is never worse than the base on validation.

``val_loss`` (what picks the checkpoint) is the calibrated geodesic error relative to the base's,
averaged over the rates, plus TIE_WEIGHT times the full correction's shortfall: over the cells,
the mean of its worst relative error (the largest of the three, less 1). Checkpoints that the
calibration cannot tell apart (scale 0 at every rate: a loss of 1 each) are so ranked by how near
the full correction is to being at or below the base on all three errors, rather than kept in
the order they came (the first of them: a barely trained network). Being what chooses the
refiner's weights, this module is part of its training fingerprint (pipeline/training.py)."""

from __future__ import annotations

import numpy as np
import torch

from motionrnn.evaluation.metrics import motion_metrics
from motionrnn.models.refiner import corrected

JUDGED = ("geodesic_deg", "mpjpe_mm", "accel_error")
TIE_WEIGHT = 1e-4  # the shortfall only orders checkpoints of one calibrated loss (a gain of 0.01 % outweighs 100 %)


def calibrate(examples, corrections: dict[int, torch.Tensor], scales: list[float],
              base_metrics: dict[int, dict]) -> dict:
    """The calibration (module docstring) from each validation example's correction."""
    rows: dict[str, dict[float, list[dict]]] = {}
    for i, example in enumerate(examples):
        base = torch.as_tensor(example.base)
        by_scale = rows.setdefault(example.cell, {})
        for scale in scales:
            if scale == 0:
                metrics = base_metrics[i]
            else:
                estimate = corrected(base, corrections[i], scale).double().numpy()
                metrics = motion_metrics(estimate, example.clean.astype(np.float64), example.skeleton, example.unit_mm)
            by_scale.setdefault(scale, []).append(metrics)
    fps_of = {e.cell: e.fps for e in examples}
    means = {cell: {s: {m: float(np.mean([r[m] for r in rs])) for m in JUDGED} for s, rs in by_scale.items()}
             for cell, by_scale in rows.items()}
    base_means = {cell: {m: float(np.mean([base_metrics[i][m] for i, e in enumerate(examples) if e.cell == cell]))
                         for m in JUDGED} for cell in rows}
    relative = {cell: {s: {m: v[m] / max(base_means[cell][m], 1e-12) for m in JUDGED} for s, v in by_scale.items()}
                for cell, by_scale in means.items()}
    chosen, rates = {}, sorted(set(fps_of.values()))
    for fps in rates:
        cells = [c for c in relative if fps_of[c] == fps]
        feasible = [s for s in scales if all(relative[c][s][m] <= 1.0 for c in cells for m in JUDGED)]
        chosen[fps] = min(feasible or [0.0], key=lambda s: (np.mean([relative[c][s]["geodesic_deg"] for c in cells])
                                                            if s else 1.0, s))
    cells_out = {cell: {"fps": fps_of[cell], "scale": chosen[fps_of[cell]], "base": base_means[cell],
                        "refined": means[cell][chosen[fps_of[cell]]] if chosen[fps_of[cell]] else base_means[cell],
                        "unscaled": means[cell].get(1.0)}
                 for cell in relative}
    loss = float(np.mean([np.mean([relative[c][chosen[f]]["geodesic_deg"] if chosen[f] else 1.0
                                   for c in relative if fps_of[c] == f]) for f in rates]))
    full = max(scales)
    shortfall = float(np.mean([max(relative[c][full][m] for m in JUDGED) - 1 for c in relative])) if full else 0.0
    return {"fps": rates, "scale": [chosen[f] for f in rates], "cells": cells_out, "relative_geodesic": loss,
            "shortfall": shortfall, "val_loss": loss + TIE_WEIGHT * shortfall}
