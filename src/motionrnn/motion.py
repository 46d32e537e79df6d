"""The two types every module exchanges: a Skeleton and a Motion on it."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from motionrnn.errors import UserError

from motionrnn.geometry.kinematics import forward_kinematics, global_rotations
from motionrnn.geometry.quaternion import make_continuous, qconj, qmul, qnormalize, qrotate


@dataclass(frozen=True)
class Skeleton:
    """Joint names, parent indices (-1 for the root, parents before children) and rest offsets
    (J, 3) of each joint from its parent, in the source's length unit."""

    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "parents", np.asarray(self.parents, dtype=np.int64))
        object.__setattr__(self, "offsets", np.asarray(self.offsets, dtype=float))
        n = len(self.names)
        if len(set(self.names)) != n:
            dupes = sorted({x for x in self.names if self.names.count(x) > 1})
            raise ValueError(f"joint names must be unique, repeated: {dupes}")
        if self.parents.shape != (n,) or self.offsets.shape != (n, 3):
            raise ValueError(
                f"skeleton of {n} joints needs parents ({n},) and offsets ({n}, 3), "
                f"got {self.parents.shape} and {self.offsets.shape}"
            )
        if n and (self.parents[0] != -1 or np.any(self.parents[1:] >= np.arange(1, n)) or np.any(self.parents[1:] < 0)):
            raise ValueError("joint 0 must be the only root and every parent must precede its child")

    @property
    def num_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def same_topology(self, other: "Skeleton") -> bool:
        return self.names == other.names and np.array_equal(self.parents, other.parents)


@dataclass
class Motion:
    """A motion clip: local joint rotations as unit quaternions (w, x, y, z) of shape (T, J, 4),
    the root joint's world position (T, 3), the frame rate, and descriptive metadata.

    ``translations`` (T, J, 3), when set, is each joint's per-frame translation from its parent
    (it replaces the rest offset in forward kinematics; the root's row is unused): a BVH file
    with position channels on joints other than the root. None when only the root translates.
    """

    name: str
    skeleton: Skeleton
    rotations: np.ndarray
    root_positions: np.ndarray
    fps: float
    subject: str = ""
    action: str = ""
    metadata: dict = field(default_factory=dict)
    translations: np.ndarray | None = None

    def __post_init__(self):
        self.rotations = np.asarray(self.rotations, dtype=float)
        self.root_positions = np.asarray(self.root_positions, dtype=float)
        t, j = self.rotations.shape[:2] if self.rotations.ndim == 3 else (None, None)
        if self.rotations.ndim != 3 or self.rotations.shape[2] != 4 or j != self.skeleton.num_joints:
            raise ValueError(
                f"{self.name}: rotations must be (frames, {self.skeleton.num_joints}, 4), got {self.rotations.shape}"
            )
        if self.root_positions.shape != (t, 3):
            raise ValueError(f"{self.name}: root_positions must be ({t}, 3), got {self.root_positions.shape}")
        if not self.fps > 0:
            raise ValueError(f"{self.name}: fps must be positive, got {self.fps}")
        if self.translations is not None:
            self.translations = np.asarray(self.translations, dtype=float)
            if self.translations.shape != (t, j, 3):
                raise ValueError(f"{self.name}: translations must be ({t}, {j}, 3), got {self.translations.shape}")

    @property
    def num_frames(self) -> int:
        return len(self.rotations)

    @property
    def duration_s(self) -> float:
        return self.num_frames / self.fps

    def positions(self) -> np.ndarray:
        """World positions (T, J, 3) of every joint by forward kinematics."""
        return forward_kinematics(
            self.rotations, self.root_positions, self.skeleton.offsets, self.skeleton.parents, self.translations
        )

    def with_frames(
        self, rotations: np.ndarray, root_positions: np.ndarray, fps: float, translations: np.ndarray | None = None
    ) -> "Motion":
        """The motion with new frames. Its translations are kept when the frame count is the same;
        a motion with translations and a new frame count needs its new translations."""
        if translations is None and self.translations is not None:
            if len(rotations) != self.num_frames:
                raise ValueError(f"{self.name}: new frames of a motion with joint translations need translations")
            translations = self.translations
        return replace(
            self, rotations=rotations, root_positions=root_positions, fps=fps, metadata=dict(self.metadata),
            translations=translations,
        )

    def take(self, frames) -> "Motion":
        """The motion at the given frame indices or slice (same frame rate)."""
        translations = None if self.translations is None else self.translations[frames]
        return self.with_frames(self.rotations[frames], self.root_positions[frames], self.fps, translations)


def canonicalize(motion: Motion) -> Motion:
    """Normalise every quaternion and make each joint's sequence sign-continuous in time."""
    rotations = make_continuous(qnormalize(motion.rotations), axis=0)
    return replace(motion, rotations=rotations)


def select_joints(motion: Motion, keep: list[str]) -> Motion:
    """Keep only the named joints, folding the dropped ones into the kept ones.

    Each kept joint gets the rotation relative to its nearest kept ancestor, so world rotations
    are exact. Its rest offset becomes the per-motion mean of its position in that ancestor's
    frame: exact whenever the dropped joints in between do not move (twist and share bones,
    a static scene root); otherwise the largest position error is recorded in metadata.
    If the root is dropped, the first kept joint (which must be an ancestor of all the others)
    becomes the root and its world position the root position.
    """
    skel = motion.skeleton
    missing = [name for name in keep if name not in skel.names]
    if missing:
        raise KeyError(missing)
    kept = sorted({skel.index(name) for name in keep})
    if list(kept) == list(range(skel.num_joints)):
        return motion
    kept_set = set(kept)

    def kept_ancestor(j: int) -> int:
        p = skel.parents[j]
        while p >= 0 and p not in kept_set:
            p = skel.parents[p]
        return int(p)

    ancestors = [kept_ancestor(j) for j in kept]
    roots = [j for j, a in zip(kept, ancestors) if a < 0]
    if len(roots) != 1:
        names = [skel.names[j] for j in roots]
        raise ValueError(f"the kept joints must form one tree, but these have no kept ancestor: {names}")

    world_rot = global_rotations(motion.rotations, skel.parents)
    world_pos = motion.positions()
    new_index = {old: new for new, old in enumerate(kept)}
    parents = np.array([-1 if a < 0 else new_index[a] for a in ancestors])
    rotations = np.empty((motion.num_frames, len(kept), 4))
    offsets = np.zeros((len(kept), 3))
    max_error = 0.0
    for new, (old, anc) in enumerate(zip(kept, ancestors)):
        if anc < 0:
            rotations[:, new] = world_rot[:, old]
            offsets[new] = skel.offsets[old] if old == 0 else 0.0
            continue
        inv_anc = qconj(world_rot[:, anc])
        rotations[:, new] = qmul(inv_anc, world_rot[:, old])
        local_offset = qrotate(inv_anc, world_pos[:, old] - world_pos[:, anc])
        offsets[new] = local_offset.mean(axis=0)
        max_error = max(max_error, float(np.abs(local_offset - offsets[new]).max(initial=0.0)))
    skeleton = Skeleton([skel.names[j] for j in kept], parents, offsets)
    metadata = dict(motion.metadata, fold_max_offset_error=max_error)
    # The source file's channel layout no longer applies to the selected joints.
    for key in ("channels", "root_translation"):
        metadata.pop(key, None)
    return replace(
        motion,
        skeleton=skeleton,
        rotations=rotations,
        root_positions=world_pos[:, roots[0]],
        metadata=metadata,
        translations=None,
    )


def embed_joints(full: Motion, part: Motion) -> Motion:
    """The inverse of select_joints: ``full``'s hierarchy and frames, with the rotations of the
    joints that ``part`` holds replaced so that each one's rotation relative to its nearest
    joint in ``part`` (its world rotation, for part's root) is part's. The other joints keep
    full's local rotations; root positions stay full's."""
    skel = full.skeleton
    column = {name: k for k, name in enumerate(part.skeleton.names)}
    unknown = [name for name in column if name not in skel.names]
    if unknown:
        raise ValueError(f"{part.name}: joints {unknown} are not in {full.name}'s hierarchy")
    if part.num_frames != full.num_frames:
        raise ValueError(f"{part.name} has {part.num_frames} frames, {full.name} {full.num_frames}")
    local = full.rotations.copy()
    world = np.empty_like(local)
    nearest_kept = np.full(skel.num_joints, -1)  # per joint, its nearest ancestor-or-self in part
    for j, p in enumerate(skel.parents):
        parent_world = world[:, p] if p >= 0 else None
        if skel.names[j] in column:
            anc = nearest_kept[p] if p >= 0 else -1
            q = part.rotations[:, column[skel.names[j]]]
            world[:, j] = q if anc < 0 else qmul(world[:, anc], q)
            local[:, j] = world[:, j] if p < 0 else qmul(qconj(parent_world), world[:, j])
            nearest_kept[j] = j
        else:
            world[:, j] = local[:, j] if p < 0 else qmul(parent_world, local[:, j])
            nearest_kept[j] = nearest_kept[p] if p >= 0 else -1
    return replace(full, rotations=make_continuous(local, axis=0), metadata=dict(full.metadata))


def varying_joints(motions: list[Motion], min_degrees: float) -> list[str]:
    """The joints, present in every motion, whose rotation turns more than ``min_degrees`` away
    from its first frame in some motion, plus their deepest common ancestor so that they form
    one tree (select_joints). The others are static and fold into their parents exactly. The
    motions may differ in static joints (a scene root present in some files only)."""
    skeleton = motions[0].skeleton
    common = [n for n in skeleton.names if all(n in m.skeleton.names for m in motions[1:])]
    largest = dict.fromkeys(common, 0.0)
    for motion in motions:
        q = qnormalize(motion.rotations)
        cos_half = np.clip(np.abs(np.sum(q * q[:1], axis=-1)), 0.0, 1.0)
        angles = np.degrees(2 * np.arccos(cos_half)).max(axis=0)
        for name in common:
            largest[name] = max(largest[name], float(angles[motion.skeleton.index(name)]))
    moving = [n for n in common if largest[n] > min_degrees]
    if not moving:
        return common[:1]

    def line(name: str) -> list[str]:  # the joint and its ancestors, deepest first
        j, out = skeleton.index(name), []
        while j >= 0:
            out.append(skeleton.names[j])
            j = int(skeleton.parents[j])
        return out

    shared = set(common).intersection(*(line(n) for n in moving))
    top = next((n for n in line(moving[0]) if n in shared), None)  # None: select_joints will say why
    return [n for n in skeleton.names if n in moving or n == top]


def listed(names: list[str], shown: int = 8) -> str:
    """Names for a message: all of them, or the first ``shown`` and how many more."""
    return str(names) if len(names) <= shown else f"{names[:shown]} and {len(names) - shown} more"


def check_same_skeleton(a: Motion, b: Motion) -> None:
    """Two recordings of one performance must share their hierarchy; the error names the joints."""
    if a.skeleton.same_topology(b.skeleton):
        return
    only_a = [n for n in a.skeleton.names if n not in b.skeleton.names]
    only_b = [n for n in b.skeleton.names if n not in a.skeleton.names]
    where = (f"joints only in {a.name}: {listed(only_a)}; joints only in {b.name}: {listed(only_b)}" if only_a or only_b
             else "the same joints with other parents or in another order")
    raise UserError(f"{a.metadata.get('source', a.name)} and {b.metadata.get('source', b.name)} have different "
                    f"skeletons ({where})")
