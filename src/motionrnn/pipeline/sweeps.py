"""Experiment jobs: one configuration trained, evaluated and logged to MLflow as a run nested
under its sweep's parent run, and the Hydra callback that creates that parent. The Hydra app
(motionrnn.pipeline.experiment) only wires Hydra to these."""

from __future__ import annotations

import json
from dataclasses import replace
import logging
import os
from pathlib import Path

import numpy as np

from hydra.experimental.callback import Callback

from motionrnn.errors import ConfigError, UserError
from motionrnn.pipeline.ablation import REALISTIC, RESULT, SMOOTHER_METRICS
from motionrnn.pipeline.config import LAUNCHER_PID
from motionrnn.pipeline.settings import SMOOTHERS, MLflow, Settings, parse
from motionrnn.sections import parse_section
from motionrnn.pipeline.tracking import (PARENT_TAG, SWEEP_TAG, close_stale_runs, experiment_id, log_results, open_client,
                                process_tags, with_retries)

log = logging.getLogger(__name__)
PARENT_RUN_FILE = "mlflow_parent_run_id"  # in the sweep folder: how jobs, wherever they run, find their parent


def job_settings(settings: Settings, job_dir: Path) -> Settings:
    """``settings`` with the job's noisy views, models and reports in ``job_dir``; the resampled
    store and the splits stay the pipeline's, so every job of a sweep is tested on the same motions.
    A job trains one predictor (models/predictor), so that is the one its evaluation measures."""
    job_dir = Path(job_dir)
    paths = replace(settings.paths, noisy=str(job_dir / "data" / "noisy"), models=str(job_dir / "models"),
                    reports=str(job_dir / "reports"))
    return replace(settings, paths=paths, evaluation=replace(settings.evaluation, predictors=["predictor"]))


def prepare_data(settings: Settings, task: str) -> None:
    """The smoother's noisy views, drawn with the job's noise and seed; the predictor reads the
    pipeline's resampled store and splits as they are."""
    if task not in SMOOTHERS:
        return
    from motionrnn.data.noisy_splits import write_noisy_splits
    from motionrnn.io.store import load_store

    name, paths = settings.dataset.name, settings.paths
    motions, _ = load_store(Path(paths.resampled) / f"{name}.npz")
    split_file = Path(paths.splits) / f"{name}.json"
    if not split_file.is_file():
        raise UserError(f"{split_file}: no such split file (run `dvc repro synthesize_noise` first)")
    write_noisy_splits(motions, json.loads(split_file.read_text()), settings.noise, settings.seed,
                       Path(paths.noisy), name)


def headline_metrics(task: str, cell: str, metrics: dict[str, float]) -> dict[str, float]:
    """The learned model's test metrics under names without the cell type, so that runs of both
    cells compare: smoother l1, geodesic_deg, mpjpe_mm, accel_error and the view mean's l1 under
    the paper's noise, the same prefixed ``realistic_`` under the realistic noise, and the
    dead-view ratios ``dead_noise_ratio``, ``dead_missing_ratio`` (the model's L1 over view A's
    when view B is pure noise or missing); predictor euler_<ms>ms averaged over the actions."""
    if task in SMOOTHERS:
        name = cell if task == "smoother" else f"{cell}_online"  # as smoothing_report.learned_methods names it
        out = {}
        for form, prefix in (("test", ""), ("test_realistic", REALISTIC)):
            out.update({f"{RESULT}{prefix}{m}": metrics[f"{form}/{name}/{m}"] for m in SMOOTHER_METRICS})
            out[f"{RESULT}{prefix}view_mean_l1"] = metrics[f"{form}/view_mean/l1"]
        for case in ("noise", "missing"):
            out[f"{RESULT}dead_{case}_ratio"] = metrics[f"test_dead_view/{name}/view_b_{case}/ratio"]
        return out
    by_horizon: dict[str, list[float]] = {}
    for name, value in metrics.items():
        parts = name.split("/")  # test_euler/<method>/<action>/<ms>
        if parts[1] == cell:
            by_horizon.setdefault(parts[3], []).append(value)
    return {f"{RESULT}euler_{ms}ms": float(np.mean(v)) for ms, v in sorted(by_horizon.items(), key=lambda kv: int(kv[0]))}


def run_experiment(settings: Settings, job_dir: Path, overrides: list[str], parent_run_id: str | None = None) -> str:
    """Train, evaluate and log one job of ``settings.task`` into ``job_dir`` (``settings`` made by
    job_settings); returns its MLflow run id. The run is created first, so that a job
    failing at any point is recorded as FAILED (with the error as a tag) before the error
    propagates."""
    import torch

    from motionrnn.pipeline.evaluate_prediction import evaluate_predictor
    from motionrnn.pipeline.evaluate_smoothing import evaluate_smoother
    from motionrnn.pipeline.training import run_name, run_tags, train

    task = settings.task
    client = open_client(settings.mlflow.tracking_uri)
    exp = experiment_id(client, settings.mlflow.sweep_experiment, settings.mlflow)
    if parent_run_id is None:  # a sweep's parent has done this for its jobs
        close_stale_runs(client, exp)
    tags = {**run_tags(settings, task), SWEEP_TAG: settings.experiment.name, "role": "job",
            "cell": settings.model.cell, "overrides": " ".join(overrides), "job_dir": str(job_dir)}
    if parent_run_id:
        tags[PARENT_TAG] = parent_run_id
    name = " ".join([run_name(settings, task), *overrides])
    run_id = with_retries(lambda: client.create_run(exp, tags=tags, run_name=name)).info.run_id
    try:
        torch.set_num_threads(settings.trainer.threads)
        prepare_data(settings, task)
        reports = Path(settings.paths.reports)
        report = train(settings, task, Path(settings.paths.models) / task, reports / "train" / f"{task}.json",
                       run_id=run_id)
        out, metrics = (evaluate_smoother if task in SMOOTHERS else evaluate_predictor)(settings)
        # what the job cost beside what it measured: sweeps on a time budget differ in steps
        cost = {f"{RESULT}train_steps": report["steps"], f"{RESULT}train_minutes": report["total_wall_s"] / 60}
        log_results(client, run_id, {**metrics, **headline_metrics(task, settings.model.cell, metrics), **cost}, out)
    except BaseException as exc:
        _terminate(client, run_id, exc)
        raise
    with_retries(lambda: client.set_terminated(run_id, "FINISHED"))
    return run_id


def _terminate(client, run_id: str, exc: BaseException) -> None:
    error, status = f"{type(exc).__name__}: {exc}"[:5000], "FAILED" if isinstance(exc, Exception) else "KILLED"
    with_retries(lambda: client.set_tag(run_id, "error", error))
    with_retries(lambda: client.set_terminated(run_id, status))


def record_config_error(cfg: dict, overrides: list[str], parent_run_id: str | None, exc: ConfigError) -> None:
    """A sweep job whose configuration does not parse: a FAILED run under the parent, with the
    error, so that the sweep's counts and report show it."""
    mlflow = parse_section(MLflow, cfg.get("mlflow"), "mlflow")  # without it there is no store to record in
    client = open_client(mlflow.tracking_uri)
    exp = experiment_id(client, mlflow.sweep_experiment, mlflow)
    tags = {SWEEP_TAG: _text(cfg, "experiment", "name"), "role": "job", "overrides": " ".join(overrides),
            "task": _text(cfg, "task"), "cell": _text(cfg, "model", "cell"), **process_tags()}
    if parent_run_id:
        tags[PARENT_TAG] = parent_run_id
    run_id = with_retries(lambda: client.create_run(exp, tags=tags, run_name=" ".join(overrides))).info.run_id
    _terminate(client, run_id, exc)


def _text(cfg: dict, *keys: str) -> str:
    """A value of a configuration that did not parse, as a tag's text ('?' where it is absent)."""
    for key in keys:
        cfg = cfg.get(key) if isinstance(cfg, dict) else None
    return "?" if cfg is None else str(cfg)


def sweep_params(hydra_cfg) -> dict[str, str]:
    """What a sweep varies: its config's hydra.sweeper.params, then the command-line overrides."""
    params = {str(k): str(v) for k, v in (hydra_cfg.sweeper.get("params") or {}).items()}
    for override in hydra_cfg.overrides.task:
        key, _, value = str(override).partition("=")
        params[key.lstrip("+~")] = value
    return params


def _create_parent_run(config) -> str:
    from mlflow.entities import Param

    from motionrnn.pipeline.training import git_commit

    from omegaconf import OmegaConf

    mlflow = parse_section(MLflow, OmegaConf.to_container(config.mlflow, resolve=True), "mlflow")
    name = str(config.experiment.name)
    client = open_client(mlflow.tracking_uri)
    exp = experiment_id(client, mlflow.sweep_experiment, mlflow)
    close_stale_runs(client, exp)  # parents and jobs of a killed sweep
    params = sweep_params(config.hydra)
    run = with_retries(lambda: client.create_run(exp, run_name=f"sweep-{name}", tags={
        SWEEP_TAG: name, "role": "sweep", "git_commit": git_commit(), "sweep_dir": str(config.hydra.sweep.dir),
        "overrides": " ".join(str(o) for o in config.hydra.overrides.task), **process_tags()}))
    with_retries(lambda: client.log_batch(run.info.run_id, params=[Param(k, v[:6000]) for k, v in params.items()]))
    return run.info.run_id


def _close_parent_run(config, run_id: str) -> bool:
    """Count the parent's jobs by status on it; the sweep has failed (the parent FAILED) when no
    job finished, else it is FINISHED, with its failed jobs counted. Returns whether it failed."""
    client = open_client(str(config.mlflow.tracking_uri))
    jobs = with_retries(lambda: client.search_runs([client.get_run(run_id).info.experiment_id],
                                                   filter_string=f"tags.`{PARENT_TAG}` = '{run_id}'", max_results=10000))
    statuses = [j.info.status for j in jobs]
    for status in ("FINISHED", "FAILED"):
        with_retries(lambda: client.set_tag(run_id, f"jobs_{status.lower()}", str(statuses.count(status))))
    failed = "FINISHED" not in statuses
    with_retries(lambda: client.set_terminated(run_id, "FAILED" if failed else "FINISHED"))
    return failed


class ParentRunCallback(Callback):
    """Hydra callback (conf/experiment.yaml, hydra.callbacks): before a sweep's jobs start, one
    MLflow parent run recording the sweep's parameters and overrides; its id goes into the
    sweep folder for the jobs. Creating it first also creates a new SQLite store before any
    parallel job touches it. At the end, the parent counts its finished and failed jobs; a sweep
    where no job finished fails: its parent run FAILED, exit status 1."""

    def __init__(self):
        self.run_id: str | None = None

    def on_multirun_start(self, config, **kwargs) -> None:
        os.environ[LAUNCHER_PID] = str(os.getpid())  # before any worker starts: see config.register_resolvers
        self.run_id = _create_parent_run(config)
        sweep_dir = Path(str(config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        (sweep_dir / PARENT_RUN_FILE).write_text(self.run_id + "\n")
        log.info("sweep %s: MLflow parent run %s", config.experiment.name, self.run_id)

    def on_multirun_end(self, config, **kwargs) -> None:
        import sys

        os.environ.pop(LAUNCHER_PID, None)
        if self.run_id is not None and _close_parent_run(config, self.run_id):
            print(f"error: sweep {config.experiment.name}: no job finished (MLflow parent run {self.run_id} "
                  "is marked failed; each job's error is a tag on its run)", file=sys.stderr)
            sys.exit(1)


def run_hydra_job(cfg) -> str | None:
    """The Hydra app's task function: one job. In a sweep a failed job is logged and the sweep
    goes on; a single run stops with the error (a user error as one line, exit status 2)."""
    import sys

    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    from omegaconf import OmegaConf

    hydra_cfg = HydraConfig.get()
    sweeping = hydra_cfg.mode == RunMode.MULTIRUN
    parent = None
    if sweeping:
        parent_file = Path(hydra_cfg.sweep.dir) / PARENT_RUN_FILE
        parent = parent_file.read_text().strip() if parent_file.is_file() else None
    overrides = [str(o) for o in hydra_cfg.overrides.task]
    raw = OmegaConf.to_container(cfg, resolve=True)
    try:
        settings = job_settings(parse(raw), Path(hydra_cfg.runtime.output_dir))  # before any work
        if settings.task is None:
            raise ConfigError("task", "missing: predictor or smoother")
    except ConfigError as exc:
        if sweeping:
            log.error("job %s (%s) failed, the sweep goes on: %s", hydra_cfg.job.num, " ".join(overrides), exc)
            record_config_error(raw, overrides, parent, exc)
            return None
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    try:
        return run_experiment(settings, Path(hydra_cfg.runtime.output_dir), overrides, parent)
    except Exception as exc:
        if sweeping:
            log.error("job %s (%s) failed, the sweep goes on: %s", hydra_cfg.job.num, " ".join(overrides), exc)
            return None
        if isinstance(exc, UserError):
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        raise
