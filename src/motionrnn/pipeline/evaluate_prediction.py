"""Evaluate the trained predictors a configuration names and write reports/prediction: the work
of the evaluate_predictor stage, shared with the experiment app's sweep jobs. Imports nothing
of the smoother's evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from motionrnn.errors import ConfigError
from motionrnn.evaluation.prediction import Predict, evaluate, zero_velocity
from motionrnn.evaluation.prediction_report import all_actions_table, plot_error_vs_horizon, read_reported, table3
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store
from motionrnn.models.tasks import PredictorTask
from motionrnn.pipeline.settings import Settings
from motionrnn.pipeline.tracking import flat_metrics


def load_predictor(path: Path) -> tuple[str, Predict]:
    """The checkpoint's cell type and a predict(observed, steps) function of numpy arrays."""
    task = PredictorTask.load_from_checkpoint(path, map_location="cpu")
    model = task.model.eval()

    def predict(observed: np.ndarray, steps: int) -> np.ndarray:
        return model.predict(torch.as_tensor(observed, dtype=torch.float32), steps).double().numpy()

    return str(task.hparams.model["cell"]), predict


def load_predictors(settings: Settings) -> dict[str, Predict]:
    """best.ckpt of every folder under paths.models that evaluation.predictors lists, named by
    its cell type (as in a sweep job's metrics), so two of one cell are an error."""
    predictors: dict[str, Predict] = {}
    for folder in settings.evaluation.predictors:
        path = Path(settings.paths.models) / str(folder) / "best.ckpt"
        if not path.is_file():
            raise ConfigError("evaluation.predictors", f"{path}: no such checkpoint (train it first)")
        name, predict = load_predictor(path)
        if name in predictors or name == "zero_velocity":
            raise ConfigError("evaluation.predictors", f"{path}: a second predictor named {name!r}")
        predictors[name] = predict
    return predictors


def evaluate_predictor(settings: Settings) -> tuple[Path, dict[str, float]]:
    """The test subject's errors by the Martinez et al. protocol for the zero-velocity baseline
    and every predictor of evaluation.predictors, beside the published rows of
    paths.paper_table3, written to paths.reports/prediction; returns that folder and the flat
    metrics."""
    table_path = Path(settings.paths.paper_table3)
    if not table_path.is_file():
        raise ConfigError("paths.paper_table3", f"{table_path}: no such file")
    reported = read_reported(table_path)
    compare_with = [str(name) for name in settings.evaluation.compare_with]
    for name in compare_with:
        if name not in reported.methods:
            raise ConfigError("evaluation.compare_with", f"{name!r} is not a method of {table_path} {reported.methods}")
    dataset = settings.prediction_dataset
    if dataset.actions is None or not isinstance(dataset.split.test, list) or not dataset.split.test:
        raise ConfigError("prediction_dataset", "the prediction protocol needs Human3.6M's actions and a test subject "
                                                "(split by subject)")
    subject = str(dataset.split.test[0])
    motions, _ = load_store(Path(settings.paths.resampled) / f"{dataset.name}.npz")
    methods = {"zero_velocity": zero_velocity, **load_predictors(settings)}
    results, missing = evaluate(motions, methods, list(dataset.actions), subject=subject)
    out = Path(settings.paths.reports) / "prediction"
    md, csv_text = table3(results, missing, reported, compare_with, subject)
    note = (f"\nEuler-angle error on {subject} (Martinez et al. 2017 protocol, 8 windows per action). "
            f"Actions without both sub-sequences: {', '.join(missing) or 'none'}.\n")
    counts = (f"Reported rows: {table_path.name}, the paper's Table 3 with the source each row cites. "
              "Cells at or below: of the cells a measured row shares with that reported row, those whose "
              "error is at most the reported one as the table prints both (two decimals).\n")
    write_text(out / "table.md", md + note + "\n" + counts)
    write_text(out / "table.csv", csv_text)
    write_text(out / "all_actions.md", all_actions_table(results) + note)
    write_text(out / "metrics.json", json.dumps(results, indent=2) + "\n")
    plot_error_vs_horizon(results, reported, out / "error_vs_horizon.png")
    return out, flat_metrics(results, "test_euler")
