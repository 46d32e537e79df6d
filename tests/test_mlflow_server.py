"""A real `mlflow server` on a loopback port with a temporary SQLite store: a smoke experiment
(of the causal smoother) logs to it over HTTP, and its run, params, metrics and artifacts are read
back over the REST API."""

import json
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

from tests.test_sweeps import experiment, fixture_overrides

pytestmark = pytest.mark.slow  # every test here trains or starts a server


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(base: str, endpoint: str, **query):
    with urllib.request.urlopen(f"{base}{endpoint}?{urllib.parse.urlencode(query)}", timeout=10) as response:
        return response.read()


@pytest.fixture
def server(tmp_path):
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    mlflow_bin = Path(sys.executable).with_name("mlflow")
    command = [str(mlflow_bin), "server", "--host", "127.0.0.1", "--port", str(port), "--workers", "1",
               "--backend-store-uri", f"sqlite:///{tmp_path / 'server.db'}",
               "--artifacts-destination", str(tmp_path / "server_artifacts"), "--serve-artifacts"]
    try:
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "server.log", "w"))
    except OSError as exc:
        pytest.skip(f"mlflow server cannot start: {exc}")
    try:
        deadline = time.monotonic() + 40
        while True:
            try:
                if get(base, "/health") == b"OK":
                    break
            except (urllib.error.URLError, ConnectionError):
                pass
            if process.poll() is not None or time.monotonic() > deadline:
                pytest.skip(f"mlflow server did not come up: {(tmp_path / 'server.log').read_text()[-500:]}")
            time.sleep(0.5)
        yield base
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()


def test_a_smoke_job_of_the_causal_smoother_is_read_back_over_the_rest_api(server, smoke_pipeline):
    """The job draws its own views and evaluates the model it trained (not the offline one)."""
    root, cfg = smoke_pipeline
    done = experiment(root, "task=smoother_online", "evaluation.classical=false", "experiment.name=served",
                      f"hydra.run.dir={root / 'outputs' / 'served'}", *fixture_overrides(root, cfg, tracking_uri=server),
                      timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (root / "outputs" / "served" / "data" / "noisy" / "test.npz").is_file()

    exp = json.loads(get(server, "/api/2.0/mlflow/experiments/get-by-name", experiment_name="ablation"))["experiment"]
    request = urllib.request.Request(f"{server}/api/2.0/mlflow/runs/search", method="POST",
                                     data=json.dumps({"experiment_ids": [exp["experiment_id"]]}).encode(),
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=10) as response:
        [run] = json.loads(response.read())["runs"]
    run_id = run["info"]["run_id"]
    assert run["info"]["status"] == "FINISHED"
    run = json.loads(get(server, "/api/2.0/mlflow/runs/get", run_id=run_id))["run"]
    params = {p["key"]: p["value"] for p in run["data"]["params"]}
    metrics = {m["key"]: m["value"] for m in run["data"]["metrics"]}
    tags = {t["key"]: t["value"] for t in run["data"]["tags"]}
    assert params["model.hidden_size"] == "16" and params["trainer.profile"] == "smoke"
    assert metrics["result/l1"] == metrics["test/lstm_online/l1"] > 0 and "val_loss" in metrics
    assert tags["sweep"] == "served" and tags["task"] == "smoother_online"

    listed = json.loads(get(server, "/api/2.0/mlflow/artifacts/list", run_id=run_id, path="smoothing"))
    names = {Path(f["path"]).name for f in listed["files"]}
    assert {"metrics.json", "table.md", "frames.png"} <= names
    summary = json.loads(get(server, "/get-artifact", path="smoothing/metrics.json", run_uuid=run_id))
    assert summary["methods"]["lstm_online"]["l1"] == pytest.approx(metrics["result/l1"])
