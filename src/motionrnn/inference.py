"""Smoothing a user's recordings with no trained model: one or two BVH files of one performance,
any skeleton, at their own frame rate. The rotations by the self-tuning smoother
(baselines.self_tuning), the positions (the root's trajectory, joint translation channels) by its
Euclidean twin, whatever smooths the rotations; the estimate on view A's hierarchy. The trained
models' side (checkpoints, the learned smoother, the predictor) is learned.py, which needs torch:
this module does not, so that the default `motionrnn smooth` starts without it.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass

import numpy as np

from motionrnn.baselines.self_tuning import NoiseReport
from motionrnn.data.resample import resample
from motionrnn.errors import UserError
from motionrnn.faults import Screened, screen
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.motion import Motion, canonicalize, check_same_skeleton, embed_joints
from motionrnn.sync import MAX_OFFSET_SECONDS, time_offset

log = logging.getLogger(__name__)

IN_PLACE = 0.01  # a position column whose range is this fraction of the other view's, or less, stays put


@dataclass
class Smoothed:
    motion: Motion         # the input hierarchy at the input frame rate
    model_frames: int      # frames the smoother processed, at its own rate
    model_seconds: float   # time spent smoothing
    method: str            # what smoothed the joints: "self-tuning" or "learned"
    noise: NoiseReport | None = None  # the self-tuning smoother's estimates, of the joints it smoothed
    noise_joints: list[str] | None = None  # ... their names
    positions: Positions | None = None  # the smoothed positions and their estimates
    offset: int = 0        # view B's frame that shows view A's first (paired_views)
    faults: dict | None = None  # what faults.screen found in the recordings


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


def smooth_positions(view_a: Motion, view_b: Motion | None, online: bool = False, lag: int = 0,
                     usable: Screened | None = None) -> Positions:
    """The root's trajectory and the joints' translation channels of one or two recordings of
    one performance (same skeleton, frames and rate) smoothed by the self-tuning smoother of
    positions (baselines.self_tuning.self_tuning_positions: noise, bias and lost positions from
    these recordings, at their frame rate); a column that stays put in every view (a fixed root,
    a translation that is its OFFSET) is the views' mean, as it was. A view that stays put
    where the other moves (an in-place recording, a tracker that froze; moving less than
    IN_PLACE of the other's range) does not measure that column: the other view alone does.
    ``online`` and ``lag`` as in classical_estimate; ``usable``: the frames of each position column
    that measure the motion (faults.screen; default: every frame)."""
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
        if usable is not None:
            valid_a = valid_a & usable.positions_a[:, moving]
            valid_b = valid_b & (usable.positions_b[:, moving] if usable.positions_b is not None else False)
        out[:, moving], noise = self_tuning_positions(a, b, valid_a, valid_b, view_a.fps, body_size(view_a),
                                                         online, lag)
    names = ["root"] + list(view_a.skeleton.names[1:])
    translations = None
    if translating:
        translations = view_a.translations.copy()
        translations[:, 1:] = out[:, 1:]
    return Positions(out[:, 0], translations, noise, [names[k] for k in moving])


def paired_views(view_a: Motion, view_b: Motion | None, offset: int | None = None) -> tuple[Motion, Motion | None, int]:
    """Two recordings of one performance on one skeleton, frame for frame: view B resampled to
    A's rate when they differ, shifted by ``offset`` frames (B's frame ``offset`` shows A's first
    frame; negative: A's frame -offset shows B's first; None: the lag sync.time_offset finds, 0
    where none is clear), the frames outside what both hold dropped. Returns the views and the
    offset. No view B: view A alone (offset 0)."""
    if view_b is None:
        return view_a, None, 0
    check_same_skeleton(view_a, view_b)
    if view_b.fps != view_a.fps:
        log.warning("%s is at %g fps, %s at %g fps: %s resampled to %g fps", view_a.name, view_a.fps, view_b.name,
                    view_b.fps, view_b.name, view_a.fps)
        # only the part of B that can pair with A's frames: a long B resampled whole to a far higher
        # rate would be millions of frames, trimmed to A's few right after
        reach = view_a.num_frames / view_a.fps + (MAX_OFFSET_SECONDS if offset is None else max(offset, 0) / view_a.fps)
        view_b = resample(view_b.take(slice(min(view_b.num_frames, int(np.ceil(reach * view_b.fps)) + 2))), view_a.fps)
    if offset is None:
        offset = time_offset(canonicalize(view_a).rotations, canonicalize(view_b).rotations, view_a.fps)
        if offset:
            later, earlier = (view_b, view_a) if offset > 0 else (view_a, view_b)
            log.warning("%s runs %d frames (%.3g s) behind %s: aligned (--offset sets it, --offset 0 takes the files "
                        "frame for frame)", later.name, abs(offset), abs(offset) / view_a.fps, earlier.name)
    if offset >= view_b.num_frames or -offset >= view_a.num_frames:
        raise UserError(f"an offset of {offset} frames leaves no frame that both {view_a.name} "
                        f"({view_a.num_frames} frames) and {view_b.name} ({view_b.num_frames}) hold")
    view_a, view_b = view_a.take(slice(max(-offset, 0), None)), view_b.take(slice(max(offset, 0), None))
    frames = min(view_a.num_frames, view_b.num_frames)
    if view_a.num_frames != view_b.num_frames:
        log.warning("%s has %d frames, %s %d%s: both trimmed to %d", view_a.name, view_a.num_frames, view_b.name,
                    view_b.num_frames, " once aligned" if offset else "", frames)
    return view_a.take(slice(frames)), view_b.take(slice(frames)), offset


def merged_motion(view_a: Motion, smoothed: Motion, rest: Motion, positions: Positions) -> Motion:
    """``smoothed``'s joints embedded into ``rest`` (on view A's hierarchy and frames: the rotations
    of the other joints), with the smoothed positions. Where ``smoothed`` holds every joint of
    view A, in its order, its rotations are the result as they are (embedding them would only
    compose and undo every parent's rotation: rounding, and most of a live frame's time)."""
    merged = view_a.with_frames(rest.rotations, positions.root, view_a.fps, positions.translations)
    if list(smoothed.skeleton.names) == list(view_a.skeleton.names):
        merged = merged.with_frames(smoothed.rotations, merged.root_positions, merged.fps, merged.translations)
    else:
        merged = embed_joints(merged, smoothed)
    merged.name = f"{view_a.name}_smoothed"
    return merged


def classical_estimate(view_a: Motion, view_b: Motion | None, online: bool = False,
                       lag: int = 0, usable: Screened | None = None) -> tuple[Motion, NoiseReport]:
    """Every joint of one or two recordings of one performance (same skeleton, frames and rate)
    smoothed by the self-tuning smoother (baselines.self_tuning: its noise levels estimated from
    these recordings, per joint, at their own frame rate; RTS offline, the causal filter when
    ``online``, with ``lag`` frames of latency the fixed-lag smoother); with view A alone, from
    that view (the one-view estimates); ``usable``: the frames of each joint that measure the
    motion (faults.screen; default: every frame). Returns the
    estimate on view A's hierarchy and the estimated noise levels."""
    from motionrnn.baselines.self_tuning import self_tuning_smooth

    part_a, rotations_b, valid_a, valid_b = smoother_inputs(view_a, view_b, usable)
    estimate, noise = self_tuning_smooth(part_a.rotations, rotations_b, valid_a, valid_b, view_a.fps, online, lag)
    return part_a.with_frames(estimate, part_a.root_positions, view_a.fps), noise


def smoother_inputs(view_a: Motion, view_b: Motion | None, usable: Screened | None = None):
    """What the self-tuning smoother reads of two paired recordings: view A normalised and
    sign-continuous (a Motion), view B's rotations likewise (zeros without it), and the cells
    (T, J) or frames (T,) of each that it uses (``usable``; default: every frame of a view)."""
    part_a = canonicalize(view_a)
    present = view_b is not None
    rotations_b = canonicalize(view_b).rotations if present else np.zeros_like(part_a.rotations)
    valid_a = np.ones(view_a.num_frames, dtype=bool) if usable is None else usable.rotations_a
    valid_b = valid_a & present if usable is None else (
        usable.rotations_b if usable.rotations_b is not None and present else np.zeros(part_a.rotations.shape[:2], bool))
    return part_a, rotations_b, valid_a, valid_b


def noise_of_joints(noise: NoiseReport, joints: list[int]) -> NoiseReport:
    """The estimates of some joints of a NoiseReport."""
    return dataclasses.replace(noise, views=tuple(noise.views[j] for j in joints), r=noise.r[:, joints], q=noise.q[joints],
                               cutoff_hz=noise.cutoff_hz[joints], gated=noise.gated[:, joints],
                               manoeuvres=noise.manoeuvres[joints], restarts=noise.restarts[joints])


def _span(values: np.ndarray) -> str:
    low, high = f"{values.min():.2g}", f"{values.max():.2g}"
    return low if low == high else f"{low}-{high}"


def _views_noise(r: np.ndarray, unit: str) -> str:
    """Each used view's noise (r (2, J), NaN where a view is not used) as a span over the joints."""
    spans = [f"{name} {_span(row[np.isfinite(row)])}" for name, row in zip("AB", r) if np.isfinite(row).any()]
    return f"noise {', '.join(spans) or 'unknown'} {unit}"


def _optional(value: float, digits: int | None = None) -> float | None:
    """A JSON number, or null for a view not used."""
    if not np.isfinite(value):
        return None
    return round(float(value), digits) if digits is not None else float(value)


def noise_summary(noise: NoiseReport) -> str:
    """The estimated noise levels in a few words, for the command's one line."""
    gated = 100 * float(noise.gated.mean())
    return (f"{_views_noise(np.degrees(2 * noise.r), 'deg')}, cut-off {_span(noise.cutoff_hz)} Hz, {gated:.2g}% of "
            "measurements gated out")


def position_summary(positions: Positions) -> str:
    """The positions' estimates in a few words (file units), for the command's one line."""
    noise = positions.noise
    if noise is None:
        return "no position moves"
    what = "root position" if positions.names == ["root"] else f"{len(positions.names)} position channels"
    return (f"{what}: {_views_noise(noise.r, 'file units')}, cut-off {_span(noise.cutoff_hz)} Hz, "
            f"{100 * float(noise.gated.mean()):.2g}% gated out")


def position_details(positions: Positions) -> list[dict]:
    """Per moving position column (the root, a joint's translation), what the self-tuning
    smoother estimated (the --report file's rows; each view's noise in the file's unit, null for
    a view not used)."""
    noise = positions.noise
    return [] if noise is None else [
        {"column": name, "views": noise.views[k], "noise_a": _optional(noise.r[0, k]), "noise_b": _optional(noise.r[1, k]),
         "cutoff_hz": round(float(noise.cutoff_hz[k]), 4),
         "gated_a": round(float(noise.gated[0, k]), 5), "gated_b": round(float(noise.gated[1, k]), 5),
         "manoeuvres": round(float(noise.manoeuvres[k]), 5), "restarts": round(float(noise.restarts[k]), 5)}
        for k, name in enumerate(positions.names)]


def noise_details(noise: NoiseReport, names: list[str]) -> list[dict]:
    """Per joint, what the self-tuning smoother estimated (the --report file's rows; each view's
    noise, null for a view not used)."""
    degrees = np.degrees(2 * noise.r)
    return [{"joint": name, "views": noise.views[j], "noise_deg_a": _optional(degrees[0, j], 5),
             "noise_deg_b": _optional(degrees[1, j], 5), "r_a": _optional(noise.r[0, j]), "r_b": _optional(noise.r[1, j]),
             "q_per_s3": float(noise.q[j]), "cutoff_hz": round(float(noise.cutoff_hz[j]), 4),
             "gated_a": round(float(noise.gated[0, j]), 5), "gated_b": round(float(noise.gated[1, j]), 5),
             "manoeuvres": round(float(noise.manoeuvres[j]), 5), "restarts": round(float(noise.restarts[j]), 5)}
            for j, name in enumerate(names)]


def smooth_motions_classical(view_a: Motion, view_b: Motion | None, online: bool = False,
                             offset: int | None = None, lag: int = 0, usable: Screened | None = None) -> Smoothed:
    """Smooth one or two recordings with no trained model: every joint of any skeleton, at the
    files' own frame rate (``classical_estimate``), and their positions (``smooth_positions``);
    the views paired by ``paired_views``, with ``offset`` as there; ``online`` and ``lag`` as in
    classical_estimate; the frames that measure nothing (faults.screen) left out, or those of
    ``usable`` (views paired already)."""
    view_a, view_b, offset = paired_views(view_a, view_b, offset)
    usable = usable or screened(view_a, view_b)
    started = time.perf_counter()
    smoothed, noise = classical_estimate(view_a, view_b, online, lag, usable)
    positions = smooth_positions(view_a, view_b, online, lag, usable)
    seconds = time.perf_counter() - started
    return Smoothed(merged_motion(view_a, smoothed, smoothed, positions), view_a.num_frames, seconds, "self-tuning", noise,
                    list(view_a.skeleton.names), positions, offset, usable.summary)


def screened(view_a: Motion, view_b: Motion | None) -> Screened:
    """faults.screen of two paired recordings, its findings each a warning."""
    usable = screen(view_a, view_b)
    for note in usable.notes:
        log.warning("%s", note)
    return usable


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
