"""A file's length unit told from its skeleton (motionrnn.units), in `motionrnn score` and in
the composer's `unit_mm: auto`."""

import json
import subprocess
import sys

import numpy as np
import pytest

from motionrnn.io.bvh import write_bvh
from motionrnn.motion import Motion, Skeleton
from motionrnn.units import file_unit, rest_extent


def person(height: float) -> Skeleton:
    """A stick figure ``height`` units tall at rest (feet to head), arms hanging."""
    return Skeleton(names=["hips", "spine", "head", "leg", "foot", "arm"], parents=[-1, 0, 1, 0, 3, 1],
                    offsets=np.array([[0, 0, 0], [0, 0.3, 0], [0, 0.2, 0], [0.1, -0.25, 0], [0, -0.25, 0],
                                      [0.2, 0, 0]]) * height)


@pytest.mark.parametrize("height, name, mm", [(1700.0, "millimetres", 1.0), (170.0, "centimetres", 10.0),
                                              (1.7, "metres", 1000.0), (67.0, "inches", 25.4),
                                              (30.0, "CMU units (inches / 0.45)", 25.4 / 0.45)])
def test_a_person_is_told_in_every_usual_unit(height, name, mm):
    unit = file_unit(person(height))
    assert unit.guessed and unit.name == name and unit.mm == pytest.approx(mm)
    assert rest_extent(person(height)) == pytest.approx(height)
    assert f"{height:.4g} units" in unit.describe()


def test_a_skeleton_that_looks_human_in_no_unit_is_taken_as_centimetres_and_said_so():
    for height in (5000.0, 0.01):
        unit = file_unit(person(height))
        assert not unit.guessed and unit.mm == 10.0 and "no usual unit" in unit.describe()
    flat = Skeleton(names=["root"], parents=[-1], offsets=np.zeros((1, 3)))
    assert rest_extent(flat) == 0.0 and not file_unit(flat).guessed


def _motion(skeleton: Skeleton, shift: float = 0.0) -> Motion:
    frames = 10
    rotations = np.tile([1.0, 0, 0, 0], (frames, skeleton.num_joints, 1))
    rotations[:, 1] = [np.cos(shift / 2), np.sin(shift / 2), 0, 0]
    return Motion("m", skeleton, rotations, np.zeros((frames, 3)), 30.0)


def test_score_tells_a_file_in_metres_in_millimetres_without_an_option(tmp_path):
    write_bvh(_motion(person(1.7)), tmp_path / "truth.bvh")
    write_bvh(_motion(person(1.7), shift=0.1), tmp_path / "estimate.bvh")
    run = [sys.executable, "-m", "motionrnn.cli", "score", str(tmp_path / "estimate.bvh"), str(tmp_path / "truth.bvh"),
           "--json"]
    told = subprocess.run(run, capture_output=True, text=True, check=True)
    said = subprocess.run(run + ["--unit-mm", "1000"], capture_output=True, text=True, check=True)
    assert "lengths taken as metres" in told.stderr and "--unit-mm" in told.stderr
    assert json.loads(told.stdout)["unit_mm"] == 1000.0
    assert json.loads(told.stdout)["mpjpe_mm"] == json.loads(said.stdout)["mpjpe_mm"] > 1.0  # millimetres, not 1/100
    assert said.stderr == ""  # given, nothing to say


def test_the_composer_writes_the_unit_an_own_folder_tells(tmp_path, monkeypatch):
    from motionrnn.pipeline.config import dump_params, load_params

    folder = tmp_path / "takes"
    folder.mkdir()
    (folder / "broken.bvh").write_text("HIERARCHY\n")  # unreadable: the next file tells
    for i in range(3):
        write_bvh(_motion(person(67.0)), folder / f"take{i}.bvh")
    dump_params(tmp_path / "params.yaml", ["setup=own_data", f"dataset.root={folder}"])
    params = load_params(tmp_path / "params.yaml")
    assert params["dataset"]["unit_mm"] == 25.4 and params["prediction_dataset"]["unit_mm"] == 25.4
    dump_params(tmp_path / "given.yaml", ["setup=own_data", f"dataset.root={folder}", "dataset.unit_mm=7"])
    assert load_params(tmp_path / "given.yaml")["dataset"]["unit_mm"] == 7
