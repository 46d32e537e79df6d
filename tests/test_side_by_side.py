"""Trainings side by side: the process runner and the stage that splits the threads."""

from __future__ import annotations

import sys
import time

import pytest

from motionrnn.errors import UserError
from motionrnn.pipeline.side_by_side import run_side_by_side
from motionrnn.pipeline.stages import train_side_by_side
from tests.conftest import ROOT

PY = sys.executable


def test_every_command_runs_at_once_and_its_lines_carry_its_name(capsys):
    started = time.perf_counter()
    run_side_by_side({"one": [PY, "-c", "import time; time.sleep(1); print('first')"],
                      "two": [PY, "-c", "import sys, time; time.sleep(1); print('second', file=sys.stderr)"]})
    assert time.perf_counter() - started < 1.9  # together, not one after the other
    err = capsys.readouterr().err
    assert "[one] first\n" in err and "[two] second\n" in err


def test_the_first_failure_stops_the_others_and_names_itself(capsys):
    started = time.perf_counter()
    with pytest.raises(UserError, match=r"broken failed with exit status 3 .*stopped: slow"):
        run_side_by_side({"slow": [PY, "-c", "import time; time.sleep(60)"],
                          "broken": [PY, "-c", "import sys; print('why'); sys.exit(3)"]})
    assert time.perf_counter() - started < 20
    assert "[broken] why" in capsys.readouterr().err


def test_jobs_share_the_threads_and_keep_their_own_overrides(monkeypatch):
    monkeypatch.chdir(ROOT)  # the project's params.yaml
    jobs = train_side_by_side.commands(["predictor", "predictor --name gru model.cell=gru trainer.threads=2"], 2)
    assert list(jobs) == ["predictor", "gru"]
    assert jobs["predictor"][2:] == ["motionrnn.pipeline.stages.train", "predictor", "--name", "predictor",
                                     "trainer.threads=1"]
    assert jobs["gru"][-2:] == ["model.cell=gru", "trainer.threads=2"]  # later: the job's own value wins
    assert train_side_by_side.commands(["predictor"], 2)["predictor"][-1] == "trainer.threads=2"


@pytest.mark.parametrize("jobs, message", [
    (["predictor", "predictor"], "two jobs train 'predictor'"),
    (["predictor trainer.max_stepz=3"], "trainer.max_stepz"),
])
def test_a_bad_job_stops_the_stage_before_anything_starts(monkeypatch, jobs, message):
    monkeypatch.chdir(ROOT)
    with pytest.raises(UserError, match=message):
        train_side_by_side.commands(jobs, 2)
