"""The pipeline's trained models on a user's files: load a checkpoint with the skeleton and frame
rate it was trained on, smooth two recordings of one performance (offline, or online frame by
frame with carried state), and continue a motion with the predictor.

Inputs keep their own hierarchy and frame rate: the joints the model sees are selected (folding
the others in, as ingestion does), resampled to the model's rate, and the result is resampled
back and embedded into the input hierarchy (motion.embed_joints). Joints the model does not see
and the positions are smoothed as inference.py smooths every joint without a model.
"""

from __future__ import annotations

import logging
import pickle
import time
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from motionrnn import inference
from motionrnn.checkpoints import checked_path, training_stage
from motionrnn.data.resample import resample, sample_frames
from motionrnn.errors import DataFormatError, UserError
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.models.streaming import StreamingSmoother
from motionrnn.motion import Motion, canonicalize, embed_joints, listed, select_joints

log = logging.getLogger(__name__)

# Offline smoothing of a causal model runs in chunks with carried state (identical to one pass)
# so that a progress bar can advance on long files.
CHUNK_FRAMES = 1000
PROGRESS_FRAMES = 250  # online: frames between progress bar updates (an update costs more than a frame)


@dataclass
class Trained:
    """A model in eval mode with the joints (in order) and frame rate of its training data."""

    model: torch.nn.Module
    joint_names: list[str]
    fps: float
    path: Path
    hparams: dict


def load_checkpoint(path: str | Path, task: str) -> Trained:
    """A trained 'smoother' or 'predictor' from a Lightning checkpoint."""
    from motionrnn.models.smoother_task import SmootherTask
    from motionrnn.models.tasks import PredictorTask

    path = Path(path)
    task_class = {"smoother": SmootherTask, "predictor": PredictorTask}[task]
    module = load_lightning_checkpoint(path, task_class, task)
    hparams = dict(module.hparams)
    if not hparams.get("joint_names") or not hparams.get("fps"):
        raise DataFormatError(path, "the checkpoint does not record the joint names and frame rate it was trained on "
                                    f"(trained before they were recorded): retrain it with `dvc repro {training_stage(path, task)}`")
    return Trained(module.model.eval(), list(hparams["joint_names"]), float(hparams["fps"]), path, hparams)


def load_lightning_checkpoint(path: Path, task_class, task: str):
    """The LightningModule ``task_class`` from the checkpoint at ``path``, with one-line errors
    for a folder, a missing file (checkpoints.checked_path) and a damaged file or another
    model's checkpoint."""
    checked_path(path, task)
    if not _looks_like_torch_file(path):
        raise DataFormatError(path, f"not a {task} checkpoint: not a PyTorch file (empty, truncated or another format)")
    # torch warns before failing on a damaged pickle (an unusual pickle protocol): the one-line error
    # says it all, so warnings are held back and passed on only when the checkpoint loads.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            module = task_class.load_from_checkpoint(path, map_location="cpu")
        # What torch.load and Lightning raise on a damaged file or another model's checkpoint.
        except (pickle.UnpicklingError, RuntimeError, KeyError, IndexError, TypeError, AttributeError, ValueError,
                EOFError, OSError) as exc:
            if isinstance(exc, pickle.UnpicklingError):  # torch's message suggests unsafe loading: not ours to give
                reason = "it holds more than tensors and plain values, or is damaged"
            else:
                reason = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else "no details"
            raise DataFormatError(path, f"not a {task} checkpoint ({type(exc).__name__}: {reason})") from None
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return module


def _looks_like_torch_file(path: Path) -> bool:
    """torch.save writes a zip archive (a pickle in older versions): anything else, text or a
    truncated archive, would only give torch.load's puzzling errors."""
    with open(path, "rb") as f:
        return f.read(1) == b"\x80" or zipfile.is_zipfile(f)  # b"\x80": the pickle protocol opcode


def model_frames(motion: Motion, trained: Trained) -> Motion:
    """The motion on the model's joints at the model's frame rate, normalised and sign-continuous
    (the pipeline's ingest and resample stages, on one file)."""
    missing = [name for name in trained.joint_names if name not in motion.skeleton.names]
    source = motion.metadata.get("source", motion.name)
    if missing:
        raise DataFormatError(source, f"lacks joints {listed(missing)} of the {len(trained.joint_names)}-joint skeleton "
                                      f"that {trained.path} was trained on")
    try:
        part = select_joints(motion, trained.joint_names)
    except ValueError as exc:
        raise DataFormatError(source, f"the model's joints do not form one tree in this hierarchy ({exc})") from None
    return resample(canonicalize(part), trained.fps)


def _tensor(x: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x), dtype=torch.float32)[None]


@torch.no_grad()
def smooth_views(model: torch.nn.Module, view_a: np.ndarray, view_b: np.ndarray, valid_a: np.ndarray,
                 valid_b: np.ndarray, online: bool = False, progress: bool = False) -> np.ndarray:
    """The smoother's estimate (T, J, 4) from two views (T, J, 4) and their frame masks (T,).

    ``online`` feeds one frame at a time with the recurrent state carried over, as a live
    capture would (a causal model's output for frame t depends on frames up to t only)."""
    if online and model.bidirectional:
        raise UserError("a bidirectional smoother reads whole sequences both ways: it cannot run online")
    frames = len(view_a)
    if online:
        return _smooth_online(model, view_a, view_b, valid_a, valid_b, progress)
    step = frames if model.bidirectional else CHUNK_FRAMES
    a, b, va, vb = _tensor(view_a), _tensor(view_b), _tensor(valid_a).bool(), _tensor(valid_b).bool()
    out, state = [], None
    with tqdm(total=frames, unit="frame", disable=not progress, leave=False) as bar:
        for start in range(0, frames, step):
            span = slice(start, start + step)
            estimate, state = model(a[:, span], b[:, span], va[:, span], vb[:, span], state)
            out.append(estimate[0])
            bar.update(estimate.shape[1])
    return torch.cat(out).double().numpy()


def _smooth_online(model, view_a, view_b, valid_a, valid_b, progress: bool) -> np.ndarray:
    """One call per frame of the streaming stepper, as a live capture would make them."""
    stepper = StreamingSmoother(model)
    a, b = np.asarray(view_a, stepper.dtype), np.asarray(view_b, stepper.dtype)
    va, vb = np.asarray(valid_a, bool).tolist(), np.asarray(valid_b, bool).tolist()
    out = np.empty(a.shape, stepper.dtype)
    with tqdm(total=len(a), unit="frame", disable=not progress, leave=False) as bar:
        for t in range(len(a)):
            stepper.step(a[t], b[t], va[t], vb[t], out=out[t])
            if t % PROGRESS_FRAMES == PROGRESS_FRAMES - 1 or t == len(a) - 1:
                bar.update(t + 1 - bar.n)
    return out.astype(np.float64)


def smooth_motions(trained: Trained, view_a: Motion, view_b: Motion, online: bool = False,
                   progress: bool = False, offset: int | None = None) -> inference.Smoothed:
    """Smooth two recordings of one performance into one motion on view A's hierarchy and frame
    rate with a trained model (at its frame rate: the input is resampled to it and the estimate
    back). Joints the model does not see get the self-tuning estimate of both views
    (``classical_estimate``, causal when ``online``); the positions by ``smooth_positions``.
    The views are paired by ``inference.paired_views``, with ``offset`` as there."""
    view_a, view_b, offset = inference.paired_views(view_a, view_b, offset)
    usable = inference.screened(view_a, view_b)
    if usable.rotations_b is None or not usable.rotations_a.any():  # one recording failed: nothing to fuse
        log.warning("the learned smoother fuses two recordings: with one usable, the self-tuning smoother smooths "
                    "every joint")
        return inference.smooth_motions_classical(view_a, view_b, online, 0, usable=usable)
    part_a, part_b = model_frames(view_a, trained), model_frames(view_b, trained)
    valid = np.ones(part_a.num_frames, dtype=bool)  # a BVH file holds every frame
    started = time.perf_counter()
    estimate = smooth_views(trained.model, part_a.rotations, part_b.rotations, valid, valid, online, progress)
    seconds = time.perf_counter() - started
    at_model_rate = part_a.with_frames(qnormalize(estimate), part_a.root_positions, trained.fps)
    at_input_rate = sample_frames(at_model_rate, np.arange(view_a.num_frames) * trained.fps / view_a.fps, view_a.fps)
    # fingers, face, twist bones: the self-tuning estimate, not view A's noise (none left: nothing to do)
    unseen = [n for n in view_a.skeleton.names if n not in trained.joint_names]
    rest, noise = inference.classical_estimate(view_a, view_b, online, usable=usable) if unseen else (view_a, None)
    if noise is not None:  # the report covers the joints it smoothed for the output
        noise = inference.noise_of_joints(noise, [view_a.skeleton.names.index(n) for n in unseen])
    positions = inference.smooth_positions(view_a, view_b, online, usable=usable)
    return inference.Smoothed(inference.merged_motion(view_a, at_input_rate, rest, positions), part_a.num_frames,
                              seconds, "learned", noise, unseen if unseen else None, positions, offset,
                              usable.summary)


@torch.no_grad()
def predict_motion(trained: Trained, motion: Motion, frames: int) -> Motion:
    """The motion at the model's frame rate followed by ``frames`` predicted frames, on the
    input's hierarchy. The predictor reads the last ``predictor.observed`` frames (as in
    training); joints it does not see and the root position hold their last observed values."""
    if frames < 1:
        raise UserError(f"--frames must be at least 1, got {frames}")
    part = model_frames(motion, trained)
    observed = trained.hparams["predictor"]["observed"]
    if part.num_frames < observed:
        log.warning("%s has %d frames at %g fps, fewer than the %d the predictor was trained to read",
                    motion.name, part.num_frames, trained.fps, observed)
    future = trained.model.predict(_tensor(part.rotations[-observed:]), frames)[0].double().numpy()
    full = resample(motion, trained.fps)
    hold = np.r_[np.arange(full.num_frames), np.full(frames, full.num_frames - 1)]
    extended = full.take(hold)
    predicted = part.take(hold).with_frames(np.concatenate([part.rotations, future]), extended.root_positions,
                                            trained.fps)
    out = embed_joints(extended, predicted)
    out.name = f"{motion.name}_predicted"
    return out
