"""Standard rigs: Mixamo, UE5 Mannequin, Unity Humanoid, SMPL-X; to and from the default."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fakes.skeleton import beat_like_skeleton, random_motion
from semgest.errors import MotionFormatError, SemgestError
from semgest.motion import Motion, Skeleton, save_bvh
from semgest.motion.files import load_motion
from semgest.motion.retarget import load_smplx_npz, to_default
from semgest.motion.rigs import RIG_NAMES, rig_joint_map, rig_skeleton, save_smplx_npz, to_rig
from semgest.motion.rotations import quat_angle_deg
from semgest.motion.skeletons import default_skeleton, detect_skeleton

RIGS = [r for r in RIG_NAMES if r != "default"]
SAME_PROPORTIONS = ["default", "mixamo", "ue5", "unity-humanoid"]  # SMPL-X has its own
TOLERANCE_CM = 1.0
SMPLX_LAYOUT = {  # BEAT2's keys, shapes (None: frames) and dtypes
    "betas": ((300,), np.float32),
    "poses": ((None, 165), np.float32),
    "expressions": ((None, 100), np.float64),
    "trans": ((None, 3), np.float64),
    "model": ((), np.str_),
    "gender": ((), np.str_),
    "mocap_frame_rate": ((), np.int32),
}


def _varied_motion(frames: int = 12, left_arm_up_deg: float = 80.0) -> Motion:
    """Arms raised and swung, elbows bent, fingers curling, the root moving and turning."""
    skel = default_skeleton()
    ramp = np.linspace(0.0, 1.0, frames)[:, None]
    rng = np.random.default_rng(7)
    rotvec = np.radians(rng.normal(scale=8.0, size=(frames, len(skel), 3)))

    def turn(name: str, deg) -> None:
        rotvec[:, skel.index(name)] += np.radians(np.asarray(deg, dtype=float)) * ramp

    turn("Hips", (0.0, 120.0, 0.0))
    turn("LeftShoulder", (0.0, 20.0, left_arm_up_deg))  # left arm (+X) up about +Z
    turn("RightShoulder", (0.0, -60.0, 30.0))  # right arm forward and down
    turn("LeftElbow", (0.0, -90.0, 0.0))
    turn("RightElbow", (0.0, 70.0, 0.0))
    for f in range(5):
        for seg in ("", "1", "2"):
            turn(f"LeftFinger{f}{seg}", (0.0, 0.0, -60.0))  # curl: about -Z on the left
            turn(f"RightFinger{f}{seg}", (0.0, 0.0, 60.0))
    quats = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, -1, 4)
    root = skel.offsets[0] + np.hstack([40.0 * ramp, 3.0 * np.sin(6.0 * ramp), 25.0 * ramp])
    return Motion(skel, 30.0, root, quats)


def _max_error_cm(a: Motion, b: Motion) -> float:
    return float(np.linalg.norm(a.positions() - b.positions(), axis=-1).max())


def _rest_motion(skel: Skeleton) -> Motion:
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (1, len(skel), 1))
    return Motion(skel, 30.0, skel.offsets[:1], quats)


def _rig_position(motion: Motion, rig: str, default_joint: str) -> np.ndarray:
    joint = motion.skeleton.index(rig_joint_map(rig)[default_joint])
    return motion.positions()[:, joint]


# -- the rigs themselves ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("rig", "detected", "names"),
    [
        ("default", "seg", ["LeftFinger42", "Chest2"]),
        ("mixamo", "mixamo", ["mixamorig:Spine1", "mixamorig:LeftHandPinky3"]),
        ("ue5", "ue5", ["spine_03", "neck_02", "thumb_03_r", "index_metacarpal_l", "ball_l"]),
        ("unity-humanoid", "unity-humanoid", ["UpperChest", "RightLittleDistal", "LeftToes"]),
        ("smplx", "smplx", ["spine2", "left_pinky3"]),
    ],
)
def test_each_rig_has_its_standard_names_fingers_and_is_detected(rig, detected, names):
    skel = rig_skeleton(rig)
    assert set(names) <= set(skel.names)
    assert detect_skeleton(skel) == detected
    assert len(skel.finger_joints) >= 30  # 5 fingers x 3 joints x 2 hands
    assert len(rig_joint_map(rig)) == 51  # every default joint, fingers included


def test_rest_poses_are_a_pose_for_ue5_and_t_pose_for_mixamo_and_unity():
    def arm_angle_below_horizontal(rig: str, side: str) -> float:
        skel = rig_skeleton(rig)
        rest = skel.rest_positions()
        names = rig_joint_map(rig)
        arm = rest[skel.index(names[f"{side}Wrist"])] - rest[skel.index(names[f"{side}Shoulder"])]
        return float(np.degrees(np.arctan2(-arm[1], np.hypot(arm[0], arm[2]))))

    for side in ("Left", "Right"):
        assert arm_angle_below_horizontal("ue5", side) == pytest.approx(45.0, abs=0.5)
        for rig in ("default", "mixamo", "unity-humanoid"):
            assert abs(arm_angle_below_horizontal(rig, side)) < 0.5


def test_a_t_pose_motion_puts_the_a_pose_rig_into_a_t_pose():
    t_pose = _rest_motion(default_skeleton())
    on_ue5 = to_rig(t_pose, "ue5")
    for side in ("Left", "Right"):
        upper_arm = on_ue5.skeleton.index(rig_joint_map("ue5")[f"{side}Shoulder"])
        assert quat_angle_deg(on_ue5.rotations[0, upper_arm], [0, 0, 0, 1]) == pytest.approx(45.0)
        wrist = _rig_position(on_ue5, "ue5", f"{side}Wrist")
        expected = t_pose.positions()[:, t_pose.skeleton.index(f"{side}Wrist")]
        assert np.allclose(wrist, expected, atol=1e-6)


# -- the same pose on every rig ------------------------------------------------------------
@pytest.mark.parametrize("rig", SAME_PROPORTIONS)
def test_rig_joints_sit_where_the_default_joints_are(rig):
    motion = _varied_motion()
    on_rig = to_rig(motion, rig)
    for default_joint in ("LeftWrist", "RightFinger42", "LeftFinger02", "Head", "RightToe"):
        expected = motion.positions()[:, motion.skeleton.index(default_joint)]
        assert np.allclose(_rig_position(on_rig, rig, default_joint), expected, atol=1e-6)


@pytest.mark.parametrize("rig", RIG_NAMES)
def test_round_trip_through_a_rig_keeps_every_joint_within_1cm(rig, tmp_path):
    motion = _varied_motion()
    on_rig = to_rig(motion, rig)
    assert _max_error_cm(to_default(on_rig), motion) < TOLERANCE_CM
    save_bvh(on_rig, tmp_path / f"{rig}.bvh")
    loaded = load_motion(tmp_path / f"{rig}.bvh")
    assert sorted(loaded.skeleton.names) == sorted(rig_skeleton(rig).names)  # BVH: depth-first
    back = to_default(loaded)
    assert back.skeleton.names == motion.skeleton.names
    assert _max_error_cm(back, motion) < TOLERANCE_CM
    if rig in SAME_PROPORTIONS:  # nothing but BVH's six decimals in the way
        assert _max_error_cm(back, motion) < 1e-3


# Each rig's own names for the left and right hand and upper arm, spelled out here rather
# than taken from the joint maps, so that a map swapping the sides cannot pass.
_HANDS_AND_UPPER_ARMS = {
    "default": ("LeftWrist", "RightWrist", "LeftShoulder", "RightShoulder"),
    "mixamo": ("mixamorig:LeftHand", "mixamorig:RightHand", "mixamorig:LeftArm",
               "mixamorig:RightArm"),
    "ue5": ("hand_l", "hand_r", "upperarm_l", "upperarm_r"),
    "unity-humanoid": ("LeftHand", "RightHand", "LeftUpperArm", "RightUpperArm"),
    "smplx": ("left_wrist", "right_wrist", "left_shoulder", "right_shoulder"),
}


@pytest.mark.parametrize("rig", RIG_NAMES)
def test_left_stays_left_and_a_raised_left_arm_stays_the_left_arm(rig):
    motion = _varied_motion(left_arm_up_deg=100.0)
    on_rig = to_rig(motion, rig)
    pos = on_rig.positions()
    left, right, left_arm, right_arm = (
        pos[:, on_rig.skeleton.index(n)] for n in _HANDS_AND_UPPER_ARMS[rig]
    )
    assert left[0, 0] > 40.0 and right[0, 0] < -40.0  # first frame: facing +Z, left at +X
    assert left[-1, 1] > left_arm[-1, 1] + 20.0  # raised in the last frame
    assert right[-1, 1] < right_arm[-1, 1]
    assert rig_joint_map(rig)["LeftWrist"] == _HANDS_AND_UPPER_ARMS[rig][0]


def test_to_rig_takes_any_known_skeleton_via_the_default():
    beat = random_motion(beat_like_skeleton(), frames=4, seed=5)
    direct = to_rig(beat, "unity-humanoid")
    via_default = to_rig(to_default(beat), "unity-humanoid")
    assert np.allclose(direct.positions(), via_default.positions(), atol=1e-9)
    on_mixamo = to_rig(direct, "mixamo")
    assert _max_error_cm(to_default(on_mixamo), to_default(beat)) < 1e-6


def test_mixamo_files_load_with_any_namespace_or_none():
    on_mixamo = to_rig(_varied_motion(frames=4), "mixamo")
    expected = to_default(on_mixamo)
    for prefix in ("", "mixamorig1:"):
        skel = on_mixamo.skeleton.copy()
        skel.names = [prefix + n.removeprefix("mixamorig:") for n in skel.names]
        renamed = Motion(Skeleton(skel.names, skel.parents, skel.offsets, skel.channels,
                                  skel.end_sites), 30.0, on_mixamo.root_translation,
                         on_mixamo.rotations)
        assert detect_skeleton(renamed.skeleton) == "mixamo"
        assert _max_error_cm(to_default(renamed), expected) < 1e-9


def test_unknown_rig_names_the_choices():
    with pytest.raises(SemgestError, match=r"unknown rig 'blender'.*mixamo, ue5"):
        rig_skeleton("blender")
    with pytest.raises(SemgestError, match="unknown rig 'UE5'"):
        to_rig(_varied_motion(frames=2), "UE5")
    with pytest.raises(SemgestError, match="unknown rig"):
        rig_joint_map("unity")


# -- SMPL-X .npz -----------------------------------------------------------------------------
def test_smplx_npz_has_the_beat2_layout_and_round_trips(tmp_path):
    motion = _varied_motion()
    save_smplx_npz(motion, tmp_path / "out.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["out.npz"]  # no temporary file left
    with np.load(tmp_path / "out.npz", allow_pickle=False) as data:
        assert set(data.files) == set(SMPLX_LAYOUT)
        for key, (shape, dtype) in SMPLX_LAYOUT.items():
            want = tuple(motion.num_frames if s is None else s for s in shape)
            assert data[key].shape == want and data[key].dtype.type == dtype, key
        assert int(data["mocap_frame_rate"]) == 30
        assert 1.1 < np.median(data["trans"][:, 1]) < 1.5  # metres, pelvis 0.35 m above
    loaded = load_smplx_npz(tmp_path / "out.npz")
    assert 0.8 < np.median(loaded.root_translation[:, 1]) < 1.1  # pelvis height, metres
    back = to_default(loaded)
    assert _max_error_cm(back, motion) < TOLERANCE_CM


def test_smplx_npz_keeps_an_smplx_motion_and_writes_other_rates_as_floats(tmp_path):
    on_smplx = to_rig(_varied_motion(frames=4), "smplx").resample(25.0)
    save_smplx_npz(on_smplx, tmp_path / "a.npz")
    first = load_smplx_npz(tmp_path / "a.npz")
    assert first.fps == 25.0
    assert np.all(quat_angle_deg(first.rotations, on_smplx.rotations) < 1e-3)
    save_smplx_npz(first, tmp_path / "b.npz")  # metres in, the same file out
    second = load_smplx_npz(tmp_path / "b.npz")
    assert np.allclose(second.root_translation, first.root_translation, atol=1e-9)


def test_save_smplx_npz_errors_name_the_file(tmp_path):
    motion = _varied_motion(frames=2)
    with pytest.raises(MotionFormatError, match=r"out\.bvh.*\.npz"):
        save_smplx_npz(motion, tmp_path / "out.bvh")
    motion.rotations[0, 3] = np.nan
    with pytest.raises(MotionFormatError, match=r"bad\.npz.*NaN"):
        save_smplx_npz(motion, tmp_path / "bad.npz")
    assert not list(tmp_path.iterdir())
