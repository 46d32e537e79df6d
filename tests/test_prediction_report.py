"""The prediction reports: published rows read from a CSV, measured rows beside them, counts of
cells at or below a published row, and the all-actions average."""

import csv
import io

import pytest

from motionrnn.errors import DataFormatError
from motionrnn.evaluation.prediction_report import all_actions_table, at_or_below, read_reported, table3

HEADER = "method,reference,walking_80,walking_400,discussion_80,discussion_400\n"


def write_table(tmp_path, text):
    path = tmp_path / "reported.csv"
    path.write_text(text)
    return path


@pytest.fixture
def reported(tmp_path):
    """Two published rows with numbers no code would type: they can only come from the file."""
    return read_reported(write_table(tmp_path, HEADER + "Paper,Someone 2031 (ref 7),0.123,0.456,0.777,1.234\n"
                                                "Rival,Other 2030 (ref 9),0.30,0.50,0.60,0.90\n"))


def measured(walking_80, walking_400):
    """A full set of horizons for walking; discussion not evaluated."""
    values = {"80": walking_80, "160": 0.0, "320": 0.0, "400": walking_400, "560": 0.0, "1000": 0.0}
    return {"walking": values}


def test_rows_come_from_the_csv_with_their_source_and_discussion_cells(reported):
    results = {"zero_velocity": measured(0.5, 0.6), "lstm": measured(0.1, 0.4)}
    md, csv_text = table3(results, ["discussion"], reported, ["Paper"])
    rows = list(csv.DictReader(io.StringIO(csv_text)))
    assert [r["method"] for r in rows] == ["Paper", "Rival", "zero_velocity", "lstm"]
    paper = rows[0]
    assert paper["source"] == "reported" and paper["reference"] == "Someone 2031 (ref 7)"
    assert [paper[c] for c in ("walking 80", "walking 400", "discussion 80", "discussion 400")] == \
        ["0.12", "0.46", "0.78", "1.23"]
    assert "| Paper | reported | Someone 2031 (ref 7) | 0.12 | 0.46 | 0.78 | 1.23 |" in md
    lstm = rows[3]
    assert lstm["source"] == "measured" and lstm["walking 80"] == "0.10"
    assert lstm["discussion 80"] == lstm["discussion 400"] == "n/a: S5 files missing"
    assert md.count("\n") == csv_text.count("\n") + 1  # the same rows, plus the separator line


def test_a_measured_action_neither_evaluated_nor_missing_is_plain_na(reported):
    md, _ = table3({"lstm": measured(0.1, 0.4)}, [], reported, [])
    assert "| n/a | n/a |" in md and "files missing" not in md


def test_cells_at_or_below_count_ties_at_the_printed_precision(reported):
    paper = reported.row("Paper")  # walking 0.123, 0.456 (printed 0.12, 0.46)
    assert at_or_below(measured(0.1249, 0.4649), paper) == (2, 2)  # printed 0.12, 0.46: ties
    assert at_or_below(measured(0.1251, 0.4649), paper) == (1, 2)  # printed 0.13
    assert at_or_below(measured(0.2, 0.9), paper) == (0, 2)
    _, csv_text = table3({"lstm": measured(0.1251, 0.45)}, ["discussion"], reported, ["Paper", "Rival"])
    lstm = list(csv.DictReader(io.StringIO(csv_text)))[-1]
    # Discussion is not measured, so only the two walking cells compare.
    assert lstm["cells at or below Paper"] == "1 of 2" and lstm["cells at or below Rival"] == "2 of 2"


@pytest.mark.parametrize("text, line, message", [
    ("name,reference,walking_80\nA,B,0.1\n", 1, "header"),
    ("method,reference,walking_90\nA,B,0.1\n", 1, "walking_90"),
    ("method,reference,walking_80\nA,B,0.1\nC,D\n", 3, "fields"),
    ("method,reference,walking_80\nA,B,x\n", 2, "not a number"),
    ("method,reference,walking_80\nA,B,nan\n", 2, "finite"),
    ("method,reference,walking_80\nA,B,0.1\nA,C,0.2\n", 3, "twice"),
])
def test_a_bad_reported_table_names_the_file_and_line(tmp_path, text, line, message):
    path = write_table(tmp_path, text)
    with pytest.raises(DataFormatError, match=message) as info:
        read_reported(path)
    assert str(info.value).startswith(f"{path}:{line}:")


def test_all_actions_table_ends_with_each_methods_average_over_the_common_actions():
    def errors(v):
        return {h: v for h in ("80", "160", "320", "400", "560", "1000")}

    results = {"zero_velocity": {"walking": errors(0.2), "eating": errors(0.4)},
               "lstm": {"walking": errors(0.1), "eating": errors(0.3)}}
    lines = all_actions_table(results).splitlines()
    assert lines[-2] == "| average of 2 actions | zero_velocity | " + " | ".join(["0.300"] * 6) + " |"
    assert lines[-1] == "| average of 2 actions | lstm | " + " | ".join(["0.200"] * 6) + " |"
