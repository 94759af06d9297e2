"""Two-bone arm IK: reaches what it can, never bends an elbow backwards, limits the wrist."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.library.ik import (
    MAX_ELBOW_FLEX_DEG,
    MAX_WRIST_SWING_DEG,
    MAX_WRIST_TWIST_DEG,
    arm_chain,
    limit_wrist,
    rotation_about,
    solve_arm,
)
from semgest.motion.motion import Motion
from semgest.motion.rotations import matrix_to_quat, quat_to_matrix
from semgest.motion.skeletons import default_skeleton

SKELETON = default_skeleton()


def posed(side: str, targets: np.ndarray, poles: np.ndarray) -> tuple[Motion, object]:
    """The default skeleton with one arm solved towards ``targets [T, 3]``."""
    chain = arm_chain(SKELETON, side)
    n = len(targets)
    rest = Motion(SKELETON, 60.0, np.tile(SKELETON.offsets[0], (n, 1)),
                  np.tile([0.0, 0.0, 0.0, 1.0], (n, len(SKELETON), 1)))
    glob, pos = rest.forward_kinematics()
    shoulder, elbow, _ = solve_arm(chain, glob[:, chain.collar], pos[:, chain.shoulder],
                                   targets, poles)
    rot = rest.rotations.copy()
    rot[:, chain.shoulder] = matrix_to_quat(shoulder)
    rot[:, chain.elbow] = matrix_to_quat(elbow)
    return Motion(SKELETON, 60.0, rest.root_translation, rot), chain


def random_targets(rng, shoulder: np.ndarray, low: float, high: float, n: int) -> np.ndarray:
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return shoulder + direction * rng.uniform(low, high, size=(n, 1))


@pytest.mark.parametrize("side", ["left", "right"])
def test_reachable_targets_are_met_within_half_a_centimetre(side):
    rng = np.random.default_rng(3)
    chain = arm_chain(SKELETON, side)
    shoulder = SKELETON.rest_positions()[chain.shoulder]
    targets = random_targets(rng, shoulder, 20.0, chain.reach - 2.0, 200)
    poles = rng.normal(size=(200, 3))
    motion, _ = posed(side, targets, poles)
    wrist = motion.positions()[:, chain.wrist]
    assert np.max(np.linalg.norm(wrist - targets, axis=1)) < 0.5


@pytest.mark.parametrize("side", ["left", "right"])
def test_elbows_only_flex_about_their_hinge(side):
    rng = np.random.default_rng(4)
    chain = arm_chain(SKELETON, side)  # targets from the shoulder out to beyond reach
    shoulder = SKELETON.rest_positions()[chain.shoulder]
    targets = random_targets(rng, shoulder, 0.0, chain.reach + 30.0, 300)
    motion, _ = posed(side, targets, rng.normal(size=(300, 3)))
    local = quat_to_matrix(motion.rotations[:, chain.elbow])
    # The local elbow rotation is a rotation about the hinge axis by a positive angle.
    axis_part = local @ chain.hinge
    assert np.allclose(axis_part, chain.hinge, atol=1e-6)
    bent = local @ chain.bone_dir
    angle = np.degrees(np.arctan2(np.cross(chain.bone_dir, bent) @ chain.hinge,
                                  bent @ chain.bone_dir))
    assert np.all(angle > 0.0) and np.all(angle <= MAX_ELBOW_FLEX_DEG + 1e-6)


def test_an_unreachable_target_is_approached_along_its_line():
    chain = arm_chain(SKELETON, "left")
    shoulder = SKELETON.rest_positions()[chain.shoulder]
    target = shoulder + np.array([[0.0, 0.0, 200.0]])
    motion, _ = posed("left", target, np.array([[0.0, -1.0, 0.0]]))
    wrist = motion.positions()[0, chain.wrist]
    to_wrist = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    assert to_wrist @ [0.0, 0.0, 1.0] > 0.999
    assert chain.reach - 0.5 < np.linalg.norm(wrist - shoulder) <= chain.reach


def test_the_elbow_points_towards_its_hint():
    chain = arm_chain(SKELETON, "right")
    shoulder = SKELETON.rest_positions()[chain.shoulder]
    target = shoulder + np.array([[10.0, -20.0, 30.0]])
    for hint in ([0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]):
        motion, _ = posed("right", target, np.array([hint]))
        elbow = motion.positions()[0, chain.elbow]
        line = (target[0] - shoulder) / np.linalg.norm(target[0] - shoulder)
        off_line = elbow - shoulder - line * ((elbow - shoulder) @ line)
        assert off_line @ np.array(hint) > 0.0


def test_wrist_limits_clamp_swing_and_twist():
    rng = np.random.default_rng(5)
    axes = rng.normal(size=(500, 3))
    local = rotation_about(axes, rng.uniform(0, np.pi, size=500))
    bone = np.array([1.0, 0.0, 0.0])
    limited = limit_wrist(local, bone)
    assert np.allclose(limited @ np.swapaxes(limited, 1, 2), np.eye(3), atol=1e-9)
    quat = matrix_to_quat(limited)
    twist = np.degrees(np.abs(2 * np.arctan2(quat[:, :3] @ bone, quat[:, 3])))
    twist = np.minimum(twist, 360.0 - twist)
    swing_dir = limited @ bone
    swing = np.degrees(np.arccos(np.clip(swing_dir @ bone, -1.0, 1.0)))
    assert np.all(twist <= MAX_WRIST_TWIST_DEG + 1e-6)
    assert np.all(swing <= MAX_WRIST_SWING_DEG + 1e-6)
    small = rotation_about(axes[:5], np.radians(20.0))
    assert np.allclose(limit_wrist(small, bone), small, atol=1e-9)  # inside the limits
