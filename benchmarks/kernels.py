"""What pinning the CPU kernels costs (motionrnn/kernels.py): the same predictor training, the `cpu`
profile's model on the pipeline's Human3.6M data, once with the kernels pinned to AVX2 (the
default) and once with MOTIONRNN_NATIVE_KERNELS=1 (the host's own), one after the other, one
thread each; their wall time and whether every weight came out equal. Run by hand on an otherwise
idle machine, after `dvc repro resample synthesize_noise`:

    python benchmarks/kernels.py [--steps 150] [--output reports/benchmarks/kernels.md]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    line = next((line for line in text.splitlines() if line.startswith("flags")), "")
    return set(line.split(":", 1)[-1].split())


def environment(native: bool) -> dict[str, str]:
    """This process's environment without any kernel setting, then the switch for ``native``."""
    from motionrnn.kernels import OFF, PINNED

    env = {k: v for k, v in os.environ.items() if k not in PINNED and k != OFF}
    return {**env, OFF: "1"} if native else env


def train(name: str, steps: int, out: Path, native: bool) -> float:
    env = environment(native)
    command = [sys.executable, "-m", "motionrnn.pipeline.stages.train", "predictor", "--name", name,
               f"trainer.max_steps={steps}", "trainer.val_every_n_epochs=10", "trainer.threads=1",
               f"mlflow.tracking_uri=sqlite:///{out / 'mlflow.db'}", f"paths.models={out / 'models'}",
               f"paths.reports={out / 'reports'}"]
    started = time.perf_counter()
    subprocess.run(command, cwd=ROOT, env=env, check=True, capture_output=True)
    return time.perf_counter() - started


def capability(native: bool) -> str:
    env = environment(native)
    code = "import motionrnn, torch; print(torch.backends.cpu.get_cpu_capability())"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True).stdout.strip()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--output", type=Path, default=ROOT / "reports" / "benchmarks" / "kernels.md")
    args = parser.parse_args()
    import torch

    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        seconds = {mode: train(mode, args.steps, out, mode == "native") for mode in ("pinned", "native")}
        load_after = os.getloadavg()[0]
        weights = {mode: torch.load(out / "models" / mode / "last.ckpt", weights_only=False)["state_dict"]
                   for mode in seconds}
    pinned, native = weights["pinned"], weights["native"]
    equal = all(torch.equal(pinned[k], native[k]) for k in pinned)
    largest = max(float((pinned[k] - native[k]).abs().max()) for k in pinned)
    flags = cpu_flags()
    facts = {"steps": args.steps, "seconds": {k: round(v, 1) for k, v in seconds.items()}, "weights_equal": equal,
             "largest_weight_difference": largest, "avx2": "avx2" in flags,
             "avx512": sorted(f for f in flags if f.startswith("avx512")),
             "torch_capability": {"pinned": capability(False), "native": capability(True)},
             "processor": platform.processor() or platform.machine(), "torch": torch.__version__,
             "load_average_1min": [round(load_before, 2), round(load_after, 2)]}
    command = shlex.join(["python", "benchmarks/kernels.py", *sys.argv[1:]])
    # Not at the top: importing the package pins this process's kernels, and main imports torch first.
    from motionrnn.markdown import table_lines

    table = table_lines(["kernels", "torch's CPU capability", "wall time (s)"],
                        [[label, f"{facts['torch_capability'][mode]}", f"{facts['seconds'][mode]}"]
                         for mode, label in (("pinned", "pinned (default)"), ("native", "native"))])
    lines = ["# Pinned CPU kernels: what they cost", "", f"Written by `{command}` "
             f"({time.strftime('%Y-%m-%d')}). The predictor (`cpu` profile model, one thread) trained "
             f"{args.steps} steps with the kernels pinned to AVX2 (`motionrnn/kernels.py`, the default) and with "
             "`MOTIONRNN_NATIVE_KERNELS=1`, one after the other.", "", *table, "",
             f"Weights equal: {'yes, every tensor' if equal else f'no (largest difference {largest:.3g})'}. Host: "
             f"AVX2 {'yes' if facts['avx2'] else 'no'}, AVX-512 {', '.join(facts['avx512']) or 'none'}; "
             f"torch {facts['torch']}. The machine's load average (1 min) before and after: "
             f"{facts['load_average_1min'][0]} and {facts['load_average_1min'][1]} (about 1 is this benchmark "
             "alone: above it, other work shared the cores and the times are upper bounds).", "",
             "On a host without AVX-512 both runs use the same kernels: equal weights and equal time are what "
             "pinning must give there; on an AVX-512 host this table shows the speed given up.", ""]
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines))
    args.output.with_suffix(".json").write_text(json.dumps(facts, indent=2) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
