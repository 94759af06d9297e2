"""Joint limits: the forearm's twist moves from the wrist to the elbow, nothing else moves."""

from __future__ import annotations

import numpy as np

from semgest.motion.limits import MAX_WRIST_TWIST_DEG, signed_twist, spread_forearm_twist
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat, quat_mul
from semgest.motion.skeletons import default_skeleton


def _twisted_wrists(degrees: np.ndarray) -> Motion:
    sk = default_skeleton()
    n = len(degrees)
    rot = np.zeros((n, len(sk), 4))
    rot[..., 3] = 1.0
    root = np.tile(sk.offsets[0], (n, 1))
    rng = np.random.default_rng(0)
    for side in ("Left", "Right"):
        wrist = sk.index(side + "Wrist")
        axis = sk.offsets[wrist] / np.linalg.norm(sk.offsets[wrist])
        swing = axis_angle_to_quat(np.cross(axis, [0.0, 1.0, 0.0]) * rng.uniform(0, 0.6, (n, 1)))
        twist = axis_angle_to_quat(np.radians(degrees)[:, None] * axis)
        rot[:, wrist] = quat_mul(swing, twist)
        rot[:, sk.index(side + "Elbow")] = axis_angle_to_quat(
            np.array([0.0, 0.0, 0.7]) * np.ones((n, 1)))
    return Motion(sk, 60.0, root, rot)


def test_twist_moves_to_the_elbow_and_every_joint_stays_put():
    degrees = np.linspace(-160.0, 160.0, 41)
    motion = _twisted_wrists(degrees)
    limited = spread_forearm_twist(motion)
    np.testing.assert_allclose(limited.positions(), motion.positions(), atol=1e-6)
    sk = motion.skeleton
    before, _ = motion.forward_kinematics()
    after, _ = limited.forward_kinematics()
    for side in ("Left", "Right"):
        wrist = sk.index(side + "Wrist")
        np.testing.assert_allclose(after[:, wrist], before[:, wrist], atol=1e-9)  # the hand
        axis = sk.offsets[wrist] / np.linalg.norm(sk.offsets[wrist])
        kept = np.degrees(np.abs(signed_twist(limited.rotations[:, wrist], axis)))
        assert kept.max() <= MAX_WRIST_TWIST_DEG + 1e-6
        assert kept.max() < 0.5 * np.abs(degrees).max()
    assert np.abs(limited.rotations - motion.rotations).max() > 0.1  # it did change
