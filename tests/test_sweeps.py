"""The experiment app's sweeps on tiny fixture data: nested MLflow runs, parallel joblib jobs on
one SQLite store, failing jobs recorded as failed, and the ablation report read back (a job of the
causal smoother: tests/test_mlflow_server.py)."""

import subprocess
import sys

import mlflow
import pytest
import yaml

from motionrnn.pipeline.tracking import PARENT_TAG, open_client, sweep_runs
from tests.conftest import ROOT


def fixture_overrides(root, cfg, tracking_uri=None):
    """Point the experiment app (which composes conf/) at the fixture's stores."""
    paths = cfg["paths"]
    return ["trainer=smoke", f"dataset.name={cfg['dataset']['name']}", f"paths.resampled={paths['resampled']}",
            f"paths.splits={paths['splits']}", f"mlflow.tracking_uri={tracking_uri or cfg['mlflow']['tracking_uri']}",
            f"mlflow.artifact_location={root / 'mlartifacts'}"]


def experiment(root, *args, timeout=600):
    return subprocess.run([sys.executable, "-m", "motionrnn.pipeline.experiment", *args], cwd=root, capture_output=True,
                          text=True, timeout=timeout, env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin",
                                                           "OMP_NUM_THREADS": "1"})


@pytest.mark.slow
def test_parallel_jobs_on_a_new_sqlite_store_one_parent_failed_jobs_recorded_and_the_report(smoke_pipeline):
    """One sweep of four jobs, two at a time (joblib), of which two fail their configuration."""
    root, cfg = smoke_pipeline
    uri = f"sqlite:///{root / 'joblib.db'}"
    # The default sweep folder (multirun/par/<time>-<pid>): the workers must resolve it as the launcher did.
    done = experiment(root, "-m", "hydra/launcher=parallel", "hydra.launcher.n_jobs=2", "experiment.name=par",
                      "model.cell=lstm,gru", "noise.p=0.02,1.5", *fixture_overrides(root, cfg, uri))
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Joblib.Parallel(n_jobs=2" in done.stdout + done.stderr
    client = mlflow.MlflowClient(tracking_uri=uri)
    parent, jobs = sweep_runs(client, "ablation", "par")
    assert parent is not None and parent.info.status == "FINISHED"  # some jobs finished
    assert parent.data.params["model.cell"] == "lstm,gru"
    assert parent.data.tags["jobs_finished"] == "2" and parent.data.tags["jobs_failed"] == "2"
    assert all(job.data.tags[PARENT_TAG] == parent.info.run_id for job in jobs)
    failed = [j for j in jobs if j.info.status == "FAILED"]
    assert sorted(j.data.tags["cell"] for j in failed) == ["gru", "lstm"]
    assert all("noise.p" in j.data.tags["error"] and "noise.p=1.5" in j.data.tags["overrides"] for j in failed)
    finished = [j for j in jobs if j.info.status == "FINISHED"]
    assert sorted(j.data.tags["cell"] for j in finished) == ["gru", "lstm"]
    for job in finished:
        assert job.data.params["model.cell"] == job.data.tags["cell"]  # the training's params, in the job's run
        assert job.data.metrics["result/l1"] > 0 and f"test/{job.data.tags['cell']}/l1" in job.data.metrics
        assert "val_loss" in job.data.metrics
        assert "smoothing" in [a.path for a in client.list_artifacts(job.info.run_id)]
    # One sweep folder, where each job drew its own views into its own folder.
    (sweep_dir,) = (root / "multirun" / "par").iterdir()
    assert (sweep_dir / "0" / "data" / "noisy" / "test.npz").is_file() and (sweep_dir / "2").is_dir()

    params = dict(cfg, paths=dict(cfg["paths"], reports=str(root / "reports")),
                  mlflow=dict(cfg["mlflow"], tracking_uri=uri, sweep_experiment="ablation"))
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    report = subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.ablation", "--sweep", "par"], cwd=root,
                            capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    text = (root / "reports" / "ablation" / "par.md").read_text()
    assert [line.split(" | ")[1] for line in text.splitlines() if line.startswith("| smoother | ")] == ["lstm", "gru"]
    assert "## Jobs that did not finish (2)" in text and parent.info.run_id in text
    assert (root / "reports" / "ablation" / "par.png").read_bytes()[:4] == b"\x89PNG"
    missing = subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.ablation", "--sweep", "nope"], cwd=root,
                             capture_output=True, text=True)
    assert missing.returncode == 2 and "no sweep 'nope'" in missing.stderr and "Traceback" not in missing.stderr


def test_a_single_run_with_a_bad_task_is_one_line_exit_2_before_any_run(smoke_pipeline):
    root, cfg = smoke_pipeline
    done = experiment(root, "task=smoothr", "experiment.name=bad", f"hydra.run.dir={root / 'outputs' / 'bad'}",
                      *fixture_overrides(root, cfg))
    assert done.returncode == 2 and "config key 'task'" in done.stderr and "Traceback" not in done.stderr
    client = mlflow.MlflowClient(tracking_uri=cfg["mlflow"]["tracking_uri"])
    exp = client.get_experiment_by_name("ablation")
    assert exp is None or not client.search_runs([exp.experiment_id], filter_string="tags.sweep = 'bad'")


def _open_and_record(uri, name):
    client = open_client(uri)
    exp = client.get_experiment_by_name("race") or client.get_experiment(client.create_experiment("race"))
    return client.create_run(exp.experiment_id, run_name=name).info.run_id


@pytest.mark.slow
def test_parallel_processes_creating_a_new_sqlite_store_do_not_collide(tmp_path):
    from joblib import Parallel, delayed

    uri = f"sqlite:///{tmp_path / 'race.db'}"
    ids = Parallel(n_jobs=2)(delayed(_open_and_record)(uri, f"r{i}") for i in range(2))
    client = mlflow.MlflowClient(tracking_uri=uri)
    found = client.search_runs([client.get_experiment_by_name("race").experiment_id])
    assert len(set(ids)) == 2 and sorted(r.info.run_id for r in found) == sorted(ids)


def test_smoother_headline_metrics_cover_both_noise_forms_and_the_dead_view_ratios():
    from motionrnn.pipeline.sweeps import headline_metrics

    metrics = {}
    for form, scale in (("test", 1.0), ("test_realistic", 2.0)):
        for method in ("gru", "view_mean"):
            metrics.update({f"{form}/{method}/{m}": scale * (method == "gru") + i
                            for i, m in enumerate(("l1", "geodesic_deg", "mpjpe_mm", "accel_error"))})
    for case, ratio in (("noise", 1.3), ("missing", 1.05)):
        metrics[f"test_dead_view/gru/view_b_{case}/ratio"] = ratio
    out = headline_metrics("smoother", "gru", metrics)
    assert out["result/l1"] == 1.0 and out["result/realistic_l1"] == 2.0 and out["result/realistic_accel_error"] == 5.0
    assert out["result/view_mean_l1"] == out["result/realistic_view_mean_l1"] == 0.0
    assert out["result/dead_noise_ratio"] == 1.3 and out["result/dead_missing_ratio"] == 1.05
    online = {k.replace("/gru/", "/gru_online/"): v for k, v in metrics.items()}
    assert headline_metrics("smoother_online", "gru", online) == out  # the causal model's names


@pytest.mark.slow
def test_the_smoother_design_sweep_reports_its_variants_in_the_sweeps_order(smoke_pipeline):
    root, cfg = smoke_pipeline
    uri = f"sqlite:///{root / 'design.db'}"
    done = experiment(root, "-m", "+sweep=smoother_design", "smoother_variant=residual,paper_form",
                      f"hydra.sweep.dir={root / 'multirun' / 'design'}", *fixture_overrides(root, cfg, uri))
    assert done.returncode == 0, done.stderr[-3000:]
    client = mlflow.MlflowClient(tracking_uri=uri)
    parent, jobs = sweep_runs(client, "ablation", "smoother_design")
    assert parent.data.tags["jobs_finished"] == "2"
    for job in jobs:
        assert {"result/realistic_l1", "result/dead_missing_ratio"} <= set(job.data.metrics)

    params = dict(cfg, paths=dict(cfg["paths"], reports=str(root / "reports")),
                  mlflow=dict(cfg["mlflow"], tracking_uri=uri, sweep_experiment="ablation"))
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    report = subprocess.run([sys.executable, "-m", "motionrnn.pipeline.stages.ablation", "--sweep", "smoother_design"],
                            cwd=root, capture_output=True, text=True)
    assert report.returncode == 0, report.stderr
    lines = (root / "reports" / "ablation" / "smoother_design.md").read_text().splitlines()
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines if line.startswith("| ")]
    header, rows = cells[0], [r for r in cells if r[0] == "smoother"]
    assert [r[1] for r in rows] == ["residual", "paper_form"]  # as swept, not alphabetical
    assert {"l1", "realistic_l1", "dead_noise_ratio", "dead_missing_ratio"} <= set(header)
    assert all(len(r) == len(header) and all(r) for r in rows)  # every cell measured


def test_a_job_keeps_its_files_in_its_folder_and_evaluates_the_predictor_it_trains(tmp_path):
    from motionrnn.pipeline.config import compose
    from motionrnn.pipeline.settings import parse
    from motionrnn.pipeline.sweeps import job_settings

    settings = parse(compose(["evaluation.predictors=[predictor,predictor_gru]"], conf_dir=ROOT / "conf"))
    job = job_settings(settings, tmp_path / "3")
    assert job.paths.models == str(tmp_path / "3" / "models") and job.paths.resampled == settings.paths.resampled
    assert job.evaluation.predictors == ["predictor"]
    assert settings.evaluation.predictors == ["predictor", "predictor_gru"]  # the input is left as it was
