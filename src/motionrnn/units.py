"""The length unit of a motion file, told from its skeleton. Files do not say which unit they use
(BVH OFFSETs are bare numbers), but a person is a person: the largest extent of a human skeleton
at rest (its height, or its arm span in a T-pose) is about 1 to 2.5 metres, and the units in use
(millimetres, centimetres, metres, inches, CMU's inches / 0.45) put that extent far apart from
one another. Smoothing needs no unit (it scales by the body's size); what is told in
millimetres (MPJPE, acceleration error) does."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionrnn.motion import Skeleton

# The units tried, in order of preference where two fit (100 units: centimetres before inches).
UNITS = (("millimetres", 1.0), ("centimetres", 10.0), ("metres", 1000.0), ("inches", 25.4),
         ("CMU units (inches / 0.45)", 25.4 / 0.45))
HUMAN_EXTENT_MM = (900.0, 2600.0)  # a standing child to a tall adult's T-pose, joint to joint
DEFAULT = ("centimetres", 10.0)    # what a file that does not look human is taken to be in


@dataclass(frozen=True)
class Unit:
    """A file's unit: its name, millimetres per file unit, and whether the skeleton told it
    (``guessed``: it looked human in this unit) or it is DEFAULT (it looks human in none)."""

    name: str
    mm: float
    extent: float  # the skeleton's largest extent at rest, in file units
    guessed: bool

    def describe(self) -> str:
        """One line for the user."""
        if self.guessed:
            return (f"lengths taken as {self.name} (the skeleton spans {self.extent:.4g} units at rest, "
                    f"{self.extent * self.mm / 1000:.2f} m so); give the unit to say otherwise")
        return (f"lengths taken as {self.name}: the skeleton's {self.extent:.4g} units at rest look like a person "
                "in no usual unit; give the unit if that is wrong")


def rest_extent(skeleton: Skeleton) -> float:
    """The largest extent (file units) of the skeleton's joints at rest, along any axis; 0 for a
    skeleton of one joint or of zero offsets."""
    rest = np.zeros((skeleton.num_joints, 3))
    for j, parent in enumerate(skeleton.parents):
        if parent >= 0:
            rest[j] = rest[parent] + skeleton.offsets[j]
    extent = float(np.ptp(rest, axis=0).max()) if len(rest) else 0.0
    return extent if np.isfinite(extent) else 0.0


def file_unit(skeleton: Skeleton) -> Unit:
    """The unit of a file with this skeleton: the first of UNITS in which it looks human
    (HUMAN_EXTENT_MM), else DEFAULT."""
    extent = rest_extent(skeleton)
    low, high = HUMAN_EXTENT_MM
    for name, mm in UNITS:
        if low <= extent * mm <= high:
            return Unit(name, mm, extent, True)
    return Unit(*DEFAULT, extent, False)


def folder_unit(root: str | Path, pattern: str) -> Unit:
    """The unit of a folder of motion files on one skeleton (a dataset of format bvh): that of
    the first file matching ``pattern`` that reads."""
    from motionrnn.errors import UserError
    from motionrnn.io.readers import read_motion

    files = sorted(Path(root).glob(pattern))
    for path in files:
        try:
            return file_unit(read_motion(path).skeleton)
        except UserError:  # unreadable: the dataset's on_bad_file decides later; the next one tells
            continue
    raise UserError(f"{root}: no readable file matching {pattern!r} to tell the unit from")
