"""What a failed recording looks like, found before it is smoothed: frames that do not measure the
motion. A tracker that loses a performer freezes (it repeats its last pose) or sends its rest
pose, frame after frame; a joint it cannot see stays put for the whole take; and a user may pass
one recording twice. To a smoother that fuses two views these look like the cleanest view there
is (a view that does not move has the likeliest innovations of all), so it would follow them.

A frame of a joint (or of a position column) that repeats the view's frame before exactly, where
the other view moves, measures nothing: it is marked unusable, and the other view alone gives
that frame. Where both views stand still, both are kept (a joint that does not move, or clean
data). A second view that equals the first in nearly every frame is the same recording: it is
dropped. Exact repetition is the test: two real captures, or a capture and its noise, never
repeat a rotation to the last digit, and a BVH file written twice from one pose holds the same
text."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionrnn.motion import Motion, Skeleton

COPY_SHARE = 0.99   # a view B equal to view A in this share of its joint frames is A again
DEAD_SHARE = 0.99   # a view unusable in this share of its joint frames is not used at all
NAMED_JOINTS = 5    # joints frozen for the whole take are named up to this many


@dataclass
class Screened:
    """Which frames of each recording measure the motion: rotations per frame and joint (T, J),
    positions per frame and column (T, C: the root, then the joints' translations); view B None
    when it was dropped or absent; one line per finding for the user."""

    rotations_a: np.ndarray
    rotations_b: np.ndarray | None
    positions_a: np.ndarray
    positions_b: np.ndarray | None
    notes: list[str]
    summary: dict

    @property
    def dropped_b(self) -> bool:
        return self.summary.get("view_b") in ("copy", "frozen")


def repeats(values: np.ndarray) -> np.ndarray:
    """(T, ...) values of (T, ..., K): True where a frame repeats the frame before exactly."""
    out = np.zeros(values.shape[:-1], bool)
    out[1:] = np.all(values[1:] == values[:-1], axis=-1)
    return out


def position_columns(view: Motion) -> np.ndarray:
    """(T, C, 3): the root's trajectory, then the joints' translations where the file has them."""
    if view.translations is None:
        return view.root_positions[:, None]
    return np.concatenate([view.root_positions[:, None], view.translations[:, 1:]], axis=1)


def frozen(mine: np.ndarray, other: np.ndarray | None) -> np.ndarray:
    """Cells of ``mine`` (T, N, K) that repeat the frame before where ``other`` does not (all
    False without another view: alone, a still view cannot be told from a still body)."""
    if other is None:
        return np.zeros(mine.shape[:-1], bool)
    return repeats(mine) & ~repeats(other)


def label(view: Motion, which: str) -> str:
    return f"view {which} ({view.metadata.get('source') or view.name})"


def usable_rotations(rot_a: np.ndarray, rot_b: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """The cells (T, J) of two views' rotations (T, J, 4) that measure the motion, as ``screen``
    finds them (view B None where absent, a copy or frozen throughout; view A all False where it
    is frozen throughout): for code that holds arrays, not Motions (the rate evaluation)."""
    skeleton = Skeleton([f"j{j}" for j in range(rot_a.shape[1])], [-1] + [0] * (rot_a.shape[1] - 1),
                        np.zeros((rot_a.shape[1], 3)))
    still = np.zeros((len(rot_a), 3))
    views = [Motion(name, skeleton, rot, still, 1.0) for name, rot in (("a", rot_a), ("b", rot_b)) if rot is not None]
    found = screen(views[0], views[1] if len(views) > 1 else None)
    return found.rotations_a, found.rotations_b


def usable_cells(rot_a: np.ndarray, rot_b: np.ndarray, present_a: bool = True,
                 present_b: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The cells (T, J) of each of two recordings (T, J, 4) that `motionrnn smooth` uses: those of
    a present view that measure something (usable_rotations: not frozen, holding the last pose or
    a copy); all False for an absent view."""
    none = np.zeros(rot_a.shape[:2], bool)
    if not (present_a and present_b):
        return (~none if present_a else none), (~none if present_b else none)
    usable_a, usable_b = usable_rotations(rot_a, rot_b)
    return usable_a, none if usable_b is None else usable_b


def screen(view_a: Motion, view_b: Motion | None) -> Screened:
    """The usable frames of one or two recordings of one performance, paired frame for frame."""
    rot_a, pos_a = view_a.rotations, position_columns(view_a)
    if view_b is None:
        return Screened(np.ones(rot_a.shape[:2], bool), None, np.ones(pos_a.shape[:2], bool), None, [], {"view_b": None})
    rot_b, pos_b = view_b.rotations, position_columns(view_b)
    names = view_a.skeleton.names
    summary: dict = {"view_b": "used"}
    same = np.all(rot_a == rot_b, axis=-1)
    if same.mean() >= COPY_SHARE:
        summary["view_b"] = "copy"
        return Screened(np.ones(rot_a.shape[:2], bool), None, np.ones(pos_a.shape[:2], bool), None,
                        [f"{label(view_b, 'B')} repeats {label(view_a, 'A')} in {100 * same.mean():.0f}% of its joint "
                         "frames (the same recording twice?): it is not used, view A is smoothed alone"], summary)
    notes = []
    out = {}
    for (mine, other), key, rot, rot_other, pos, pos_other in (
            ((label(view_a, "A"), label(view_b, "B")), "a", rot_a, rot_b, pos_a, pos_b),
            ((label(view_b, "B"), label(view_a, "A")), "b", rot_b, rot_a, pos_b, pos_a)):
        bad_rot, bad_pos = frozen(rot, rot_other), frozen(pos, pos_other)
        out[key] = (~bad_rot, ~bad_pos)
        share = float(bad_rot.mean())
        summary[f"frozen_{key}"] = round(share, 5)
        if share >= DEAD_SHARE:
            notes.append(f"{mine} repeats its last pose in {100 * share:.0f}% of its joint frames while "
                         f"{other} moves (a tracker that froze, lost the performer or sends its rest pose): "
                         f"it is not used, {other} is smoothed alone")
            summary[f"view_{key}"] = "frozen"
            continue
        still = bad_rot[1:].all(axis=0) if len(bad_rot) > 1 else np.zeros(rot.shape[1], bool)
        if still.any():
            whole = [names[j] for j in np.flatnonzero(still)]
            listed = ", ".join(whole[:NAMED_JOINTS]) + (f" and {len(whole) - NAMED_JOINTS} more" if len(whole) > NAMED_JOINTS else "")
            notes.append(f"{mine}: {len(whole)} joint{'s' if len(whole) > 1 else ''} ({listed}) "
                         f"{'stay' if len(whole) > 1 else 'stays'} put for the whole take while {other} moves: "
                         f"{other} alone gives {'them' if len(whole) > 1 else 'it'}")
        partial = float(bad_rot[:, ~still].mean()) if (~still).any() else 0.0
        if partial > 0:
            notes.append(f"{mine} repeats its frame before in {100 * partial:.2g}% of its other joint frames while "
                         f"{other} moves (frozen tracking): those frames are not used")
    if summary.get("view_b") == "frozen":
        return Screened(np.ones(rot_a.shape[:2], bool), None, np.ones(pos_a.shape[:2], bool), None, notes, summary)
    if summary.get("view_a") == "frozen":  # view A failed: B alone, but still on A's hierarchy and frames
        return Screened(np.zeros(rot_a.shape[:2], bool), np.ones(rot_b.shape[:2], bool),
                        np.zeros(pos_a.shape[:2], bool), np.ones(pos_b.shape[:2], bool), notes, summary)
    return Screened(out["a"][0], out["b"][0], out["a"][1], out["b"][1], notes, summary)
