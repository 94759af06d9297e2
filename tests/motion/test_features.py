import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from semgest.errors import SemgestError
from semgest.motion import Motion, Skeleton
from semgest.motion.features import (
    FeatureStats,
    RootOrigin,
    feature_dims,
    features_to_motion,
    joint_feature_columns,
    motion_to_features,
)
from semgest.motion.rotations import quat_angle_deg, quat_mul, yaw_quat


def _walking_motion(frames: int = 90, seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    skel = Skeleton(
        ["Hips", "Chest", "LeftWrist", "LeftFinger1"],
        [-1, 0, 1, 2],
        [[0, 95, 0], [0, 20, 0], [30, 0, 0], [8, 0, 0]],
        [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")]
        + [("Zrotation", "Xrotation", "Yrotation")] * 3,
    )
    t = np.arange(frames) / 30.0
    root = np.stack([40 * np.sin(t), 95 + 2 * np.cos(3 * t), 60 * t], axis=1)
    rots = Rotation.from_rotvec(rng.normal(0, 0.6, (frames * 4, 3))).as_quat().reshape(frames, 4, 4)
    rots[:, 0] = quat_mul(yaw_quat(2.5 * t), rots[:, 0])  # turning through more than 180 deg
    return Motion(skel, 30.0, root, rots)


def test_features_invert_exactly():
    motion = _walking_motion()
    feats, origin = motion_to_features(motion)
    assert feats.shape == (motion.num_frames, feature_dims(4))
    back = features_to_motion(feats, motion.skeleton, motion.fps, origin)
    assert quat_angle_deg(back.rotations, motion.rotations).max() < 1e-6
    assert np.abs(back.root_translation - motion.root_translation).max() < 1e-9
    assert np.abs(back.positions() - motion.positions()).max() < 1e-6


def test_features_do_not_depend_on_where_the_character_stands_or_faces():
    motion = _walking_motion()
    turn = 1.1
    moved = motion.copy()
    moved.rotations[:, 0] = quat_mul(
        yaw_quat(np.full(motion.num_frames, turn)), motion.rotations[:, 0]
    )
    moved.root_translation = Rotation.from_rotvec([0, turn, 0]).apply(motion.root_translation)
    moved.root_translation += [300.0, 0.0, -120.0]
    (a, origin_a), (b, origin_b) = motion_to_features(motion), motion_to_features(moved)
    assert np.abs(a - b).max() < 1e-9
    assert origin_b.x == pytest.approx(origin_a.x + 300.0)
    assert origin_b.yaw == pytest.approx(origin_a.yaw + turn)


def test_decoding_without_origin_starts_at_the_floor_origin_facing_forward():
    motion = _walking_motion()
    feats, _ = motion_to_features(motion)
    back = features_to_motion(feats, motion.skeleton, motion.fps)
    assert np.allclose(back.root_translation[0, [0, 2]], 0.0)
    assert np.allclose(back.root_translation[:, 1], motion.root_translation[:, 1])


def test_joint_columns_select_six_values_per_joint():
    cols = joint_feature_columns([0, 3])
    assert cols.tolist() == [4, 5, 6, 7, 8, 9, 22, 23, 24, 25, 26, 27]


def test_wrong_feature_width_is_a_clear_error():
    motion = _walking_motion(10)
    with pytest.raises(SemgestError, match="expected"):
        features_to_motion(np.zeros((10, 7)), motion.skeleton, 30.0, RootOrigin())


def test_stats_normalise_and_round_trip_through_safetensors(tmp_path):
    feats, _ = motion_to_features(_walking_motion())
    stats = FeatureStats.fit([feats[:50], feats[50:]])
    normed = stats.normalize(feats)
    assert np.allclose(normed.mean(0)[stats.std > 1e-3], 0.0, atol=1e-9)
    stats.save(tmp_path / "stats.safetensors")
    loaded = FeatureStats.load(tmp_path / "stats.safetensors")
    assert np.allclose(loaded.denormalize(normed), feats)


def test_stats_load_names_a_broken_file(tmp_path):
    bad = tmp_path / "stats.safetensors"
    bad.write_bytes(b"not a tensor file")
    with pytest.raises(SemgestError, match=r"stats\.safetensors"):
        FeatureStats.load(bad)


def test_person_floor_keeps_unseen_motion_a_few_standard_deviations_away():
    from semgest.motion.features import FeatureStats, feature_dims

    data = np.zeros((100, feature_dims(2)))
    data[:, 2] = 95.0  # a root that never rises or sinks, joints that never turn
    plain, floored = FeatureStats.fit([data]), FeatureStats.fit([data], person_floor=True)
    dipped = data[:1].copy()
    dipped[0, 2], dipped[0, 10] = 93.0, 0.1  # 2 cm lower, a few degrees of one joint
    assert np.abs(plain.normalize(dipped)).max() > 1e3
    z = floored.normalize(dipped)
    assert z[0, 2] == pytest.approx(-1.0) and z[0, 10] == pytest.approx(2.0)
