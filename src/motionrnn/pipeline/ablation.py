"""Ablation reports: a sweep's jobs (as recorded in MLflow) as a table with one row per
configuration, in the order the sweep lists its values, mean and spread over seeds, and a figure of
a metric against the swept value with one line per cell type."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motionrnn.markdown import pyplot, save_figure, table_lines

RESULT = "result/"  # prefix of the metrics a sweep job logs under the same name for every cell type
# The smoother's result metrics (sweeps.headline_metrics), in the report's column order: these under
# the paper's noise, the same prefixed REALISTIC under the realistic noise, then the dead-view ratios.
SMOOTHER_METRICS = ("l1", "geodesic_deg", "mpjpe_mm", "accel_error")
REALISTIC = "realistic_"
COLUMNS = (*SMOOTHER_METRICS, "view_mean_l1")
LEGENDS = {  # the columns' meaning, for the tasks a report holds
    "smoother": "Smoother metrics on the test split: unprefixed under the paper's noise, `realistic_*` under "
                "`evaluation.realistic_noise`; `view_mean_l1` is the views' plain mean (no model); "
                "`dead_noise_ratio`, `dead_missing_ratio`: the model's L1 over view A's own when view B is pure "
                "noise or missing (paper noise; the target is at most 1.1).",
    "predictor": "Predictor metrics: `euler_<ms>ms`, the Euler-angle error of the Martinez et al. protocol "
                 "averaged over the test subject's actions.",
}
COST_LEGEND = "`train_steps`, `train_minutes`: what each job's training took (every attempt of it: a resumed job counts its earlier minutes)."
FIGURE_METRIC = {"smoother": "l1", "predictor": "euler_400ms"}
BASELINE = {"smoother": ("view_mean_l1", "view mean (no model)")}
NOT_ON_X = ("seed", "model.cell", "task")


@dataclass
class Job:
    """One job run: its overrides (key -> value as typed), task, cell, status and result metrics."""

    overrides: dict[str, str]
    task: str
    cell: str
    status: str
    metrics: dict[str, float] = field(default_factory=dict)
    error: str = ""


def parse_overrides(text: str) -> dict[str, str]:
    """'a=1 +b=x' -> {'a': '1', 'b': 'x'}."""
    pairs = (item.partition("=") for item in text.split())
    return {key.lstrip("+~"): value for key, _, value in pairs if key}


def jobs_from_runs(runs) -> list[Job]:
    """MLflow runs (as MlflowClient.search_runs returns them) -> Jobs."""
    return [Job(parse_overrides(r.data.tags.get("overrides", "")), r.data.tags.get("task", "?"),
                r.data.tags.get("cell", "?"), r.info.status,
                {k[len(RESULT):]: v for k, v in r.data.metrics.items() if k.startswith(RESULT)},
                r.data.tags.get("error", "")) for r in runs]


def swept_keys(jobs: list[Job]) -> list[str]:
    """Override keys whose values differ between jobs, in the order they first appear."""
    keys = list(dict.fromkeys(k for j in jobs for k in j.overrides))
    return [k for k in keys if len({j.overrides.get(k) for j in jobs}) > 1]


def sweep_order(params: dict[str, str]) -> dict[str, list[str]]:
    """A sweep's parameters as its parent run records them ({'noise_level': '0.25,0.5,1'}) -> the
    values of each key in the order the sweep lists them."""
    return {k.lstrip("+~"): [v.strip() for v in str(value).split(",")] for k, value in params.items()}


def _sort_key(value: str):
    try:
        return (0, float(value), "")
    except ValueError:
        return (1, 0.0, value)


def _value_key(key: str, value: str, order: dict[str, list[str]]):
    """The sweep's order of ``value`` where it lists it, else after those, sorted."""
    listed = order.get(key, [])
    return (0, listed.index(value), ()) if value in listed else (1, 0, _sort_key(value))


def _column_key(metric: str):
    form = 1 if metric.startswith(REALISTIC) else 2 if metric.startswith("dead_") else 3 if metric.startswith("train_") else 0
    base = metric.removeprefix(REALISTIC)
    digits = "".join(c for c in base if c.isdigit())  # euler_80ms before euler_160ms
    return form, COLUMNS.index(base) if base in COLUMNS else len(COLUMNS), int(digits or 0), base


def configurations(jobs: list[Job], keys: list[str], order: dict[str, list[str]] | None = None) -> dict[tuple, list[Job]]:
    """Finished jobs grouped by their values of ``keys`` (seed excluded), in the sweep's
    ``order`` (sweep_order) where it lists the values, else sorted."""
    config_keys = [k for k in keys if k != "seed"]
    groups: dict[tuple, list[Job]] = {}
    for job in jobs:
        if job.status == "FINISHED":
            groups.setdefault((job.task, *(job.overrides.get(k, "") for k in config_keys)), []).append(job)
    return dict(sorted(groups.items(), key=lambda kv: [_sort_key(kv[0][0])] + [
        _value_key(k, v, order or {}) for k, v in zip(config_keys, kv[0][1:])]))


def mean_spread(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


# The cells of the paper's Table 3: the actions and horizons (ms) it reports.
TABLE3_ACTIONS = ("walking", "eating", "smoking", "discussion")
TABLE3_MS = ("80", "160", "320", "400")


def prediction_cells(per_job: list[dict[str, float]], cell: str, header: list[str]) -> str:
    """Table 3's cells over the jobs of a predictor sweep (e.g. seeds of one design): per action
    and horizon the mean ± sample standard deviation of the ``cell`` model's Euler error, from each
    job's logged ``test_euler/<cell>/<action>/<ms>`` metrics; then the same for each job's average
    over every action it evaluated. Actions no job evaluated are left out."""
    def errors(metrics, action, ms):
        return metrics.get(f"test_euler/{cell}/{action}/{ms}")

    def cell_text(values):
        mean, spread = mean_spread(values)
        return f"{mean:.3f} ± {spread:.3f}"

    rows = []
    for action in TABLE3_ACTIONS:
        values = [[errors(m, action, ms) for m in per_job] for ms in TABLE3_MS]
        if all(v is not None for row in values for v in row):
            rows.append([action, *(cell_text(row) for row in values)])
    averages, counts = [], set()
    for ms in TABLE3_MS:
        row = []
        for metrics in per_job:
            found = [v for k, v in metrics.items() if k.startswith(f"test_euler/{cell}/") and k.endswith(f"/{ms}")]
            counts.add(len(found))
            row.append(float(np.mean(found)))
        averages.append(row)
    rows.append([f"average of {'/'.join(map(str, sorted(counts)))} actions", *(cell_text(row) for row in averages)])
    head = [f"action ({len(per_job)} jobs)", *(f"{ms} ms" for ms in TABLE3_MS)]
    return "\n".join([*header, "", *table_lines(head, rows)]) + "\n"


def markdown_report(sweep: str, jobs: list[Job], header: list[str], figure: str,
                    order: dict[str, list[str]] | None = None) -> str:
    """The report: ``header`` lines, the table (rows in the sweep's ``order``, see
    configurations), the failed jobs and a link to the figure."""
    keys = swept_keys(jobs)
    config_keys = [k for k in keys if k != "seed"]
    groups = configurations(jobs, keys, order)
    metrics = sorted({m for js in groups.values() for j in js for m in j.metrics}, key=_column_key)
    seeds = sorted({len(js) for js in groups.values()})
    lines = [f"# Ablation: sweep `{sweep}`\n", *header,
             f"Swept: {', '.join(keys) or 'nothing'}. Seeds per configuration: {', '.join(map(str, seeds)) or '0'}"
             + (" (cells: mean ± sample standard deviation over seeds)." if seeds and max(seeds) > 1 else "."), "",
             " ".join([*(LEGENDS[t] for t in sorted({task for task, *_ in groups}) if t in LEGENDS), COST_LEGEND]), ""]
    rows = []
    for (task, *values), members in groups.items():
        cells = []
        for metric in metrics:
            found = [j.metrics[metric] for j in members if metric in j.metrics]
            if not found:
                cells.append("")
                continue
            mean, spread = mean_spread(found)
            cells.append(f"{mean:.4g} ± {spread:.2g}" if len(found) > 1 else f"{mean:.4g}")
        rows.append([task, *values, str(len(members)), *cells])
    lines += table_lines(["task", *config_keys, "seeds", *metrics], rows)
    failed = [j for j in jobs if j.status != "FINISHED"]
    if failed:
        lines += ["", f"## Jobs that did not finish ({len(failed)})", ""]
        lines += [f"- `{' '.join(f'{k}={v}' for k, v in j.overrides.items())}`: {j.status}"
                  + (f": {j.error.splitlines()[0]}" if j.error else "") for j in failed]
    lines += ["", f"![test metric against the swept value, one line per cell]({figure})", ""]
    return "\n".join(lines)


def plot_ablation(jobs: list[Job], path: Path, order: dict[str, list[str]] | None = None) -> None:
    """Per task, its headline metric against the first swept key other than seed, cell and task
    (its values in the sweep's ``order``, see configurations), one line per cell type with the
    spread over seeds as error bars."""
    plt = pyplot()
    keys = swept_keys(jobs)
    x_key = next((k for k in keys if k not in NOT_ON_X), None)
    finished = [j for j in jobs if j.status == "FINISHED"]
    tasks = sorted({j.task for j in finished}) or ["?"]
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 4), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        mine = [j for j in finished if j.task == task]
        metric = FIGURE_METRIC.get(task, "")
        xs = {j.overrides.get(x_key, "") if x_key else j.cell for j in mine}
        numeric = bool(xs) and all(_sort_key(x)[0] == 0 for x in xs)
        xs = sorted(xs, key=_sort_key if numeric else lambda x: _value_key(x_key or "model.cell", x, order or {}))
        position = {x: float(x) if numeric else i for i, x in enumerate(xs)}

        def curve(jobs_of_line, name):
            points = []
            for x in xs:
                values = [j.metrics[name] for j in jobs_of_line
                          if (j.overrides.get(x_key, "") if x_key else j.cell) == x and name in j.metrics]
                if values:
                    points.append((position[x], *mean_spread(values)))
            return np.array(points).reshape(-1, 3)

        for cell in sorted({j.cell for j in mine}):
            p = curve([j for j in mine if j.cell == cell], metric)
            ax.errorbar(p[:, 0], p[:, 1], yerr=p[:, 2], marker="o", capsize=3, label=cell)
        if task in BASELINE:
            name, label = BASELINE[task]
            p = curve(mine, name)
            ax.plot(p[:, 0], p[:, 1], ls="--", color="grey", label=label)
        if numeric and min(position.values()) > 0 and max(position.values()) / min(position.values()) >= 8:
            ax.set_xscale("log", base=2)
            ax.set_xticks(list(position.values()), xs)  # the values as typed, not powers of 2
        if not numeric:
            ax.set_xticks(list(position.values()), xs, rotation=30 if len(xs) > 4 else 0, ha="right" if len(xs) > 4 else "center")
        ax.set_xlabel(x_key or "model.cell")
        ax.set_ylabel(f"test {metric}")
        ax.set_title(task)
        ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
