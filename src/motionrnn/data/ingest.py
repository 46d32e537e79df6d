"""Read every motion of one dataset config into Motions on the joints the model sees."""

from __future__ import annotations

import csv
import logging
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from motionrnn.data.dataset_config import DatasetConfig
from motionrnn.errors import ConfigError, UserError
from motionrnn.io.asfamc import read_amc, read_asf
from motionrnn.io.bvh import read_bvh
from motionrnn.io.h36m import read_h36m_expmap
from motionrnn.motion import Motion, canonicalize, check_same_skeleton, select_joints, varying_joints

log = logging.getLogger(__name__)

# With `joints: auto`, a joint that never turns more than this from its first frame is static
# (twist, share and scene bones, unused fingers): it is folded into its parent, which is exact.
# 1 degree sits well above the exact zeros of such bones and below any limb's motion.
STATIC_JOINT_DEGREES = 1.0


@dataclass
class IngestResult:
    motions: list[Motion]
    missing_files: list[str] = field(default_factory=list)
    skipped_files: dict[str, str] = field(default_factory=dict)
    test_root: str | None = None   # the dataset's test_root, whose motions are test_motions
    test_motions: list[str] = field(default_factory=list)

    def info(self) -> dict:
        info = {"source_motions": len(self.motions), "missing_files": self.missing_files, "skipped_files": self.skipped_files}
        if self.test_root is not None:
            info.update(test_root=self.test_root, test_motions=self.test_motions)
        return info


def _require_dir(ds: DatasetConfig, key: str) -> Path:
    if getattr(ds, key) == "???":  # Hydra's mark of a required value nobody set
        raise ConfigError(f"{ds.name}.{key}", "must be set to the dataset's folder (e.g. dataset.root=/path/to/folder)")
    root = Path(str(getattr(ds, key)))
    if not root.is_dir():
        raise UserError(
            f"dataset '{ds.name}': folder {root} does not exist (config key '{key}'; "
            "link the raw data with: make link-data DATA=/path/to/datasets)"
        )
    return root


def _cmu_index(ds: DatasetConfig) -> dict[tuple[int, int], dict[str, str]]:
    """Trial descriptions and frame rates from the CMU database listing, when configured."""
    path = ds.index
    if not path or not Path(path).is_file():
        return {}
    with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:  # -sig: a BOM would hide 'Subject'
        rows = csv.DictReader(f)
        index = {}
        for row in rows:
            try:
                index[(int(row["Subject"]), int(row["Trial #"]))] = row
            except (KeyError, ValueError):
                continue
    return index


_TRIAL = re.compile(r"^(\d+)_(\d+)$")


def _describe_cmu(motion: Motion, index: dict) -> Motion:
    match = _TRIAL.match(motion.name)
    if match:
        subject, trial = int(match[1]), int(match[2])
        motion.subject = str(subject)
        row = index.get((subject, trial))
        if row:
            motion.action = row.get("Motion Description", "").strip()
    return motion


def _h36m_files(ds: DatasetConfig, key: str) -> tuple[list[tuple[Path, str, str]], list[str]]:
    root = _require_dir(ds, key)
    found, missing = [], []
    for subject in ds.subjects:
        for action in ds.actions:
            for sub in ds.subsequences:
                stem = root / str(subject) / f"{action}_{sub}"
                path = next((p for p in (stem.with_suffix(".txt"), Path(f"{stem}.txt.gz")) if p.is_file()), None)
                if path is None:
                    missing.append(f"{subject}/{action}_{sub}")
                else:
                    found.append((path, str(subject), str(action)))
    return found, missing


def _read_h36m(ds: DatasetConfig, key: str) -> tuple[list[tuple[str, Callable[[], Motion]]], list[str]]:
    files, missing = _h36m_files(ds, key)
    return [(str(p), lambda p=p, s=s, a=a: read_h36m_expmap(p, s, a)) for p, s, a in files], missing


def _glob(ds: DatasetConfig, key: str) -> list[Path]:
    root = _require_dir(ds, key)
    files = sorted(root.glob(str(ds.pattern)))
    if not files:
        raise UserError(f"dataset '{ds.name}': no files match {ds.pattern!r} in {root}")
    return files


def _read_bvh(ds: DatasetConfig, key: str) -> tuple[list[tuple[str, Callable[[], Motion]]], list[str]]:
    index = _cmu_index(ds)
    return [(str(p), lambda p=p: _describe_cmu(read_bvh(p), index)) for p in _glob(ds, key)], []


def _read_asfamc(ds: DatasetConfig, key: str) -> tuple[list[tuple[str, Callable[[], Motion]]], list[str]]:
    index = _cmu_index(ds)
    skeletons: dict[Path, Any] = {}

    def load(amc: Path) -> Motion:
        subject = amc.stem.split("_")[0]
        asf_path = amc.parent / ds.skeleton_pattern.format(subject=subject)
        if asf_path not in skeletons:
            skeletons[asf_path] = read_asf(asf_path)
        match = _TRIAL.match(amc.stem)
        row = index.get((int(match[1]), int(match[2]))) if match else None
        fps = float(row["framerate"]) if row and row.get("framerate") else ds.fps
        return _describe_cmu(read_amc(amc, skeletons[asf_path], fps), index)

    return [(str(p), lambda p=p: load(p)) for p in _glob(ds, key)], []


READERS = {"h36m_expmap": _read_h36m, "bvh": _read_bvh, "asfamc": _read_asfamc}


def ingest_dataset(ds: DatasetConfig) -> IngestResult:
    """Read, select joints, normalise and sign-align every motion that ``ds`` names.

    ``joints`` is ``all``, a list of names, or ``auto``: every joint of all files that moves in
    some motion, and their common ancestor (motion.varying_joints, threshold ``static_joint_degrees``).

    An optional ``test_root`` is a second folder read like ``root`` (same format, pattern and
    joints): its motions are the test split (``test_motions``). Motion names are unique over both.

    A file that cannot be read stops the ingestion with its error unless ``on_bad_file: skip``,
    in which case it is listed in ``skipped_files``.
    """
    keys = ["root"] + (["test_root"] if ds.test_root is not None else [])
    joints = ds.joints
    result = IngestResult([], test_root=ds.test_root)
    source_of: dict[str, str] = {}
    for key in keys:
        loaders, missing = READERS[ds.format](ds, key)
        result.missing_files += missing
        for path, load in loaders:
            try:
                motion = load()
            except UserError as exc:
                if ds.on_bad_file == "fail":
                    raise
                log.warning("skipping %s", exc)
                result.skipped_files[path] = str(exc)
                continue
            if motion.name in source_of:  # splits, stores and reports know a motion by its name
                raise UserError(f"dataset '{ds.name}': {path} and {source_of[motion.name]} are both motion "
                                f"{motion.name!r}; rename one (names must be unique over root and test_root)")
            source_of[motion.name] = path
            if joints not in ("all", "auto"):
                motion = _select(ds, motion, list(joints), path)
            result.motions.append(motion)
            if key == "test_root":
                result.test_motions.append(motion.name)
    if not result.motions:
        raise UserError(f"dataset '{ds.name}': no motion could be read")
    if result.test_root is not None and not result.test_motions:
        raise UserError(f"dataset '{ds.name}': no motion of test_root {result.test_root} could be read")
    if result.test_root is not None and len(result.test_motions) == len(result.motions):
        raise UserError(f"dataset '{ds.name}': no motion of root {ds.root} could be read, only test_root's")
    if joints == "auto":
        threshold = STATIC_JOINT_DEGREES if ds.static_joint_degrees is None else ds.static_joint_degrees
        chosen = varying_joints(result.motions, threshold)
        log.info("%s: joints: auto keeps %d of %d joints (%s)", ds.name, len(chosen),
                 result.motions[0].skeleton.num_joints, ", ".join(chosen))
        try:
            result.motions = [_select(ds, m, chosen, m.metadata.get("source", m.name)) for m in result.motions]
        except ConfigError:  # no tree of moving joints common to all files: name two whose skeletons differ
            _check_one_topology(ds, result.motions)
            raise
    _check_one_topology(ds, result.motions)
    result.motions = [canonicalize(m) for m in result.motions]
    result.test_motions.sort()
    return result


def _select(ds: DatasetConfig, motion: Motion, joints: list[str], path: str) -> Motion:
    try:
        return select_joints(motion, joints)
    except KeyError as exc:
        raise ConfigError(
            f"{ds.name}.joints", f"unknown joint(s) {exc.args[0]} in {path}; its joints are {list(motion.skeleton.names)}"
        ) from None
    except ValueError as exc:
        raise ConfigError(f"{ds.name}.joints", f"{path}: {exc}") from None


def _check_one_topology(ds: DatasetConfig, motions: list[Motion]) -> None:
    for motion in motions[1:]:
        if not motion.skeleton.same_topology(motions[0].skeleton):
            try:
                check_same_skeleton(motions[0], motion)
            except UserError as exc:
                raise UserError(f"dataset '{ds.name}': {exc}; select the same joints (config key "
                                f"'{ds.name}.joints')") from None
