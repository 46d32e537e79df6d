"""The reports' rendering: Markdown tables and figures (motionrnn/markdown.py)."""

import subprocess
import sys

from motionrnn.markdown import pyplot, save_figure, table, table_lines


def test_table_shape():
    assert table(["a", "b"], [["1", "2"], ["3", ""]]) == "| a | b |\n|---|---|\n| 1 | 2 |\n| 3 |  |\n"
    assert table_lines(["a", "b"], [["1", "2"]]) == ["| a | b |", "|---|---|", "| 1 | 2 |"]


def test_a_table_without_rows_is_its_header():
    assert table(["only"], []) == "| only |\n|---|\n"


def test_cells_are_written_as_given():
    # Markdown in a cell (bold, code, a pipe) is the caller's: the reports' bytes stay as they were.
    assert table_lines(["x"], [["**a|b** `c`"]])[2] == "| **a|b** `c` |"


def test_save_figure_writes_a_png_and_leaves_nothing_else(tmp_path):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [1, 0])
    path = tmp_path / "sub" / "figure.png"
    assert save_figure(fig, path) == path
    assert path.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert [p.name for p in path.parent.iterdir()] == ["figure.png"]  # no temporary file left
    assert not plt.fignum_exists(fig.number)  # closed


def test_save_figure_closes_the_figure_and_leaves_no_file_when_writing_fails(tmp_path):
    plt = pyplot()
    fig = plt.figure(figsize=(1, 1))
    path = tmp_path / "figure.png"
    try:
        save_figure(fig, path, dpi="not a dpi")
    except (TypeError, ValueError):
        pass
    else:
        raise AssertionError("a bad dpi should fail")
    assert list(tmp_path.iterdir()) == []
    assert not plt.fignum_exists(fig.number)


def test_importing_it_imports_no_matplotlib():
    code = "import sys, motionrnn.markdown; print('matplotlib' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"
