"""`motionrnn live`: a BVH stream smoothed as it arrives, row for row what `motionrnn smooth
--online --lag N` writes for the same file; bad lines, a stall and an early end said on stderr."""

import subprocess
import sys
import time

import numpy as np
import pytest

from motionrnn.geometry.quaternion import from_expmap, qnormalize
from motionrnn.io.bvh import read_bvh_header, write_bvh
from motionrnn.live import LiveSmoother
from motionrnn.motion import Motion, Skeleton

FPS = 30.0


@pytest.fixture
def recording(rng, tmp_path):
    """A noisy 8-second take (longer than the smoother's fit span) with a moving root, as a file."""
    skeleton = Skeleton(["root", "spine", "head", "arm", "hand"], [-1, 0, 1, 1, 3],
                        [[0, 0, 0], [0, 1.0, 0], [0, 0.5, 0.1], [0.4, 0.2, 0], [0.3, 0, 0]])
    t = np.arange(240)[:, None, None] / FPS
    clean = from_expmap(rng.normal(size=(1, 5, 3)) * np.sin(2 * np.pi * 0.5 * t + rng.uniform(0, 6, (1, 5, 1))))
    root = np.concatenate([np.sin(t[:, 0]), 1 + 0.1 * np.cos(t[:, 0]), 0.5 * t[:, 0]], axis=1)
    noisy = Motion("take", skeleton, qnormalize(clean + rng.normal(0, 0.01, clean.shape)),
                   root + rng.normal(0, 0.005, root.shape), FPS)
    write_bvh(noisy, tmp_path / "take.bvh")
    return tmp_path / "take.bvh"


def cli(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "motionrnn.cli", *args], input=stdin, capture_output=True, text=True)


@pytest.mark.parametrize("lag", [0, 3])
def test_the_stream_is_smoothed_into_the_rows_the_file_path_writes(recording, tmp_path, lag):
    done = cli("smooth", str(recording), "--online", "--lag", str(lag), "-o", str(tmp_path / "file.bvh"))
    assert done.returncode == 0, done.stderr
    live = cli("live", "--lag", str(lag), stdin=recording.read_text())
    assert live.returncode == 0, live.stderr
    assert live.stdout == (tmp_path / "file.bvh").read_text()
    assert "240 frames smoothed" in live.stderr


def test_each_frame_comes_out_lag_frames_after_it_went_in(recording):
    lines = recording.read_text().splitlines()
    motion_line = lines.index("MOTION")
    header = read_bvh_header(recording, lines[:motion_line + 3])
    smoother = LiveSmoother(header, lines[motion_line + 2].split(":")[1].strip(), lag=4)
    rows = [np.array(line.split(), float) for line in lines[motion_line + 3:]]
    out = [len(smoother.push(row)) for row in rows]
    span = 150  # the fit span: 5 s at 30 fps
    assert out[:span - 1] == [0] * (span - 1) and out[span - 1] == span - 4  # the fit, then the frames up to it
    assert out[span:] == [1] * (len(rows) - span)  # then one row out for each row in, 4 behind
    assert len(smoother.finish()) == 4


def test_a_bad_line_is_a_lost_frame_and_an_early_end_is_said(recording):
    text = recording.read_text().splitlines()
    first = text.index("MOTION") + 3
    text[first + 50] = "1 2 nan"
    damaged = "\n".join(text[:-1]) + "\n" + text[-1][:20]  # the last line cut short, no newline
    done = cli("live", stdin=damaged)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert f"line {first + 51}: 3 values, the hierarchy declares" in done.stderr and "taken as a lost frame" in done.stderr
    assert "the stream ended mid-line" in done.stderr
    rows = done.stdout.splitlines()
    assert len(rows) - rows.index("MOTION") - 3 == 239  # every frame but the cut one


def test_a_stream_without_its_header_is_refused_in_one_line():
    done = cli("live", stdin="HIERARCHY\nROOT hips\n{\n")
    assert done.returncode == 2 and "ended before its header did" in done.stderr and "Traceback" not in done.stderr


def test_a_stall_is_said_once_and_the_stream_goes_on():
    import os
    import threading

    from motionrnn.live import _Lines

    read, write = os.pipe()
    stalls = []

    os.write(write, b"one\ntw")  # before the reader starts: the only wait is the one below

    def writer():
        time.sleep(0.6)
        os.write(write, b"o\nthree")
        os.close(write)

    thread = threading.Thread(target=writer)
    thread.start()
    lines = list(_Lines(read, 0.1, stalls.append))
    thread.join()
    os.close(read)
    assert lines == [("one", True), ("two", True), ("three", False)]
    assert len(stalls) == 1 and stalls[0] == pytest.approx(0.1)


def _two_views(recording, tmp_path, rng):
    """View B: another noisy recording of the take (its own noise, same hierarchy), as a file; and
    the stream that interleaves the two files' rows."""
    from motionrnn.io.bvh import read_bvh

    a = read_bvh(recording)
    b = a.with_frames(qnormalize(a.rotations + rng.normal(0, 0.02, a.rotations.shape)),
                      a.root_positions + rng.normal(0, 0.01, a.root_positions.shape), a.fps)
    write_bvh(b, tmp_path / "take_b.bvh")
    lines_a, lines_b = recording.read_text().splitlines(), (tmp_path / "take_b.bvh").read_text().splitlines()
    start = lines_a.index("MOTION") + 3
    rows = [row for pair in zip(lines_a[start:], lines_b[start:]) for row in pair]
    return tmp_path / "take_b.bvh", "\n".join(lines_a[:start] + rows) + "\n"


@pytest.mark.parametrize("lag", [0, 3])
def test_two_interleaved_views_are_fused_into_the_rows_the_file_path_writes(recording, tmp_path, rng, lag):
    view_b, stream = _two_views(recording, tmp_path, rng)
    done = cli("smooth", str(recording), str(view_b), "--online", "--lag", str(lag), "--offset", "0",
               "-o", str(tmp_path / "file.bvh"))
    assert done.returncode == 0, done.stderr
    live = cli("live", "--views", "2", "--lag", str(lag), stdin=stream)
    assert live.returncode == 0, live.stderr
    assert live.stdout == (tmp_path / "file.bvh").read_text()
    alone = cli("live", "--lag", str(lag), stdin=recording.read_text())
    assert alone.stdout != live.stdout  # view B counts


def test_a_bad_row_of_view_b_is_its_lost_frame_and_a_half_frame_at_the_end_is_dropped(recording, tmp_path, rng):
    _, stream = _two_views(recording, tmp_path, rng)
    lines = stream.splitlines()
    start = lines.index("MOTION") + 3
    row = lines[start + 2 * 200 + 1].split()
    lines[start + 2 * 200 + 1] = " ".join(["abc", *row[1:]])  # view B's row of frame 200
    live = cli("live", "--views", "2", stdin="\n".join(lines[:-1]) + "\n")  # the last frame: A's row alone
    assert live.returncode == 0, live.stderr
    assert f"line {start + 2 * 200 + 2} (view B): a value that is not a number: taken as a lost frame" in live.stderr
    assert "ended between view A's and view B's rows" in live.stderr
    assert "239 frames smoothed" in live.stderr
