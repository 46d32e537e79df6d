"""The motion store: every motion of one dataset in one compressed ``.npz`` file.

One joint topology per store (names and parents written once); per motion its frames (rotations
as float32 quaternions, root positions), fps, subject, action, metadata and rest offsets, since
offsets differ between subjects; per-frame joint translations (``translations``, with
``has_translations`` per motion) only when some motion has them, so stores written before they
existed still load. Motions are concatenated along time and indexed by ``frame_start``. ``info`` holds dataset-level facts (missing files, dropped motions).
"""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.io.files import atomic_output
from motionrnn.motion import Motion, Skeleton

FORMAT_VERSION = 1


def save_store(path: str | Path, motions: list[Motion], info: dict | None = None) -> None:
    if not motions:
        raise ValueError(f"{path}: refusing to write a motion store with no motions")
    skeleton = motions[0].skeleton
    for m in motions:
        if not m.skeleton.same_topology(skeleton):
            raise ValueError(f"{m.name}: joint topology differs from {motions[0].name}; one store holds one topology")
    lengths = np.array([m.num_frames for m in motions])
    arrays = {
        "format_version": np.array(FORMAT_VERSION),
        "joint_names": np.array(skeleton.names),
        "parents": skeleton.parents,
        "offsets": np.stack([m.skeleton.offsets for m in motions]).astype(np.float32),
        "names": np.array([m.name for m in motions]),
        "subjects": np.array([m.subject for m in motions]),
        "actions": np.array([m.action for m in motions]),
        "fps": np.array([m.fps for m in motions], dtype=np.float64),
        "frame_start": np.concatenate([[0], np.cumsum(lengths)]),
        "rotations": np.concatenate([m.rotations for m in motions]).astype(np.float32),
        "root_positions": np.concatenate([m.root_positions for m in motions]).astype(np.float32),
        "metadata": np.array([json.dumps(m.metadata) for m in motions]),
        "info": np.array(json.dumps(info or {})),
    }
    if any(m.translations is not None for m in motions):
        arrays["has_translations"] = np.array([m.translations is not None for m in motions])
        arrays["translations"] = np.concatenate(
            [m.translations if m.translations is not None else np.zeros((m.num_frames, skeleton.num_joints, 3))
             for m in motions]
        ).astype(np.float32)
    with atomic_output(path) as tmp:
        write_npz(tmp, arrays)


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Like np.savez_compressed, but byte-identical for identical arrays (fixed zip timestamps),
    so that DVC sees an unchanged output when nothing changed."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)


# The arrays of a motion store and their shapes (see check_arrays): N motions, F frames, J joints.
STORE_ARRAYS = {
    "names": ("N",), "subjects": ("N",), "actions": ("N",), "fps": ("N",), "metadata": ("N",),
    "joint_names": ("J",), "parents": ("J",), "offsets": ("N", "J", 3),
    "rotations": ("F", "J", 4), "root_positions": ("F", 3), "info": (),
}
TRANSLATION_ARRAYS = {"has_translations": ("N",), "translations": ("F", "J", 3)}


def load_store(path: str | Path) -> tuple[list[Motion], dict]:
    """Motions (float64 in memory) and the store's info dict. A store with missing or
    inconsistent arrays or non-finite values is a DataFormatError naming the file."""
    path = Path(path)
    data = read_npz(path, "motion store")
    if int(data.get("format_version", -1)) != FORMAT_VERSION:
        raise DataFormatError(path, f"motion store format {data.get('format_version')} is not {FORMAT_VERSION}")
    translated = "has_translations" in data or "translations" in data
    check_arrays(path, "motion store", data, {**STORE_ARRAYS, **(TRANSLATION_ARRAYS if translated else {})},
                 finite=("offsets", "fps", "rotations", "root_positions", "translations"))
    if not len(data["names"]):
        raise DataFormatError(path, "the motion store holds no motions")
    try:
        return _motions(data), json.loads(str(data["info"]))
    except ValueError as exc:  # the joint tree (Skeleton), fps > 0 (Motion), metadata and info (JSON)
        raise DataFormatError(path, f"not a valid motion store ({exc})") from None


def _motions(data: dict[str, np.ndarray]) -> list[Motion]:
    names = [str(n) for n in data["joint_names"]]
    motions = []
    starts = data["frame_start"]
    has_translations = data.get("has_translations", np.zeros(len(data["names"]), dtype=bool))
    for i, name in enumerate(data["names"]):
        frames = slice(starts[i], starts[i + 1])
        translations = data["translations"][frames].astype(np.float64) if has_translations[i] else None
        motions.append(
            Motion(
                name=str(name),
                skeleton=Skeleton(names, data["parents"], data["offsets"][i]),
                rotations=data["rotations"][frames].astype(np.float64),
                root_positions=data["root_positions"][frames].astype(np.float64),
                fps=float(data["fps"][i]),
                subject=str(data["subjects"][i]),
                action=str(data["actions"][i]),
                metadata=json.loads(str(data["metadata"][i])),
                translations=translations,
            )
        )
    return motions


def check_arrays(path: Path, what: str, data: dict[str, np.ndarray], shapes: dict[str, tuple],
                 finite: tuple[str, ...]) -> None:
    """Refuse, naming the file, an .npz of items (motions) concatenated along time whose arrays
    do not fit ``shapes``: each named array present, of that shape, where a letter is a size
    that every array using it shares (N items, F frames, J joints); ``frame_start`` the N + 1
    frame indices from 0 to F, rising at every item; the arrays of ``finite`` that are present
    numbers without NaN or infinity (the first bad one named by item and frame). ``names`` is
    the items' names."""
    missing = next((key for key in ("frame_start", *shapes) if key not in data), None)
    if missing is not None:
        raise DataFormatError(path, f"not a {what}: it lacks the array {missing!r}")
    sizes: dict[str, int] = {}
    for key, shape in shapes.items():
        actual = data[key].shape
        if len(actual) == len(shape):  # the first array with a letter gives its size
            sizes.update((dim, n) for dim, n in zip(shape, actual) if isinstance(dim, str) and dim not in sizes)
        expected = tuple(sizes.get(dim, dim) for dim in shape)
        if actual != expected:
            raise DataFormatError(path, f"{what}: array {key!r} has shape {_shape(actual)}, "
                                        f"expected {_shape(expected)}")
    starts, items, frames = data["frame_start"], data["names"], sizes["F"]
    if (starts.shape != (len(items) + 1,) or not np.issubdtype(starts.dtype, np.integer) or starts[0] != 0
            or np.any(starts[1:] <= starts[:-1]) or starts[-1] != frames):
        raise DataFormatError(path, f"{what}: its frame index 'frame_start' must rise from 0 to {frames} (the frame "
                                    f"count) at each of the {len(items)} motions")
    for key in (k for k in finite if k in shapes):
        values = data[key]
        if not np.issubdtype(values.dtype, np.number):
            raise DataFormatError(path, f"{what}: array {key!r} holds {values.dtype} values, not numbers")
        bad = ~np.isfinite(values).all(axis=tuple(range(1, values.ndim)))  # per item or frame
        if bad.any():
            first = int(np.argmax(bad))
            item = int(np.searchsorted(starts, first, side="right")) - 1 if shapes[key][0] == "F" else first
            frame = f", frame {first - starts[item]}" if shapes[key][0] == "F" else ""
            raise DataFormatError(path, f"{what}: array {key!r} holds NaN or infinite values "
                                        f"(first in motion {str(items[item])!r}{frame})")


def _shape(shape: tuple) -> str:
    """A shape as numpy prints it, letters unquoted: (F, 5, 4), (3,)."""
    return f"({', '.join(map(str, shape))}{',' if len(shape) == 1 else ''})"


def read_npz(path: str | Path, what: str) -> dict[str, np.ndarray]:
    """Every array of an .npz file (no pickles), or a DataFormatError saying what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise DataFormatError(path, f"no such {what} (run the stage that writes it first: dvc repro)")
    if not zipfile.is_zipfile(path):  # else np.load guesses a pickle or a bare .npy and fails obscurely
        raise DataFormatError(path, f"not a readable {what}: not an .npz archive (empty, truncated or another format)")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        raise DataFormatError(path, f"not a readable {what} ({type(exc).__name__}: {exc})") from None
