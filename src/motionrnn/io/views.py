"""Noisy view sets, in memory and on disk: for each motion of a split, its clean quaternions and
two noisy views (data/noise.py synthesizes them)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.io.files import atomic_output
from motionrnn.io.store import check_arrays, read_npz, write_npz

_VIEWS = ("a", "b")


@dataclass
class NoisyView:
    """One noisy recording of a motion.

    rotations (T, J, 4) are the noisy quaternions (zero where ``valid`` is False); lost (T, J)
    marks lost-tracking joints; valid (T,) marks frames the view holds; scales are the drawn
    thB, thI, thL; dead is True when the whole view is noise or missing.
    """

    rotations: np.ndarray
    lost: np.ndarray
    valid: np.ndarray
    scales: dict[str, float]
    dead: bool = False


@dataclass
class NoisySet:
    """For each motion of a split: its name, clean quaternions (T, J, 4) and views A and B."""

    names: list[str]
    clean: list[np.ndarray]
    views: list[tuple[NoisyView, NoisyView]]

    def __len__(self) -> int:
        return len(self.names)


def save_noisy_set(path: str | Path, data: NoisySet, info: dict | None = None) -> None:
    lengths = [len(c) for c in data.clean]
    arrays = {
        "names": np.array(data.names),
        "frame_start": np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        "clean": np.concatenate(data.clean).astype(np.float32),
        "info": np.array(json.dumps(info or {})),
    }
    for i, v in enumerate(_VIEWS):
        views = [pair[i] for pair in data.views]
        arrays[f"rotations_{v}"] = np.concatenate([x.rotations for x in views]).astype(np.float32)
        arrays[f"lost_{v}"] = np.concatenate([x.lost for x in views])
        arrays[f"valid_{v}"] = np.concatenate([x.valid for x in views])
        arrays[f"scales_{v}"] = np.array([[x.scales["bias"], x.scales["imprecision"], x.scales["lost"]] for x in views])
        arrays[f"dead_{v}"] = np.array([x.dead for x in views])
    with atomic_output(path) as tmp:
        write_npz(tmp, arrays)


# The arrays of a noisy view set and their shapes (store.check_arrays): N motions, F frames, J joints.
NOISY_SET_ARRAYS = {"names": ("N",), "clean": ("F", "J", 4), "info": ()} | {
    f"{key}_{v}": shape for v in _VIEWS
    for key, shape in (("rotations", ("F", "J", 4)), ("lost", ("F", "J")), ("valid", ("F",)), ("scales", ("N", 3)),
                       ("dead", ("N",)))
}


def load_noisy_set(path: str | Path) -> tuple[NoisySet, dict]:
    """The set and its info dict; one with missing or inconsistent arrays or non-finite values
    is a DataFormatError naming the file."""
    data = read_npz(path, "noisy view set")
    check_arrays(Path(path), "noisy view set", data, NOISY_SET_ARRAYS,
                 finite=("clean", *(f"{key}_{v}" for key in ("rotations", "scales") for v in _VIEWS)))
    try:
        return _noisy_set(data), json.loads(str(data["info"]))
    except ValueError as exc:  # info (JSON)
        raise DataFormatError(path, f"not a valid noisy view set ({exc})") from None


def _noisy_set(data: dict[str, np.ndarray]) -> NoisySet:
    starts = data["frame_start"]
    spans = [slice(starts[i], starts[i + 1]) for i in range(len(data["names"]))]
    views = []
    for i, span in enumerate(spans):
        pair = []
        for v in _VIEWS:
            bias, imprecision, lost = data[f"scales_{v}"][i]
            pair.append(
                NoisyView(
                    rotations=data[f"rotations_{v}"][span].astype(np.float64),
                    lost=data[f"lost_{v}"][span],
                    valid=data[f"valid_{v}"][span],
                    scales={"bias": float(bias), "imprecision": float(imprecision), "lost": float(lost)},
                    dead=bool(data[f"dead_{v}"][i]),
                )
            )
        views.append(tuple(pair))
    return NoisySet([str(n) for n in data["names"]], [data["clean"][s].astype(np.float64) for s in spans], views)
