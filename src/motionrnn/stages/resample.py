"""DVC stage `resample`: every motion store to the common frame rate, plus the data summary."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from motionrnn.config import dataset_configs, get, load_params
from motionrnn.data.resample import resample
from motionrnn.data.summary import dataset_summary
from motionrnn.errors import ConfigError
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store, save_store
from motionrnn.stages import run_stage

log = logging.getLogger("motionrnn.resample")


def _min_frames(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(key, f"must be a positive integer, got {value!r}")
    return value


def main() -> None:
    cfg = load_params()
    fps = get(cfg, "resample.fps")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or fps <= 0:
        raise ConfigError("resample.fps", f"must be a positive number, got {fps!r}")
    default_min = _min_frames(get(cfg, "resample.min_frames"), "resample.min_frames")
    summary = {}
    for ds in dataset_configs(cfg):
        name = ds["name"]
        # A dataset's own minimum (a folder of short takes for the smoother) overrides the default.
        key = "resample.min_frames" if ds.get("min_frames") is None else f"{name}.min_frames"
        min_frames = default_min if ds.get("min_frames") is None else _min_frames(ds["min_frames"], key)
        motions, info = load_store(Path(get(cfg, "paths.ingested")) / f"{name}.npz")
        kept, dropped = [], []
        for motion in motions:
            out = resample(motion, fps)
            (kept if out.num_frames >= min_frames else dropped).append(out)
        if not kept:
            raise ConfigError(key, f"dataset '{name}': every motion is shorter than {min_frames} frames at {fps} fps")
        info = dict(info, dropped_short=[m.name for m in dropped])
        save_store(Path(get(cfg, "paths.resampled")) / f"{name}.npz", kept, info=info)
        summary[name] = dataset_summary(kept, info, dropped, min_frames)
        log.info("%s: %d motions at %g fps, %d too short", name, len(kept), fps, len(dropped))
        if dropped:
            print(f"resample: {name}: dropped {len(dropped)} of {len(motions)} motions shorter than {min_frames} "
                  f"frames at {fps:g} fps ({key}); listed in reports/data/summary.json", file=sys.stderr)
    write_text(Path(get(cfg, "paths.reports")) / "data" / "summary.json", json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    run_stage(main)
