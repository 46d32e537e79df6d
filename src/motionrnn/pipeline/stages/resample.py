"""DVC stage `resample`: every motion store to the common frame rate, plus the data summary."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from motionrnn.data.resample import resample
from motionrnn.data.summary import dataset_summary
from motionrnn.errors import ConfigError
from motionrnn.io.files import write_text
from motionrnn.io.store import load_store, save_store
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.stages import run_stage

log = logging.getLogger("motionrnn.resample")


def main() -> None:
    settings = load_settings()
    fps, paths = settings.resample.fps, settings.paths
    summary = {}
    for ds in settings.datasets():
        # A dataset's own minimum (a folder of short takes for the smoother) overrides the default.
        key, min_frames = ("resample.min_frames", settings.resample.min_frames) if ds.min_frames is None else \
            (f"{ds.name}.min_frames", ds.min_frames)
        motions, info = load_store(Path(paths.ingested) / f"{ds.name}.npz")
        kept, dropped = [], []
        for motion in motions:
            out = resample(motion, fps)
            (kept if out.num_frames >= min_frames else dropped).append(out)
        if not kept:
            raise ConfigError(key, f"dataset '{ds.name}': every motion is shorter than {min_frames} frames at {fps} fps")
        info = dict(info, dropped_short=[m.name for m in dropped])
        save_store(Path(paths.resampled) / f"{ds.name}.npz", kept, info=info)
        summary[ds.name] = dataset_summary(kept, info, dropped, min_frames)
        log.info("%s: %d motions at %g fps, %d too short", ds.name, len(kept), fps, len(dropped))
        if dropped:
            print(f"resample: {ds.name}: dropped {len(dropped)} of {len(motions)} motions shorter than {min_frames} "
                  f"frames at {fps:g} fps ({key}); listed in reports/data/summary.json", file=sys.stderr)
    write_text(Path(paths.reports) / "data" / "summary.json", json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    run_stage(main)
