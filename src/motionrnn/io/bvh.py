"""BVH reader and writer for any hierarchy and any channel layout.

Conventions: position channels on a joint other than the root are its translation from its
parent, replacing its OFFSET for that frame (as MotionBuilder and Blender read them); the Motion
holds them in ``translations``. The root's position channels are its world position when they
lie near its OFFSET (MotionBuilder, Blender exports), and are added to the OFFSET when the OFFSET
is far from them (iClone exports: OFFSET at hip height, channels near zero); the reading is kept
in ``metadata['root_translation']``. Rotation channels compose in the order listed
(``Zrotation Yrotation Xrotation`` is R = Rz @ Ry @ Rx), in degrees. The file's layout (channels
per joint, End Sites, the Frame Time as written) is kept in metadata, so that writing a motion
read from a file gives that file back up to float formatting.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motionrnn.errors import DataFormatError
from motionrnn.geometry.quaternion import from_euler, to_euler
from motionrnn.io.files import atomic_output, read_text
from motionrnn.motion import Motion, Skeleton

# Frame rates a recording can have: outside, the Frame Time is a typo (and would make resampling
# allocate absurd arrays).
MIN_FPS, MAX_FPS = 1.0, 1000.0

_CHANNELS = {
    "xposition": ("pos", 0), "yposition": ("pos", 1), "zposition": ("pos", 2),
    "xrotation": ("rot", "X"), "yrotation": ("rot", "Y"), "zrotation": ("rot", "Z"),
}


@dataclass
class _Joint:
    name: str
    parent: int
    line: int
    offset: np.ndarray | None = None
    channels: list[str] = field(default_factory=list)
    end_site: list[float] | None = None


def _tokens(lines: list[str], start: int, stop: int):
    for lineno in range(start, stop):
        for tok in lines[lineno].split():
            yield tok, lineno + 1


def _parse_hierarchy(path: Path, lines: list[str], motion_line: int) -> list[_Joint]:
    joints: list[_Joint] = []
    stack: list[int | None] = []  # joint index per open brace; None for an End Site
    pending: _Joint | None = None  # a joint named but whose brace is not yet open
    in_end_site = False
    toks = _tokens(lines, 0, motion_line)
    seen_root = False
    lineno = 1

    def next_tok(what: str, same_line: bool = False) -> str:
        """The next token; ``same_line``: one on the current line, else ``what`` is missing."""
        try:
            tok, at = next(toks)
        except StopIteration:
            raise DataFormatError(path, f"hierarchy ends while expecting {what} (truncated file?)", lineno) from None
        if same_line and at != lineno:
            raise DataFormatError(path, f"expected {what} on this line", lineno)
        return tok

    for tok, lineno in toks:
        key = tok.upper()
        if key == "HIERARCHY" and not joints:
            continue
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and seen_root:
                raise DataFormatError(path, "only one ROOT is supported", lineno)
            if key == "JOINT" and not stack:
                raise DataFormatError(path, "JOINT outside of the ROOT's braces", lineno)
            if key == "ROOT":
                seen_root = True
            parent = stack[-1] if stack else -1
            if parent is None:
                raise DataFormatError(path, "an End Site cannot have children", lineno)
            name = next_tok(f"the name of the {tok}", same_line=True)
            if name in ("{", "}"):
                raise DataFormatError(path, f"expected the name of the {tok} on this line", lineno)
            pending = _Joint(name, parent, lineno)
        elif key == "END":
            next_tok("'Site'")
            in_end_site = True
        elif tok == "{":
            if pending is not None:
                joints.append(pending)
                stack.append(len(joints) - 1)
                pending = None
            elif in_end_site:
                stack.append(None)
                in_end_site = False
            else:
                raise DataFormatError(path, "'{' without a ROOT, JOINT or End Site before it", lineno)
        elif tok == "}":
            if not stack:
                raise DataFormatError(path, "unbalanced '}'", lineno)
            stack.pop()
        elif key == "OFFSET":
            values = [next_tok("three OFFSET values") for _ in range(3)]
            try:
                offset = [float(v) for v in values]
            except ValueError:
                raise DataFormatError(path, f"OFFSET needs three numbers, got {' '.join(values)}", lineno) from None
            if not np.all(np.isfinite(offset)):
                raise DataFormatError(path, "OFFSET is not finite", lineno)
            if stack and stack[-1] is None:
                parent_joint = joints[_last_joint(stack)]
                parent_joint.end_site = offset
            elif stack:
                joints[stack[-1]].offset = np.array(offset)
            else:
                raise DataFormatError(path, "OFFSET outside of any joint", lineno)
        elif key == "CHANNELS":
            count_tok = next_tok("a channel count")
            if not count_tok.isdigit():
                raise DataFormatError(path, f"CHANNELS needs a count, got {count_tok!r}", lineno)
            names = [next_tok("channel names") for _ in range(int(count_tok))]
            bad = [n for n in names if n.lower() not in _CHANNELS]
            if bad:
                raise DataFormatError(
                    path, f"CHANNELS {count_tok} lists {bad[0]!r}, not a channel name (wrong channel count?)", lineno
                )
            lowered = [n.lower() for n in names]
            repeated = next((n for i, n in enumerate(names) if n.lower() in lowered[:i]), None)
            # An axis rotated twice has no Euler order that the writer can give back; a position twice loses one.
            if repeated is not None:
                raise DataFormatError(path, f"CHANNELS {count_tok} lists {repeated!r} twice; a joint has each "
                                            "channel at most once", lineno)
            if not stack or stack[-1] is None:
                raise DataFormatError(path, "CHANNELS outside of a joint", lineno)
            joints[stack[-1]].channels = names  # as spelled, so that a written file keeps them
        elif key in ("FRAMES:", "FRAMES", "FRAME"):
            raise DataFormatError(path, f"{tok!r} with no MOTION line before it", lineno)
        else:
            raise DataFormatError(path, f"unexpected {_quoted(tok)} in the hierarchy", lineno)
    if not joints:
        raise DataFormatError(path, "no ROOT joint in the hierarchy")
    if stack or pending is not None:
        raise DataFormatError(path, "hierarchy is not closed (truncated file?)", lineno)
    for joint in joints:
        if joint.offset is None:
            raise DataFormatError(path, f"joint {joint.name!r} has no OFFSET", joint.line)
    return joints


def _quoted(text: str, limit: int = 60) -> str:
    """``text`` quoted for a message, cut short: a frame row runs to thousands of characters."""
    text = text.strip()
    return repr(text if len(text) <= limit else text[:limit] + " ...")


def _last_joint(stack: list[int | None]) -> int:
    return next(j for j in reversed(stack) if j is not None)


def _parse_frames(path: Path, lines: list[str], start: int, num_channels: int) -> tuple[np.ndarray, str]:
    """Parse 'MOTION', 'Frames: N', 'Frame Time: dt' and N rows beginning at line index start;
    the frames and the Frame Time as written."""
    header = []
    i = start + 1
    while len(header) < 2 and i < len(lines):
        if lines[i].strip():
            header.append((i, lines[i]))
        i += 1
    if len(header) < 2:
        raise DataFormatError(path, "MOTION section lacks 'Frames:' and 'Frame Time:' (truncated file?)", start + 1)
    (frames_idx, frames_line), (time_idx, time_line) = header
    try:
        label, value = frames_line.split(":")
        assert label.strip().lower() == "frames"
        num_frames = int(value)
    except (ValueError, AssertionError):
        raise DataFormatError(path, f"expected 'Frames: <count>', got {_quoted(frames_line)}", frames_idx + 1) from None
    try:
        label, value = time_line.split(":")
        assert label.strip().lower() == "frame time"
        frame_time = float(value)
        assert frame_time > 0 and np.isfinite(frame_time)
    except (ValueError, AssertionError):
        if ":" not in time_line:  # a row of values where the Frame Time belongs
            raise DataFormatError(path, "no 'Frame Time: <seconds>' line after 'Frames:' (this line holds a frame's "
                                        "values)", time_idx + 1) from None
        raise DataFormatError(path, f"expected 'Frame Time: <seconds> > 0', got {_quoted(time_line)}", time_idx + 1) from None
    fps = 1.0 / frame_time
    if not MIN_FPS <= fps <= MAX_FPS:
        hint = "milliseconds typed as seconds?" if fps < MIN_FPS else f"more than {MAX_FPS:g} fps"
        raise DataFormatError(path, f"Frame Time {value.strip()} s is {fps:.3g} fps: {hint}", time_idx + 1)

    rows = []
    for idx in range(i, len(lines)):
        fields = lines[idx].split()
        if not fields:
            continue
        if len(rows) == num_frames:
            # Refused, not ignored: text after the declared frames is frames that 'Frames:' does
            # not count (they would be lost without a word) or not motion data at all.
            extra = sum(1 for line in lines[idx:] if line.strip())
            raise DataFormatError(path, f"{extra} line(s) after the last of the {num_frames} declared frames "
                                        f"('Frames: {num_frames}' too small, or text that is not a frame)", idx + 1)
        if len(fields) != num_channels:
            last = not any(line.strip() for line in lines[idx + 1 :])
            hint = " (truncated file?)" if last and len(fields) < num_channels else ""
            raise DataFormatError(
                path,
                f"frame {len(rows) + 1} has {len(fields)} values, the hierarchy declares {num_channels} channels{hint}",
                idx + 1,
            )
        rows.append((idx, fields))
    if len(rows) != num_frames:
        raise DataFormatError(
            path, f"'Frames: {num_frames}' but {len(rows)} frame lines follow (truncated file?)", frames_idx + 1
        )
    if num_frames == 0:
        raise DataFormatError(path, "the motion has no frames", frames_idx + 1)
    try:
        values = np.array([fields for _, fields in rows], dtype=float)
    except ValueError:
        values = None
    bad_row = None
    if values is None:
        for idx, fields in rows:
            try:
                [float(v) for v in fields]
            except ValueError:
                bad_row = (idx, "a non-numeric value")
                break
    elif not np.all(np.isfinite(values)):
        first = int(np.argmax(~np.all(np.isfinite(values), axis=1)))
        bad_row = (rows[first][0], "a NaN or infinite value")
    if bad_row is not None:
        raise DataFormatError(path, f"frame line has {bad_row[1]}", bad_row[0] + 1)
    return values, value.strip()


def _fps_from_frame_time(frame_time: float) -> float:
    fps = 1.0 / frame_time
    # Frame times are written with few digits (0.016667 for 60 fps): snap to a whole rate.
    return float(round(fps)) if abs(fps - round(fps)) < 1e-4 * fps else fps


def read_bvh(path: str | Path) -> Motion:
    """Read a BVH file into a Motion with every joint of its hierarchy."""
    path = Path(path)
    lines = read_text(path).splitlines()
    header = _header(path, lines)
    values, frame_time = _parse_frames(path, lines, header.motion_line, header.num_channels)
    return header.motion(values, frame_time, path.stem)


@dataclass
class BvhHeader:
    """A BVH file's hierarchy (what comes before MOTION): enough to turn rows of channel values into
    a Motion, as a file's frames or a stream's (motionrnn.live)."""

    path: Path
    joints: list[_Joint]
    motion_line: int  # the index of the MOTION line

    @property
    def num_channels(self) -> int:
        return sum(len(j.channels) for j in self.joints)

    def motion(self, values: np.ndarray, frame_time: str, name: str, root_translation: str | None = None) -> Motion:
        """The Motion of ``values`` (T, channels) at ``frame_time`` (as written); the root's
        position channels read as ``root_translation`` ('absolute' or 'offset'; None: as the
        values suggest, _root_translation)."""
        return _motion(self.path, self.joints, values, frame_time, name, root_translation)


def _header(path: Path, lines: list[str]) -> BvhHeader:
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None or lines[first].split()[0].upper() != "HIERARCHY":
        raise DataFormatError(path, "a BVH file starts with HIERARCHY", (first or 0) + 1)
    motion_line = next((i for i, line in enumerate(lines) if line.strip().upper() == "MOTION"), None)
    if motion_line is None:
        _parse_hierarchy(path, lines, len(lines))  # a broken hierarchy is the more useful error
        raise DataFormatError(path, "no MOTION section (truncated file?)", len(lines))
    return BvhHeader(path, _parse_hierarchy(path, lines, motion_line), motion_line)


def read_bvh_header(path: str | Path, lines: list[str]) -> BvhHeader:
    """The hierarchy of a BVH text's ``lines`` (up to MOTION at least) named ``path`` in errors."""
    return _header(Path(path), lines)


def _motion(path: Path, joints: list[_Joint], values: np.ndarray, frame_time: str, name: str,
            root_translation: str | None) -> Motion:
    num_frames = len(values)
    offsets = np.stack([j.offset for j in joints])
    rotations = np.empty((num_frames, len(joints), 4))
    translations = np.tile(offsets, (num_frames, 1, 1))
    translating = False
    orders, column = {}, 0
    # Joints sharing a rotation order are converted together: one vectorised call per order.
    groups: dict[str, list[tuple[int, list[int]]]] = {}
    for j, joint in enumerate(joints):
        rot_cols, order = [], ""
        for channel in joint.channels:
            kind, axis = _CHANNELS[channel.lower()]
            if kind == "rot":
                rot_cols.append(column)
                order += axis
            else:
                translations[:, j, axis] = values[:, column]
                translating |= j > 0
            column += 1
        orders[joint.name] = order
        groups.setdefault(order, []).append((j, rot_cols))
    for order, members in groups.items():
        idx = [j for j, _ in members]
        if not order:
            rotations[:, idx] = [1.0, 0.0, 0.0, 0.0]
            continue
        angles = values[:, [c for _, cols in members for c in cols]].reshape(num_frames, len(members), len(order))
        rotations[:, idx] = from_euler(angles, order, degrees=True)

    try:
        skeleton = Skeleton([j.name for j in joints], [j.parent for j in joints], offsets)
    except ValueError as exc:
        raise DataFormatError(path, str(exc)) from None
    metadata = {
        "source": str(path),
        "source_format": "bvh",
        "rotation_orders": orders,
        "channels": {j.name: j.channels for j in joints},
        "end_sites": {j.name: j.end_site for j in joints if j.end_site is not None},
        "frame_time": frame_time,
    }
    root_positions = translations[:, 0].copy()
    root_axes = [_CHANNELS[c.lower()][1] for c in joints[0].channels if _CHANNELS[c.lower()][0] == "pos"]
    if root_axes:
        mode = root_translation or _root_translation(root_positions, offsets[0])
        metadata["root_translation"] = mode
        if mode == "offset":
            root_positions[:, root_axes] += offsets[0, root_axes]
    return Motion(
        name, skeleton, rotations, root_positions.copy(), _fps_from_frame_time(float(frame_time)),
        metadata=metadata, translations=translations if translating else None,
    )


def _root_translation(channels: np.ndarray, offset: np.ndarray) -> str:
    """'absolute' when the root's position channels (T, 3; OFFSET on axes without a channel) lie
    nearer its OFFSET than the origin, typically, else 'offset' (OFFSET + channels)."""
    to_offset = np.median(np.linalg.norm(channels - offset, axis=1))
    to_origin = np.median(np.linalg.norm(channels, axis=1))
    return "absolute" if to_offset <= to_origin else "offset"


def _euler_channels(q: np.ndarray, order: str, previous: np.ndarray | None = None) -> np.ndarray:
    """Angles (T, J, len(order)) in degrees for the rotations q (T, J, 4) of joints that share a
    channel order of one, two or three axes, continuous in time: of the two Euler solutions
    (a, b, c) and (a + 180, 180 - b, c + 180), and their turns by 360, each frame takes the one
    nearest the previous frame's, so that curves do not jump by 360 or flip. Fewer than three
    axes take the leading angles of a three-axis order, exact for rotations about those axes
    (what a file with such joints holds). ``previous``: the angles (J, 3) of the frame before the
    first (frames written in chunks go on as one); default: the first frame's first solution."""
    full = order + "".join(a for a in "XYZ" if a not in order)
    first = to_euler(q, full, degrees=True)
    if len(order) < 3:
        return first[..., : len(order)]
    second = first + [180.0, 0.0, 180.0]
    second[..., 1] = 180.0 - first[..., 1]
    options = np.stack([first, second], axis=2)  # (T, J, 2, 3)
    out = np.empty_like(first)
    previous = first[0] if previous is None else previous
    joints = np.arange(q.shape[1])
    # Frame by frame (each choice depends on the last), all joints at once.
    for t in range(len(first)):
        turned = options[t] + 360.0 * np.round((previous[:, None] - options[t]) / 360.0)
        nearest = np.argmin(np.abs(turned - previous[:, None]).sum(axis=2), axis=1)
        previous = out[t] = turned[joints, nearest]
    return out


def _layout(motion: Motion, default_order: str) -> tuple[list[list[str]], dict, bool]:
    """Per joint its channel names, the End Sites to write, and whether the layout is the
    file's (else: 6 channels on the root, 3 rotations elsewhere, an End Site on every leaf)."""
    skel = motion.skeleton
    source = motion.metadata.get("channels") or {}
    end_sites = motion.metadata.get("end_sites", {})
    if all(name in source for name in skel.names):
        return [list(source[name]) for name in skel.names], end_sites, True
    source_orders = motion.metadata.get("rotation_orders", {})
    channels = []
    for j, name in enumerate(skel.names):
        order = source_orders.get(name, default_order).upper()
        order = order if sorted(order) == ["X", "Y", "Z"] else default_order
        pos = ["Xposition", "Yposition", "Zposition"] if j == 0 else []
        channels.append(pos + [f"{axis}rotation" for axis in order])
    has_child = set(int(p) for p in skel.parents[1:])
    leaves = {name: end_sites.get(name, [0.0, 0.0, 0.0]) for j, name in enumerate(skel.names) if j not in has_child}
    return channels, leaves, False


def write_bvh(motion: Motion, path: str | Path, default_order: str = "ZYX", precision: int = 6) -> None:
    """Write a Motion as BVH. A motion read from a BVH file (and not reduced to fewer joints) is
    written in that file's layout: its channels per joint in their order, its End Sites and its
    Frame Time. Others get 6 channels on the root and 3 rotation channels elsewhere, in each
    joint's source rotation order when it has three axes, else ``default_order``."""
    writer = BvhWriter(motion, default_order, precision)
    text = "\n".join(writer.header(motion.num_frames)) + "\n" + "\n".join(writer.rows(motion)) + "\n"
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


class BvhWriter:
    """write_bvh's text of a motion's layout: the header, and the frame rows of the motion or of
    later frames on its skeleton, chunk by chunk (a stream's: motionrnn.live), the Euler angles of
    each chunk continuous with the chunk before, as one file's are."""

    def __init__(self, motion: Motion, default_order: str = "ZYX", precision: int = 6):
        skel = motion.skeleton
        self.motion, self.precision = motion, precision
        channels, self.end_sites, from_file = _layout(motion, default_order)
        self.root_mode = motion.metadata.get("root_translation", "offset") if from_file else "offset"
        self.channels = channels
        self.kinds = [[_CHANNELS[c.lower()] for c in names] for names in channels]
        self.orders = ["".join(axis for kind, axis in joint if kind == "rot") for joint in self.kinds]
        children: list[list[int]] = [[] for _ in range(skel.num_joints)]
        for j, p in enumerate(skel.parents):
            if p >= 0:
                children[int(p)].append(j)
        self.children = children
        self.written_order: list[int] = []
        self.hierarchy = self._hierarchy()
        self._previous: dict[str, np.ndarray] = {}  # per rotation order: the last frame's angles

    def _hierarchy(self) -> list[str]:
        skel, fmt = self.motion.skeleton, f"{{:.{self.precision}f}}"

        def vec(v) -> str:
            return " ".join(fmt.format(x) for x in v)

        # Depth-first with an explicit stack (hierarchies can be deeper than Python's recursion limit).
        out = ["HIERARCHY"]
        stack: list[tuple[int, int, bool]] = [(0, 0, False)]  # joint, depth, closing
        while stack:
            j, depth, closing = stack.pop()
            pad = "\t" * depth
            name = skel.names[j]
            if closing:
                if name in self.end_sites:
                    out += [f"{pad}\tEnd Site", pad + "\t{", f"{pad}\t\tOFFSET {vec(self.end_sites[name])}", pad + "\t}"]
                out.append(pad + "}")
                continue
            self.written_order.append(j)
            out += [f"{pad}{'ROOT' if j == 0 else 'JOINT'} {name}", pad + "{", f"{pad}\tOFFSET {vec(skel.offsets[j])}"]
            out.append(f"{pad}\tCHANNELS {len(self.channels[j])} {' '.join(self.channels[j])}".rstrip())
            stack.append((j, depth, True))
            stack.extend((c, depth + 1, False) for c in reversed(self.children[j]))
        return out

    def header(self, frames) -> list[str]:
        """The lines up to the first frame, with ``frames`` as the Frames: count."""
        return [*self.hierarchy, "MOTION", f"Frames: {frames}", f"Frame Time: {_frame_time(self.motion)}"]

    def rows(self, motion: Motion) -> list[str]:
        """One line per frame of ``motion`` (on this writer's skeleton), after the frames before."""
        skel = self.motion.skeleton
        translations = motion.translations
        angles = {}
        for order in set(self.orders) - {""}:
            group = [j for j in range(skel.num_joints) if self.orders[j] == order]
            values = _euler_channels(motion.rotations[:, group], order, self._previous.get(order))
            if len(values):
                self._previous[order] = values[-1]
            for j, joint_values in zip(group, np.moveaxis(values, 1, 0)):
                angles[j] = joint_values
        columns = []
        for j in self.written_order:
            position = None  # only for joints with position channels
            rot = 0
            for kind, axis in self.kinds[j]:
                if kind == "pos":
                    if position is None and j == 0:
                        position = motion.root_positions - (skel.offsets[0] if self.root_mode == "offset" else 0.0)
                    elif position is None:
                        position = translations[:, j] if translations is not None else np.broadcast_to(
                            skel.offsets[j], (motion.num_frames, 3))
                    columns.append(position[:, axis])
                else:
                    columns.append(angles[j][:, rot])
                    rot += 1
        frames = np.stack(columns, axis=1) if columns else np.zeros((motion.num_frames, 0))
        row = " ".join([f"%.{self.precision}f"] * frames.shape[1])  # printf-style: one call per frame
        return [row % tuple(values) for values in frames.tolist()]


def _frame_time(motion: Motion) -> str:
    """The source's Frame Time as written when the frame rate is unchanged, else 1 / fps."""
    written = motion.metadata.get("frame_time")
    if written is not None and _fps_from_frame_time(float(written)) == motion.fps:
        return written
    return f"{1.0 / motion.fps:.8f}"
