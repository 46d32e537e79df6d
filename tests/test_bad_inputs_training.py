"""Issue 14's training, configuration and sweep cases, kept as tests: nonsense config values are
one line naming the key, before any work; profiles' values arrive; unique job folders; failed
sweeps fail; corrupt checkpoints and killed runs do not wedge the next run; noise that scales
out; progress on the log; sweeps scale the configured noise."""

import json
import os
import re
import subprocess
import sys

import mlflow
import numpy as np
import pytest
import torch
import yaml

from motionrnn.pipeline.config import compose
from motionrnn.errors import ConfigError
from motionrnn.pipeline.settings import parse
from tests.conftest import ROOT

CONF = ROOT / "conf"


def smoke(*overrides):
    return compose(["trainer=smoke", *overrides], conf_dir=CONF)


def experiment(cwd, *args, timeout=300):
    return subprocess.run([sys.executable, "-m", "motionrnn.pipeline.experiment", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin",
                                                           "OMP_NUM_THREADS": "1"})


# 3. Nonsense values: one line naming the key, exit 2, before any work.

@pytest.mark.parametrize("override, key", [("optim.lr=abc", "optim.lr"), ("trainer.threads=0", "trainer.threads"),
                                           ("seed=abc", "seed"), ("trainer.max_steps=1.5", "trainer.max_steps")])
def test_the_train_stage_rejects_a_nonsense_value_by_its_key_before_any_work(tmp_path, monkeypatch, capsys,
                                                                               override, key):
    from motionrnn.pipeline.stages import train

    params = compose([override], conf_dir=CONF)
    params["paths"] = {k: str(tmp_path / v) for k, v in params["paths"].items()}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["train", "predictor"])
    with pytest.raises(SystemExit) as exited:
        train.run_stage(train.main)
    err = capsys.readouterr().err.strip()
    assert exited.value.code == 2 and len(err.splitlines()) == 1 and f"config key '{key}'" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml"]  # no models, reports, MLflow store


def test_the_experiment_app_rejects_a_nonsense_value_before_any_run(tmp_path):
    done = experiment(tmp_path, "optim.lr=abc", f"mlflow.tracking_uri=sqlite:///{tmp_path / 'm.db'}")
    assert done.returncode == 2 and "config key 'optim.lr'" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "m.db").exists()


# 4. Silent config mistakes.

def test_an_unknown_key_is_rejected_with_the_likely_one():
    with pytest.raises(ConfigError, match=r"'trainer.max_step': unknown key \(did you mean max_steps\?\)"):
        parse(smoke("+trainer.max_step=5"))
    with pytest.raises(ConfigError, match="'smoother.fusoin'"):
        parse(smoke("+smoother.fusoin=mean"))


@pytest.mark.parametrize("key", ["predictor.mirror", "smoother.augment.mirror"])
def test_a_probability_above_one_is_rejected(key):
    with pytest.raises(ConfigError, match=rf"'{re.escape(key)}': must be at most 1, got 1.5"):
        parse(smoke(f"{key}=1.5"))
    with pytest.raises(ConfigError, match=rf"'{re.escape(key)}': must be at least 0"):
        parse(smoke(f"{key}=-0.1"))


def _leaves(node, prefix=""):
    for key, value in node.items():
        if isinstance(value, dict):
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


@pytest.mark.parametrize("profile", sorted(p.stem for p in (CONF / "trainer").glob("*.yaml") if p.stem != "base"))
def test_every_value_a_trainer_profile_sets_arrives(profile):
    own = yaml.safe_load((CONF / "trainer" / f"{profile}.yaml").read_text())
    own.pop("defaults", None)
    settings = parse(compose([f"trainer={profile}"], conf_dir=CONF))
    for dotted, value in _leaves(own):
        found = settings
        for key in dotted.split("."):  # sections are dataclasses; some hold mappings (smoother.online)
            found = found[key] if isinstance(found, dict) else getattr(found, key)
        assert found == value, f"{profile}: {dotted}"
    # and what it leaves out comes from the base profile
    base = yaml.safe_load((CONF / "trainer" / "base.yaml").read_text())
    assert settings.trainer.num_workers == own["trainer"].get("num_workers", base["trainer"]["num_workers"])


def test_smoke_trains_with_its_own_batch_size():
    assert parse(smoke()).optim.batch_size == 8 and parse(compose([], conf_dir=CONF)).optim.batch_size == 64


# 5. Two single runs started at once get their own job folders.

def test_two_single_runs_started_at_once_get_their_own_job_folders(tmp_path):
    # task=nope stops each run with a config error right after Hydra made its job folder.
    args = [sys.executable, "-m", "motionrnn.pipeline.experiment", "task=nope", f"mlflow.tracking_uri=sqlite:///{tmp_path / 'm.db'}"]
    env = {"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"}
    runs = [subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    for run in runs:
        run.communicate(timeout=300)
        assert run.returncode == 2
    assert len(list((tmp_path / "outputs" / "adhoc").iterdir())) == 2


# 6. A sweep where every job fails fails.

@pytest.mark.slow
def test_a_sweep_where_every_job_fails_exits_non_zero_and_its_parent_run_failed(tmp_path):
    uri = f"sqlite:///{tmp_path / 'm.db'}"
    done = experiment(tmp_path, "-m", "experiment.name=allbad", "optim.lr=-1,abc", f"mlflow.tracking_uri={uri}",
                      f"mlflow.artifact_location={tmp_path / 'art'}", f"hydra.sweep.dir={tmp_path / 'multirun'}")
    assert done.returncode != 0 and "no job finished" in done.stderr
    from motionrnn.pipeline.tracking import sweep_runs

    parent, jobs = sweep_runs(mlflow.MlflowClient(tracking_uri=uri), "ablation", "allbad")
    assert parent.info.status == "FAILED" and parent.data.tags["jobs_failed"] == "2"
    assert sorted(j.info.status for j in jobs) == ["FAILED", "FAILED"]
    assert all("optim.lr" in j.data.tags["error"] for j in jobs)


# 7. Corrupt state and killed runs.

def _checkpoint(path, step):
    torch.save({"state_dict": {}, "global_step": step}, path)


def test_a_corrupt_last_checkpoint_falls_back_to_best_then_to_a_fresh_start(tmp_path, caplog):
    from motionrnn.pipeline.training import _resume_checkpoint

    out = tmp_path / "models"
    out.mkdir()
    (out / "fingerprint.txt").write_text("abc\n")
    (out / "last.ckpt").write_bytes(os.urandom(200))
    _checkpoint(out / "best.ckpt", 3)
    assert _resume_checkpoint(out, "abc") == str(out / "best.ckpt")
    assert "last.ckpt" in caplog.text and "trying best.ckpt" in caplog.text
    (out / "best.ckpt").write_text("not a checkpoint\n")
    assert _resume_checkpoint(out, "abc") is None
    assert "starting afresh" in caplog.text
    assert sorted(p.name for p in out.iterdir()) == ["fingerprint.txt"]


@pytest.mark.slow
def test_runs_left_running_by_a_killed_process_are_closed_as_killed(tmp_path):
    from motionrnn.pipeline.settings import MLflow
    from motionrnn.pipeline.tracking import close_stale_runs, experiment_id, open_client, process_tags

    uri = f"sqlite:///{tmp_path / 'm.db'}"
    client = open_client(uri)
    exp = experiment_id(client, "predictor", MLflow(tracking_uri=uri, artifact_location=str(tmp_path / "a"),
                                                    sweep_experiment="ablation"))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    killed = client.create_run(exp, tags={**process_tags(), "pid": str(dead.pid)}).info.run_id
    live = client.create_run(exp, tags=process_tags()).info.run_id  # this process: still running
    other_host = client.create_run(exp, tags={"host": "elsewhere", "pid": str(dead.pid)}).info.run_id
    assert close_stale_runs(client, exp) == [killed]
    assert client.get_run(killed).info.status == "KILLED" and "ended without closing" in client.get_run(killed).data.tags["error"]
    assert client.get_run(live).info.status == client.get_run(other_host).info.status == "RUNNING"
    # The experiment opens in MLflow 3's model-training view.
    assert client.get_experiment(exp).tags["mlflow.experimentKind"] == "custom_model_development"


@pytest.mark.slow
def test_a_resumed_run_counts_only_its_own_steps_names_its_run_and_logs_progress(smoke_pipeline, caplog):
    import logging

    from motionrnn.pipeline.training import train

    root, cfg = smoke_pipeline
    cfg = json.loads(json.dumps(cfg))
    cfg["trainer"]["progress_every_s"] = 0  # a progress line at every step
    settings = parse(cfg)
    out = root / "models" / "counted"
    with caplog.at_level(logging.INFO, logger="motionrnn.pipeline.training"):
        first = train(settings, "predictor", out)
    assert first["attempt_steps"] == first["steps"] == 6 and first["frames_per_s"] > 0
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("step ")]
    assert lines and "/6" in lines[-1] and "train_loss" in lines[-1] and "elapsed" in lines[-1] and "left ~" in lines[-1]
    # The same run again resumes at its end: no step of this attempt, no throughput.
    again = train(settings, "predictor", out)
    assert again["steps"] == 6 and again["attempt_steps"] == 0 and again["frames_per_s"] == 0
    run = mlflow.MlflowClient(tracking_uri=cfg["mlflow"]["tracking_uri"]).get_run(again["mlflow_run_id"])
    assert re.fullmatch(r"predictor-smoke-lstm-h36m-\d{4}-\d{4}", run.info.run_name) and run.data.tags["pid"] == str(os.getpid())


# 9. Noise that scales out: distinct per draw, whichever rank and worker serves it.

def test_two_ranks_with_two_workers_each_serve_every_draw_once_with_distinct_noise(rng):
    from lightning_fabric.utilities.distributed import DistributedSamplerWrapper
    from torch.utils.data import DataLoader

    from motionrnn.data.datamodules import RandomWindows
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import synthesize_set
    from motionrnn.data.windows import SmoothingWindows
    from tests.conftest import random_quaternions

    clean = [random_quaternions(rng, (70, 2)), random_quaternions(rng, (65, 2))]
    windows = SmoothingWindows(synthesize_set(["a", "b"], clean, NoiseConfig(), seed=0), length=60,
                               mix=[(1.0, NoiseConfig())], seed=0)
    served = {}
    for rank in range(2):  # each rank's process holds its own sampler, seeded alike
        sampler = DistributedSamplerWrapper(RandomWindows(len(windows), 16, seed=0), num_replicas=2, rank=rank,
                                            shuffle=False)
        loader = DataLoader(_Keyed(windows), batch_size=2, sampler=sampler, num_workers=2)
        for epoch in range(2):
            sampler.set_epoch(epoch)
            for batch in loader:
                for draw, view in zip(batch["draw"].tolist(), batch["view_a"]):
                    assert draw not in served, f"draw {draw} served twice"
                    served[draw] = view
    assert sorted(served) == list(range(32))  # both epochs' draws, all of them, once
    noise = [v.flatten() for v in served.values()]
    assert all(not torch.equal(a, b) for i, a in enumerate(noise) for b in noise[i + 1:])


class _Keyed(torch.utils.data.Dataset):
    """The windows, with the draw number each item was served for."""

    def __init__(self, windows):
        self.windows = windows

    def __len__(self):
        return len(self.windows)

    def __getitem__(self, key):
        return {**self.windows[key], "draw": key[0]}


# 11. Sweeps scale the configured noise.

def test_the_noise_levels_sweep_scales_the_configured_noise():
    base = parse(compose(["noise=webcam", "noise.imprecision_mean=0.01"], conf_dir=CONF)).noise
    cfg = compose(["+sweep=noise_levels", "noise=webcam", "noise.imprecision_mean=0.01", "noise_level=2"],
                  conf_dir=CONF, config_name="experiment")
    noise = parse(cfg).noise
    assert noise.imprecision_mean == pytest.approx(0.02) and noise.p == pytest.approx(2 * base.p)
    assert noise.bias_std == pytest.approx(2 * base.bias_std)
    assert noise.burst_mean_length == base.burst_mean_length == 5.0  # webcam's, unscaled
