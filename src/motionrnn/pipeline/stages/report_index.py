"""DVC stage `report_index`: reports/README.md, the index of the current results, from the files
the evaluation stages wrote."""

from __future__ import annotations

from pathlib import Path

from motionrnn.pipeline.config import load_settings
from motionrnn.pipeline.results_index import write_index
from motionrnn.pipeline.stages import run_stage


def main() -> None:
    write_index(Path(load_settings().paths.reports))


if __name__ == "__main__":
    run_stage(main)
