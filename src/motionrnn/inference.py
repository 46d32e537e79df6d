"""Trained models on new motions: load a checkpoint with the skeleton and frame rate it was
trained on, smooth two recordings of one performance (offline, or online frame by frame with
carried state), and continue a motion with the predictor. Positions (the root's trajectory, joint
translation channels) are smoothed by the self-tuning smoother of positions, whatever smooths
the rotations.

Inputs keep their own hierarchy and frame rate: the joints the model sees are selected (folding
the others in, as ingestion does), resampled to the model's rate, and the result is resampled
back and embedded into the input hierarchy (motion.embed_joints).
"""

from __future__ import annotations

import dataclasses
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

from motionrnn.baselines.self_tuning import NoiseReport
from motionrnn.data.resample import resample, sample_frames
from motionrnn.errors import DataFormatError, UserError
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.models.streaming import StreamingSmoother
from motionrnn.motion import Motion, canonicalize, check_same_skeleton, embed_joints, listed, select_joints

log = logging.getLogger(__name__)

# Offline smoothing of a causal model runs in chunks with carried state (identical to one pass)
# so that a progress bar can advance on long files.
CHUNK_FRAMES = 1000
PROGRESS_FRAMES = 250  # online: frames between progress bar updates (an update costs more than a frame)
IN_PLACE = 0.01  # a position column whose range is this fraction of the other view's, or less, stays put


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
    if not path.is_file():
        raise UserError(f"{path}: no such checkpoint (train one with `dvc repro train_{task}`, or give --checkpoint)")
    task_class = {"smoother": SmootherTask, "predictor": PredictorTask}[task]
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
    hparams = dict(module.hparams)
    if not hparams.get("joint_names") or not hparams.get("fps"):
        raise DataFormatError(path, "the checkpoint does not record the joint names and frame rate it was trained on "
                                    f"(trained before they were recorded): retrain it with `dvc repro train_{task}`")
    return Trained(module.model.eval(), list(hparams["joint_names"]), float(hparams["fps"]), path, hparams)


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


@dataclass
class Smoothed:
    motion: Motion         # the input hierarchy at the input frame rate
    model_frames: int      # frames the smoother processed, at its own rate
    model_seconds: float   # time spent smoothing
    method: str            # what smoothed the joints: "self-tuning" or "learned"
    noise: NoiseReport | None = None  # the self-tuning smoother's estimates, of the joints it smoothed
    noise_joints: list[str] | None = None  # ... their names
    positions: Positions | None = None  # the smoothed positions and their estimates


@dataclass
class Positions:
    """A motion's positions smoothed: the root's trajectory (T, 3), the joints' translations
    (T, J, 3; None without translation channels), and the self-tuning estimates (NoiseReport, r
    in the file's unit) of the columns that move, named ``names`` ("root" or a joint's name);
    None where nothing moves."""

    root: np.ndarray
    translations: np.ndarray | None
    noise: NoiseReport | None
    names: list[str]


def body_size(motion: Motion) -> float:
    """A length that scales the positions' smoother: the diagonal of the bounding box of the
    skeleton at rest (its OFFSETs, the root's own left out), else of the root's trajectory, else 1."""
    skel = motion.skeleton
    rest = np.zeros((skel.num_joints, 3))
    for j, parent in enumerate(skel.parents):
        if parent >= 0:
            rest[j] = rest[parent] + skel.offsets[j]
    for points in (rest, motion.root_positions):
        size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        if np.isfinite(size) and size > 0:
            return size
    return 1.0


def smooth_positions(view_a: Motion, view_b: Motion | None, online: bool = False) -> Positions:
    """The root's trajectory and the joints' translation channels of one or two recordings of
    one performance (same skeleton, frames and rate) smoothed by the self-tuning smoother of
    positions (baselines.self_tuning.self_tuning_positions: noise, bias and lost positions from
    these recordings, at their frame rate); a column that stays put in every view (a fixed root,
    a translation that is its OFFSET) is the views' mean, as it was. A view that stays put
    where the other moves (an in-place recording, a tracker that froze; moving less than
    IN_PLACE of the other's range) does not measure that column: the other view alone does."""
    from motionrnn.baselines.self_tuning import self_tuning_positions

    views = [view_a] if view_b is None else [view_a, view_b]
    translating = all(v.translations is not None for v in views)
    columns = [np.concatenate([v.root_positions[:, None], v.translations[:, 1:] if translating else
                               np.zeros((v.num_frames, 0, 3))], axis=1) for v in views]
    mean = sum(columns) / len(columns)
    spans = np.array([np.ptp(c, axis=0).max(axis=-1) for c in columns])  # (views, columns)
    moving = np.flatnonzero(spans.max(axis=0) > 0)
    in_place = spans[:, moving] <= IN_PLACE * spans[:, moving].max(axis=0)
    out, noise = mean.copy(), None
    if moving.size:
        a = columns[0][:, moving]
        b = columns[1][:, moving] if view_b is not None else np.zeros_like(a)
        frames = view_a.num_frames
        valid_a = np.broadcast_to(~in_place[0], (frames, moving.size))
        valid_b = np.broadcast_to(~in_place[-1] & (view_b is not None), (frames, moving.size))
        out[:, moving], noise = self_tuning_positions(a, b, valid_a, valid_b, view_a.fps, body_size(view_a), online)
    names = ["root"] + list(view_a.skeleton.names[1:])
    translations = None
    if translating:
        translations = view_a.translations.copy()
        translations[:, 1:] = out[:, 1:]
    return Positions(out[:, 0], translations, noise, [names[k] for k in moving])


def _paired(view_a: Motion, view_b: Motion | None) -> tuple[Motion, Motion | None]:
    """Two recordings of one performance on one skeleton, frame for frame: view B resampled to
    A's rate when they differ, the longer one trimmed. No view B: view A alone."""
    if view_b is None:
        return view_a, None
    check_same_skeleton(view_a, view_b)
    if view_b.fps != view_a.fps:
        log.warning("%s is at %g fps, %s at %g fps: %s resampled to %g fps", view_a.name, view_a.fps, view_b.name,
                    view_b.fps, view_b.name, view_a.fps)
        view_b = resample(view_b, view_a.fps)
    frames = min(view_a.num_frames, view_b.num_frames)
    if view_a.num_frames != view_b.num_frames:
        log.warning("%s has %d frames, %s %d: both trimmed to %d", view_a.name, view_a.num_frames, view_b.name,
                    view_b.num_frames, frames)
    return view_a.take(slice(frames)), view_b.take(slice(frames))


def _merged(view_a: Motion, smoothed: Motion, rest: Motion, positions: Positions) -> Motion:
    """``smoothed``'s joints embedded into ``rest`` (on view A's hierarchy and frames: the rotations
    of the other joints), with the smoothed positions."""
    merged = embed_joints(view_a.with_frames(rest.rotations, positions.root, view_a.fps, positions.translations),
                          smoothed)
    merged.name = f"{view_a.name}_smoothed"
    return merged


def smooth_motions(trained: Trained, view_a: Motion, view_b: Motion, online: bool = False,
                   progress: bool = False) -> Smoothed:
    """Smooth two recordings of one performance into one motion on view A's hierarchy and frame
    rate with a trained model (at its frame rate: the input is resampled to it and the estimate
    back). Joints the model does not see get the self-tuning estimate of both views
    (``classical_estimate``, causal when ``online``); the positions by ``smooth_positions``.
    View B is resampled to A's rate when they differ; the longer view is trimmed."""
    view_a, view_b = _paired(view_a, view_b)
    part_a, part_b = model_frames(view_a, trained), model_frames(view_b, trained)
    valid = np.ones(part_a.num_frames, dtype=bool)  # a BVH file holds every frame
    started = time.perf_counter()
    estimate = smooth_views(trained.model, part_a.rotations, part_b.rotations, valid, valid, online, progress)
    seconds = time.perf_counter() - started
    at_model_rate = part_a.with_frames(qnormalize(estimate), part_a.root_positions, trained.fps)
    at_input_rate = sample_frames(at_model_rate, np.arange(view_a.num_frames) * trained.fps / view_a.fps, view_a.fps)
    # fingers, face, twist bones: the self-tuning estimate, not view A's noise (none left: nothing to do)
    unseen = [n for n in view_a.skeleton.names if n not in trained.joint_names]
    rest, noise = classical_estimate(view_a, view_b, online) if unseen else (view_a, None)
    if noise is not None:  # the report covers the joints it smoothed for the output
        noise = noise_of_joints(noise, [view_a.skeleton.names.index(n) for n in unseen])
    positions = smooth_positions(view_a, view_b, online)
    return Smoothed(_merged(view_a, at_input_rate, rest, positions), part_a.num_frames, seconds, "learned", noise,
                    unseen if unseen else None, positions)


def classical_estimate(view_a: Motion, view_b: Motion | None, online: bool = False) -> tuple[Motion, NoiseReport]:
    """Every joint of one or two recordings of one performance (same skeleton, frames and rate)
    smoothed by the self-tuning smoother (baselines.self_tuning: its noise levels estimated from
    these recordings, per joint, at their own frame rate; RTS offline, the causal filter when
    ``online``); with view A alone, from that view (the one-view estimates). Returns the
    estimate on view A's hierarchy and the estimated noise levels."""
    from motionrnn.baselines.self_tuning import self_tuning_smooth

    part_a = canonicalize(view_a)
    present = view_b is not None
    rotations_b = canonicalize(view_b).rotations if present else np.zeros_like(part_a.rotations)
    valid_a = np.ones(view_a.num_frames, dtype=bool)
    estimate, noise = self_tuning_smooth(part_a.rotations, rotations_b, valid_a, valid_a & present, view_a.fps, online)
    return part_a.with_frames(estimate, part_a.root_positions, view_a.fps), noise


def noise_of_joints(noise: NoiseReport, joints: list[int]) -> NoiseReport:
    """The estimates of some joints of a NoiseReport."""
    return dataclasses.replace(noise, views=tuple(noise.views[j] for j in joints), r=noise.r[joints], q=noise.q[joints],
                               cutoff_hz=noise.cutoff_hz[joints], gated=noise.gated[:, joints],
                               manoeuvres=noise.manoeuvres[joints], restarts=noise.restarts[joints])


def _span(values: np.ndarray) -> str:
    low, high = f"{values.min():.2g}", f"{values.max():.2g}"
    return low if low == high else f"{low}-{high}"


def noise_summary(noise: NoiseReport) -> str:
    """The estimated noise levels in a few words, for the command's one line."""
    gated = 100 * float(noise.gated.mean())
    return (f"noise {_span(np.degrees(2 * noise.r))} deg, cut-off {_span(noise.cutoff_hz)} Hz, {gated:.2g}% of "
            "measurements gated out")


def position_summary(positions: Positions) -> str:
    """The positions' estimates in a few words (file units), for the command's one line."""
    noise = positions.noise
    if noise is None:
        return "no position moves"
    what = "root position" if positions.names == ["root"] else f"{len(positions.names)} position channels"
    return (f"{what}: noise {_span(noise.r)} file units, cut-off {_span(noise.cutoff_hz)} Hz, "
            f"{100 * float(noise.gated.mean()):.2g}% gated out")


def position_details(positions: Positions) -> list[dict]:
    """Per moving position column (the root, a joint's translation), what the self-tuning
    smoother estimated (the --report file's rows; noise in the file's unit)."""
    noise = positions.noise
    return [] if noise is None else [
        {"column": name, "views": noise.views[k], "noise": float(noise.r[k]), "cutoff_hz": round(float(noise.cutoff_hz[k]), 4),
         "gated_a": round(float(noise.gated[0, k]), 5), "gated_b": round(float(noise.gated[1, k]), 5),
         "manoeuvres": round(float(noise.manoeuvres[k]), 5), "restarts": round(float(noise.restarts[k]), 5)}
        for k, name in enumerate(positions.names)]


def noise_details(noise: NoiseReport, names: list[str]) -> list[dict]:
    """Per joint, what the self-tuning smoother estimated (the --report file's rows)."""
    return [{"joint": name, "views": noise.views[j], "noise_deg": round(float(np.degrees(2 * noise.r[j])), 5),
             "r": float(noise.r[j]), "q_per_s3": float(noise.q[j]), "cutoff_hz": round(float(noise.cutoff_hz[j]), 4),
             "gated_a": round(float(noise.gated[0, j]), 5), "gated_b": round(float(noise.gated[1, j]), 5),
             "manoeuvres": round(float(noise.manoeuvres[j]), 5), "restarts": round(float(noise.restarts[j]), 5)}
            for j, name in enumerate(names)]


def smooth_motions_classical(view_a: Motion, view_b: Motion | None, online: bool = False) -> Smoothed:
    """Smooth one or two recordings with no trained model: every joint of any skeleton, at the
    files' own frame rate (``classical_estimate``), and their positions (``smooth_positions``)."""
    view_a, view_b = _paired(view_a, view_b)
    started = time.perf_counter()
    smoothed, noise = classical_estimate(view_a, view_b, online)
    positions = smooth_positions(view_a, view_b, online)
    seconds = time.perf_counter() - started
    return Smoothed(_merged(view_a, smoothed, smoothed, positions), view_a.num_frames, seconds, "self-tuning", noise,
                    list(view_a.skeleton.names), positions)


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


def synthetic_recording(motion: Motion, seed: int, noise=None) -> Motion:
    """A noisy copy of a clean motion, to try the smoother without two real captures: the
    configured noise model (default: the paper's) on every joint's quaternions, renormalised,
    since a BVH file stores rotations only."""
    from motionrnn.data.noise_config import NoiseConfig
    from motionrnn.data.noise import motion_rng, synthesize_view

    view = synthesize_view(motion.rotations, noise or NoiseConfig(), motion_rng(seed, motion.name))
    noisy = motion.with_frames(qnormalize(view.rotations), motion.root_positions, motion.fps)
    noisy.name = f"{motion.name}_noisy{seed}"
    return noisy
