"""Stroke detection: rest is trimmed where it is, the stroke lies where the hands are out."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from semgest.errors import SemgestError
from semgest.library.strokes import detect_stroke
from semgest.motion import Motion, load_bvh
from semgest.motion.skeletons import default_skeleton

FPS = 60.0
HANG_DEG = 75.0  # the default skeleton's arms point sideways; this lowers them to an A-pose


def a_pose_motion(seconds: float) -> Motion:
    """Standing still with both arms hanging (an A-pose)."""
    skel = default_skeleton()
    n = round(seconds * FPS)
    rot = np.zeros((n, len(skel), 4))
    rot[..., 3] = 1.0
    rot[:, skel.index("LeftShoulder")] = _about_z(-HANG_DEG)
    rot[:, skel.index("RightShoulder")] = _about_z(HANG_DEG)
    root = np.tile([0.0, 95.0, 0.0], (n, 1))
    return Motion(skel, FPS, root, rot)


def _about_z(degrees) -> np.ndarray:
    angles = np.atleast_1d(np.radians(degrees))
    return Rotation.from_rotvec(np.outer(angles, [0.0, 0.0, 1.0])).as_quat().squeeze()


def raise_right_arm(motion: Motion, start: float, stop: float, shake: bool = True) -> Motion:
    """Lift the right arm out and back along a raised cosine, shaking the forearm at the top."""
    motion = motion.copy()
    skel = motion.skeleton
    t = np.arange(motion.num_frames) / FPS
    inside = (t >= start) & (t < stop)
    phase = (t[inside] - start) / (stop - start)
    lift = 0.5 - 0.5 * np.cos(2 * np.pi * phase)  # 0 -> 1 -> 0
    motion.rotations[inside, skel.index("RightShoulder")] = _about_z(HANG_DEG - 80.0 * lift)
    if shake:
        wobble = 40.0 * lift**2 * np.sin(2 * np.pi * 4 * phase)
        motion.rotations[inside, skel.index("RightElbow")] = _about_z(wobble)
    return motion


def test_stroke_is_found_inside_the_one_second_movement():
    motion = raise_right_arm(a_pose_motion(4.0), 1.5, 2.5)
    found = detect_stroke(motion)
    assert found.rest_found
    assert found.active[0] == pytest.approx(1.5, abs=0.15)
    assert found.active[1] == pytest.approx(2.5, abs=0.15)
    assert found.stroke[1] - found.stroke[0] == pytest.approx(1.0, abs=1 / FPS)
    assert found.stroke[0] >= 1.5 - 0.15 and found.stroke[1] <= 2.5 + 0.15
    assert found.hands == "right"


def test_stroke_follows_the_movement_not_the_clip_middle():
    motion = raise_right_arm(a_pose_motion(6.0), 3.8, 5.4)
    found = detect_stroke(motion)
    middle = (found.stroke[0] + found.stroke[1]) / 2
    assert 4.1 < middle < 5.1  # the apex of a 1.6 s lift is at 4.6 s
    assert found.active[0] == pytest.approx(3.8, abs=0.2)


def test_a_clip_that_never_rests_keeps_all_its_frames():
    motion = a_pose_motion(3.0)
    skel = motion.skeleton
    motion.rotations[:, skel.index("LeftShoulder")] = _about_z(0.0)  # arms straight out
    motion.rotations[:, skel.index("RightShoulder")] = _about_z(0.0)
    found = detect_stroke(motion)
    assert not found.rest_found
    assert found.active == (0.0, pytest.approx(3.0))


def test_a_clip_shorter_than_the_window_gives_the_whole_clip():
    found = detect_stroke(raise_right_arm(a_pose_motion(0.5), 0.0, 0.5))
    assert found.stroke == (0.0, pytest.approx(0.5))


def test_a_single_frame_is_refused():
    motion = a_pose_motion(1.0)
    with pytest.raises(SemgestError, match="at least two frames"):
        detect_stroke(motion.slice(0, 1))


@pytest.mark.parametrize("name", ["HAND_CHOP-2", "FINGERS_FIVE-1", "ARMS_AKIMBO-1"])
def test_real_seg_clips_are_trimmed_and_get_a_stroke_inside(seg_dir, name):
    motion = load_bvh(seg_dir / "bvh" / f"{name}.bvh")
    found = detect_stroke(motion)
    assert found.rest_found
    assert 0.0 < found.active[0] < found.active[1] < motion.seconds  # both ends in A-pose
    assert found.active[0] - 0.5 <= found.stroke[0] and found.stroke[1] <= found.active[1] + 0.5
    assert found.stroke[1] - found.stroke[0] == pytest.approx(1.0, abs=1 / motion.fps)
