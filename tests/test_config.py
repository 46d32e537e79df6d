import re
from pathlib import Path

import pytest
import yaml

from motionrnn.config import compose, dataset_configs, with_overrides
from motionrnn.errors import ConfigError
from tests.conftest import ROOT


def test_params_yaml_is_conf_composed():
    with open(ROOT / "params.yaml") as f:
        params = yaml.safe_load(f)
    assert params == compose(conf_dir=ROOT / "conf"), "params.yaml drifted from conf/: run `make params`"


def test_conf_has_no_hydra_interpolations():
    offenders = [p.name for p in Path(ROOT / "conf").rglob("*.yaml") if "${hydra:" in p.read_text()]
    assert not offenders, f"DVC's Hydra composition cannot resolve ${{hydra:...}} in {offenders}"


def test_overrides_compose_like_dvc_exp_run():
    cfg = compose(["dataset=cmu_bvh", "resample.fps=30"], conf_dir=ROOT / "conf")
    assert cfg["dataset"]["name"] == "cmu_bvh" and cfg["resample"]["fps"] == 30
    assert cfg["dataset"]["root"] == "data/raw/cmu/bvh"  # interpolations are resolved
    # cmu_bvh is now both the smoother's dataset and an extra: it is ingested once.
    assert [d["name"] for d in dataset_configs(cfg)] == ["h36m", "cmu_bvh", "cmu_asfamc"]


def test_with_overrides_changes_existing_keys_only():
    cfg = {"model": {"cell": "lstm", "hidden_size": 256}, "seed": 0}
    out = with_overrides(cfg, ["model.cell=gru", "seed=3", "model.hidden_size=128"])
    assert out == {"model": {"cell": "gru", "hidden_size": 128}, "seed": 3}
    assert cfg["model"]["cell"] == "lstm"  # the input is left as it was
    for bad, key in (["model.cel=gru"], "model.cel"), (["modle.cell=gru"], "modle"), (["model.cell"], "model.cell"):
        with pytest.raises(ConfigError, match=re.escape(key)):
            with_overrides(cfg, bad)


@pytest.mark.parametrize("profile, offline, online", [("cpu", 256, 128), ("paper", 1000, 1000), ("smoke", 16, 16)])
def test_each_profile_sizes_the_causal_smoother_for_its_use(profile, offline, online):
    from motionrnn.settings import parse

    settings = parse(compose([f"trainer={profile}"], conf_dir=ROOT / "conf"))
    sizes = [settings.smoother_for(task).hidden_size or settings.model.hidden_size
             for task in ("smoother", "smoother_online")]
    assert sizes == [offline, online]
