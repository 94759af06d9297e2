"""GLB out and in: round trips, the character's skin, third-party layouts, bad files."""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import numpy as np
import pygltflib
import pytest
from scipy.spatial.transform import Rotation

from semgest.errors import MotionFormatError
from semgest.motion.character import build_character, skin_vertices
from semgest.motion.gltf import glb_bytes, load_glb, save_glb
from semgest.motion.motion import Motion
from semgest.motion.skeletons import default_skeleton


def moving_motion(frames: int = 40, fps: float = 30.0, seed: int = 0) -> Motion:
    """Default skeleton (with fingers) walking and turning, every joint rotating."""
    sk = default_skeleton()
    rng = np.random.default_rng(seed)
    angles = np.cumsum(rng.normal(0, 0.08, (frames, len(sk), 3)), axis=0)
    rots = Rotation.from_rotvec(angles.reshape(-1, 3)).as_quat().reshape(frames, len(sk), 4)
    t = np.arange(frames) / fps
    root = np.c_[40 * t, 95 + 3 * np.sin(5 * t), -25 * t]
    return Motion(sk, fps, root, rots)


def test_round_trip_keeps_names_hierarchy_and_positions(tmp_path):
    motion = moving_motion()
    save_glb(motion, tmp_path / "m.glb")
    back = load_glb(tmp_path / "m.glb")
    assert back.skeleton.names == motion.skeleton.names
    assert np.array_equal(back.skeleton.parents, motion.skeleton.parents)
    assert back.fps == motion.fps and back.num_frames == motion.num_frames
    assert np.abs(back.positions() - motion.positions()).max() < 0.1  # cm: under 1 mm
    assert sorted(back.skeleton.end_sites) == sorted(motion.skeleton.end_sites)
    assert back.skeleton.channels == motion.skeleton.channels
    assert back.local_translations is None


def test_round_trip_with_animated_joint_translations(tmp_path):
    motion = moving_motion(frames=12)
    local = np.broadcast_to(motion.skeleton.offsets, (12, len(motion.skeleton), 3)).copy()
    neck = motion.skeleton.index("Neck")
    local[:, neck, 1] += np.linspace(0, 5, 12)  # the neck stretches by 5 cm
    motion = Motion(motion.skeleton, motion.fps, motion.root_translation, motion.rotations,
                    local)
    save_glb(motion, tmp_path / "m.glb", character=False)
    back = load_glb(tmp_path / "m.glb")
    assert back.local_translations is not None
    assert np.abs(back.positions() - motion.positions()).max() < 0.1


def test_character_skin_weights_are_valid():
    sk = default_skeleton()
    mesh = build_character(sk)
    assert mesh.joints.shape == mesh.weights.shape == (len(mesh.vertices), 4)
    assert np.allclose(mesh.weights.sum(axis=1), 1.0)
    assert mesh.weights.min() >= 0
    assert mesh.joints.min() >= 0 and mesh.joints.max() < len(sk)
    assert 500 < mesh.num_triangles <= 5000
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)
    assert mesh.triangles.max() < len(mesh.vertices)
    finger_joints = set(sk.finger_joints)
    assert finger_joints <= set(np.unique(mesh.joints[mesh.weights > 0.5]))


def test_character_stands_on_the_floor_and_hugs_its_bones():
    sk = default_skeleton()
    mesh = build_character(sk)
    assert abs(mesh.vertices[:, 1].min()) < 1.0  # soles at y = 0 (cm)
    rest = sk.rest_positions()
    bones = {j: [rest[c] for c in sk.children(j)] for j in range(len(sk))}
    for j, offset in sk.end_sites.items():
        bones[j].append(rest[j] + offset)
    main = mesh.joints[np.arange(len(mesh.vertices)), mesh.weights.argmax(axis=1)]
    gaps = np.array([_distance_to_bones(v, rest[j], bones[j]) for v, j in zip(
        mesh.vertices, main, strict=True)])
    assert gaps.max() < 20.0  # nothing strays from its bone (the torso is widest)
    fingers = np.isin(main, sk.finger_joints)
    assert gaps[fingers].max() < 2.5


def _distance_to_bones(point, start, ends) -> float:
    best = np.linalg.norm(point - start)
    for end in ends:
        ab = end - start
        t = np.clip((point - start) @ ab / max(ab @ ab, 1e-12), 0, 1)
        best = min(best, np.linalg.norm(point - (start + t * ab)))
    return float(best)


def test_bent_elbow_and_fingers_stay_attached():
    sk = default_skeleton()
    mesh = build_character(sk)
    rots = np.tile([0.0, 0, 0, 1], (1, len(sk), 1))
    rots[0, sk.index("LeftElbow")] = Rotation.from_rotvec([0, -1.7, 0]).as_quat()
    for f in range(1, 5):
        rots[0, sk.index(f"LeftFinger{f}1")] = Rotation.from_rotvec([0, 0, -1.4]).as_quat()
    posed = Motion(sk, 30, sk.offsets[None, 0], rots)
    moved = skin_vertices(mesh, posed, 0)
    rest = skin_vertices(mesh, Motion(sk, 30, sk.offsets[None, 0], np.tile(
        [0.0, 0, 0, 1], (1, len(sk), 1))), 0)
    assert np.allclose(rest, mesh.vertices)
    # Edges stretch smoothly across the bends instead of tearing.
    edges = np.concatenate([mesh.triangles[:, [0, 1]], mesh.triangles[:, [1, 2]]])
    before = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    after = np.linalg.norm(moved[edges[:, 0]] - moved[edges[:, 1]], axis=1)
    assert after.max() < 3 * before.max()
    assert np.all(after < before + 6.0)


def test_trimesh_loads_the_skinned_character(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    save_glb(moving_motion(frames=5), tmp_path / "m.glb")
    scene = trimesh.load(tmp_path / "m.glb", force="scene")
    (geometry,) = scene.geometry.values()
    assert len(geometry.faces) == build_character(default_skeleton()).num_triangles


def test_glb_json_has_skin_animation_and_metres():
    data = glb_bytes(moving_motion(frames=5))
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    assert data[:4] == b"glTF"
    assert len(gltf.skins[0].joints) == len(default_skeleton())
    assert gltf.nodes[1].name == "Chest"
    assert np.allclose(gltf.nodes[1].translation, [0.0, 0.10, 0.0])  # 10 cm
    sampler = gltf.animations[0].samplers[0]
    assert sampler.interpolation == "LINEAR"
    assert gltf.accessors[sampler.input].max[0] == pytest.approx(4 / 30.0)


def test_reads_a_rig_under_a_scaled_rotated_armature(tmp_path):
    motion = moving_motion(frames=6)
    gltf = pygltflib.GLTF2.load_from_bytes(glb_bytes(motion, character=False))
    for node in gltf.nodes[:len(motion.skeleton)]:
        node.translation = [2 * x for x in node.translation]
    armature = pygltflib.Node(name="Armature", children=[0], scale=[0.5, 0.5, 0.5],
                              rotation=[0.0, 0.0, 0.0, 1.0])
    gltf.nodes.append(armature)
    gltf.scenes[0].nodes = [len(gltf.nodes) - 1]
    sampler = gltf.animations[0].samplers[0]  # the root translation doubles too
    raw = _accessor_floats(gltf, sampler.output)
    _write_accessor(gltf, sampler.output, raw * 2)
    gltf.save_binary(str(tmp_path / "rig.glb"))
    back = load_glb(tmp_path / "rig.glb")
    assert back.skeleton.names == motion.skeleton.names
    assert np.abs(back.positions() - motion.positions()).max() < 0.1


def _accessor_floats(gltf, index):
    acc = gltf.accessors[index]
    view = gltf.bufferViews[acc.bufferView]
    blob = gltf.binary_blob()
    width = {"VEC3": 3, "VEC4": 4, "SCALAR": 1}[acc.type]
    data = blob[view.byteOffset + (acc.byteOffset or 0):][:acc.count * width * 4]
    return np.frombuffer(data, dtype="<f4").reshape(acc.count, width)


def _write_accessor(gltf, index, values):
    acc = gltf.accessors[index]
    view = gltf.bufferViews[acc.bufferView]
    blob = bytearray(gltf.binary_blob())
    start = view.byteOffset + (acc.byteOffset or 0)
    data = np.asarray(values, dtype="<f4").tobytes()
    blob[start:start + len(data)] = data
    gltf.set_binary_blob(bytes(blob))


@pytest.mark.parametrize("damage", ["text", "truncated", "no_skin", "no_animation",
                                    "short_output", "nan", "huge_count"])
def test_bad_files_raise_a_clear_error(tmp_path, damage):
    path = tmp_path / "bad.glb"
    data = glb_bytes(moving_motion(frames=4), character=False)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    sampler = gltf.animations[0].samplers[1]
    if damage == "text":
        path.write_text("HIERARCHY\nROOT Hips\n")
    elif damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:
        if damage == "no_skin":
            gltf.skins = []
        elif damage == "no_animation":
            gltf.animations = []
        elif damage == "short_output":
            gltf.accessors[sampler.output].count -= 1
        elif damage == "nan":
            _write_accessor(gltf, sampler.output, np.full((4, 4), np.nan))
        elif damage == "huge_count":
            gltf.accessors[sampler.input].count = 10**12
        gltf.save_binary(str(path))
    with pytest.raises(MotionFormatError) as info:
        load_glb(path)
    assert str(path) in str(info.value)


def test_missing_file_raises_a_clear_error(tmp_path):
    with pytest.raises(MotionFormatError, match="cannot read"):
        load_glb(tmp_path / "absent.glb")


def test_failed_save_leaves_no_file_behind(tmp_path):
    motion = moving_motion(frames=3)
    path = tmp_path / "m.glb"
    save_glb(motion, path)
    good = path.read_bytes()
    broken = motion.copy()
    broken.rotations[1, 3] = np.nan
    with pytest.raises(MotionFormatError, match="NaN"):
        save_glb(broken, path)
    assert path.read_bytes() == good  # the old file survives whole
    with pytest.raises(MotionFormatError):
        save_glb(broken, tmp_path / "new.glb")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.glb"]


def test_khronos_validator_finds_no_errors(tmp_path):
    """Runs the official glTF validator when node can load it (npm install gltf-validator,
    with NODE_PATH pointing at its node_modules)."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    probe = subprocess.run([node, "-e", "require.resolve('gltf-validator')"],
                           capture_output=True, env=os.environ)
    if probe.returncode != 0:
        pytest.skip("the gltf-validator npm package is not installed")
    save_glb(moving_motion(frames=5), tmp_path / "m.glb")
    script = ("const v=require('gltf-validator');const fs=require('fs');"
              "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])))"
              ".then(r=>console.log(JSON.stringify(r.issues)))")
    run = subprocess.run([node, "-e", script, str(tmp_path / "m.glb")], capture_output=True,
                         text=True, timeout=60, env=os.environ, check=True)
    issues = json.loads(run.stdout)
    assert issues["numErrors"] == 0, issues["messages"]
    assert issues["numWarnings"] == 0, issues["messages"]
