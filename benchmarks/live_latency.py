"""End-to-end latency of `motionrnn live` through a pipe, on one core: a noisy recording of a CMU
take (100 joints, resampled to the stream's rate) written line by line at its frame rate, as a
capture streams it, into `motionrnn live --lag N` pinned to one core (taskset, one thread); each
output row timed as it arrives. Latency of a frame = when its smoothed row came out minus when
its row went in, in frames of the stream; after the fit span (the first ONLINE_FIT_SECONDS, which
the smoother buffers to fit its parameters) it must stay within lag + 2 frames. Also the
process's CPU time per frame. ``--views 2``: two noisy recordings (seeds 1 and 2) in one stream,
their rows alternating (`motionrnn live --views 2`), both rows of a frame written at its time; a
frame's latency counts from its second row. Run by hand on an otherwise idle machine:

    python benchmarks/live_latency.py [--fps 120] [--lags 0 4 8] [--views 1] [--take data/raw/cmu/iclone/001_01.bvh]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from motionrnn.markdown import table_lines

ROOT = Path(__file__).resolve().parents[1]


def stream_text(take: Path, fps: float, views: int = 1) -> str:
    """The stream: a header, then each frame's row of each of ``views`` noisy recordings."""
    from motionrnn.data.capture import at_rate
    from motionrnn.inference import synthetic_recording
    from motionrnn.io.bvh import write_bvh
    from motionrnn.io.readers import read_motion

    clean = at_rate(read_motion(take), fps)
    texts = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, views + 1):
            write_bvh(synthetic_recording(clean, seed=seed), Path(tmp) / "stream.bvh")
            texts.append((Path(tmp) / "stream.bvh").read_text().splitlines())
    first = texts[0].index("MOTION") + 3
    return "\n".join(texts[0][:first] + [row for rows in zip(*(t[first:] for t in texts)) for row in rows]) + "\n"


def measure(text: str, fps: float, lag: int, views: int = 1) -> dict:
    lines = text.splitlines()
    first = lines.index("MOTION") + 3
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    command = ["taskset", "-c", "0", sys.executable, "-m", "motionrnn.cli", "live", "--lag", str(lag),
               "--views", str(views)]
    process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, bufsize=1, env=env)
    arrived: list[float] = []

    def read():
        for line in process.stdout:
            arrived.append(time.perf_counter())

    reader = threading.Thread(target=read)
    reader.start()
    process.stdin.write("\n".join(lines[:first]) + "\n")
    process.stdin.flush()
    sent, start = [], time.perf_counter() + 0.5  # the process's start-up first
    rows_in = lines[first:]
    for k in range(len(rows_in) // views):
        delay = start + k / fps - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        process.stdin.write("".join(row + "\n" for row in rows_in[k * views:(k + 1) * views]))
        process.stdin.flush()
        sent.append(time.perf_counter())
    process.stdin.close()
    reader.join()
    err = process.stderr.read()
    process.wait()
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    rows = arrived[first:]  # the header's lines come first
    if len(rows) != len(sent):
        raise RuntimeError(f"{len(sent)} frames in, {len(rows)} out: {err}")
    span = max(2, round(5.0 * fps))
    latency = (np.array(rows) - np.array(sent)) * fps  # frames
    settle = round(fps)  # the fit's frames go out at once: one second to catch up with the stream
    after = latency[span + settle:len(sent) - lag]  # then on, before the end's flush
    behind = latency[span:span + settle]
    return {"lag": lag, "frames": len(sent), "fit_span_frames": span, "settle_frames": settle,
            "catch_up_max_frames": float(behind.max()),
            "latency_frames": {"median": float(np.median(after)), "p95": float(np.percentile(after, 95)),
                               "max": float(after.max())},
            "within_lag_plus_2": bool(after.max() <= lag + 2), "startup_latency_s": float(latency[0] / fps),
            "cpu_s_total": usage.ru_utime + usage.ru_stime}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fps", type=float, default=120.0)
    parser.add_argument("--lags", type=int, nargs="+", default=[0, 4, 8])
    parser.add_argument("--views", type=int, choices=(1, 2), default=1)
    parser.add_argument("--take", type=Path, default=ROOT / "data" / "raw" / "cmu" / "iclone" / "001_01.bvh")
    parser.add_argument("--output", type=Path, default=None,
                        help="default: reports/benchmarks/live_latency.md (live_latency_two_views.md with --views 2)")
    args = parser.parse_args()
    if args.output is None:
        args.output = ROOT / "reports" / "benchmarks" / ("live_latency.md" if args.views == 1 else "live_latency_two_views.md")
    text = stream_text(args.take, args.fps, args.views)
    joints = sum(1 for line in text.splitlines() if line.strip().startswith(("ROOT", "JOINT")))
    results, cpu_before, load_before = [], 0.0, os.getloadavg()[0]
    for lag in args.lags:
        result = measure(text, args.fps, lag, args.views)
        result["cpu_ms_per_frame"] = 1000 * (result["cpu_s_total"] - cpu_before) / result["frames"]
        cpu_before = result["cpu_s_total"]
        results.append(result)
        print(json.dumps(result))
    command = shlex.join(["python", "benchmarks/live_latency.py", *sys.argv[1:]])
    recordings = ("A noisy recording (`motionrnn noisy` model, seed 1)" if args.views == 1 else
                  "Two noisy recordings (`motionrnn noisy` model, seeds 1 and 2), their rows alternating,")
    lines = ["# `motionrnn live`: latency through a pipe, one core" + ("" if args.views == 1 else ", two views"), "",
             f"Written by `{command}` ({time.strftime('%Y-%m-%d')}). {recordings} "
             f"of `{args.take.relative_to(ROOT) if args.take.is_relative_to(ROOT) else args.take}` at {args.fps:g} fps, "
             f"{joints} joints, {results[0]['frames']} frames, written into `taskset -c 0 motionrnn live --lag N"
             f"{'' if args.views == 1 else ' --views 2'}` at its frame rate; latency of a frame: its smoothed row's "
             f"arrival minus its row's{'' if args.views == 1 else ' (the second of its two)'}, in frames. The first "
             f"{results[0]['fit_span_frames']} frames (the fit span) come out together once it has arrived (their "
             "latency is the start-up's), and the next second catches up with the stream (its largest latency: "
             "'catching up'); the table's latency is of the frames after that, up to the last lag frames "
             "(flushed at the end).", ""]
    rows = []
    for r in results:
        lat = r["latency_frames"]
        rows.append([f"{r['lag']}", f"{lat['median']:.2f}", f"{lat['p95']:.2f}", f"{lat['max']:.2f}",
                     "yes" if r["within_lag_plus_2"] else "NO", f"{r['startup_latency_s']:.2f}",
                     f"{r['catch_up_max_frames']:.1f}", f"{r['cpu_ms_per_frame']:.2f}"])
    lines += table_lines(["lag (frames)", "median", "p95", "max", "within lag + 2", "start-up (s)",
                          "catching up (frames)", "CPU per frame (ms)"], rows)
    lines += ["", f"One frame lasts {1000 / args.fps:.2f} ms: a CPU time per frame below that keeps up (it counts "
              "the process's start-up too). The machine's load average (1 min) before and after: "
              f"{load_before:.2f} and {os.getloadavg()[0]:.2f} (about 1 is this benchmark alone; above it other work "
              "shared the cores, and the latencies are upper bounds).", ""]
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines))
    args.output.with_suffix(".json").write_text(json.dumps(results, indent=2) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
