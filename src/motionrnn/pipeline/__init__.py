"""The application around the library: configuration (Hydra compose, typed settings), DVC stage
entry points, training with Lightning and MLflow, sweeps, and the evaluation drivers that write
reports/. Nothing outside this package imports it (tests/test_layers.py)."""

import os

# Threads that wait for work sleep instead of spinning, so that two jobs sharing the cores (a second
# training, a parallel sweep) do not burn each other's time: benchmarks/threads.py measures it.
# Before torch is imported (the OpenMP runtime reads it once); a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
