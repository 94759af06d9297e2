"""Pose-space coverage clips: the arms' whole reach, every hand shape, never inside the body."""

from __future__ import annotations

import numpy as np

from semgest.data.coverage import (
    REACH_CM,
    SHOULDER,
    TORSO_CM,
    build_coverage,
    coverage_clip,
    coverage_keys,
    reachable_target,
    wander_joints,
    wander_limits,
)
from semgest.eval.motion_stats import body_frame_positions
from semgest.motion.bvh import load_bvh
from semgest.motion.rotations import quat_angle_deg


def test_targets_fill_the_reach_but_stay_out_of_the_torso():
    rng = np.random.default_rng(0)
    targets = np.array([reachable_target(rng) for _ in range(2000)])
    reach = np.linalg.norm(targets - SHOULDER, axis=1)
    assert reach.min() >= REACH_CM[0] - 1e-9 and reach.max() <= REACH_CM[1] + 1e-9
    in_torso_height = (targets[:, 1] > -35.0) & (targets[:, 1] < 25.0)
    assert np.all(np.hypot(targets[in_torso_height, 0], targets[in_torso_height, 2]) >= TORSO_CM)
    assert targets[:, 1].max() > 50.0 and targets[:, 1].min() < -25.0  # above the head, low
    assert targets[:, 0].min() < -10.0  # across the midline


def test_keys_use_many_hand_shapes_and_move_the_head_and_torso():
    keys = coverage_keys(60.0, np.random.default_rng(1))
    shapes = {k.right.shape for k in keys if k.right is not None}
    assert len(shapes) >= 15
    assert sum(k.head is not None for k in keys) > 30
    assert sum(k.torso is not None for k in keys) > 30


def test_build_writes_clips_that_move_everywhere(tmp_path):
    assert build_coverage(tmp_path, minutes=0.3, progress=False) == 2
    motion = load_bvh(tmp_path / "coverage_0000.bvh")
    body = body_frame_positions(motion)
    wrist = body[:, motion.skeleton.index("RightWrist")]
    assert np.ptp(wrist[:, 1]) > 40.0 and np.ptp(wrist[:, 0]) > 30.0
    assert build_coverage(tmp_path, minutes=0.3, progress=False) == 2  # kept, not redone


def test_joint_space_clips_turn_every_joint_within_its_limit():
    ik = coverage_clip(4, seconds=4.0)
    # the least scale a joint-space clip draws: even then each joint goes well into its range
    wandering = wander_joints(ik, np.random.default_rng(4), scale=0.5)
    np.testing.assert_allclose(wandering.root_translation, ik.root_translation)
    offset = quat_angle_deg(ik.rotations, wandering.rotations)  # [T, J] degrees
    limits = np.degrees(wander_limits(ik.skeleton.names))
    assert np.all(offset.max(axis=0) <= limits + 1e-6)
    names = ik.skeleton.names
    for joint in ("Hips", "LeftCollar", "RightShoulder", "LeftElbow", "RightKnee"):
        j = names.index(joint)
        assert offset[:, j].max() > 0.4 * limits[j]  # reaches well into its range
        assert np.abs(np.diff(offset[:, j])).max() < 5.0  # smooth: no jump between frames


def test_a_fraction_of_the_built_clips_are_joint_space(tmp_path):
    build_coverage(tmp_path, minutes=0.4, progress=False, joint_space=0.5)
    ik = coverage_clip(1)
    first, second = (load_bvh(tmp_path / f"coverage_000{k}.bvh") for k in (0, 1))
    assert np.abs(quat_angle_deg(first.rotations, coverage_clip(0).rotations)).max() < 0.1
    assert quat_angle_deg(second.rotations, ik.rotations).max() > 5.0


def test_joint_space_clips_also_hang_the_arms_nearly_straight():
    def hanging(keys):  # the left wrist nearly at full reach, within 50 deg of straight down
        reach = [np.array(k.left.at) - SHOULDER for k in keys if k.left is not None]
        return sum(np.linalg.norm(r) >= 48.0 and -r[1] / np.linalg.norm(r) >= np.cos(np.radians(50))
                   for r in reach)

    more = hanging(coverage_keys(120.0, np.random.default_rng(2), hanging=True))
    assert more >= hanging(coverage_keys(120.0, np.random.default_rng(2))) + 10
