"""Joint limits: the forearm's twist moves from the wrist to the elbow, nothing else moves."""

from __future__ import annotations

import numpy as np
import pytest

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


def _bent_elbow(degrees: float) -> Motion:
    """The left elbow bent by ``degrees`` about its hinge (negative: backwards)."""
    sk = default_skeleton()
    rot = np.zeros((2, len(sk), 4))
    rot[..., 3] = 1.0
    hinge = np.cross(sk.offsets[sk.index("LeftElbow")], [0.0, 0.0, 1.0])
    hinge /= np.linalg.norm(hinge)
    rot[:, sk.index("LeftElbow")] = axis_angle_to_quat(np.radians(degrees) * hinge)
    return Motion(sk, 60.0, np.tile(sk.offsets[0], (2, 1)), rot)


def test_limit_report_sees_a_backwards_elbow_and_a_hand_in_the_torso():
    from semgest.motion.limits import limit_report

    forwards, backwards = limit_report(_bent_elbow(60.0)), limit_report(_bent_elbow(-25.0))
    assert forwards["elbow_backwards_deg"] == 0.0
    assert backwards["elbow_backwards_deg"] == pytest.approx(25.0, abs=0.5)
    assert limit_report(_bent_elbow(0.0))["wrist_torso_clearance_cm"] > 40.0
    assert limit_report(_bent_elbow(150.0))["wrist_torso_clearance_cm"] < 30.0
    assert limit_report(_twisted_wrists(np.array([0.0, 90.0])))["wrist_twist_max_deg"] \
        == pytest.approx(90.0, abs=0.5)
