"""How the reports are rendered, in one place: Markdown tables (``| a | b |`` rows under a
``|---|---|`` separator) and PNG figures (matplotlib's Agg backend, written atomically, the
figure closed). Nothing heavy is imported here: matplotlib only when a figure is drawn."""

from __future__ import annotations

from pathlib import Path

from motionrnn.io.files import atomic_output


def table_lines(header: list[str], rows: list[list[str]]) -> list[str]:
    """A Markdown table as lines: the header row, the separator, one line per row. Cells are
    written as given (Markdown in them, e.g. **bold** or `code`, is kept; nothing is escaped)."""
    return [_row(header), "|" + "---|" * len(header), *map(_row, rows)]


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table as text: table_lines joined by newlines, ending in a newline."""
    return "\n".join(table_lines(header, rows)) + "\n"


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only: no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path, dpi: float | str = 100, bbox_inches: str | None = None) -> Path:
    """Write ``fig`` to ``path`` (through atomic_output: never a half-written file) in the
    format of its suffix (PNG without one), then close it, also when writing fails. ``dpi`` and
    ``bbox_inches`` go to savefig ("figure": the figure's own dpi; "tight": crop to the drawn
    artists, legends outside the axes included). Returns the path."""
    import matplotlib.pyplot as plt  # the figure's own backend: not switched here

    path = Path(path)
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix[1:].lower() or "png", bbox_inches=bbox_inches)
    finally:
        plt.close(fig)
    return path
