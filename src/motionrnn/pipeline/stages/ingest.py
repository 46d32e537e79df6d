"""DVC stage `ingest`: raw files of every configured dataset -> one motion store each."""

from __future__ import annotations

import logging
from pathlib import Path

from motionrnn.data.ingest import ingest_dataset
from motionrnn.io.store import save_store
from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.stages import run_stage

log = logging.getLogger("motionrnn.ingest")


def main() -> None:
    settings = load_settings()
    out_dir = Path(settings.paths.ingested)
    for ds in settings.datasets():
        result = ingest_dataset(ds)
        save_store(out_dir / f"{ds.name}.npz", result.motions, info=result.info())
        log.info(
            "%s: %d motions, %d missing files%s", ds.name, len(result.motions), len(result.missing_files),
            f" ({', '.join(result.missing_files)})" if result.missing_files else "",
        )


if __name__ == "__main__":
    run_stage(main)
