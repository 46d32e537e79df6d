"""One thin entry point per DVC stage: read params.yaml, call the library, write outputs."""

from __future__ import annotations

import logging
import sys
from typing import Callable

from motionrnn.errors import UserError


def run_stage(main: Callable[[], None]) -> None:
    """Run a stage; a user error becomes one line on stderr and exit status 2."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        main()
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
