"""Acclaim ASF (skeleton) and AMC (motion) reader, as used by the CMU mocap database.

Each ASF bone becomes a joint placed at the bone's start; its rest offset from the parent joint
is the parent bone's direction * length, and a leaf bone's own vector becomes its End Site.
A bone's rotation is C M C^-1, with C the bone's ``axis`` rotation and M the AMC degrees of
freedom, both composed in their listed order (``axis ... XYZ`` rotates about X first). Lengths
stay in the file's unit (``metadata['length_scale']`` holds the ASF's ``:units length``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.geometry.quaternion import from_euler, qconj, qmul
from motionrnn.io.files import read_text
from motionrnn.motion import Motion, Skeleton


@dataclass
class AsfBone:
    name: str
    direction: np.ndarray
    length: float
    axis: np.ndarray  # degrees (or radians, per the units)
    axis_order: str
    dofs: list[str]  # e.g. ['rx', 'ry', 'rz'] or ['tx', ..., 'rz'] for the root


@dataclass
class AsfSkeleton:
    path: Path
    bones: dict[str, AsfBone]
    children: dict[str, list[str]]
    degrees: bool
    length_scale: float


def _extrinsic_quat(angles: np.ndarray, order: str, degrees: bool) -> np.ndarray:
    """Rotations applied about fixed axes in ``order`` (first letter first)."""
    return from_euler(angles[..., ::-1], order[::-1], degrees=degrees)


_DOFS = {"tx", "ty", "tz", "rx", "ry", "rz", "l"}


def read_asf(path: str | Path) -> AsfSkeleton:
    path = Path(path)
    text = read_text(path)
    lines = text.splitlines()
    section = None
    bones: dict[str, AsfBone] = {}
    children: dict[str, list[str]] = {}
    units = {"length": 1.0, "angle": "deg"}
    root = {"order": ["tx", "ty", "tz", "rx", "ry", "rz"], "axis": "XYZ", "orientation": np.zeros(3)}
    bone: dict | None = None

    def fail(lineno: int, message: str):
        raise DataFormatError(path, message, lineno)

    def axis_order(lineno: int, order: str) -> str:
        if sorted(order.upper()) != ["X", "Y", "Z"]:
            fail(lineno, f"axis order {order!r} is not an order of X, Y and Z")
        return order.upper()

    def dofs(lineno: int, names: list[str]) -> list[str]:
        unknown = [d for d in names if d.lower() not in _DOFS]
        if unknown:
            fail(lineno, f"unknown degrees of freedom {unknown}; known: {sorted(_DOFS)}")
        return [d.lower() for d in names]

    for lineno, raw in enumerate(lines, start=1):
        fields = raw.split()
        if not fields or fields[0].startswith("#"):
            continue
        head = fields[0].lower()
        if head.startswith(":"):
            section = head
            continue
        try:
            if section == ":units" and head in units and len(fields) > 1:
                units[head] = float(fields[1]) if head == "length" else fields[1].lower()
            elif section == ":root":
                if head == "order":
                    root["order"] = dofs(lineno, fields[1:])
                elif head == "axis":
                    root["axis"] = axis_order(lineno, fields[1])
                elif head == "orientation":
                    root["orientation"] = np.array([float(v) for v in fields[1:4]])
            elif section == ":bonedata":
                if head == "begin":
                    bone = {"dofs": [], "line": lineno}
                elif head == "end":
                    if bone is None or "name" not in bone:
                        fail(lineno, "bone 'end' without a 'begin' and a 'name'")
                    for key in ("direction", "length", "axis"):
                        if key not in bone:
                            fail(bone["line"], f"bone {bone['name']!r} has no '{key}'")
                    bones[bone["name"]] = AsfBone(
                        bone["name"], bone["direction"], bone["length"], bone["axis"], bone["axis_order"], bone["dofs"]
                    )
                    bone = None
                elif bone is not None:
                    if head == "name":
                        bone["name"] = fields[1]
                    elif head == "direction":
                        bone["direction"] = np.array([float(v) for v in fields[1:4]])
                    elif head == "length":
                        bone["length"] = float(fields[1])
                    elif head == "axis":
                        bone["axis"] = np.array([float(v) for v in fields[1:4]])
                        bone["axis_order"] = axis_order(lineno, fields[4]) if len(fields) > 4 else "XYZ"
                    elif head == "dof":
                        bone["dofs"] = dofs(lineno, fields[1:])
            elif section == ":hierarchy" and head not in ("begin", "end"):
                parent = fields[0]
                for child in fields[1:]:
                    if child not in bones:
                        fail(lineno, f"hierarchy names unknown bone {child!r}")
                    if any(child in kids for kids in children.values()):  # also what would close a cycle
                        fail(lineno, f"bone {child!r} has a second parent {parent!r}")
                    children.setdefault(parent, []).append(child)
                if parent != "root" and parent not in bones:
                    fail(lineno, f"hierarchy names unknown bone {parent!r}")
        except (ValueError, IndexError):
            fail(lineno, f"cannot read {raw.strip()!r}")
    if not bones:
        raise DataFormatError(path, "no :bonedata bones")
    if "root" not in children:
        raise DataFormatError(path, "no :hierarchy line for 'root'")
    bones["root"] = AsfBone("root", np.zeros(3), 0.0, root["orientation"], root["axis"], root["order"])
    return AsfSkeleton(path, bones, children, units["angle"].startswith("deg"), units["length"])


def _joint_order(asf: AsfSkeleton) -> list[str]:
    order, stack = [], ["root"]
    while stack:
        name = stack.pop()
        order.append(name)
        stack.extend(reversed(asf.children.get(name, [])))
    return order


def read_amc(path: str | Path, asf: AsfSkeleton, fps: float) -> Motion:
    """Read an AMC file on the skeleton ``asf``; AMC files do not store their frame rate."""
    path = Path(path)
    text = read_text(path)
    names = _joint_order(asf)
    values: dict[str, list[list[float]]] = {name: [] for name in names}
    degrees = asf.degrees
    frames = 0
    frame_bones: set[str] = set()
    first_frame_bones: set[str] | None = None
    frame_line = 0

    def close_frame():
        nonlocal first_frame_bones
        if frames == 0:
            return
        if first_frame_bones is None:
            first_frame_bones = set(frame_bones)
        elif frame_bones != first_frame_bones:
            lost = sorted(first_frame_bones - frame_bones) or sorted(frame_bones - first_frame_bones)
            raise DataFormatError(path, f"frame {frames} lacks or adds bones {lost} (truncated file?)", frame_line)

    for lineno, raw in enumerate(text.splitlines(), start=1):
        fields = raw.split()
        if not fields or fields[0].startswith("#"):
            continue
        if fields[0].startswith(":"):
            if fields[0].upper() == ":RADIANS":
                degrees = False
            elif fields[0].upper() == ":DEGREES":
                degrees = True
            continue
        if len(fields) == 1 and fields[0].isdigit():
            close_frame()
            frames += 1
            frame_bones = set()
            frame_line = lineno
            continue
        name = fields[0]
        if frames == 0:
            raise DataFormatError(path, f"bone line before the first frame number: {raw.strip()!r}", lineno)
        if name not in asf.bones:
            raise DataFormatError(path, f"unknown bone {name!r} (not in {asf.path.name})", lineno)
        dofs = asf.bones[name].dofs
        if len(fields) - 1 != len(dofs):
            raise DataFormatError(path, f"bone {name!r} has {len(fields) - 1} values, its dof needs {len(dofs)}", lineno)
        try:
            row = [float(v) for v in fields[1:]]
        except ValueError:
            raise DataFormatError(path, f"non-numeric value for bone {name!r}", lineno) from None
        if not np.all(np.isfinite(row)):
            raise DataFormatError(path, f"NaN or infinite value for bone {name!r}", lineno)
        values[name].append(row)
        frame_bones.add(name)
    close_frame()
    if frames == 0:
        raise DataFormatError(path, "no frames")

    rotations = np.tile([1.0, 0.0, 0.0, 0.0], (frames, len(names), 1))
    root_positions = np.zeros((frames, 3))
    for j, name in enumerate(names):
        bone = asf.bones[name]
        if not values[name]:
            rot_local = None
        else:
            data = np.asarray(values[name])
            rot_axes = [d for d in bone.dofs if d.startswith("r")]
            rot_cols = [bone.dofs.index(d) for d in rot_axes]
            for k, d in enumerate(bone.dofs):
                if d.startswith("t") and name == "root":
                    root_positions[:, "xyz".index(d[1])] = data[:, k]
            rot_local = _extrinsic_quat(data[:, rot_cols], "".join(d[1] for d in rot_axes).upper(), degrees) if rot_axes else None
        if rot_local is not None:
            c = _extrinsic_quat(bone.axis, bone.axis_order, asf.degrees)
            rotations[:, j] = qmul(qmul(c, rot_local), qconj(c))
    index = {name: j for j, name in enumerate(names)}
    parents = [-1] + [index[p] for name in names[1:] for p, kids in asf.children.items() if name in kids]
    offsets = np.zeros((len(names), 3))
    for j, name in enumerate(names[1:], start=1):
        parent = asf.bones[names[parents[j]]]
        offsets[j] = parent.direction * parent.length
    end_sites = {
        name: (asf.bones[name].direction * asf.bones[name].length).tolist()
        for name in names
        if name != "root" and not asf.children.get(name)
    }
    metadata = {
        "source": str(path),
        "source_format": "asfamc",
        "skeleton_file": str(asf.path),
        "length_scale": asf.length_scale,
        "end_sites": end_sites,
    }
    return Motion(path.stem, Skeleton(names, parents, offsets), rotations, root_positions, fps, metadata=metadata)
