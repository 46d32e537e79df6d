"""Reports of the prediction results: the paper's Table 3 layout, with every published row read
from a CSV (labelled reported, with the source it cites) beside the measured rows, how many
cells each measured row has at or below chosen published rows, the all-actions table with its
average, the cells as mean ± std over repeated runs (e.g. seeds), and a figure."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.evaluation.h36m_protocol import HORIZONS_MS
from motionrnn.markdown import pyplot, save_figure, table

Cell = tuple[str, int]  # (action, horizon in ms)
AVERAGE = "average"  # the figure's panel (and a reported table's columns average_<ms>) of the average over actions


@dataclass(frozen=True)
class ReportedRow:
    method: str
    reference: str
    cells: dict[Cell, float]


@dataclass(frozen=True)
class ReportedTable:
    """A published table: its cells in the file's column order, and its rows."""

    columns: list[Cell]
    rows: list[ReportedRow]

    @property
    def actions(self) -> list[str]:
        return list(dict.fromkeys(a for a, _ in self.columns))

    @property
    def methods(self) -> list[str]:
        return [r.method for r in self.rows]

    def row(self, method: str) -> ReportedRow:
        return self.rows[self.methods.index(method)]


def read_reported(path: str | Path) -> ReportedTable:
    """A CSV with the header ``method,reference,<action>_<ms>,...`` and one number per cell."""
    path = Path(path)
    with open(path, newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    if not lines or lines[0][:2] != ["method", "reference"] or len(lines[0]) < 3:
        raise DataFormatError(path, "header must be method,reference,<action>_<ms>,...", line=1)
    columns = []
    for name in lines[0][2:]:
        action, _, ms = name.rpartition("_")
        if not action or not ms.isdigit() or int(ms) not in HORIZONS_MS:
            raise DataFormatError(path, f"column {name!r} is not <action>_<ms> with ms one of {HORIZONS_MS}", line=1)
        columns.append((action, int(ms)))
    rows = []
    for number, fields in enumerate(lines[1:], start=2):
        if len(fields) != len(lines[0]):
            raise DataFormatError(path, f"{len(fields)} fields, the header has {len(lines[0])}", line=number)
        try:
            values = [float(v) for v in fields[2:]]
        except ValueError as exc:
            raise DataFormatError(path, f"not a number: {exc}", line=number) from None
        if not all(math.isfinite(v) and v >= 0 for v in values):
            raise DataFormatError(path, "errors must be finite and non-negative", line=number)
        if fields[0] in [r.method for r in rows]:
            raise DataFormatError(path, f"method {fields[0]!r} appears twice", line=number)
        rows.append(ReportedRow(fields[0], fields[1], dict(zip(columns, values))))
    if not rows:
        raise DataFormatError(path, "no rows")
    return ReportedTable(columns, rows)


def shown(value: float) -> float:
    """An error as the table prints it. Published errors have two decimals, so cells compare at
    that precision, and a reader can check the counts against the printed table."""
    return round(value, 2)


def at_or_below(by_action: dict, row: ReportedRow) -> tuple[int, int]:
    """(cells of ``row`` that the measured errors match or beat as printed, cells both have)."""
    pairs = [(shown(by_action[a][str(ms)]), shown(v)) for (a, ms), v in row.cells.items() if a in by_action]
    return sum(m <= v for m, v in pairs), len(pairs)


def table3(results: dict, missing: list[str], reported: ReportedTable, compare_with: list[str],
           subject: str = "S5") -> tuple[str, str]:
    """Markdown and CSV in the layout of ``reported``: its rows, then the measured ones, each
    with how many cells it has at or below each row named in ``compare_with``."""
    header = (["method", "source", "reference"] + [f"{a} {ms}" for a, ms in reported.columns]
              + [f"cells at or below {name}" for name in compare_with])
    rows = [[r.method, "reported", r.reference] + [f"{r.cells[c]:.2f}" for c in reported.columns]
            + [""] * len(compare_with) for r in reported.rows]
    for name, by_action in results.items():
        cells = []
        for a, ms in reported.columns:
            if a in by_action:
                cells.append(f"{by_action[a][str(ms)]:.2f}")
            else:
                cells.append(f"n/a: {subject} files missing" if a in missing else "n/a")
        counts = ["{} of {}".format(*at_or_below(by_action, reported.row(c))) for c in compare_with]
        rows.append([name, "measured", "this pipeline"] + cells + counts)
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([header] + rows)
    return table(header, rows), buffer.getvalue()


def common_actions(results: dict) -> list[str]:
    """The actions every method of ``results`` was evaluated on, sorted."""
    return sorted(set.intersection(*(set(by_action) for by_action in results.values())))


def action_average(by_action: dict, actions: list[str] | None = None) -> dict[str, float]:
    """One method's error per horizon (ms -> error) averaged over ``actions`` (default: all it has)."""
    actions = sorted(by_action) if actions is None else actions
    return {str(h): float(np.mean([by_action[a][str(h)] for a in actions])) for h in HORIZONS_MS}


def all_actions_table(results: dict) -> str:
    """Every evaluated action and horizon per method, then each method's average over the
    actions that every method has."""
    header = ["action", "method"] + [f"{h} ms" for h in HORIZONS_MS]
    actions = common_actions(results)
    rows = [[action, name] + [f"{by_action[action][str(h)]:.2f}" for h in HORIZONS_MS]
            for action in actions for name, by_action in results.items()]
    for name, by_action in results.items():
        means = action_average(by_action, actions)
        rows.append([f"average of {len(actions)} actions", name] + [f"{means[str(h)]:.3f}" for h in HORIZONS_MS])
    return table(header, rows)


def spread_text(mean: float, std: float, digits: int = 3) -> str:
    """``mean ± std``; the mean alone where the spread is undefined (NaN: a single run)."""
    return f"{mean:.{digits}f}" if math.isnan(std) else f"{mean:.{digits}f} ± {std:.{digits}f}"


def table3_spread(rows: dict[str, tuple[dict, dict, str]], reported: ReportedTable, missing: list[str],
                  subject: str = "S5") -> str:
    """Markdown in the layout of ``reported``: per row (label -> (mean, std, runs), mean and std
    {action: {ms: value}} over repeated runs such as training seeds, runs a description of them)
    each cell as mean ± sample std."""
    header = ["method", "runs"] + [f"{a} {ms}" for a, ms in reported.columns]
    body = []
    for name, (mean, std, runs) in rows.items():
        cells = [spread_text(mean[a][str(ms)], std[a][str(ms)]) if a in mean
                 else (f"n/a: {subject} files missing" if a in missing else "n/a") for a, ms in reported.columns]
        body.append([name, runs] + cells)
    return table(header, body)


def merged_legend(ax, axes) -> None:
    """One legend right of ``ax`` with the labelled lines of every panel of ``axes``, each label
    once (save the figure with bbox_inches="tight" to keep it)."""
    legend = {}
    for panel in axes:
        for handle, label in zip(*panel.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    ax.legend(list(legend.values()), list(legend), fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1))


def plot_error_vs_horizon(results: dict, reported: ReportedTable, path: str | Path, bands: dict | None = None,
                          average: bool = False, targets: dict | None = None) -> None:
    """Per action of the published table: the measured errors over all horizons, and the
    published rows dashed. With ``average``, a last panel of each method's average over the
    actions every method has. ``bands`` ({method: {panel: {ms: std}}}, a panel an action or
    AVERAGE) shades mean ± std; ``targets`` ({panel: {ms: value}}) marks target errors."""
    plt = pyplot()
    actions = [a for a in reported.actions if any(a in r for r in results.values())]
    shared = common_actions(results)
    panels = actions + ([AVERAGE] if average and shared else [])
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.5), sharey=True, squeeze=False)
    for ax, panel in zip(axes[0], panels):
        for name, by_action in results.items():
            values = action_average(by_action, shared) if panel == AVERAGE else by_action.get(panel)
            if values is None:
                continue
            mean = np.array([values[str(h)] for h in HORIZONS_MS])
            line, = ax.plot(HORIZONS_MS, mean, marker="o", label=name)
            spread = (bands or {}).get(name, {}).get(panel)
            if spread is not None and not any(math.isnan(spread[str(h)]) for h in HORIZONS_MS):
                std = np.array([spread[str(h)] for h in HORIZONS_MS])
                ax.fill_between(HORIZONS_MS, mean - std, mean + std, color=line.get_color(), alpha=0.2)
        horizons = [ms for a, ms in reported.columns if a == panel]
        for row in reported.rows if horizons else []:
            ax.plot(horizons, [row.cells[(panel, ms)] for ms in horizons], ls="--", marker="x", alpha=0.6,
                    label=f"{row.method} (reported)")
        target = (targets or {}).get(panel)
        if target:
            ax.plot([int(ms) for ms in target], list(target.values()), ls="none", marker="_", ms=14, mew=2,
                    color="black", label="target")
        ax.set_title(f"average of {len(shared)} actions" if panel == AVERAGE else panel)
        ax.set_xlabel("horizon (ms)")
    axes[0][0].set_ylabel("Euler angle error")
    merged_legend(axes[0][-1], axes.flat)
    fig.tight_layout()
    save_figure(fig, path, bbox_inches="tight")
