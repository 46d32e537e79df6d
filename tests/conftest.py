from __future__ import annotations

import os
from pathlib import Path

# `make test` runs the tests in parallel workers (pytest-xdist), one per core: each worker's
# OpenMP threads sleep when idle and, with several workers, one thread each, so that workers do not
# burn each other's time (benchmarks/threads.py). Before torch is imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest

from motionrnn.geometry.quaternion import qnormalize
from motionrnn.motion import Motion, Skeleton

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "data" / "raw"


def requires_data(*parts: str):
    """Skip a test that needs the real datasets when they are not linked under data/raw."""
    path = RAW.joinpath(*parts)
    return pytest.mark.skipif(
        not path.exists(),
        reason=f"needs the real dataset at {path} (link it: ln -s \"$(realpath ../shared/datasets)\" data/raw)",
    )


# The two runs of the whole pipeline take minutes: started first, they do not leave one worker
# running them alone at the end of the suite.
FIRST = ("tests/test_pipeline_smoke.py", "tests/test_own_data.py")


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: item.nodeid.split("::")[0] not in FIRST)  # stable: the rest keep their order


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def random_quaternions(rng, shape):
    q = qnormalize(rng.normal(size=shape + (4,)))
    return np.where(q[..., :1] < 0, -q, q)


@pytest.fixture
def chain_motion(rng) -> Motion:
    """A five-joint skeleton with a branch, random smooth-ish rotations, 40 frames at 30 fps."""
    skeleton = Skeleton(
        names=["root", "spine", "head", "arm", "hand"],
        parents=[-1, 0, 1, 1, 3],
        offsets=[[0, 0, 0], [0, 1.0, 0], [0, 0.5, 0.1], [0.4, 0.2, 0], [0.3, 0, 0]],
    )
    t = np.linspace(0, 1, 40)[:, None, None]
    axes = rng.normal(size=(1, 5, 3))
    from motionrnn.geometry.quaternion import from_expmap

    rotations = from_expmap(axes * np.sin(2 * np.pi * t) * 0.8)
    root = np.concatenate([t[:, 0] * 2, np.ones((40, 1)), np.zeros((40, 1))], axis=1)
    return Motion("chain", skeleton, rotations, root, 30.0)


@pytest.fixture(scope="module")
def smoke_pipeline(tmp_path_factory):
    """Fixture raw data run through ingest, resample and synthesize_noise (tests.fixtures):
    (root, params) of a pipeline the smoke profile trains on in seconds."""
    from motionrnn.geometry.quaternion import from_expmap
    from tests.fixtures import prepare_pipeline

    rng = np.random.default_rng(0)
    root = tmp_path_factory.mktemp("pipeline")
    skeleton = Skeleton(["root", "spine", "head", "arm", "hand"], [-1, 0, 1, 1, 3],
                        [[0, 0, 0], [0, 1.0, 0], [0, 0.5, 0.1], [0.4, 0.2, 0], [0.3, 0, 0]])
    t = np.linspace(0, 4, 120)[:, None, None]
    chain = Motion("chain", skeleton, from_expmap(rng.normal(size=(1, 5, 3)) * np.sin(2 * np.pi * t) * 0.8),
                   np.zeros((120, 3)), 30.0)
    return root, prepare_pipeline(root, rng, chain)
