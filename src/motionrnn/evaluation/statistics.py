"""Statistics for comparing methods on the same test motions: paired bootstrap intervals of the
mean difference, and mean +- sample std over training seeds."""

from __future__ import annotations

import numpy as np

from motionrnn.evaluation.smoothing import METRICS
from motionrnn.markdown import table


def paired_bootstrap(a, b, n: int = 10000, seed: int = 0, level: float = 0.95) -> dict:
    """The mean of the paired differences a - b, its bootstrap percentile interval at ``level``
    (items resampled with replacement ``n`` times), and whether the interval excludes zero."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.ndim != 1 or a.shape != b.shape or len(a) == 0:
        raise ValueError(f"paired_bootstrap needs two equally long, non-empty 1-d sequences, got shapes {a.shape} and {b.shape}")
    diff = a - b
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    rng = np.random.default_rng(seed)
    means = diff[rng.integers(0, len(diff), size=(n, len(diff)))].mean(axis=1)
    low, high = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    return {"mean_difference": float(diff.mean()), "low": float(low), "high": float(high),
            "excludes_zero": bool(low > 0 or high < 0), "items": len(diff)}


def paired_comparison(rows: list[dict], x: str, y: str, metrics=METRICS, **bootstrap) -> dict[str, dict]:
    """Per metric, method ``x`` against ``y`` on the motions both were scored on (rows with keys
    motion, method and the metrics) where the metric is defined (not NaN: no acceleration error
    for a motion of fewer than 3 frames): their means, the relative difference (x - y) / y and the
    paired bootstrap of x - y (keyword arguments go to paired_bootstrap); NaN, of 0 items, where
    it is defined for none."""
    value = {(r["motion"], r["method"]): r for r in rows}
    motions = [m for m in dict.fromkeys(r["motion"] for r in rows) if (m, x) in value and (m, y) in value]
    if not motions:
        raise ValueError(f"no motion holds rows of both {x!r} and {y!r}")
    out = {}
    for metric in metrics:
        xs = np.array([value[(m, x)][metric] for m in motions], float)
        ys = np.array([value[(m, y)][metric] for m in motions], float)
        defined = ~(np.isnan(xs) | np.isnan(ys))
        if not defined.any():
            out[metric] = {**dict.fromkeys(("mean_x", "mean_y", "relative", "mean_difference", "low", "high"),
                                           float("nan")), "excludes_zero": False, "items": 0}
            continue
        if not defined.all():
            xs, ys = xs[defined], ys[defined]
        result = paired_bootstrap(xs, ys, **bootstrap)
        out[metric] = {"mean_x": float(xs.mean()), "mean_y": float(ys.mean()),
                       "relative": float((xs.mean() - ys.mean()) / ys.mean()), **result}
    return out


def comparison_table(comparison: dict[str, dict], x: str, y: str, level: float = 0.95) -> str:
    """Markdown: per metric the two means, the mean paired difference with its interval."""
    header = ["metric", x, y, f"mean difference ({x} - {y})", f"{level:.0%} interval", "relative", "excludes 0"]
    return table(header, [[metric, f"{c['mean_x']:.4g}", f"{c['mean_y']:.4g}", f"{c['mean_difference']:+.4g}",
                           f"[{c['low']:+.4g}, {c['high']:+.4g}]", f"{c['relative']:+.1%}",
                           "yes" if c["excludes_zero"] else "no"] for metric, c in comparison.items()])


def mean_std(summaries: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """Per metric the mean and the sample standard deviation (ddof 1; NaN for one summary) over
    summaries, e.g. one per training seed; every summary must hold the same metrics."""
    if not summaries:
        raise ValueError("mean_std needs at least one summary")
    keys = list(summaries[0])
    if any(set(s) != set(keys) for s in summaries):
        raise ValueError(f"summaries hold different metrics: {[sorted(s) for s in summaries]}")
    out = {}
    for key in keys:
        values = np.array([s[key] for s in summaries], float)
        out[key] = {"mean": float(values.mean()), "std": float(values.std(ddof=1)) if len(values) > 1 else float("nan")}
    return out
