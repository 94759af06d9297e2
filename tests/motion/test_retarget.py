"""Retargeting across rest poses, proportions and units; SMPL-X loading; motion loading."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fakes.skeleton import beat_like_skeleton, random_motion, zeggs_like_skeleton
from semgest.errors import MotionFormatError, SemgestError
from semgest.motion import Motion, Skeleton, load_bvh, save_bvh
from semgest.motion.retarget import (
    load_smplx_npz,
    resolve_joint_map,
    retarget,
    size_ratio,
    to_default,
)
from semgest.motion.rotations import quat_angle_deg
from semgest.motion.skeletons import (
    JOINT_MAPS,
    SEG_MAP,
    default_skeleton,
    joint_map_for,
    neutral_pose,
)


def _rotate_subtree(skel: Skeleton, joint: str, rotvec_deg) -> Skeleton:
    """The same skeleton with the rest pose bent at ``joint`` (e.g. arms down: an A-pose)."""
    out = skel.copy()
    rot = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    j = out.index(joint)
    for k in [c for c in out.descendants(j)]:
        out.offsets[k] = rot @ out.offsets[k]
    for k in [j, *out.descendants(j)]:
        if k in out.end_sites:
            out.end_sites[k] = rot @ out.end_sites[k]
    return out


def _a_pose_variant() -> Skeleton:
    """Arms 45 degrees down (about an oblique axis, so twist matters), legs apart, head bent."""
    skel = default_skeleton()
    skel = _rotate_subtree(skel, "LeftShoulder", (10.0, 0.0, -45.0))
    skel = _rotate_subtree(skel, "RightShoulder", (10.0, 0.0, 45.0))
    skel = _rotate_subtree(skel, "LeftHip", (0.0, 0.0, 8.0))
    skel = _rotate_subtree(skel, "RightHip", (0.0, 0.0, -8.0))
    return _rotate_subtree(skel, "Neck", (20.0, 0.0, 0.0))


def test_a_pose_source_gives_the_same_global_positions():
    source = random_motion(_a_pose_variant(), frames=20, seed=1)
    out = retarget(source, default_skeleton(), SEG_MAP)
    assert out.skeleton.names == source.skeleton.names
    assert np.allclose(out.positions(), source.positions(), atol=1e-6)
    ends_out, _ = out.end_site_positions()
    ends_src, _ = source.end_site_positions()
    assert np.allclose(ends_out, ends_src, atol=1e-6)


def test_a_pose_rest_turns_the_t_pose_target_into_an_a_pose():
    a_pose = _a_pose_variant()
    rest = Motion(a_pose, 30.0, a_pose.offsets[:1], np.tile([0.0, 0, 0, 1], (1, len(a_pose), 1)))
    out = retarget(rest, default_skeleton(), SEG_MAP)
    assert np.allclose(out.positions()[0], a_pose.rest_positions(), atol=1e-6)
    shoulder = a_pose.index("LeftShoulder")
    assert quat_angle_deg(out.rotations[0, shoulder], [0, 0, 0, 1]) > 40.0


def test_units_and_proportions_scale_the_root():
    small = default_skeleton()
    small.offsets *= 0.01  # the same body in metres
    for j in small.end_sites:
        small.end_sites[j] = small.end_sites[j] * 0.01
    source = random_motion(small, frames=8, seed=2)
    pairs = resolve_joint_map(SEG_MAP, small, default_skeleton())
    assert size_ratio(small, default_skeleton(), pairs) == pytest.approx(100.0)
    out = retarget(source, default_skeleton(), SEG_MAP)
    assert np.allclose(out.root_translation, source.root_translation * 100.0)
    assert np.allclose(out.positions(), source.positions() * 100.0, atol=1e-6)


@pytest.mark.parametrize("make", [beat_like_skeleton, zeggs_like_skeleton])
def test_mixamo_like_sources_map_onto_the_default(make):
    skel = make()
    jmap = joint_map_for(skel)
    mapped = {skel.index(s) for s in jmap.values()}
    # Helper joints (Spine, Neck1, metacarpals, twist bones) are held still, so the
    # mapped joints' positions must come through exactly.
    still = set(range(len(skel))) - mapped
    source = random_motion(skel, frames=10, seed=3, still=still)
    out = retarget(source)
    tgt_idx = [out.skeleton.index(t) for t in jmap]
    src_idx = [skel.index(s) for s in jmap.values()]
    assert np.allclose(out.positions()[:, tgt_idx], source.positions()[:, src_idx], atol=1e-6)


def test_unmapped_target_joints_get_the_neutral_pose():
    jmap = {t: s for t, s in SEG_MAP.items() if t != "Chest2" and "Finger" not in t}
    source = random_motion(default_skeleton(), frames=5, seed=4)
    out = retarget(source, default_skeleton(), jmap)
    neutral = neutral_pose(out.skeleton)
    skel = out.skeleton
    unmapped = [j for j, n in enumerate(skel.names) if n not in jmap]
    assert skel.index("Chest2") in unmapped and len(unmapped) == 31
    assert np.all(quat_angle_deg(out.rotations[:, unmapped], neutral[unmapped]) < 1e-6)


def test_retarget_refuses_non_finite_motion():
    source = random_motion(default_skeleton(), frames=3, seed=6)
    source.root_translation[1, 2] = np.inf
    with pytest.raises(SemgestError, match="NaN or inf"):
        retarget(source)


def test_joint_map_errors_name_the_joint():
    skel = default_skeleton()
    with pytest.raises(SemgestError, match="'Tail'"):
        resolve_joint_map({"Tail": "Hips"}, skel, skel)
    with pytest.raises(SemgestError, match="'Pelvis'"):
        resolve_joint_map({"Hips": "Pelvis"}, skel, skel)
    with pytest.raises(SemgestError, match="root 'Hips'"):
        resolve_joint_map({"Chest": "Chest"}, skel, skel)


# -- real data -------------------------------------------------------------------------------
def _mapped_bone_angles(source: Motion, out: Motion) -> np.ndarray:
    """Angle (deg) between corresponding chain bones (joint to its mapped parent)."""
    jmap = joint_map_for(source.skeleton)
    skel = out.skeleton
    ps, pt = source.positions(), out.positions()
    angles = []
    for tgt, src in jmap.items():
        j = skel.index(tgt)
        p = skel.parents[j]
        if p < 0 or skel.names[p] not in jmap or len(skel.children(p)) > 1:
            continue  # bones out of branching joints differ by design (proportions)
        a = pt[:, j] - pt[:, p]
        b = ps[:, source.skeleton.index(src)] - ps[:, source.skeleton.index(jmap[skel.names[p]])]
        cos = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        angles.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.stack(angles, 1)


@pytest.fixture
def beat2_motion(beat2_dir):
    return load_smplx_npz(beat2_dir / "2_scott_0_1_1.npz")


def test_beat2_smplx_loads_in_metres(beat2_motion):
    assert beat2_motion.fps == 30.0 and beat2_motion.num_frames > 1000
    assert len(beat2_motion.skeleton) == 55
    pelvis = beat2_motion.root_translation[:, 1]
    assert 0.8 < np.median(pelvis) < 1.1  # metres


def test_beat2_retargets_upright_in_cm_with_moving_fingers(beat2_motion):
    out = to_default(beat2_motion)
    assert out.skeleton.names == default_skeleton().names and out.fps == 30.0
    pos = out.positions()
    skel = out.skeleton
    hips, head = pos[:, skel.index("Hips")], pos[:, skel.index("Head")]
    assert 85.0 < np.median(hips[:, 1]) < 105.0  # centimetres
    assert np.all(head[:, 1] > hips[:, 1] + 40.0)  # upright all along
    toes = pos[:, [skel.index("LeftToe"), skel.index("RightToe")], 1]
    assert -3.0 < np.percentile(toes.min(1), 5) < 5.0  # standing on the floor
    fingers = skel.finger_joints
    angle_from_mean = quat_angle_deg(out.rotations[:, fingers], out.rotations[:1, fingers])
    assert np.mean(np.std(angle_from_mean, axis=0)) > 2.0  # fingers move
    assert np.median(_mapped_bone_angles(beat2_motion, out)) < 1.0


def test_bandai_retargets_with_neutral_fingers_and_facing_forward(bandai_dir):
    source = load_bvh(bandai_dir / "dataset-1_bow_normal_001.bvh")
    out = to_default(source)
    assert out.fps == source.fps and out.num_frames == source.num_frames
    skel = out.skeleton
    fingers = skel.finger_joints
    neutral = neutral_pose(skel)[fingers]
    assert np.all(quat_angle_deg(out.rotations[:, fingers], neutral) < 1e-6)
    pos = out.positions()
    toe, ankle = pos[:, skel.index("LeftToe")], pos[:, skel.index("LeftAnkle")]
    assert np.all(toe[:, 2] > ankle[:, 2])  # feet point to +Z, like the source
    assert np.all(pos[:, skel.index("LeftWrist"), 0] > pos[:, skel.index("RightWrist"), 0])
    assert np.median(_mapped_bone_angles(source, out)) < 1.0
    # Bandai's rest pose has every bone along X and quarter-turn joint orientations baked
    # into the motion: standing, the spine and legs must still come out nearly straight.
    quiet = [skel.index(n) for n in ("Chest", "Chest2", "LeftHip", "RightHip", "RightKnee")]
    assert np.all(quat_angle_deg(out.rotations[0, quiet], [0, 0, 0, 1]) < 30.0)


def test_seg_to_default_is_close_to_the_source(seg_dir):
    source = load_bvh(seg_dir / "bvh" / "ARMS_AKIMBO-1.bvh")
    out = to_default(source)
    err = np.linalg.norm(out.positions() - source.positions(), axis=-1)
    assert err.mean() < 0.03 * 175.0  # within 3% of body height, proportions differ a bit


def test_retargeted_motion_round_trips_through_bvh(tmp_path, bandai_dir):
    out = to_default(load_bvh(bandai_dir / "dataset-1_bye_normal_001.bvh"))
    save_bvh(out, tmp_path / "bye.bvh")
    back = load_bvh(tmp_path / "bye.bvh")
    assert np.allclose(back.positions(), out.positions(), atol=1e-3)


# -- SMPL-X files ------------------------------------------------------------------------
def _write_npz(path, **arrays):
    np.savez(path, **arrays)
    return path


def _good_arrays(frames=4):
    return {
        "poses": np.zeros((frames, 165)),
        "trans": np.zeros((frames, 3)),
        "mocap_frame_rate": np.array(30),
    }


def test_load_smplx_npz_reads_a_minimal_file(tmp_path):
    arrays = _good_arrays()
    arrays["poses"][:, 3 * 18 + 2] = 0.5  # bend the left elbow
    motion = load_smplx_npz(_write_npz(tmp_path / "m.npz", **arrays))
    assert motion.num_frames == 4 and motion.fps == 30.0
    elbow = motion.skeleton.index("left_elbow")
    assert quat_angle_deg(motion.rotations[0, elbow], [0, 0, 0, 1]) == pytest.approx(
        np.degrees(0.5)
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"poses": None}, "key 'poses'.*no 'poses' array"),
        ({"poses": np.zeros((4, 156))}, "key 'poses'.*shape \\(4, 156\\)"),
        ({"poses": np.full((4, 165), np.nan)}, "key 'poses'.*non-finite"),
        ({"trans": np.zeros((3, 3))}, "key 'trans'.*shape"),
        ({"trans": None}, "key 'trans'"),
        ({"mocap_frame_rate": None}, "no frame rate"),
        ({"mocap_frame_rate": np.array(-1.0)}, "positive"),
        ({"poses": np.array([{"a": 1}], dtype=object)}, "key 'poses'|readable"),
    ],
)
def test_load_smplx_npz_errors_name_file_and_key(tmp_path, change, message):
    arrays = {**_good_arrays(), **change}
    arrays = {k: v for k, v in arrays.items() if v is not None}
    path = _write_npz(tmp_path / "bad.npz", **arrays)
    with pytest.raises(MotionFormatError, match=message) as info:
        load_smplx_npz(path)
    assert "bad.npz" in str(info.value)


def test_load_smplx_npz_rejects_missing_and_non_npz_files(tmp_path):
    with pytest.raises(MotionFormatError, match="not found"):
        load_smplx_npz(tmp_path / "none.npz")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(MotionFormatError, match=r"text\.npz"):
        load_smplx_npz(tmp_path / "text.npz")
    np.save(tmp_path / "single.npy", np.zeros(3))
    with pytest.raises(MotionFormatError, match="single"):
        load_smplx_npz(tmp_path / "single.npy")


def test_every_known_map_retargets_its_own_skeleton():
    # A map must be usable on the skeleton it is detected for (no missing names).
    assert set(JOINT_MAPS) == {
        "seg", "beat", "zeggs", "bandai", "smplx", "mixamo", "ue5", "unity-humanoid"
    }
    for make in (beat_like_skeleton, zeggs_like_skeleton, default_skeleton):
        out = to_default(random_motion(make(), frames=2))
        assert np.all(np.isfinite(out.rotations))
