"""The default skeleton, the SMPL-X template, joint maps, detection and the neutral pose."""

from __future__ import annotations

import numpy as np
import pytest

from fakes.skeleton import beat_like_skeleton, zeggs_like_skeleton
from semgest.errors import SemgestError
from semgest.motion import Motion, Skeleton, load_bvh
from semgest.motion.skeletons import (
    DEFAULT_JOINTS,
    JOINT_MAPS,
    SMPLX_JOINTS,
    default_skeleton,
    detect_skeleton,
    joint_map_for,
    neutral_pose,
    smplx_skeleton,
)


def _pos(skel: Skeleton, name: str) -> np.ndarray:
    return skel.rest_positions()[skel.index(name)]


def test_default_skeleton_has_seg_names_hierarchy_and_channels(seg_dir):
    seg = load_bvh(seg_dir / "bvh" / "ARMS_AKIMBO-1.bvh").skeleton
    ours = default_skeleton()
    assert ours.names == seg.names
    assert np.array_equal(ours.parents, seg.parents)
    assert ours.channels == seg.channels
    assert sorted(ours.end_sites) == sorted(seg.end_sites)
    # Our own proportions: no bone offset is SeG's.
    same = np.all(np.isclose(ours.offsets, seg.offsets, atol=1e-3), axis=1)
    assert not same[1:].any(), [ours.names[j] for j in np.flatnonzero(same) if j]


def test_default_skeleton_is_a_standing_t_pose_facing_plus_z():
    skel = default_skeleton()
    assert len(skel) == 51 and skel.names == list(DEFAULT_JOINTS)
    assert _pos(skel, "Hips")[1] == pytest.approx(95.0, abs=3.0)
    head_top = _pos(skel, "Head") + skel.end_sites[skel.index("Head")]
    assert 165.0 < head_top[1] < 185.0
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        wrist, shoulder = _pos(skel, f"{side}Wrist"), _pos(skel, f"{side}Shoulder")
        assert sign * wrist[0] > 60.0 and wrist[1] == pytest.approx(shoulder[1])  # arms out
        thumb, pinky = _pos(skel, f"{side}Finger0"), _pos(skel, f"{side}Finger4")
        assert thumb[2] > pinky[2]  # thumb forward, so the palms face down
        toe, ankle = _pos(skel, f"{side}Toe"), _pos(skel, f"{side}Ankle")
        assert toe[2] > ankle[2] + 5.0 and 0.0 <= toe[1] < 5.0  # feet forward, on the floor
    assert skel.channels[0][:3] == ("Xposition", "Yposition", "Zposition")
    assert all(c == ("Zrotation", "Xrotation", "Yrotation") for c in skel.channels[1:])
    leaves = [j for j in range(len(skel)) if not skel.children(j)]
    assert sorted(skel.end_sites) == leaves


def test_default_skeleton_is_mirror_symmetric():
    skel = default_skeleton()
    rest = skel.rest_positions()
    for j, name in enumerate(skel.names):
        if name.startswith("Left"):
            mirror = rest[skel.index(name.replace("Left", "Right"))]
            assert np.allclose(mirror, rest[j] * [-1, 1, 1])


def test_default_skeleton_returns_independent_copies():
    a = default_skeleton()
    a.offsets[1] += 100.0
    assert not np.allclose(default_skeleton().offsets[1], a.offsets[1])


def test_smplx_template_is_a_standing_t_pose_in_metres():
    skel = smplx_skeleton()
    assert skel.names == list(SMPLX_JOINTS) and len(skel) == 55
    rest = skel.rest_positions()
    height = rest[:, 1].max() - rest[:, 1].min()
    assert 1.4 < height < 1.9  # metres; the head top end site adds the rest
    assert _pos(skel, "left_wrist")[0] > 0.5 > -0.5 > _pos(skel, "right_wrist")[0]
    assert _pos(skel, "left_foot")[2] > _pos(skel, "left_ankle")[2]


def test_finger_masks_by_joint_role(seg_dir, bandai_dir):
    assert len(default_skeleton().finger_joints) == 30
    assert len(load_bvh(seg_dir / "bvh" / "ARMS_AKIMBO-1.bvh").skeleton.finger_joints) == 30
    bandai = load_bvh(sorted(bandai_dir.glob("*.bvh"))[0]).skeleton
    assert bandai.finger_joints == []
    smplx = smplx_skeleton()
    fingers = {smplx.names[j] for j in smplx.finger_joints}
    assert len(fingers) == 30 and not fingers & {"jaw", "left_eye_smplhf", "right_eye_smplhf"}
    assert not {"left_wrist", "right_wrist"} & fingers
    # BEAT: 3 metacarpals + 4+4+4+4+4 phalanx joints (incl. the *4 tips) per hand.
    assert len(beat_like_skeleton().finger_joints) == 46
    assert len(zeggs_like_skeleton().finger_joints) == 40


def test_joint_maps_name_default_joints_and_distinct_sources():
    for name, jmap in JOINT_MAPS.items():
        assert set(jmap) <= set(DEFAULT_JOINTS), name
        assert len(set(jmap.values())) == len(jmap), name
        assert "Hips" in jmap, name
    assert set(JOINT_MAPS["smplx"].values()) <= set(SMPLX_JOINTS)
    assert JOINT_MAPS["smplx"]["LeftFinger0"] == "left_thumb1"
    assert JOINT_MAPS["beat"]["RightFinger42"] == "RightHandPinky3"
    assert not any("Finger" in t for t in JOINT_MAPS["bandai"])


def test_detect_skeleton_by_joint_names(seg_dir, bandai_dir):
    assert detect_skeleton(default_skeleton()) == "seg"
    assert detect_skeleton(load_bvh(seg_dir / "bvh" / "ARMS_AKIMBO-1.bvh").skeleton) == "seg"
    assert detect_skeleton(load_bvh(sorted(bandai_dir.glob("*.bvh"))[0]).skeleton) == "bandai"
    assert detect_skeleton(smplx_skeleton()) == "smplx"
    assert detect_skeleton(beat_like_skeleton()) == "beat"
    assert detect_skeleton(zeggs_like_skeleton()) == "zeggs"
    assert joint_map_for(smplx_skeleton())["Hips"] == "pelvis"


def test_namespaced_and_plain_mixamo_names_are_detected_beside_beat_and_zeggs():
    # BEAT and ZEGGS carry every plain Mixamo name too: their signatures must still win.
    assert detect_skeleton(beat_like_skeleton()) == "beat"
    assert detect_skeleton(zeggs_like_skeleton()) == "zeggs"
    names = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"]
    for side in ("Left", "Right"):
        names += [side + n for n in ("Shoulder", "Arm", "ForeArm", "Hand")]
        names += [f"{side}Hand{f}{k}" for f in ("Thumb", "Index", "Middle", "Ring", "Pinky")
                  for k in (1, 2, 3)]
        names += [side + n for n in ("UpLeg", "Leg", "Foot", "ToeBase")]
    for prefix in ("", "mixamorig:", "mixamorig7:"):
        skel = Skeleton([prefix + n for n in names], [-1] + [0] * (len(names) - 1),
                        np.zeros((len(names), 3)), [("Xrotation",)] * len(names))
        assert detect_skeleton(skel) == "mixamo"
        assert joint_map_for(skel)["LeftFinger42"] == prefix + "LeftHandPinky3"


def test_detect_skeleton_rejects_an_unknown_skeleton():
    skel = Skeleton(["root", "arm"], [-1, 0], [[0, 0, 0], [1, 0, 0]], [("Xrotation",)] * 2)
    with pytest.raises(SemgestError, match="unknown skeleton"):
        detect_skeleton(skel)


def test_neutral_pose_curls_fingers_only_and_mirrors():
    skel = default_skeleton()
    quats = neutral_pose(skel)
    fingers = skel.finger_mask
    assert np.allclose(quats[~fingers], [0, 0, 0, 1])
    assert np.all(np.abs(quats[fingers, 3]) < 0.9999)
    pos = Motion(skel, 30.0, skel.offsets[:1], quats[None]).positions()[0]
    for side in ("Left", "Right"):
        wrist = pos[skel.index(f"{side}Wrist")]
        tip = pos[skel.index(f"{side}Finger22")]
        assert tip[1] < wrist[1] - 1.0  # curled towards the palm (down in the T-pose)
    left = [j for j, n in enumerate(skel.names) if n.startswith("Left")]
    right = [skel.index(skel.names[j].replace("Left", "Right")) for j in left]
    assert np.allclose(pos[right], pos[left] * [-1, 1, 1])
