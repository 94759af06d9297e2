"""Motion: forward kinematics, resampling, joint roles and shape checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from semgest.errors import SemgestError
from semgest.motion import Motion, Skeleton, load_bvh
from semgest.motion.rotations import euler_to_quat, quat_angle_deg

ZXY = ("Zrotation", "Xrotation", "Yrotation")
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", *ZXY)


def two_joints() -> Skeleton:
    return Skeleton(
        ["Root", "Child"],
        [-1, 0],
        [[0, 0, 0], [1, 0, 0]],
        [ROOT_CHANNELS, ZXY],
        {1: np.array([0.0, 2.0, 0.0])},
    )


def random_quats(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def random_motion(fps: float, frames: int, seed: int = 0) -> Motion:
    """A three-joint chain with smooth-ish random rotations (keys < 90 degrees apart)."""
    rng = np.random.default_rng(seed)
    skel = Skeleton(
        ["A", "B", "C"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 1, 0]], [ROOT_CHANNELS, ZXY, ZXY]
    )
    angles = np.cumsum(rng.uniform(-20, 20, size=(frames, 3, 3)), axis=0)
    return Motion(skel, fps, rng.uniform(-10, 10, (frames, 3)), euler_to_quat(angles, "ZXY"))


# -- forward kinematics ---------------------------------------------------------------------
def test_fk_root_turned_90_degrees_about_y():
    # Ry(90) maps +X to -Z: the child at offset (1, 0, 0) ends at (0, 0, -1).
    rot = euler_to_quat(np.array([[[0.0, 0.0, 90.0], [0.0, 0.0, 0.0]]]), "ZXY")
    motion = Motion(two_joints(), 30, np.zeros((1, 3)), rot)
    glob, pos = motion.forward_kinematics()
    np.testing.assert_allclose(pos[0], [[0, 0, 0], [0, 0, -1]], atol=1e-12)
    np.testing.assert_allclose(glob[0, 1] @ [1, 0, 0], [0, 0, -1], atol=1e-12)


def test_fk_chains_rotations_and_adds_the_root_translation():
    # Root: Ry(90) at (5, 0, 0). Child: Rz(90). The child's End Site (0, 2, 0) is turned
    # by Rz to (-2, 0, 0), then by Ry to (0, 0, 2), and hangs from the child at (5, 0, -1).
    angles = np.array([[[0.0, 0.0, 90.0], [90.0, 0.0, 0.0]]])
    motion = Motion(two_joints(), 30, [[5.0, 0.0, 0.0]], euler_to_quat(angles, "ZXY"))
    np.testing.assert_allclose(motion.positions()[0, 1], [5, 0, -1], atol=1e-12)
    ends, owners = motion.end_site_positions()
    assert owners == [1]
    np.testing.assert_allclose(ends[0, 0], [5, 0, 1], atol=1e-12)


def test_fk_at_rest_equals_rest_positions():
    skel = two_joints()
    rot = np.zeros((2, 2, 4))
    rot[..., 3] = 1
    motion = Motion(skel, 30, np.zeros((2, 3)), rot)
    np.testing.assert_allclose(motion.positions()[1], skel.rest_positions())


def test_fk_uses_animated_local_translations():
    skel = two_joints()
    rot = np.zeros((1, 2, 4))
    rot[..., 3] = 1
    local = np.array([[[9, 9, 9], [0, 3, 0]]], dtype=float)
    motion = Motion(skel, 30, [[1.0, 0.0, 0.0]], rot, local)
    # The root's row of local translations is ignored in favour of root_translation.
    np.testing.assert_allclose(motion.positions()[0], [[1, 0, 0], [1, 3, 0]])


def test_fk_matches_a_per_frame_reference():
    motion = random_motion(30, 7, seed=3)
    glob, pos = motion.forward_kinematics()
    for t in range(motion.num_frames):
        r_a = Rotation.from_quat(motion.rotations[t, 0])
        r_b = r_a * Rotation.from_quat(motion.rotations[t, 1])
        p_b = motion.root_translation[t] + r_a.apply([0, 1, 0])
        p_c = p_b + r_b.apply([0, 1, 0])
        np.testing.assert_allclose(pos[t], [motion.root_translation[t], p_b, p_c], atol=1e-10)
        np.testing.assert_allclose(glob[t, 1], r_b.as_matrix(), atol=1e-12)


# -- resampling -----------------------------------------------------------------------------
def slerp_midpoint(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Halfway along the shortest arc: the normalised sum once both share a hemisphere."""
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b)
    mid = a + b
    return mid / np.linalg.norm(mid, axis=-1, keepdims=True)


def test_resample_60_to_30_halves_the_frames():
    motion = random_motion(60, 120)
    half = motion.resample(30)
    assert half.fps == 30 and half.num_frames == 60
    assert quat_angle_deg(half.rotations, motion.rotations[::2]).max() < 1e-6
    np.testing.assert_allclose(half.root_translation, motion.root_translation[::2], atol=1e-9)


def test_resample_30_to_60_interpolates_halfway():
    motion = random_motion(30, 40, seed=1)
    double = motion.resample(60)
    assert double.num_frames == 2 * 40 - 1
    assert quat_angle_deg(double.rotations[::2], motion.rotations).max() < 1e-6
    mid = slerp_midpoint(motion.rotations[:-1], motion.rotations[1:])
    assert quat_angle_deg(double.rotations[1::2], mid).max() < 1e-6
    linear = 0.5 * (motion.root_translation[:-1] + motion.root_translation[1:])
    np.testing.assert_allclose(double.root_translation[1::2], linear, atol=1e-9)


def test_resample_interpolates_local_translations_linearly():
    motion = random_motion(30, 5)
    local = np.random.default_rng(2).uniform(-5, 5, (5, 3, 3))
    motion = Motion(motion.skeleton, 30, motion.root_translation, motion.rotations, local)
    double = motion.resample(60)
    np.testing.assert_allclose(
        double.local_translations[1::2], 0.5 * (local[:-1] + local[1:]), atol=1e-9
    )


def test_resample_to_the_same_rate_is_a_copy():
    motion = random_motion(30, 5)
    same = motion.resample(30)
    assert same is not motion and same.rotations is not motion.rotations
    np.testing.assert_array_equal(same.rotations, motion.rotations)


@pytest.mark.parametrize("fps", [0, -30, float("nan"), float("inf")])
def test_resample_rejects_a_bad_rate(fps):
    with pytest.raises(SemgestError):
        random_motion(30, 5).resample(fps)


def test_resample_real_clip_keeps_duration(seg_dir):
    motion = load_bvh(sorted((seg_dir / "bvh").glob("*.bvh"))[0])
    half = motion.resample(30)
    assert half.num_frames == (motion.num_frames - 1) // 2 + 1
    assert abs(half.seconds - motion.seconds) < 2 / 30
    assert quat_angle_deg(half.rotations, motion.rotations[::2]).max() < 1e-6


# -- joint roles ----------------------------------------------------------------------------
def test_seg_has_30_finger_joints(seg_dir):
    skel = load_bvh(sorted((seg_dir / "bvh").glob("*.bvh"))[0]).skeleton
    assert skel.finger_mask.sum() == 30
    names = [skel.names[j] for j in skel.finger_joints]
    assert all("Finger" in n for n in names)
    assert "LeftWrist" in [skel.names[j] for j in skel.body_joints]


def test_bandai_has_no_finger_joints(bandai_dir):
    for path in sorted(bandai_dir.glob("*.bvh"))[:3]:
        skel = load_bvh(path).skeleton
        assert skel.finger_mask.sum() == 0 and len(skel.body_joints) == len(skel)


# -- shape and value checks -----------------------------------------------------------------
def test_motion_rejects_mismatched_shapes():
    skel = two_joints()
    rot = np.zeros((3, 2, 4))
    rot[..., 3] = 1
    with pytest.raises(SemgestError):
        Motion(skel, 30, np.zeros((2, 3)), rot)
    with pytest.raises(SemgestError):
        Motion(skel, 30, np.zeros((3, 3)), rot[:, :1])
    with pytest.raises(SemgestError):
        Motion(skel, 30, np.zeros((3, 3)), rot, np.zeros((3, 1, 3)))


@pytest.mark.parametrize("fps", [0, -1, float("nan"), float("inf")])
def test_motion_rejects_a_bad_rate(fps):
    rot = np.zeros((1, 2, 4))
    rot[..., 3] = 1
    with pytest.raises(SemgestError):
        Motion(two_joints(), fps, np.zeros((1, 3)), rot)


def test_slice_and_copy_are_independent():
    motion = random_motion(30, 10)
    part = motion.slice(2, 5)
    assert part.num_frames == 3 and part.seconds == pytest.approx(0.1)
    clone = motion.copy()
    clone.rotations[:] = 0
    assert np.all(np.linalg.norm(motion.rotations, axis=-1) > 0.99)


def test_smoothing_removes_frame_jitter_and_survives_quaternion_sign_flips():
    from semgest.motion.motion import smooth_motion
    from semgest.motion.skeletons import default_skeleton

    sk = default_skeleton()
    t = np.arange(120) / 60.0

    def motion(noise: float) -> Motion:
        rng = np.random.default_rng(0)
        angle = 0.6 * np.sin(0.6 * np.pi * t)[:, None] + noise * rng.normal(size=(120, len(sk)))
        q = np.zeros((120, len(sk), 4))
        q[..., 2], q[..., 3] = np.sin(angle / 2), np.cos(angle / 2)
        q[::2] *= -1  # the same rotations, every other frame written as -q
        return Motion(sk, 60.0, np.zeros((120, 3)), q)

    clean, noisy = motion(0.0), motion(0.01)
    smooth = smooth_motion(noisy, 2 / 60)
    jerk = lambda m: np.abs(np.diff(m.positions(), 3, axis=0)).mean()  # noqa: E731
    assert jerk(smooth) < 0.35 * jerk(noisy)
    error = lambda m: np.abs(m.positions() - clean.positions()).mean()  # noqa: E731
    assert error(smooth) < 0.7 * error(noisy)  # closer to the clean motion than before
    assert smooth_motion(noisy, 0.0) is noisy


@pytest.mark.parametrize("frames", [1, 5, 200])
def test_gaussian_over_time_matches_scipy_nearest_mode(frames):
    from scipy.ndimage import gaussian_filter1d

    from semgest.motion.motion import gaussian_over_time

    x = np.random.default_rng(frames).standard_normal((frames, 3, 4))
    for sigma in (0.7, 2.0, 5.3):
        expected = gaussian_filter1d(x, sigma, axis=0, mode="nearest")
        np.testing.assert_allclose(gaussian_over_time(x, sigma), expected, atol=1e-12)
