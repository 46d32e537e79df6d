"""Stick-figure drawings of motions by forward kinematics: an animation of several motions side
by side (GIF, or MP4 where ffmpeg is installed) and a strip of stills, as the paper's Fig. 1."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from motionrnn.data.resample import resample
from motionrnn.errors import UserError
from motionrnn.io.files import atomic_output
from motionrnn.markdown import pyplot, save_figure
from motionrnn.motion import Motion

log = logging.getLogger(__name__)

# Screen axes per up axis: (horizontal, vertical) coordinate indices of a front view.
SCREEN_AXES = {"y": (0, 1), "z": (0, 2)}
ANIMATION_SUFFIXES = (".gif", ".mp4")
STILL_SUFFIXES = (".png",)


def screen_positions(motion: Motion, up: str) -> np.ndarray:
    """Joint positions (T, J, 2) of a front view with ``up`` ('y', as BVH, or 'z') vertical."""
    if up not in SCREEN_AXES:
        raise UserError(f"up axis must be one of {sorted(SCREEN_AXES)}, got {up!r}")
    return motion.positions()[..., list(SCREEN_AXES[up])]


def bones(parents: np.ndarray) -> list[tuple[int, int]]:
    """(parent, child) joint index pairs."""
    return [(int(p), j) for j, p in enumerate(parents) if p >= 0]


def draw_skeleton(ax, points: np.ndarray, parents: np.ndarray):
    """One frame's bones (points (J, 2)) as black line segments, in bones() order."""
    return [ax.plot(points[[p, j], 0], points[[p, j], 1], color="black", lw=1)[0] for p, j in bones(parents)]


def _limits(points: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """One view box for every panel, so that they compare at one scale; percentiles keep a
    noisy view's wild frames from shrinking the figures."""
    every = np.concatenate([p.reshape(-1, 2) for p in points])
    low, high = np.percentile(every, 0.5, axis=0), np.percentile(every, 99.5, axis=0)
    margin = 0.05 * float(np.max(high - low)) + 1e-9
    return low - margin, high + margin


def _frame_axes(ax, limits: tuple[np.ndarray, np.ndarray]) -> None:
    """Fixed limits over the whole motion (the figure may walk), equal scale, no ticks."""
    (x0, y0), (x1, y1) = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.axis("off")


def _common_frames(motions: list[Motion], fps: float) -> list[Motion]:
    motions = [m if m.fps == fps else resample(m, fps) for m in motions]
    frames = min(m.num_frames for m in motions)
    if any(m.num_frames != frames for m in motions):
        log.warning("motions have different lengths at %g fps: drawing the first %d frames", fps, frames)
    return [m.take(slice(frames)) for m in motions]


def animation_path(path: str | Path) -> Path:
    """The file that animate() writes for ``path``: an MP4 needs ffmpeg, without it the GIF
    beside it is written, unless a file of that name exists: the user did not name it, so it is
    not ours to replace."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        return path
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        return path
    gif = path.with_suffix(".gif")
    if gif.exists() or gif.is_symlink():
        raise UserError(f"{path}: ffmpeg is not installed, and {gif}, the GIF to write instead, exists already; "
                        "name another output or install ffmpeg")
    return gif


def animate(motions: list[Motion], labels: list[str], path: str | Path, fps: float = 25.0, up: str = "y") -> Path:
    """Write an animation of the motions side by side, resampled to ``fps`` and cut to the
    shortest. ``.gif`` (Pillow) or ``.mp4`` (ffmpeg; without it a GIF beside it, see
    animation_path). Returns the path written."""
    from matplotlib import animation

    plt = pyplot()
    path = Path(path)
    if path.suffix.lower() not in ANIMATION_SUFFIXES:
        raise UserError(f"{path}: an animation is written as {' or '.join(ANIMATION_SUFFIXES)}")
    written = animation_path(path)
    if written != path:
        log.warning("ffmpeg is not installed: writing %s instead of an MP4", written)
    path = written
    writer = animation.FFMpegWriter(fps=fps) if path.suffix.lower() == ".mp4" else animation.PillowWriter(fps=fps)
    motions = _common_frames(motions, fps)
    points = [screen_positions(m, up) for m in motions]
    fig, axes = plt.subplots(1, len(motions), figsize=(3 * len(motions), 3.6), squeeze=False)
    limits = _limits(points)
    for ax, label in zip(axes[0], labels):
        _frame_axes(ax, limits)
        ax.set_title(label, fontsize=9)
    caption = fig.suptitle("", fontsize=8)
    artists = [draw_skeleton(ax, p[0], m.skeleton.parents) for ax, p, m in zip(axes[0], points, motions)]
    try:
        with atomic_output(path) as tmp, writer.saving(fig, str(tmp), dpi=80):
            for t in range(motions[0].num_frames):
                for lines, p, m in zip(artists, points, motions):
                    for line, (parent, child) in zip(lines, bones(m.skeleton.parents)):
                        line.set_data(p[t, [parent, child], 0], p[t, [parent, child], 1])
                caption.set_text(f"frame {t} ({t / fps:.2f} s)")
                writer.grab_frame()
    finally:
        plt.close(fig)
    return path


def still_strip(motions: list[Motion], labels: list[str], path: str | Path, count: int, up: str = "y") -> Path:
    """A PNG grid of stills: one row per motion, ``count`` evenly spaced frames as columns."""
    plt = pyplot()
    if count < 1:
        raise UserError(f"--frames must be at least 1, got {count}")
    path = Path(path)
    if path.suffix.lower() not in STILL_SUFFIXES:
        raise UserError(f"{path}: a strip of stills is written as {' or '.join(STILL_SUFFIXES)}")
    motions = _common_frames(motions, motions[0].fps)
    frames = np.linspace(0, motions[0].num_frames - 1, count).astype(int)
    fig, axes = plt.subplots(len(motions), count, figsize=(1.3 * count, 1.8 * len(motions)), squeeze=False)
    points = [screen_positions(m, up) for m in motions]
    limits = _limits(points)
    for row, (m, p, label) in enumerate(zip(motions, points, labels)):
        for col, t in enumerate(frames):
            ax = axes[row, col]
            draw_skeleton(ax, p[t], m.skeleton.parents)
            _frame_axes(ax, limits)
            ax.set_title(f"{t}", fontsize=7)
        axes[row, 0].text(-0.3, 0.5, label, transform=axes[row, 0].transAxes, rotation=90, va="center", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
