"""Blender (the ``bpy`` module) reads our BVH and GLB as we mean them; FBX out and back in.

Every Blender run is a subprocess (``semgest.motion.fbx``). Axis mapping checked here:
Blender (X, Y, Z) in metres = (x, -z, y) / 100 of our Y-up, +Z-facing centimetres.
"""

from __future__ import annotations

import importlib.util
import struct

import numpy as np
import pytest

from semgest.errors import MotionFormatError, SemgestError
from semgest.motion import fbx
from semgest.motion.bvh import save_bvh
from semgest.motion.fbx import load_fbx, read_in_blender, run_blender_job, save_fbx
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat
from semgest.motion.skeletons import ROOT_CHANNELS, default_skeleton

needs_blender = pytest.mark.skipif(
    importlib.util.find_spec("bpy") is None,
    reason="Blender as a Python module (pip install bpy) is not installed",
)

FPS = 30.0
FRAMES = 45
MM = 0.1  # in cm
PROBE_FRAME = 17


def swaying_motion(frames: int = FRAMES, fps: float = FPS) -> Motion:
    """Every joint turning smoothly about all three axes, the root walking a curve."""
    skeleton = default_skeleton()
    rng = np.random.default_rng(7)
    phase = rng.uniform(0.0, 2 * np.pi, (len(skeleton), 3))
    amplitude = rng.uniform(0.1, 0.6, (len(skeleton), 3))
    time = np.arange(frames)[:, None, None] / fps
    rotations = axis_angle_to_quat(amplitude * np.sin(3.0 * time + phase))
    t = time[:, 0, 0]
    root = np.stack([12.0 * np.sin(t), 95.0 + 3.0 * np.cos(2 * t), 20.0 * t], axis=1)
    return Motion(skeleton, fps, root, rotations)


def to_blender_axes_m(points_cm: np.ndarray) -> np.ndarray:
    x, y, z = np.moveaxis(points_cm, -1, 0)
    return np.stack([x, -z, y], axis=-1) / 100.0


def wrist_error_cm(armature: fbx.BlenderArmature, motion: Motion, blender_frame: int, first: int):
    """Distance between Blender's left wrist and our FK at one frame, in Blender's axes."""
    ours = motion.positions()[blender_frame - first, motion.skeleton.index("LeftWrist")]
    theirs = armature.blender_heads[blender_frame - first, armature.names.index("LeftWrist")]
    return 100.0 * float(np.linalg.norm(theirs - to_blender_axes_m(ours)))


def all_joints_error_cm(armature: fbx.BlenderArmature, motion: Motion) -> float:
    order = [armature.names.index(name) for name in motion.skeleton.names]
    return float(np.linalg.norm(armature.heads[:, order] - motion.positions(), axis=-1).max())


def fbx_unit_scale_factor(data: bytes) -> float:
    """``UnitScaleFactor`` of a binary FBX: the property's name, 3 more strings, a double."""
    at = data.index(b"UnitScaleFactor") + len(b"UnitScaleFactor")
    for _ in range(3):
        assert data[at:at + 1] == b"S"
        (length,) = struct.unpack_from("<I", data, at + 1)
        at += 5 + length
    assert data[at:at + 1] == b"D"
    return struct.unpack_from("<d", data, at + 1)[0]


@pytest.fixture(scope="module")
def motion() -> Motion:
    return swaying_motion()


# -- Blender reads our files -------------------------------------------------------------
@needs_blender
@pytest.mark.parametrize(("units", "importer_scale"), [("cm", 0.01), ("m", 1.0)])
def test_blender_imports_our_bvh_at_our_positions(motion, tmp_path, units, importer_scale):
    path = tmp_path / "motion.bvh"
    save_bvh(motion, path, units=units)
    armature = read_in_blender(path, bvh_scale=importer_scale)
    assert len(armature.names) == 51
    assert armature.names == motion.skeleton.names
    assert armature.frame_range == (1, FRAMES)  # the BVH importer starts at frame 1
    assert armature.fps == FPS
    assert wrist_error_cm(armature, motion, PROBE_FRAME, first=1) < MM
    assert all_joints_error_cm(armature, motion) < MM


@needs_blender
def test_blender_imports_our_glb_character_at_our_positions(motion, tmp_path):
    from semgest.motion.gltf import save_glb

    path = tmp_path / "motion.glb"
    save_glb(motion, path)
    armature = read_in_blender(path, fps=FPS)
    assert len(armature.names) == 51
    assert sorted(armature.names) == sorted(motion.skeleton.names)
    assert armature.frame_range == (0, FRAMES - 1)  # glTF keys land at time * fps
    assert armature.fps == FPS
    assert armature.skinned_meshes == 1
    assert wrist_error_cm(armature, motion, PROBE_FRAME, first=0) < MM
    assert all_joints_error_cm(armature, motion) < MM


# -- FBX ---------------------------------------------------------------------------------
@needs_blender
@pytest.mark.parametrize("character", [False, True], ids=["armature", "character"])
def test_save_fbx_reimports_in_blender_at_true_size(motion, tmp_path, character):
    path = tmp_path / "motion.fbx"
    save_fbx(motion, path, character=character)
    assert fbx_unit_scale_factor(path.read_bytes()) == 100.0  # metres: 175 cm in Unreal
    assert [p.name for p in tmp_path.iterdir()] == ["motion.fbx"]  # no partial files left
    armature = read_in_blender(path)
    assert len(armature.names) == 51
    assert sorted(armature.names) == sorted(motion.skeleton.names)
    assert armature.frame_range == (1, FRAMES)  # FBX time 0 is Blender's frame 1
    assert armature.fps == FPS
    np.testing.assert_allclose(armature.object_scale, 1.0)
    assert armature.mesh_count == armature.skinned_meshes == (1 if character else 0)
    if character:
        assert 170.0 < armature.mesh_height_cm < 182.0  # our 175 cm adult, in metres
    assert all_joints_error_cm(armature, motion) < MM


@needs_blender
def test_load_fbx_round_trip_keeps_joint_positions(motion, tmp_path):
    path = tmp_path / "motion.fbx"
    save_fbx(motion, path, character=False)
    loaded = load_fbx(path)
    assert loaded.num_frames == FRAMES and loaded.fps == FPS
    assert sorted(loaded.skeleton.names) == sorted(motion.skeleton.names)
    order = [loaded.skeleton.index(name) for name in motion.skeleton.names]
    error = np.linalg.norm(loaded.positions()[:, order] - motion.positions(), axis=-1)
    assert error.max() < MM
    rest_height = loaded.skeleton.rest_positions()[:, 1]
    assert 150.0 < rest_height.max() - rest_height.min() < 180.0  # cm, not m


@needs_blender
def test_load_fbx_keeps_animated_bone_translations(motion, tmp_path):
    skeleton = motion.skeleton.copy()
    chest = skeleton.index("Chest")
    skeleton.channels[chest] = ROOT_CHANNELS  # position channels, as BVH writes them
    moved = motion.joint_translations()
    moved[:, chest, 1] += 4.0 * np.sin(np.arange(FRAMES) / 5.0)  # the spine stretches
    stretched = Motion(skeleton, FPS, motion.root_translation, motion.rotations, moved)
    path = tmp_path / "stretched.fbx"
    save_fbx(stretched, path, character=False)
    loaded = load_fbx(path)
    assert loaded.local_translations is not None
    order = [loaded.skeleton.index(name) for name in motion.skeleton.names]
    error = np.linalg.norm(loaded.positions()[:, order] - stretched.positions(), axis=-1)
    assert error.max() < MM


@needs_blender
def test_load_fbx_of_a_broken_file_names_it(tmp_path):
    path = tmp_path / "broken.fbx"
    path.write_bytes(b"Kaydara FBX Binary  \x00 not really")
    with pytest.raises(SemgestError, match=r"broken\.fbx.*Blender"):
        load_fbx(path)


@needs_blender
def test_blender_job_past_its_timeout_is_a_clear_error(tmp_path):
    request = {"job": "read_armature", "input": str(tmp_path / "x.bvh"), "output": "x.npz"}
    with pytest.raises(SemgestError, match="did not finish within"):
        run_blender_job(request, tmp_path / "x.bvh", timeout=0.05)


# -- without Blender -----------------------------------------------------------------------
def test_load_fbx_of_a_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(MotionFormatError, match=r"missing\.fbx: file not found"):
        load_fbx(tmp_path / "missing.fbx")


def test_fbx_without_bpy_names_the_install_line_before_any_work(motion, tmp_path, monkeypatch):
    monkeypatch.setattr(fbx, "blender_available", lambda: False)
    with pytest.raises(SemgestError, match=r"pip install --no-deps \"bpy=="):
        save_fbx(motion, tmp_path / "out.fbx")
    assert not any(tmp_path.iterdir())
