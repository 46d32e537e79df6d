"""Reports of the prediction results: the paper's Table 3 layout, with every published row read
from a CSV (labelled reported, with the source it cites) beside the measured rows, how many
cells each measured row has at or below chosen published rows, the all-actions table with its
average, and a figure."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.evaluation.h36m_protocol import HORIZONS_MS
from motionrnn.io.files import atomic_output

Cell = tuple[str, int]  # (action, horizon in ms)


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
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([header] + rows)
    return "\n".join(md) + "\n", buffer.getvalue()


def all_actions_table(results: dict) -> str:
    """Every evaluated action and horizon per method, then each method's average over the
    actions that every method has."""
    header = ["action", "method"] + [f"{h} ms" for h in HORIZONS_MS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    actions = sorted(set.intersection(*(set(by_action) for by_action in results.values())))
    for action in actions:
        for name, by_action in results.items():
            lines.append("| " + " | ".join([action, name] + [f"{by_action[action][str(h)]:.2f}" for h in HORIZONS_MS]) + " |")
    for name, by_action in results.items():
        means = [np.mean([by_action[a][str(h)] for a in actions]) for h in HORIZONS_MS]
        lines.append("| " + " | ".join([f"average of {len(actions)} actions", name] + [f"{m:.3f}" for m in means]) + " |")
    return "\n".join(lines) + "\n"


def plot_error_vs_horizon(results: dict, reported: ReportedTable, path: str | Path) -> None:
    """Per action of the published table: the measured errors over all horizons, and the
    published rows dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    actions = [a for a in reported.actions if any(a in r for r in results.values())]
    fig, axes = plt.subplots(1, len(actions), figsize=(4 * len(actions), 3.5), sharey=True, squeeze=False)
    for ax, action in zip(axes[0], actions):
        for name, by_action in results.items():
            if action in by_action:
                ax.plot(HORIZONS_MS, [by_action[action][str(h)] for h in HORIZONS_MS], marker="o", label=name)
        horizons = [ms for a, ms in reported.columns if a == action]
        for row in reported.rows:
            ax.plot(horizons, [row.cells[(action, ms)] for ms in horizons], ls="--", marker="x", alpha=0.6,
                    label=f"{row.method} (reported)")
        ax.set_title(action)
        ax.set_xlabel("horizon (ms)")
    axes[0][0].set_ylabel("Euler angle error")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
