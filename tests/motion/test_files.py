"""Motion files by suffix (.bvh, .glb, .npz, .fbx) and ``convert_motion`` between them."""

from __future__ import annotations

import numpy as np
import pytest

from fakes.skeleton import random_motion
from semgest.errors import MotionFormatError
from semgest.motion import fbx
from semgest.motion.files import convert_motion, load_motion, save_motion
from semgest.motion.rigs import rig_skeleton
from semgest.motion.skeletons import default_skeleton


@pytest.fixture()
def motion():
    return random_motion(default_skeleton(), frames=6, seed=3)


@pytest.mark.parametrize("suffix", [".bvh", ".glb", ".npz"])
def test_every_suffix_round_trips_through_the_default_skeleton(motion, tmp_path, suffix):
    path = tmp_path / f"m{suffix}"
    save_motion(motion, path)
    back = convert_motion(path, tmp_path / "back.bvh", skeleton="default")
    # SMPL-X has its own proportions; its way back is exact to 1 cm (tests/motion/test_rigs)
    tolerance = 1.0 if suffix == ".npz" else 0.01
    np.testing.assert_allclose(back.positions(), motion.positions(), atol=tolerance)
    assert load_motion(tmp_path / "back.bvh").num_frames == motion.num_frames


def test_convert_to_a_rig_and_resample(motion, tmp_path):
    out = convert_motion_to(motion, tmp_path, "mixamo", fps=15)
    assert out.skeleton.names == rig_skeleton("mixamo").names and out.fps == 15
    again = load_motion(tmp_path / "out.glb")
    assert again.skeleton.names == out.skeleton.names and again.num_frames == out.num_frames


def convert_motion_to(motion, folder, rig, **kwargs):
    save_motion(motion, folder / "in.bvh")
    return convert_motion(folder / "in.bvh", folder / "out.glb", skeleton=rig, **kwargs)


def test_bvh_output_in_metres(motion, tmp_path):
    save_motion(motion, tmp_path / "in.bvh")
    convert_motion(tmp_path / "in.bvh", tmp_path / "m.bvh", units="m")
    np.testing.assert_allclose(load_motion(tmp_path / "m.bvh", units="m").positions(),
                               motion.positions(), atol=1e-3)


def test_bad_requests_fail_before_writing(motion, tmp_path):
    save_motion(motion, tmp_path / "in.bvh")
    with pytest.raises(MotionFormatError, match=r"expected \.bvh, \.glb, \.npz, \.fbx"):
        convert_motion(tmp_path / "in.bvh", tmp_path / "out.obj")
    with pytest.raises(MotionFormatError, match="SMPL-X parameters"):
        convert_motion(tmp_path / "in.bvh", tmp_path / "out.npz", skeleton="mixamo")
    with pytest.raises(MotionFormatError, match="unknown skeleton"):
        convert_motion(tmp_path / "in.bvh", tmp_path / "out.bvh", skeleton="maya")
    with pytest.raises(MotionFormatError, match="unknown motion file type"):
        load_motion(tmp_path / "in.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.bvh"]


def test_fbx_without_blender_is_a_clear_error(motion, tmp_path, monkeypatch):
    monkeypatch.setattr(fbx, "blender_available", lambda: False)
    with pytest.raises(Exception, match="bpy"):
        save_motion(motion, tmp_path / "out.fbx")
    assert not (tmp_path / "out.fbx").exists()
