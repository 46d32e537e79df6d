"""Augmentation of clean windows: mirroring found from names and offsets, speed change, heading."""

import numpy as np
from scipy.spatial.transform import Rotation

from motionrnn.data.augment import Augmentation, find_symmetry, mirror, random_heading, time_warp
from motionrnn.geometry.kinematics import forward_kinematics

NAMES = ["Hips", "LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg", "Spine", "Head"]
PARENTS = np.array([-1, 0, 1, 0, 3, 0, 5])
OFFSETS = np.array([[0, 90, 0], [10, -5, 0], [0, -40, 1], [-10, -5, 0], [0, -40, 1], [0, 20, 0], [0, 30, 2]], float)


def _wxyz(r: Rotation) -> np.ndarray:
    return np.roll(r.as_quat(), 1, axis=-1)


def test_symmetry_is_found_from_names_and_offsets():
    sym = find_symmetry(NAMES, OFFSETS, PARENTS)
    assert sym is not None and sym.lateral == 0 and sym.up == 1
    assert sym.swap.tolist() == [0, 3, 4, 1, 2, 5, 6]
    for names in (["mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:RightUpLeg",
                   "mixamorig:RightLeg", "mixamorig:Spine", "mixamorig:Head"],
                  ["root", "lfemur", "ltibia", "rfemur", "rtibia", "spine", "head"],
                  ["CC_Base_Hip", "CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_R_Thigh", "CC_Base_R_Calf", "Spine", "Head"]):
        assert find_symmetry(names, OFFSETS, PARENTS).swap.tolist() == [0, 3, 4, 1, 2, 5, 6], names


def test_asymmetric_or_unpaired_skeletons_are_not_mirrored():
    lopsided = OFFSETS.copy()
    lopsided[3] = [-30, -5, 0]
    assert find_symmetry(NAMES, lopsided, PARENTS) is None
    assert find_symmetry(["a", "b", "c", "d", "e", "f", "g"], OFFSETS, PARENTS) is None


def test_mirror_gives_the_mirror_image_of_every_joint_position(rng):
    sym = find_symmetry(NAMES, OFFSETS, PARENTS)
    q = _wxyz(Rotation.random(5 * len(NAMES), random_state=1)).reshape(5, len(NAMES), 4)
    pos = forward_kinematics(q, np.zeros((5, 3)), OFFSETS, PARENTS)
    pos_m = forward_kinematics(mirror(q, sym), np.zeros((5, 3)), OFFSETS, PARENTS)
    expected = pos[:, sym.swap].copy()
    expected[..., 0] *= -1
    assert np.allclose(pos_m, expected, atol=1e-9)
    assert np.allclose(mirror(mirror(q, sym), sym), q)


def test_time_warp_plays_faster_and_stays_inside_the_motion():
    angles = np.linspace(0, 1, 50)
    motion = _wxyz(Rotation.from_rotvec(np.outer(angles, [0, 0, 1]))).reshape(50, 1, 4)
    fast = time_warp(motion, 0, 20, 1.25)
    assert np.allclose(Rotation.from_quat(np.roll(fast[:, 0], -1, axis=-1)).as_rotvec()[:, 2],
                       angles[0] + np.arange(20) * 1.25 * (angles[1] - angles[0]), atol=1e-9)
    late = time_warp(motion, 40, 20, 1.25)  # would run past the end: slowed to fit
    assert len(late) == 20 and np.allclose(late[-1], motion[-1])
    assert np.allclose(time_warp(motion, 3, 10, 1.0), motion[3:13])


def test_heading_turns_only_the_root_about_the_vertical(rng):
    q = _wxyz(Rotation.random(4 * len(NAMES), random_state=2)).reshape(4, len(NAMES), 4)
    turned = random_heading(q, 1, np.random.default_rng(0))
    assert np.allclose(turned[:, 1:], q[:, 1:])
    pos, pos_t = (forward_kinematics(x, np.zeros((4, 3)), OFFSETS, PARENTS) for x in (q, turned))
    assert np.allclose(pos[..., 1], pos_t[..., 1])  # heights unchanged
    assert np.allclose(np.linalg.norm(pos[..., [0, 2]], axis=-1), np.linalg.norm(pos_t[..., [0, 2]], axis=-1))
    assert not np.allclose(pos, pos_t)


def test_augmentation_windows_are_unit_and_deterministic():
    sym = find_symmetry(NAMES, OFFSETS, PARENTS)
    aug = Augmentation(0.5, (0.8, 1.25), True, sym)
    motion = _wxyz(Rotation.random(80 * len(NAMES), random_state=3)).reshape(80, len(NAMES), 4)
    w1 = aug.window(motion, 10, 30, np.random.default_rng(5))
    w2 = aug.window(motion, 10, 30, np.random.default_rng(5))
    assert w1.shape == (30, len(NAMES), 4) and np.allclose(w1, w2)
    assert np.allclose(np.linalg.norm(w1, axis=-1), 1.0)
    assert not Augmentation().active and not Augmentation(0.5, symmetry=None).active
