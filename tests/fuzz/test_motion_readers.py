"""BVH, SMPL-X npz and GLB readers under hand-made and mutated input."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from fuzz_tools import attempt, bvh_text, mutate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semgest.errors import MotionFormatError
from semgest.motion import load_bvh, save_bvh
from semgest.motion.bvh import MAX_DEPTH, MAX_JOINTS
from semgest.motion.gltf import load_glb, save_glb
from semgest.motion.retarget import load_smplx_npz
from semgest.motion.skeletons import default_skeleton

FUZZ = settings(max_examples=120, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
def valid_bvh_bytes() -> bytes:
    from semgest.motion import Motion

    skeleton = default_skeleton()
    rng = np.random.default_rng(0)
    rot = rng.normal(size=(4, len(skeleton), 4))
    rot /= np.linalg.norm(rot, axis=-1, keepdims=True)
    buf = io.StringIO()
    from semgest.motion.bvh import format_bvh

    buf.write(format_bvh(Motion(skeleton, 30.0, rng.normal(size=(4, 3)), rot)))
    return buf.getvalue().encode()


HAND_MADE_BVH = {
    "deep": bvh_text(MAX_DEPTH + 10).encode(),
    "many joints": bvh_text(MAX_JOINTS + 5, frames=1, chain=False).encode(),
    "frame time 1e6": bvh_text(frame_time="1e6").encode(),
    "frame time 1e-9": bvh_text(frame_time="1e-9").encode(),
    "frame time nan": bvh_text(frame_time="nan").encode(),
    "frames declared 1e12": bvh_text().replace("Frames: 2", "Frames: 1000000000000").encode(),
    "frames short": bvh_text().replace("Frames: 2", "Frames: 5").encode(),
    "frames extra": bvh_text().replace("Frames: 2", "Frames: 1").encode(),
    "root 1e300": bvh_text(row="1e300 0 0 0 0 0 0 0 0").encode(),
    "nan value": bvh_text(row="nan 0 0 0 0 0 0 0 0").encode(),
    "inf offset": bvh_text().replace("OFFSET 0 1 0", "OFFSET 0 inf 0").encode(),
    "channels 7": bvh_text().replace("CHANNELS 6", "CHANNELS 7").encode(),
    "channels 99999999999": bvh_text().replace("CHANNELS 3", "CHANNELS 99999999999").encode(),
    "utf-16": bvh_text().encode("utf-16"),
    "latin-1 name": bvh_text().replace("j1", "gel\xe9nk").encode("latin-1"),
    "bom": b"\xef\xbb\xbf" + bvh_text().encode(),
    "ansi name": bvh_text().replace("j1", "\x1b[2J\u202eevil").encode(),
    "empty": b"",
    "binary": bytes(range(256)) * 10,
    "one huge line": b"HIERARCHY " + b"x" * 2_000_000,
}


@pytest.mark.parametrize("name", sorted(HAND_MADE_BVH))
def test_bvh_hand_made(tmp_path, name):
    path = tmp_path / "x.bvh"
    path.write_bytes(HAND_MADE_BVH[name])
    result = attempt("BVH", load_bvh, path)
    if not isinstance(result, MotionFormatError):  # what loads must also save
        assert name in ("bom", "ansi name"), f"{name} was accepted"
        attempt("BVH", save_bvh, result, tmp_path / "again.bvh")


@FUZZ
@given(st.integers(0, 2**32 - 1))
def test_bvh_mutated(tmp_path_factory, seed):
    path = tmp_path_factory.mktemp("bvh") / "m.bvh"
    path.write_bytes(mutate(valid_bvh_bytes(), seed))
    result = attempt("BVH", load_bvh, path)
    if not isinstance(result, MotionFormatError):
        assert np.isfinite(result.rotations).all() and result.fps >= 1
        attempt("BVH", save_bvh, result, path.with_name("out.bvh"))


# -- SMPL-X npz ------------------------------------------------------------------------------
def npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def bomb_npz(shape) -> bytes:
    """A small archive whose array header declares ``shape`` of float64."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": shape})
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("poses.npy", header.getvalue() + bytes(4096))
    return buf.getvalue()


GOOD_POSES = {"poses": np.zeros((5, 165)), "trans": np.zeros((5, 3)), "mocap_frame_rate": 30}
HAND_MADE_NPZ = {
    "truncated": npz_bytes(**GOOD_POSES)[:300],
    "shape bomb": bomb_npz((10**8, 165)),
    "object array": npz_bytes(poses=np.array([{"a": 1}], dtype=object)),
    "nan poses": npz_bytes(**{**GOOD_POSES, "poses": np.full((5, 165), np.nan)}),
    "wrong shape": npz_bytes(**{**GOOD_POSES, "poses": np.zeros((5, 7))}),
    "no rate": npz_bytes(poses=np.zeros((5, 165)), trans=np.zeros((5, 3))),
    "zero rate": npz_bytes(**{**GOOD_POSES, "mocap_frame_rate": 0}),
    "npy only": b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
    "text": b"poses = 1",
    "empty zip": npz_bytes(),
}


@pytest.mark.parametrize("name", sorted(HAND_MADE_NPZ))
def test_npz_hand_made(tmp_path, name):
    path = tmp_path / "x.npz"
    path.write_bytes(HAND_MADE_NPZ[name])
    assert isinstance(attempt("SMPL-X npz", load_smplx_npz, path), MotionFormatError)


def test_npz_declared_size_bomb_is_refused_before_inflating(tmp_path, monkeypatch):
    import semgest.motion.retarget as retarget

    monkeypatch.setattr(retarget, "MAX_NPZ_MEMBER_BYTES", 10**7)  # 2e9 by default
    path = tmp_path / "bomb.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive, \
            archive.open("poses.npy", "w", force_zip64=True) as member:
        for _ in range(5):  # 50 MB of zeros, 50 kB deflated
            member.write(bytes(10**7))
    assert path.stat().st_size < 10**6
    err = attempt("SMPL-X npz", load_smplx_npz, path)
    assert isinstance(err, MotionFormatError) and "declares" in str(err)


@FUZZ
@given(st.integers(0, 2**32 - 1))
def test_npz_mutated(tmp_path_factory, seed):
    path = tmp_path_factory.mktemp("npz") / "m.npz"
    path.write_bytes(mutate(npz_bytes(**GOOD_POSES), seed))
    attempt("SMPL-X npz", load_smplx_npz, path)


# -- GLB (reader of motion/gltf.py) --------------------------------------------------------------
@pytest.fixture(scope="module")
def glb_bytes(tmp_path_factory) -> bytes:
    from semgest.motion import Motion

    skeleton = default_skeleton()
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (3, len(skeleton), 1))
    path = tmp_path_factory.mktemp("glb") / "m.glb"
    save_glb(Motion(skeleton, 30.0, np.zeros((3, 3)), rot), path, character=False)
    return path.read_bytes()


@settings(max_examples=80, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**32 - 1))
def test_glb_mutated(tmp_path_factory, glb_bytes, seed):
    path = tmp_path_factory.mktemp("glb") / "m.glb"
    path.write_bytes(mutate(glb_bytes, seed))
    attempt("GLB", load_glb, path)


@pytest.mark.parametrize("data", [b"", b"glTF", b"glTF\x02\x00\x00\x00\xff\xff\xff\x7f",
                                  b"\x00" * 100])
def test_glb_hand_made(tmp_path, data):
    path = tmp_path / "x.glb"
    path.write_bytes(data)
    assert isinstance(attempt("GLB", load_glb, path), MotionFormatError)
