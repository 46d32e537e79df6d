"""The pipeline's checkpoints by path, without torch: which DVC stage trains one, and the
one-line errors for a path that holds none, said before the seconds that loading torch takes."""

from __future__ import annotations

from pathlib import Path

from motionrnn.errors import UserError


def training_stage(path: str | Path, task: str) -> str:
    """The DVC stage that trains the ``task`` ('smoother', 'predictor', 'refiner') checkpoint at
    ``path`` (models/<name>/best.ckpt), or the task's usual one for a path of the user's."""
    name = Path(path).parent.name
    if task == "predictor":
        return "train_predictors"
    if task == "refiner":
        return f"train_refiner@{'refiner_held_out' if name == 'refiner_held_out' else 'refiner'}"
    return f"train@{name}" if name in ("smoother", "smoother_online") else "train@smoother"


def checked_path(path: str | Path, task: str) -> Path:
    """``path`` if it is a file; else a UserError for a folder, or for a missing file naming the
    stage that trains it."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{path}: a folder, not a checkpoint (give the .ckpt file in it, e.g. {path / 'best.ckpt'})")
    if not path.is_file():
        raise UserError(f"{path}: no such checkpoint (train one with `dvc repro {training_stage(path, task)}`, "
                        "or give --checkpoint)")
    return path
