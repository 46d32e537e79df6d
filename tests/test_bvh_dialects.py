"""BVH fidelity: read -> write -> read gives the same file up to float formatting, over the
dialects animators meet (fixtures written in code), and position channels on any joint stand
for its translation (they replace its OFFSET)."""

import numpy as np
import pytest

from motionrnn.cli import main
from motionrnn.data.resample import resample
from motionrnn.errors import DataFormatError
from motionrnn.io.bvh import read_bvh, write_bvh
from motionrnn.io.store import load_store, save_store
from motionrnn.motion import embed_joints, select_joints
from tests.test_inference import MODEL_JOINTS, smoother_checkpoint

POS = ["Xposition", "Yposition", "Zposition"]


def rot(order: str) -> list[str]:
    return [f"{axis}rotation" for axis in order]


def tree(chains: list[tuple[str, list[str]]]) -> list[tuple[str, str | None]]:
    """(name, parent) in file order from chains hung below named joints (the first below None)."""
    out = []
    for attach, names in chains:
        parent = attach
        for name in names:
            out.append((name, parent))
            parent = name
    return out


def bvh_text(joints, channels, frames=40, frame_time="0.033333", newline="\n", indent="\t", end_sites=True,
             offset=None, values=None, seed=0) -> str:
    """A BVH file: ``joints`` [(name, parent)], ``channels`` name -> channel list (or one list
    for all), offsets from ``offset(name)`` (default random), smooth curves as frame values:
    rotations within +-40 degrees, positions near the OFFSET (``values`` overrides per channel)."""
    rng = np.random.default_rng(seed)
    names = [n for n, _ in joints]
    kids = {n: [c for c, p in joints if p == n] for n in names}
    offsets = {n: (offset(n) if offset else np.round(rng.uniform(-10, 10, 3), 4)) for n in names}
    chans = {n: (channels(n) if callable(channels) else channels) for n in names}
    lines = ["HIERARCHY"]
    order = []
    stack = [(names[0], 0, False)]
    while stack:
        name, depth, closing = stack.pop()
        pad = indent * depth
        if closing:
            if end_sites and not kids[name]:
                lines += [f"{pad}{indent}End Site", f"{pad}{indent}{{", f"{pad}{indent * 2}OFFSET 0 1.5 0",
                          f"{pad}{indent}}}"]
            lines.append(pad + "}")
            continue
        order.append(name)
        lines += [f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}", pad + "{",
                  f"{pad}{indent}OFFSET {' '.join(f'{v:.4f}' for v in offsets[name])}"]
        if chans[name]:
            lines.append(f"{pad}{indent}CHANNELS {len(chans[name])} {' '.join(chans[name])}")
        stack.append((name, depth, True))
        stack += [(c, depth + 1, False) for c in reversed(kids[name])]
    t = np.arange(frames)
    columns = []
    for name in order:
        for ch in chans[name]:
            phase, speed = rng.uniform(0, 6), rng.uniform(0.05, 0.2)
            if values and (name, ch) in values:
                columns.append(values[(name, ch)](t))
            elif ch.endswith("rotation"):
                columns.append(40 * np.sin(speed * t + phase))
            else:
                columns.append(offsets[name]["XYZ".index(ch[0])] + 2 * np.sin(speed * t + phase))
    data = np.stack(columns, axis=1)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {frame_time}"]
    lines += [" ".join(f"{v:.5f}" for v in row) for row in data]
    return newline.join(lines) + newline


def tokens(text: str) -> list:
    out = []
    for tok in text.split():
        try:
            out.append(float(tok))
        except ValueError:
            out.append(tok)
    return out


def assert_same_file(original: str, written: str):
    a, b = tokens(original), tokens(written)
    assert len(a) == len(b)
    for i, (x, y) in enumerate(zip(a, b)):
        if isinstance(x, str) or isinstance(y, str):
            assert x == y, f"token {i}: {x!r} != {y!r}"
        else:
            assert abs(x - y) <= 1e-4 * max(1.0, abs(x)), f"token {i}: {x} != {y}"


def round_trip(tmp_path, text: str, name="take.bvh"):
    src = tmp_path / name
    src.write_bytes(text.encode())
    motion = read_bvh(src)
    out = tmp_path / f"written_{name}"
    write_bvh(motion, out)
    assert_same_file(text, out.read_text())
    again = read_bvh(out)
    assert np.allclose(again.positions(), motion.positions(), atol=1e-4)
    return motion


CMU = tree([(None, ["Hips"]),
            ("Hips", ["LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"]),
            ("Hips", ["RHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]),
            ("Hips", ["LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"]),
            ("Spine1", ["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LeftHandIndex1"]),
            ("LeftHand", ["LThumb"]),
            ("Spine1", ["RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightFingerBase",
                        "RightHandIndex1"]),
            ("RightHand", ["RThumb"])])


def test_cmu_style_31_joints_120_fps(tmp_path):
    assert len(CMU) == 31
    text = bvh_text(CMU, lambda n: POS + rot("ZYX") if n == "Hips" else rot("ZYX"), frame_time=".0083333",
                    offset=lambda n: np.zeros(3) if n == "Hips" else np.array([1.0, -2.0, 0.5]))
    motion = round_trip(tmp_path, text)
    assert motion.fps == 120 and motion.skeleton.num_joints == 31 and motion.translations is None
    assert "Frame Time: .0083333" in (tmp_path / "written_take.bvh").read_text()


def cc_joints() -> list[tuple[str, str | None]]:
    """Character Creator: a scene root RL_BoneRoot above CC_Base_Hip, 99 joints with fingers."""
    chains = [(None, ["RL_BoneRoot", "CC_Base_Hip", "CC_Base_Pelvis"]),
              ("CC_Base_Hip", ["CC_Base_Waist", "CC_Base_Spine01", "CC_Base_Spine02", "CC_Base_NeckTwist01",
                               "CC_Base_NeckTwist02", "CC_Base_Head"])]
    for side in "LR":
        chains.append(("CC_Base_Pelvis", [f"CC_Base_{side}_{b}" for b in ("Thigh", "Calf", "Foot", "ToeBase")]))
        chains.append((f"CC_Base_{side}_Thigh", [f"CC_Base_{side}_ThighTwist01", f"CC_Base_{side}_ThighTwist02"]))
        chains.append(("CC_Base_Spine02", [f"CC_Base_{side}_{b}" for b in ("Clavicle", "Upperarm", "Forearm",
                                                                           "Hand")]))
        for finger in ("Thumb", "Index", "Mid", "Ring", "Pinky"):
            chains.append((f"CC_Base_{side}_Hand", [f"CC_Base_{side}_{finger}{k}" for k in (1, 2, 3, 4)]))
        chains.append((f"CC_Base_{side}_Forearm", [f"CC_Base_{side}_ForearmTwist01",
                                                   f"CC_Base_{side}_ForearmTwist02"]))
        chains.append((f"CC_Base_{side}_Upperarm", [f"CC_Base_{side}_UpperarmTwist01",
                                                    f"CC_Base_{side}_UpperarmTwist02"]))
        chains.append((f"CC_Base_{side}_Foot", [f"CC_Base_{side}_ToeBaseShare{k}" for k in (1, 2, 3, 4)]))
        chains.append(("CC_Base_Head", [f"CC_Base_{side}_Eye", f"CC_Base_{side}_EyeLid"]))
        chains.append(("CC_Base_Head", [f"CC_Base_{side}_Ear{k}" for k in (1, 2)]))
    chains.append(("CC_Base_Head", ["CC_Base_JawRoot", "CC_Base_Tongue01", "CC_Base_Tongue02", "CC_Base_Tongue03"]))
    chains.append(("CC_Base_JawRoot", ["CC_Base_Teeth02"]))
    chains.append(("CC_Base_Head", ["CC_Base_Teeth01"]))
    return tree(chains)


def test_iclone_character_creator_scene_root_above_the_hips(tmp_path):
    joints = cc_joints()
    assert len(joints) == 99
    text = bvh_text(joints, lambda n: POS + rot("ZXY") if n in ("RL_BoneRoot", "CC_Base_Hip") else rot("ZXY"),
                    frame_time="0.016667", indent="    ",
                    offset=lambda n: {"RL_BoneRoot": np.zeros(3), "CC_Base_Hip": np.array([0.0, 105.2, 0.0])}
                    .get(n, np.array([0.0, 8.0, 0.5])))
    motion = round_trip(tmp_path, text)
    assert motion.fps == 60 and motion.translations is not None
    hip = motion.skeleton.index("CC_Base_Hip")
    # The hip's position channels (105.2 + a few cm) are its translation from the scene root.
    assert np.allclose(np.linalg.norm(motion.positions()[:, hip] - motion.root_positions, axis=1),
                       np.linalg.norm(motion.translations[:, hip], axis=1))
    assert 100 < np.linalg.norm(motion.translations[0, hip]) < 110


def test_iclone_root_offset_at_hip_height_is_added_to_its_channels(tmp_path):
    """iClone exports: the root's OFFSET holds the hip height, its channels move around zero."""
    joints = tree([(None, ["CC_Base_Hip", "CC_Base_Waist", "CC_Base_Head"])])
    values = {("CC_Base_Hip", "Yposition"): lambda t: 3 * np.sin(0.1 * t)}
    text = bvh_text(joints, lambda n: POS + rot("ZYX") if n == "CC_Base_Hip" else rot("ZYX"), values=values,
                    offset=lambda n: np.array([0.0, 105.0, 0.0]) if n == "CC_Base_Hip" else np.array([0, 10.0, 0]))
    motion = round_trip(tmp_path, text)
    assert motion.metadata["root_translation"] == "offset"
    assert np.allclose(motion.root_positions[:, 1], 105 + 3 * np.sin(0.1 * np.arange(40)), atol=1e-4)


MOBU = tree([(None, ["Hips"]),
             ("Hips", ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"]),
             ("Hips", ["RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]),
             ("Hips", ["Spine", "Spine1", "Spine2", "Neck", "Head"]),
             ("Spine2", ["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"]),
             ("Spine2", ["RightShoulder", "RightArm", "RightForeArm", "RightHand"])])


def mobu_offset(name):
    return np.array([0.0, 93.5, 0.0]) if name == "Hips" else np.array([0.0, 15.7357, 1.25])


def test_motionbuilder_6_channels_on_every_joint_are_translations_not_added_to_offsets(tmp_path):
    assert len(MOBU) == 22
    constant = {(n, ch): (lambda t, v=mobu_offset(n)["XYZ".index(ch[0])]: np.full(len(t), v))
                for n, _ in MOBU[1:] for ch in POS}
    six = bvh_text(MOBU, POS + rot("ZXY"), frame_time="0.033333", values=constant, offset=mobu_offset, seed=3)
    motion = round_trip(tmp_path, six)
    # 132 data columns, as in the file, and the root channels are its world position near 93.5.
    written = (tmp_path / "written_take.bvh").read_text().splitlines()
    assert len(written[-1].split()) == 132
    assert motion.metadata["root_translation"] == "absolute"
    assert 90 < motion.root_positions[:, 1].mean() < 97
    pos = motion.positions()
    spine, hips = motion.skeleton.index("Spine"), motion.skeleton.index("Hips")
    assert np.allclose(np.linalg.norm(pos[:, spine] - pos[:, hips], axis=1), np.linalg.norm(mobu_offset("Spine")))
    # FK equals the three-channel equivalent: the same rotations on the OFFSETs alone.
    three = motion.with_frames(motion.rotations, motion.root_positions, motion.fps)
    three.translations = None
    assert np.allclose(three.positions(), pos, atol=1e-9)


def test_blender_export_metres_xyz_root_channels_absolute(tmp_path):
    joints = tree([(None, ["Hips", "Spine", "Chest", "Neck", "Head"]), ("Chest", ["Shoulder.L", "UpperArm.L"]),
                   ("Chest", ["Shoulder.R", "UpperArm.R"]), ("Hips", ["Thigh.L", "Shin.L"]),
                   ("Hips", ["Thigh.R", "Shin.R"])])
    sway = {("Hips", ch): (lambda t, v=v: v + 0.05 * np.sin(0.1 * t)) for ch, v in zip(POS, (0.0, 1.02, 0.0))}
    text = bvh_text(joints, lambda n: POS + rot("XYZ") if n == "Hips" else rot("XYZ"), frame_time="0.041667",
                    values=sway,
                    offset=lambda n: np.array([0.0, 1.02, 0.0]) if n == "Hips" else np.array([0.0, 0.12, 0.01]))
    motion = round_trip(tmp_path, text)
    assert motion.fps == 24 and motion.metadata["root_translation"] == "absolute"
    assert 0.9 < motion.root_positions[:, 1].mean() < 1.2


def test_mixamo_names(tmp_path):
    joints = tree([(None, ["mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Neck",
                           "mixamorig:Head", "mixamorig:HeadTop_End"]),
                   ("mixamorig:Spine1", ["mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm"])])
    text = bvh_text(joints, lambda n: POS + rot("ZXY") if n == "mixamorig:Hips" else rot("ZXY"))
    motion = round_trip(tmp_path, text)
    assert motion.skeleton.names[0] == "mixamorig:Hips"


@pytest.mark.parametrize("order", ["XYZ", "ZXY", "ZYX", "YXZ"])
def test_rotation_orders(tmp_path, order):
    joints = tree([(None, ["root", "a", "b", "c"])])
    motion = round_trip(tmp_path, bvh_text(joints, lambda n: POS + rot(order) if n == "root" else rot(order)))
    assert set(motion.metadata["rotation_orders"].values()) == {order}


def test_crlf_line_ends_tabs_and_no_end_sites(tmp_path):
    joints = tree([(None, ["root", "a", "b"]), ("root", ["c"])])
    text = bvh_text(joints, lambda n: POS + rot("ZYX") if n == "root" else rot("ZYX"), newline="\r\n",
                    end_sites=False)
    motion = round_trip(tmp_path, text)
    assert motion.metadata["end_sites"] == {}
    assert "End Site" not in (tmp_path / "written_take.bvh").read_text()


def test_rotation_only_root_one_and_two_axis_joints_and_positions_after_rotations(tmp_path):
    joints = tree([(None, ["root", "knee", "elbow", "slider"])])
    layout = {"root": rot("YXZ"), "knee": rot("X"), "elbow": rot("ZX"), "slider": rot("XYZ") + ["Yposition"]}
    motion = round_trip(tmp_path, bvh_text(joints, layout.get))
    assert motion.metadata["channels"] == layout and "root_translation" not in motion.metadata
    slider = motion.skeleton.index("slider")
    assert not np.allclose(motion.translations[:, slider, 1], motion.skeleton.offsets[slider, 1])


def test_a_1200_deep_hierarchy_is_read_and_written_without_recursion(tmp_path):
    joints = tree([(None, [f"j{k}" for k in range(1200)])])
    motion = round_trip(tmp_path, bvh_text(joints, lambda n: POS + rot("ZYX") if n == "j0" else rot("ZYX"),
                                           frames=2))
    assert motion.skeleton.num_joints == 1200


@pytest.mark.parametrize(("frame_time", "says"), [
    ("1000", "Frame Time 1000 s is 0.001 fps: milliseconds typed as seconds?"),
    ("1e300", "Frame Time 1e300 s is 1e-300 fps: milliseconds typed as seconds?"),
    ("1e-300", "Frame Time 1e-300 s is 1e+300 fps: more than 1000 fps"),
])
def test_absurd_frame_times_are_one_line_errors_naming_file_and_line(tmp_path, frame_time, says, capsys):
    path = tmp_path / "take.bvh"
    path.write_text(bvh_text(tree([(None, ["root", "a"])]), POS + rot("ZYX"), frames=300, frame_time=frame_time))
    with pytest.raises(DataFormatError) as info:
        read_bvh(path)
    assert says in str(info.value) and "take.bvh:18:" in str(info.value)
    with pytest.raises(SystemExit) as code:
        main(["inspect", str(path)])
    assert code.value.code == 2 and says in capsys.readouterr().err


def test_translations_resample_linearly_fold_and_store(tmp_path):
    joints = tree([(None, ["root", "a", "b"])])
    values = {("a", "Yposition"): lambda t: 10.0 + t}  # moves 1 per frame
    path = tmp_path / "take.bvh"
    path.write_text(bvh_text(joints, lambda n: POS + rot("ZYX"), values=values, frame_time="0.02"))
    motion = read_bvh(path)
    half = resample(motion, 20.0)  # 50 -> 20 fps: frame positions 0, 2.5, 5, ...
    assert np.allclose(half.translations[:4, 1, 1], 10 + np.arange(4) * 2.5)
    # Folding a translating joint away records the error instead of hiding it.
    folded = select_joints(motion, ["root", "b"])
    assert folded.translations is None and folded.metadata["fold_max_offset_error"] > 1
    assert np.allclose(folded.positions()[:, 1].mean(0), motion.positions()[:, 2].mean(0), atol=25)
    save_store(tmp_path / "s.npz", [motion, motion.take(slice(5))])
    loaded, _ = load_store(tmp_path / "s.npz")
    assert np.allclose(loaded[0].translations, motion.translations, atol=1e-4)
    assert np.allclose(loaded[0].positions(), motion.positions(), atol=1e-3)


def test_smooth_and_noisy_outputs_keep_the_input_channel_layout(tmp_path, capsys):
    """MotionBuilder layout (6 channels per joint) on the smoke checkpoint's joints."""
    joints = tree([(None, ["root", "spine", "twist", "head"]), ("spine", ["arm", "hand"])])
    assert sorted(n for n, _ in joints if n != "twist") == sorted(MODEL_JOINTS)
    constant = {(n, ch): (lambda t, v=[0.0, 5.0, 0.5]["XYZ".index(ch[0])]: np.full(len(t), v))
                for n, _ in joints[1:] for ch in POS}
    text = bvh_text(joints, POS + rot("ZXY"), frames=80, frame_time="0.04", values=constant,
                    offset=lambda n: np.array([0.0, 5.0, 0.5]))
    (tmp_path / "clean.bvh").write_text(text)
    for seed in (1, 2):
        main(["noisy", str(tmp_path / "clean.bvh"), "--seed", str(seed), "-o", str(tmp_path / f"v{seed}.bvh")])
    checkpoint = smoother_checkpoint(tmp_path / "s.ckpt")
    main(["smooth", str(tmp_path / "v1.bvh"), str(tmp_path / "v2.bvh"), "-o", str(tmp_path / "out.bvh"),
          "--checkpoint", str(checkpoint)])
    clean = read_bvh(tmp_path / "clean.bvh")
    header = text.split("MOTION")[0]
    for name in ("v1.bvh", "out.bvh"):
        written = (tmp_path / name).read_text()
        assert_same_file(header, written.split("MOTION")[0])
        assert "Frame Time: 0.04\n" in written
        again = read_bvh(tmp_path / name)
        assert again.num_frames == 80 and len(written.splitlines()[-1].split()) == 36
        # Bones keep their lengths: nothing doubled.
        pos, ref = again.positions(), clean.positions()
        assert np.allclose(np.linalg.norm(pos[:, 3] - pos[:, 2], axis=1), np.linalg.norm(ref[:, 3] - ref[:, 2], axis=1))


def test_embedding_back_keeps_translations(tmp_path):
    joints = tree([(None, ["root", "a", "b"])])
    path = tmp_path / "take.bvh"
    path.write_text(bvh_text(joints, POS + rot("ZYX")))
    motion = read_bvh(path)
    back = embed_joints(motion, select_joints(motion, ["root", "b"]))
    assert np.array_equal(back.translations, motion.translations)


def _broken(tmp_path, edit) -> tuple[str, int]:
    """A valid take with one ``edit`` (lines -> lines, and the 1-based line the error is on)."""
    lines = bvh_text(tree([(None, ["root", "a", "b"])]), POS + rot("ZYX"), frames=5).splitlines()
    lines, line = edit(lines)
    path = tmp_path / "take.bvh"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError) as info:
        read_bvh(path)
    return str(info.value), line


def test_a_missing_motion_line_a_nameless_joint_and_a_missing_frame_time_are_named_on_their_line(tmp_path):
    def no_motion(lines):
        k = lines.index("MOTION")
        return lines[:k] + lines[k + 1:], k + 1  # 'Frames:' moves up to MOTION's line

    def nameless(lines):
        k = next(i for i, line in enumerate(lines) if line.strip().startswith("JOINT"))
        return lines[:k] + [lines[k].split("JOINT")[0] + "JOINT"] + lines[k + 1:], k + 1

    def no_frame_time(lines):
        k = next(i for i, line in enumerate(lines) if line.startswith("Frame Time"))
        return lines[:k] + lines[k + 1:], k + 1  # the first row moves up to its line

    for edit, says in ((no_motion, "'Frames:' with no MOTION line before it"), (nameless, "expected the name of the JOINT on this line"),
                       (no_frame_time, "no 'Frame Time: <seconds>' line after 'Frames:'")):
        message, line = _broken(tmp_path, edit)
        assert says in message and f"take.bvh:{line}:" in message, message
        assert len(message) < 200  # no frame row quoted whole
