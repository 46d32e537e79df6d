"""Smoothing a recording as it streams in: a BVH header, then frame rows, one at a time (as capture
software streams them), each smoothed row out ``lag`` frames later. The rows are those that
`motionrnn smooth --online --lag N` writes for the same frames as one file: the same smoother
(baselines.self_tuning.SelfTuningStream, which gives self_tuning_smooth's values frame by frame),
the same conversions (io.bvh's reader and writer, a frame at a time), the same composition
(inference.merged_motion). Two things a file's reading decides from every frame are decided here
from the first: whether the root's position channels are absolute or added to its OFFSET, and
(unlike a file, where a column that never moves is copied) every position column is smoothed
(a still column comes out as it went in). One recording, or two (``views`` 2: the rows alternate
between them, view A's frame then view B's, on one hierarchy), smoothed as `motionrnn smooth A B
--online --lag N --offset 0` smooths them where the file's screening finds every frame usable: a
stream cannot know from its first frames that a recording will freeze for the whole take, or
that the two are one recording twice.

``LiveSmoother`` is the library side (rows in, rows out); ``run`` reads a text stream (a pipe,
standard input) and writes one.
"""

from __future__ import annotations

import os
import select
import sys
import time
from typing import Callable, TextIO

import numpy as np

from motionrnn.baselines.self_tuning import SelfTuningStream
from motionrnn.errors import DataFormatError, UserError
from motionrnn.geometry.quaternion import qnormalize
from motionrnn.inference import Positions, body_size, merged_motion
from motionrnn.io.bvh import BvhHeader, BvhWriter, read_bvh_header
from motionrnn.motion import Motion

STREAM = "<stream>"


class _View:
    """One recording of the stream: its last frame's values (held through a lost frame) and its
    quaternions' signs, kept continuous as canonicalize's make_continuous keeps a file's."""

    def __init__(self):
        self.last_values: np.ndarray | None = None
        self._previous_q: np.ndarray | None = None
        self._flipped: np.ndarray | None = None

    def held(self, values: np.ndarray | None) -> tuple[np.ndarray | None, bool]:
        """The values to use (the last ones for a lost frame, None before any) and whether they are new."""
        if values is None:
            return self.last_values, False
        self.last_values = values
        return values, True

    def quaternions(self, frame: Motion) -> np.ndarray:
        q = qnormalize(frame.rotations[0])
        flip = np.zeros(len(q), bool) if self._previous_q is None else np.sum(q * self._previous_q, -1) < 0
        self._flipped = flip if self._flipped is None else self._flipped ^ flip
        self._previous_q = q
        return np.where(self._flipped[:, None], -q, q)


class LiveSmoother:
    """One or two recordings' frames (rows of channel values, one hierarchy) smoothed as they
    come: ``push`` a row (with ``views=2``, one row of each recording), get back the output rows
    now ready (none during the first seconds, while the smoother's parameters are fitted; then
    each row ``lag`` frames after it went in); ``finish`` returns the rest. A row that is no
    frame (None) is a lost frame of that recording: the smoother predicts through it, or takes
    the other recording alone. The output is on view A's frames (its channels that are not
    smoothed)."""

    def __init__(self, header: BvhHeader, frame_time: str, lag: int, name: str = "live", precision: int = 6,
                 views: int = 1):
        if views not in (1, 2):
            raise ValueError(f"a stream holds one or two recordings, got {views}")
        self.header, self.frame_time, self.lag, self.name, self.precision = header, frame_time, lag, name, precision
        self.views = [_View() for _ in range(views)]
        self.writer: BvhWriter | None = None
        self.first: Motion | None = None
        self.rotations: SelfTuningStream | None = None
        self.positions: SelfTuningStream | None = None
        self._frames: list[Motion] = []  # view A's input frames not yet out (their hierarchy, positions' layout)

    def header_lines(self, frames) -> list[str]:
        """The output's lines up to its first frame (after the first push), ``frames`` as its count."""
        if self.writer is None:
            raise RuntimeError("the header is known with the first frame")
        return self.writer.header(frames)

    def push(self, values: np.ndarray | None, values_b: np.ndarray | None = None) -> list[str]:
        """One frame's channel values (C,) of each recording, or None for a lost frame (the
        recording's previous frame held, not used)."""
        rows = [values, values_b][:len(self.views)]
        held = [view.held(None if r is None else np.asarray(r, float)) for view, r in zip(self.views, rows)]
        if self.first is None and held[0][0] is None:
            raise UserError("the stream's first frame of view A is lost: nothing to begin from")
        frames = [None if v is None else self._frame(v) for v, _ in held]
        if self.first is None:
            self._begin(frames[0])
        self._frames.append(frames[0])
        if len(self.views) == 1:
            a, valid = self.views[0].quaternions(frames[0]), held[0][1]
            ready = self.rotations.push(a, np.zeros_like(a), valid, False)
            moved = self.positions.push(_columns(frames[0])[0], np.zeros((self._width, 3)), valid, False)
            return self._rows(ready, moved)
        (_, valid_a), (_, valid_b) = held
        a = self.views[0].quaternions(frames[0])
        if frames[1] is None:  # no frame of B yet: A's as a placeholder, not used
            b, b_columns = a, _columns(frames[0])[0]
        else:
            b, b_columns = self.views[1].quaternions(frames[1]), _columns(frames[1])[0]
        ready = self.rotations.push(a, b, valid_a, valid_b)
        moved = self.positions.push(_columns(frames[0])[0], b_columns, valid_a, valid_b)
        return self._rows(ready, moved)

    def finish(self) -> list[str]:
        if self.first is None:
            return []
        return self._rows(self.rotations.finish(), self.positions.finish())

    def _frame(self, values: np.ndarray) -> Motion:
        mode = None if self.first is None else self.first.metadata.get("root_translation")
        return self.header.motion(values[None], self.frame_time, self.name, mode)

    def _begin(self, frame: Motion) -> None:
        self.first = frame
        self.writer = BvhWriter(frame, precision=self.precision)
        self.rotations = SelfTuningStream(frame.fps, self.lag)
        self._width = _columns(frame).shape[1]
        self.positions = SelfTuningStream(frame.fps, self.lag, size=body_size(frame))

    def _rows(self, ready: list[np.ndarray], moved: list[np.ndarray]) -> list[str]:
        if len(ready) != len(moved):
            raise AssertionError("the rotations and positions streams share their fit span and lag")
        if not ready:
            return []
        frames, self._frames = self._frames[:len(ready)], self._frames[len(ready):]
        view = _concat(frames)
        estimate = view.with_frames(np.stack(ready), view.root_positions, view.fps)
        columns = np.stack(moved)
        translations = None
        if view.translations is not None:
            translations = view.translations.copy()
            translations[:, 1:] = columns[:, 1:]
        positions = Positions(columns[:, 0], translations, None, [])
        return self.writer.rows(merged_motion(view, estimate, estimate, positions))


def _columns(motion: Motion) -> np.ndarray:
    """(T, C, 3) as inference.smooth_positions lays them out: the root, then the translations."""
    if motion.translations is None:
        return motion.root_positions[:, None]
    return np.concatenate([motion.root_positions[:, None], motion.translations[:, 1:]], axis=1)


def _concat(frames: list[Motion]) -> Motion:
    first = frames[0]
    translations = None if first.translations is None else np.concatenate([f.translations for f in frames])
    return first.with_frames(np.concatenate([f.rotations for f in frames]),
                             np.concatenate([f.root_positions for f in frames]), first.fps, translations)


class _Lines:
    """Lines of a file descriptor as they arrive; ``stall_s`` without one calls ``on_stall`` once
    per stall."""

    def __init__(self, fd: int, stall_s: float, on_stall: Callable[[float], None]):
        self.fd, self.stall_s, self.on_stall = fd, stall_s, on_stall
        self.buffer, self.eof, self.partial = b"", False, None

    def __iter__(self):
        while True:
            while b"\n" not in self.buffer and not self.eof:
                waited, stalled = 0.0, False
                while not select.select([self.fd], [], [], self.stall_s)[0]:
                    waited += self.stall_s
                    if not stalled:
                        self.on_stall(waited)
                        stalled = True
                chunk = os.read(self.fd, 1 << 16)
                if not chunk:
                    self.eof = True
                self.buffer += chunk
            if b"\n" in self.buffer:
                line, self.buffer = self.buffer.split(b"\n", 1)
                yield line.decode("utf-8", "replace"), True
                continue
            if self.buffer:
                line, self.buffer = self.buffer, b""
                yield line.decode("utf-8", "replace"), False  # the stream ended without a newline
            return


def run(lag_frames: Callable[[float], int], source: int, out: TextIO, err: TextIO, stall_s: float = 1.0,
        precision: int = 6, views: int = 1) -> int:
    """Read a BVH stream from the file descriptor ``source``, write the smoothed one to ``out``
    (flushed per row); ``lag_frames`` turns the stream's frame rate into the lag; ``views`` 2:
    after the header, the rows alternate between two recordings (view A's frame, then view B's
    frame of the same instant). Messages go to ``err``. Returns the number of frames written."""
    def say(message: str) -> None:
        print(f"motionrnn live: {message}", file=err, flush=True)

    lines = iter(_Lines(source, stall_s, lambda s: say(f"no input for {s:g} s (stalled? waiting)")))
    header_lines: list[str] = []
    number = 0
    for text, _ in lines:
        number += 1
        header_lines.append(text)
        if text.strip().lower().startswith("frame time"):
            break
    else:
        raise DataFormatError(STREAM, "the stream ended before its header did (no 'Frame Time:' line)", number)
    header = read_bvh_header(STREAM, header_lines)
    frames_text = next((t for t in header_lines if t.strip().lower().startswith("frames")), "Frames: 0")
    frame_time = header_lines[-1].split(":", 1)[1].strip()
    try:
        fps = 1.0 / float(frame_time)
    except (ValueError, ZeroDivisionError):
        raise DataFormatError(STREAM, f"expected 'Frame Time: <seconds> > 0', got {header_lines[-1].strip()!r}",
                              number) from None
    smoother = LiveSmoother(header, frame_time, lag_frames(fps), precision=precision, views=views)
    written, started = 0, False

    def emit(rows: list[str]) -> None:
        nonlocal written, started
        if rows and not started:
            out.write("\n".join(smoother.header_lines(frames_text.split(":", 1)[1].strip())) + "\n")
            started = True
        for row in rows:
            out.write(row + "\n")
            out.flush()
        written += len(rows)

    channels = header.num_channels
    pending: list[np.ndarray | None] = []  # the rows of this instant so far (one per view)
    for text, whole in lines:
        number += 1
        fields = text.split()
        if not fields:
            continue
        problem, values = None, None
        if len(fields) != channels:
            problem = (f"the stream ended mid-line ({len(fields)} of {channels} values)" if not whole
                       else f"{len(fields)} values, the hierarchy declares {channels} channels")
        else:
            try:
                values = np.array(fields, dtype=float)
                if not np.all(np.isfinite(values)):
                    problem = "a NaN or infinite value"
            except ValueError:
                problem = "a value that is not a number"
        which = "" if views == 1 else f" (view {'AB'[len(pending)]})"
        if problem is not None and not whole:
            say(f"line {number}{which}: {problem}: that frame is dropped")
            pending = []
            break
        if problem is not None:
            if smoother.first is None and not pending and views == 1:
                say(f"line {number}: {problem}: skipped (no frame before it to hold)")
                continue
            say(f"line {number}{which}: {problem}: taken as a lost frame")
            values = None
        pending.append(values)
        if len(pending) < views:
            continue
        if smoother.first is None and pending[0] is None:
            say(f"line {number - views + 1}: view A's first frame is lost: skipped (no frame before it to hold)")
        else:
            emit(smoother.push(*pending))
        pending = []
    if pending:
        say("the stream ended between view A's and view B's rows of a frame: that frame is dropped")
    emit(smoother.finish())
    return written


def main(lag: int | None, lag_ms: float | None, stall_s: float, views: int = 1) -> None:
    """`motionrnn live`: standard input to standard output."""
    def lag_frames(fps: float) -> int:
        return lag if lag_ms is None else round(lag_ms * fps / 1000)

    started = time.perf_counter()
    frames = run(lag_frames, sys.stdin.fileno(), sys.stdout, sys.stderr, stall_s, views=views)
    print(f"motionrnn live: {frames} frames smoothed in {time.perf_counter() - started:.1f} s", file=sys.stderr)
