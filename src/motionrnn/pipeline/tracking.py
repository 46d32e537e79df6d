"""MLflow: open a store safely from parallel processes, attach evaluation results to a run, and
read a sweep's runs back."""

from __future__ import annotations

import fcntl
import json
import logging
import os
import socket
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, TypeVar

from motionrnn.pipeline.settings import MLflow, Settings

log = logging.getLogger(__name__)
T = TypeVar("T")
SWEEP_TAG = "sweep"          # the sweep's name, on its parent run and on every job run
PARENT_TAG = "mlflow.parentRunId"  # MLflow's own tag: the UI nests a run under this parent
# MLflow 3's experiment type: its UI opens an untyped experiment on the GenAI overview, a typed
# one on the model-training view (runs, metrics, charts).
KIND_TAG, KIND = "mlflow.experimentKind", "custom_model_development"
DESCRIPTION_TAG = "mlflow.note.content"  # the experiment's description in the UI
# What each experiment holds, for the reader of `mlflow ui` (experiments not listed get none).
DESCRIPTIONS = {
    "predictor": "Training runs of the motion predictor (Human3.6M, Martinez et al. protocol on S5); one run per "
                 "training, its evaluation logged onto it.",
    "smoother": "Training runs of the offline two-view smoother (`motionrnn smooth --learned`), with their evaluation.",
    "smoother_online": "Training runs of the causal smoother (live use, `motionrnn smooth --learned --online`).",
    "ablation": "Hydra sweeps of the experiment app: one parent run per sweep, its jobs nested under it "
                "(reports/ablation/<sweep>.md).",
}
HOST_TAG, PID_TAG = "host", "pid"  # the process behind a run, to tell a killed run from a live one


def flat_metrics(results: dict, prefix: str) -> dict[str, float]:
    """{'a': {'b': 1.0}} -> {'prefix/a/b': 1.0}, numbers only."""
    out = {}
    for key, value in results.items():
        name = f"{prefix}/{key}"
        if isinstance(value, dict):
            out.update(flat_metrics(value, name))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[name] = float(value)
    return out


def sqlite_path(tracking_uri: str) -> Path | None:
    """The database file of a `sqlite:///path` URI, else None."""
    prefix = "sqlite:///"
    return Path(tracking_uri[len(prefix):]) if tracking_uri.startswith(prefix) else None


@contextmanager
def _exclusive(lock_path: Path):
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with open(lock_path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def with_retries(call: Callable[[], T], attempts: int = 8, first_wait_s: float = 0.2) -> T:
    """``call()``, retried with growing waits while SQLite reports its database locked (parallel
    jobs writing to one file)."""
    from mlflow.exceptions import MlflowException
    from sqlalchemy.exc import OperationalError

    for attempt in range(attempts - 1):
        try:
            return call()
        except (OperationalError, MlflowException) as exc:
            if "locked" not in str(exc):
                raise
            time.sleep(first_wait_s * 2 ** attempt)
    return call()


def open_client(tracking_uri: str):
    """An MlflowClient whose store exists. MLflow creates a new SQLite database's tables on first
    use; two processes doing so at once collide, so the first use happens under a file lock (the
    store is then cached for the process, and the MLFlowLogger of training reuses it)."""
    from mlflow import MlflowClient

    db = sqlite_path(tracking_uri)
    if db is None:
        return MlflowClient(tracking_uri=tracking_uri)
    with _exclusive(db.with_name(db.name + ".lock")):  # the client may open the store at once
        client = MlflowClient(tracking_uri=tracking_uri)
        with_retries(lambda: client.search_experiments(max_results=1))
    return client


def artifact_location(mlflow: MLflow) -> str | None:
    """Where a new experiment keeps its artifacts: mlflow.artifact_location for a local store; a
    tracking server chooses itself (its --artifacts-destination), so None."""
    if mlflow.tracking_uri.startswith(("http://", "https://")):
        return None
    return Path(mlflow.artifact_location).resolve().as_uri()


def experiment_id(client, name: str, mlflow: MLflow) -> str:
    """The id of MLflow experiment ``name``, created if new (see artifact_location), typed as
    model training for the UI and described (DESCRIPTIONS)."""
    from mlflow.exceptions import MlflowException

    tags = {KIND_TAG: KIND, **({DESCRIPTION_TAG: DESCRIPTIONS[name]} if name in DESCRIPTIONS else {})}
    found = with_retries(lambda: client.get_experiment_by_name(name))
    if found is None:
        try:
            return with_retries(lambda: client.create_experiment(name, artifact_location(mlflow), tags=tags))
        except MlflowException:  # another job created it a moment ago
            found = client.get_experiment_by_name(name)
    for key, value in tags.items():  # experiments made before they were typed and described
        if key not in found.tags:
            with_retries(lambda: client.set_experiment_tag(found.experiment_id, key, value))
    return found.experiment_id


def process_tags() -> dict[str, str]:
    return {HOST_TAG: socket.gethostname(), PID_TAG: str(os.getpid())}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def close_stale_runs(client, experiment: str) -> list[str]:
    """Mark KILLED the RUNNING runs of ``experiment`` that a process of this host started and that
    process is gone (killed before it could close them); returns their ids."""
    host = socket.gethostname()
    running = with_retries(lambda: client.search_runs(
        [experiment], filter_string=f"attributes.status = 'RUNNING' and tags.{HOST_TAG} = '{host}'",
        max_results=10000))
    closed = []
    for run in running:
        pid = run.data.tags.get(PID_TAG, "")
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            with_retries(lambda: client.set_tag(run.info.run_id, "error", f"process {pid} on {host} ended without closing the run"))
            with_retries(lambda: client.set_terminated(run.info.run_id, "KILLED"))
            closed.append(run.info.run_id)
    if closed:
        log.warning("closed %d run(s) left RUNNING by killed processes as KILLED: %s", len(closed), ", ".join(closed))
    return closed


def log_results(client, run_id: str, metrics: dict[str, float], artifacts: Path | None = None) -> None:
    """Metrics and, when given, a folder of files (under its own name) on an existing run."""
    from mlflow.entities import Metric

    stamp = int(time.time() * 1000)
    batch = [Metric(name, value, stamp, 0) for name, value in metrics.items()]
    for start in range(0, len(batch), 1000):  # MLflow's limit per batch
        with_retries(lambda: client.log_batch(run_id, metrics=batch[start:start + 1000]))
    if artifacts is not None:
        client.log_artifacts(run_id, str(artifacts), artifact_path=artifacts.name)


def log_evaluation(settings: Settings, task: str, metrics: dict[str, float], artifacts: Path) -> None:
    """Log metrics and a folder of files to the run recorded in reports/train/<task>.json.
    A missing run (a model trained elsewhere) is reported, not fatal."""
    from mlflow.exceptions import MlflowException

    report = Path(settings.paths.reports) / "train" / f"{task}.json"
    try:
        run_id = json.loads(report.read_text())["mlflow_run_id"]
        log_results(open_client(settings.mlflow.tracking_uri), run_id, metrics, artifacts)
    except (OSError, KeyError, ValueError, MlflowException) as exc:
        log.warning("evaluation not logged to MLflow (%s): %s", report, exc)


def sweep_runs(client, experiment: str, sweep: str):
    """The newest parent run of sweep ``sweep`` in MLflow experiment ``experiment`` and its job
    runs, oldest first; (None, []) when there is none."""
    found = client.get_experiment_by_name(experiment)
    if found is None:
        return None, []
    ids = [found.experiment_id]
    parents = client.search_runs(ids, filter_string=f"tags.{SWEEP_TAG} = '{sweep}' and tags.role = 'sweep'",
                                 order_by=["attributes.start_time DESC"], max_results=1)
    if not parents:
        return None, []
    parent = parents[0]
    jobs = client.search_runs(ids, filter_string=f"tags.`{PARENT_TAG}` = '{parent.info.run_id}'",
                              order_by=["attributes.start_time ASC"], max_results=10000)
    return parent, jobs
