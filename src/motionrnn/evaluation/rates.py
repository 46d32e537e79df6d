"""Smoothing at the files' own frame rates: what `motionrnn smooth` gives a user, beside the
paper's 25 fps protocol. Each cell is a dataset at one frame rate; its motions become two
recordings as files hold them (unit quaternions, every frame: a dropped frame holds the last
pose), and every method smooths them at that rate:

- ``three_line``: per view a 3-frame median, the sign-aligned mean of the views, Savitzky-Golay,
  its window and order chosen per cell on the validation motions, for each metric separately;
- ``fixed_rts``: the RTS smoother with fixed parameters (those the 25 fps evaluation chose for L1
  under the realistic noise; r scaled by sqrt(fps / 25)), what `--classical` was;
- ``self_tuning``: the self-tuning smoother (baselines.self_tuning), `motionrnn smooth`'s default,
  with the frames that measure nothing left out first as there (faults.usable_cells);
- learned models, where the cell's skeleton is theirs (the pipeline's driver adds them: a
  Method of the same form, pipeline/evaluate_rates.py).

Pure library code: the driver reads the files and writes the report."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from motionrnn.baselines import filters, kalman
from motionrnn.baselines.self_tuning import self_tuning_smooth
from motionrnn.data.capture import as_file
from motionrnn.data.noise import synthesize_set
from motionrnn.data.noise_config import NoiseConfig
from motionrnn.evaluation.metrics import motion_metrics
from motionrnn.evaluation.smoothing import METRICS
from motionrnn.faults import usable_cells
from motionrnn.motion import Skeleton

# The three-line filter's Savitzky-Golay grid; windows longer than a motion leave it unfiltered.
SAVGOL_WINDOWS = (5, 7, 9, 11, 15, 21, 31, 45, 61)
SAVGOL_ORDERS = (2, 3)
FIXED_FPS = 25.0  # the rate the fixed parameters were chosen at


@dataclass
class Recordings:
    """A cell's motions as two recordings each: names, clean rotations (T, J, 4), the views
    (T, J, 4) as files hold them, and which view is present at all."""

    names: list[str]
    clean: list[np.ndarray]
    views: list[tuple[np.ndarray, np.ndarray]]
    present: list[tuple[bool, bool]]


def recordings(names: list[str], clean: list[np.ndarray], noise: NoiseConfig, seed: int) -> Recordings:
    """Two recordings of every motion, drawn as the pipeline draws views (seed and name)."""
    noisy = synthesize_set(names, clean, noise, seed)
    views, present = [], []
    for a, b in noisy.views:
        (ra, pa), (rb, pb) = as_file(a.rotations, a.valid), as_file(b.rotations, b.valid)
        views.append((ra, rb))
        present.append((pa, pb))
    return Recordings(list(names), list(clean), views, present)


def bias_only(noise: NoiseConfig) -> NoiseConfig:
    """``noise`` with its per-motion bias alone: drawn from the same generator, the recordings of
    ``recordings`` carry the same biases and nothing else."""
    return dataclasses.replace(noise, imprecision_mean=0.0, imprecision_std=0.0, p=0.0, dead_view_fraction=0.0,
                               dropped_frame_p=0.0)


def views_mean(a, b, present_a, present_b, fps, skeleton):
    """The sign-aligned mean of the views: of bias-only recordings (bias_only), the bias floor. The
    bias is constant over a motion, so no smoothing over time goes below it; only a prior on
    poses could."""
    return filters.fuse(a, b, _flags(a, present_a), _flags(b, present_b))


# A method maps (view A, view B, present A, present B, fps, skeleton) to an estimate (T, J, 4).
Method = Callable[[np.ndarray, np.ndarray, bool, bool, float, Skeleton], np.ndarray]


def _flags(view: np.ndarray, present: bool) -> np.ndarray:
    return np.full(len(view), present)


def three_line(window: int, order: int) -> Method:
    def run(a, b, present_a, present_b, fps, skeleton):
        fused = filters.fuse(filters.median(a, 3), filters.median(b, 3), _flags(a, present_a), _flags(b, present_b))
        return filters.savgol(fused, window, order) if window > order else fused
    return run


def fixed_rts(params: dict) -> Method:
    def run(a, b, present_a, present_b, fps, skeleton):
        scaled = dict(params, r=params["r"] * np.sqrt(fps / FIXED_FPS))
        return kalman.kalman_rts(a, b, _flags(a, present_a), _flags(b, present_b), fps, **scaled)
    return run


def self_tuning(a, b, present_a, present_b, fps, skeleton):
    """As `motionrnn smooth` runs it: the frames that measure nothing left out first (faults.usable_cells)."""
    return self_tuning_smooth(a, b, *usable_cells(a, b, present_a, present_b), fps)[0]


class Fits:
    """The self-tuning fit of each recording (usable cells, estimate, NoiseReport), made once and
    shared by the methods that start from it (``self_tuning``; the refiner, over the same base).
    Keyed by the views' identity: the fits hold the views, so no other array takes their ids;
    ``clear`` between cells."""

    def __init__(self):
        self._fits: dict[tuple, tuple] = {}

    def __call__(self, a, b, present_a: bool, present_b: bool, fps: float):
        key = (id(a), id(b), present_a, present_b, fps)
        if key not in self._fits:
            usable = usable_cells(a, b, present_a, present_b)
            self._fits[key] = (a, b, usable, *self_tuning_smooth(a, b, *usable, fps))
        return self._fits[key][2:]

    def self_tuning(self, a, b, present_a, present_b, fps, skeleton):
        """rates.self_tuning, from the shared fit."""
        return self(a, b, present_a, present_b, fps)[1]

    def clear(self) -> None:
        self._fits.clear()


def score(data: Recordings, method: Method, fps: float, skeletons: dict, unit_mm: float, name: str) -> list[dict]:
    """Rows (motion, method, the four metrics) of ``method`` on every motion of ``data``. The L1 is
    of the estimate in the truth's sign, frame by frame and joint by joint: q and -q are one
    rotation, and a method owes no file its sign convention (a stored take may flip sign where a
    smoother's output stays continuous; the other metrics do not see the sign)."""
    rows = []
    for motion, clean, (a, b), (pa, pb) in zip(data.names, data.clean, data.views, data.present):
        estimate = method(a, b, pa, pb, fps, skeletons[motion])
        estimate = np.where(np.sum(estimate * clean, axis=-1, keepdims=True) < 0, -estimate, estimate)
        rows.append({"motion": motion, "method": name, **motion_metrics(estimate, clean, skeletons[motion], unit_mm)})
    return rows


def tune_three_line(validation: Recordings, fps: float, skeletons: dict, unit_mm: float) -> dict[str, tuple[int, int]]:
    """Per metric the (window, order) of the three-line filter with the lowest mean on the
    validation recordings."""
    longest = max(len(c) for c in validation.clean)
    grid = [(w, o) for w, o in itertools.product(SAVGOL_WINDOWS, SAVGOL_ORDERS) if w <= longest]
    means = {}
    for window, order in grid:
        rows = score(validation, three_line(window, order), fps, skeletons, unit_mm, "three_line")
        means[(window, order)] = {m: np.nanmean([r[m] for r in rows]) for m in METRICS}
    return {m: min(grid, key=lambda point: means[point][m]) for m in METRICS}
