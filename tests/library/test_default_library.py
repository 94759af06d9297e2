"""The shipped default library: loads, is big enough, and every clip solves to sane motion."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from semgest.library import load_library
from semgest.library.authoring import phase_seconds, rest_pose
from semgest.library.ik import MAX_ELBOW_FLEX_DEG, arm_chain
from semgest.motion.rotations import quat_to_matrix
from semgest.motion.skeletons import default_skeleton

LIBRARY = load_library()
SKELETON = default_skeleton()
CHAINS = {side: arm_chain(SKELETON, side) for side in ("left", "right")}

REQUIRED = [
    "point_you", "point_me", "point_there", "point_up",
    "count_one", "count_two", "count_three", "count_four", "count_five",
    "thumbs_up", "thumbs_down", "ok_ring", "v_sign", "wave_hello", "stop_palm", "shush",
    "fingers_crossed", "present_idea", "weigh_options", "big", "small", "growth", "cut_off",
    "wipe_away", "together", "apart", "precise", "outline_box", "ball", "line", "rising",
    "falling", "shrug", "facepalm", "hand_on_heart", "fist_pump", "applause",
    "beat_emphasis", "list_first", "no_headshake", "come_here", "calm_down",
    "thinking_chin", "so_so", "all_of_you",
]  # fmt: skip


def test_size_and_variants():
    assert len(LIBRARY) >= 80
    assert all(len(g.clips) >= 2 for g in LIBRARY)


def test_the_gestures_the_issue_asks_for_are_there():
    missing = [g for g in REQUIRED if g not in LIBRARY]
    assert not missing


def test_text_is_complete_and_unique():
    labels = [g.label for g in LIBRARY]
    assert len(set(labels)) == len(labels)
    for g in LIBRARY:
        assert len(g.examples) >= 3 and len(set(g.examples)) == len(g.examples), g.id
        assert g.description and g.meaning and g.source and g.category, g.id


@pytest.mark.parametrize("gesture_id", LIBRARY.ids)
def test_clips_solve_to_finite_limited_motion(gesture_id):
    for variant in range(len(LIBRARY.get(gesture_id).clips)):
        motion = LIBRARY.motion(gesture_id, variant)
        assert np.all(np.isfinite(motion.rotations))
        assert 1.5 <= motion.seconds <= 4.0
        pos = motion.positions()
        for side, chain in CHAINS.items():
            reach = np.linalg.norm(pos[:, chain.wrist] - pos[:, chain.shoulder], axis=1)
            assert np.all(reach <= chain.reach + 1e-6), (gesture_id, variant, side)
            assert_elbow_within_hinge(motion.rotations[:, chain.elbow], chain)


def assert_elbow_within_hinge(quats: np.ndarray, chain) -> None:
    """The elbow bends only about its hinge, after the forearm's own twist (which it carries
    for the wrist, see semgest.motion.limits) is taken off."""
    from semgest.motion.limits import signed_twist
    from semgest.motion.rotations import axis_angle_to_quat, quat_mul

    untwist = axis_angle_to_quat(-np.outer(signed_twist(quats, chain.bone_dir), chain.bone_dir))
    local = quat_to_matrix(quat_mul(quats, untwist))
    assert np.allclose(local @ chain.hinge, chain.hinge, atol=1e-6)  # only about the hinge
    bent = local @ chain.bone_dir
    flex = np.degrees(np.arctan2(np.cross(chain.bone_dir, bent) @ chain.hinge,
                                 bent @ chain.bone_dir))
    assert np.all(flex > 0.0) and np.all(flex <= MAX_ELBOW_FLEX_DEG + 1e-6)  # never backwards


@pytest.mark.parametrize("gesture_id", LIBRARY.ids)
def test_strokes_lie_inside_the_clip(gesture_id):
    for variant, clip in enumerate(LIBRARY.get(gesture_id).clips):
        start, end = LIBRARY.stroke(gesture_id, variant)
        seconds = LIBRARY.motion(gesture_id, variant).seconds
        assert 0.0 < start < end < seconds
        assert 0.15 <= end - start <= 1.2
        phases = phase_seconds(LIBRARY.authored_clip(clip), LIBRARY.variation(clip))
        bounds = [phases[p] for p in ("preparation", "stroke", "hold", "retraction")]
        assert all(a[1] == b[0] for a, b in itertools.pairwise(bounds))


def test_clips_start_and_end_at_the_rest_pose():
    rest = rest_pose(SKELETON).positions()[0]
    wrists = [CHAINS[s].wrist for s in CHAINS]
    for gesture_id in LIBRARY.ids[::7]:
        pos = LIBRARY.motion(gesture_id, 0).positions()
        for frame in (0, -1):
            assert np.max(np.linalg.norm(pos[frame, wrists] - rest[wrists], axis=1)) < 2.0


def test_hands_match_the_motion():
    for gesture_id in ("thumbs_up", "count_three", "applause"):
        for variant in range(2):
            hands = LIBRARY.hands(gesture_id, variant)
            motion = LIBRARY.motion(gesture_id, variant)
            pos = motion.positions()
            moved = {side for side, c in CHAINS.items()
                     if np.ptp(pos[:, c.wrist], axis=0).max() > 10.0}
            assert moved == ({"left", "right"} if hands == "both" else {hands})


def test_mirrored_variant_mirrors_the_wrist_path():
    base = LIBRARY.motion("point_there", "right").positions()
    mirror = LIBRARY.motion("point_there", "left").positions()
    right, left = CHAINS["right"].wrist, CHAINS["left"].wrist
    gap = np.linalg.norm(base[:, right] * [-1.0, 1.0, 1.0] - mirror[:, left], axis=1)
    assert gap.max() < 2.5  # only the breathing and sway differ


def direction_at_hold(gesture_id: str, side: str, finger: int) -> np.ndarray:
    """World direction from a finger's base joint to its tip, at the end of the hold."""
    motion = LIBRARY.motion(gesture_id, side)
    hold_end = LIBRARY.authored_clip(LIBRARY.clip(gesture_id, side))
    frame = int(phase_seconds(hold_end)["hold"][1] * motion.fps) - 2
    prefix = side.title()
    ends, owners = motion.end_site_positions()
    tip = ends[frame, owners.index(SKELETON.index(f"{prefix}Finger{finger}2"))]
    base = motion.positions()[frame, SKELETON.index(f"{prefix}Finger{finger}")]
    return (tip - base) / np.linalg.norm(tip - base)


@pytest.mark.parametrize("side", ["right", "left"])
def test_emblems_point_where_they_should(side):
    up = np.array([0.0, 1.0, 0.0])
    assert direction_at_hold("thumbs_up", side, 0) @ up > 0.8
    assert direction_at_hold("thumbs_down", side, 0) @ up < -0.8
    assert direction_at_hold("point_up", side, 1) @ up > 0.8
    assert direction_at_hold("point_you", side, 1) @ [0.0, 0.0, 1.0] > 0.8
    outwards = np.array([-1.0 if side == "right" else 1.0, 0.0, 0.0])
    assert direction_at_hold("point_there", side, 1) @ outwards > 0.6


@pytest.mark.parametrize("gesture_id, finger", [("list_first", 1), ("list_second", 2),
                                                ("list_third", 3)])
def test_listing_index_touches_the_listed_finger(gesture_id, finger):
    for variant, clip in enumerate(LIBRARY.get(gesture_id).clips):
        motion = LIBRARY.motion(gesture_id, variant)
        phases = phase_seconds(LIBRARY.authored_clip(clip), LIBRARY.variation(clip))
        touch = round(0.9 / clip.tempo * motion.fps) + 4  # the touch key, fingers trail
        active, holder = ("Left", "Right") if clip.mirror else ("Right", "Left")
        ends, owners = motion.end_site_positions()
        tip = {SKELETON.names[o]: ends[touch, k] for k, o in enumerate(owners)}
        gap = np.linalg.norm(tip[f"{active}Finger12"] - tip[f"{holder}Finger{finger}2"])
        assert gap < 2.5, (variant, gap)
        assert phases["stroke"][0] < touch / motion.fps < phases["hold"][1]
