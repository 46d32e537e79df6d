"""Run several commands at once, one process each: their output relayed line by line under each
one's name, and the first to fail stops the others (so that a broken job does not leave its
sibling running for half an hour before anyone sees the error)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from typing import IO

from motionrnn.errors import UserError

STOP_WAIT_S = 10.0  # how long a stopped process has to exit on SIGTERM before it is killed


def _relay(name: str, stream: IO[str], lock: threading.Lock) -> None:
    for line in stream:
        with lock:
            sys.stderr.write(f"[{name}] {line}")
            sys.stderr.flush()


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def run_side_by_side(commands: dict[str, list[str]], poll_s: float = 0.2) -> None:
    """Run every command of ``commands`` (name -> argv) at once and wait for all of them. The
    first that exits with a nonzero status stops the rest and raises a UserError naming it (its
    own output, relayed above, says why); an interrupt stops them all."""
    lock = threading.Lock()
    running: dict[str, subprocess.Popen] = {}
    relays = []
    failed: tuple[str, int] | None = None
    try:
        for name, argv in commands.items():
            process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
            running[name] = process
            relay = threading.Thread(target=_relay, args=(name, process.stdout, lock), daemon=True)
            relay.start()
            relays.append(relay)
        while running and failed is None:
            for name, process in list(running.items()):
                status = process.poll()
                if status is None:
                    continue
                del running[name]
                if status != 0:
                    failed = (name, status)
                    break
            time.sleep(poll_s)
    finally:
        for process in running.values():
            _stop(process)
        for relay in relays:
            relay.join(STOP_WAIT_S)
    if failed is not None:
        name, status = failed
        stopped = f"; stopped: {', '.join(running)}" if running else ""
        raise UserError(f"{name} failed with exit status {status} (its output above, marked [{name}]){stopped}")
