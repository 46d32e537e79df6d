"""dvc.yaml's code deps and the training fingerprint's code list, checked against the import
closure of the code they stand for (motionrnn.codedeps), so that a change to imported code
always reruns the stages that run it and never resumes old weights."""

import re
import typing

import pytest
import yaml

from motionrnn.codedeps import import_closure
from tests.conftest import ROOT

STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def covered(file: str, deps: list[str]) -> bool:
    return any(file == dep or file.startswith(dep.rstrip("/") + "/") for dep in deps)


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_stage_deps_cover_every_file_its_command_imports(stage):
    modules = re.findall(r"python -m (\S+)", STAGES[stage]["cmd"])
    assert modules, f"{stage}: no `python -m` module in its cmd"
    files = [f"src/motionrnn/{f.as_posix()}" for f in import_closure(*modules)]
    missing = [f for f in files if not covered(f, STAGES[stage]["deps"])]
    assert not missing, f"dvc.yaml stage {stage} lacks deps on code it imports: {missing}"


def test_import_closure_follows_imports_inside_functions_and_package_inits():
    files = {f.as_posix() for f in import_closure("motionrnn.stages.resample")}
    # The SLERP resampling uses, and the store it writes (imported inside functions).
    assert {"geometry/quaternion.py", "motion.py", "io/store.py", "io/__init__.py", "stages/__init__.py"} <= files
    assert "training.py" not in files


def test_training_fingerprint_covers_the_whole_import_closure_of_the_weight_code():
    from motionrnn.training import WEIGHT_MODULES, weight_code

    code = {f.as_posix() for f in weight_code()}
    assert code == {f.as_posix() for f in import_closure(*WEIGHT_MODULES)}
    # What the hand-kept list missed: the stores the datamodules read.
    assert {"io/views.py", "io/store.py", "data/noise.py", "models/smoother.py", "geometry/quaternion.py"} <= code
    assert "training.py" not in code and "tracking.py" not in code  # logging changes cost no retraining


def test_the_settings_choices_are_the_models_own():
    from motionrnn.models.losses import LOSSES
    from motionrnn.models.smoother import BASES, FUSIONS
    from motionrnn.settings import Smoother

    hints = typing.get_type_hints(Smoother)
    assert set(typing.get_args(hints["fusion"])) == set(FUSIONS)
    assert set(typing.get_args(hints["loss"])) == set(LOSSES)
    assert set(typing.get_args(hints["base"])) == set(BASES)
