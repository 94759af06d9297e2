"""Fuzzing ``load_bvh`` with mutated files: the only error that may escape is
MotionFormatError; whatever still loads must be a consistent, finite motion.

Bases are a few real SeG and Bandai clips cut to their first frames (so that mutations
hit the hierarchy often and each load is quick) plus a synthetic file, which alone keeps
the test meaningful where ../shared/data is absent. The seed is fixed: a failure
reproduces, and its mutation is named in the assertion message.
"""

from __future__ import annotations

import random
import re
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from semgest.errors import MotionFormatError
from semgest.motion import Motion, load_bvh, save_bvh

SEED = 20240613
MUTANTS_PER_BASE = 130
FRAMES_KEPT = 3
REAL_CLIPS_PER_DATASET = 2

SYNTHETIC = b"""HIERARCHY\r
ROOT Hips\r
{\r
  OFFSET 0.0 90.0 0.0\r
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r
  JOINT Spine\r
  {\r
    OFFSET 0.0 10.0 0.0\r
    CHANNELS 3 Zrotation Xrotation Yrotation\r
    JOINT LeftWrist\r
    {\r
      OFFSET 20.0 0.0 0.0\r
      CHANNELS 3 Yrotation Zrotation Xrotation\r
      End Site\r
      {\r
        OFFSET 5.0 0.0 0.0\r
      }\r
    }\r
  }\r
  JOINT LeftHip\r
  {\r
    OFFSET 8.0 0.0 0.0\r
    CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\r
    End Site\r
    {\r
      OFFSET 0.0 -40.0 0.0\r
    }\r
  }\r
}\r
MOTION\r
Frames: 3\r
Frame Time: 0.0333333\r
1 2 3 10 20 30 5 -5 15 40 50 60 8 0 0 1.5e-03 2 3\r
1 2 3 11 21 31 6 -6 16 41 51 61 8 0 0 1.0e-03 2 3\r
1 2 3 12 22 32 7 -7 17 42 52 62 8 0 0 0.5e-03 2 3\r
"""

GARBAGE = [
    b"x", b"nan", b"NaN", b"inf", b"-inf", b"1e308", b"-1e308", b"1e999", b"9" * 400,
    b"1e-320", b"99999999999999999999", b"-1", b"0", b"3", b"6", b"-0", b"1_0", b"0x1F",
    b"{", b"}", b"", b"#", b"\x00", b"\xff\xfe", b"\xe2\x80\xa8", b"\x0c", b"\r", b"\n",
    b"ROOT", b"JOINT", b"End", b"Site", b"CHANNELS", b"OFFSET", b"MOTION", b"Frames:",
    b"Frame", b"Time:", b"Xrotation", b"Yposition", b"HIERARCHY",
]  # fmt: skip
TOKEN = re.compile(rb"\S+")


def shorten(raw: bytes, frames: int = FRAMES_KEPT) -> bytes:
    """The clip with only its first ``frames`` frames (and a matching ``Frames:`` line)."""
    lines = raw.splitlines(keepends=True)
    motion = next(k for k, line in enumerate(lines) if line.strip() == b"MOTION")
    newline = b"\r\n" if raw.endswith(b"\r\n") else b"\n"
    header = [lines[motion], b"Frames: " + str(frames).encode() + newline, lines[motion + 2]]
    return b"".join(lines[:motion] + header + lines[motion + 3 : motion + 3 + frames])


def optional_dir(request, fixture: str) -> Path | None:
    try:
        return request.getfixturevalue(fixture)
    except pytest.skip.Exception:
        return None


@pytest.fixture
def bases(request) -> list[tuple[str, bytes]]:
    found = [("synthetic", SYNTHETIC)]
    for fixture, sub in (("seg_dir", "bvh"), ("bandai_dir", "")):
        folder = optional_dir(request, fixture)
        if folder is not None:
            for path in sorted((folder / sub).glob("*.bvh"))[:REAL_CLIPS_PER_DATASET]:
                found.append((path.name, shorten(path.read_bytes())))
    return found


# -- mutations: each takes the bytes and a seeded Random, returns new bytes -------------------
def flip_byte(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data))
    return data[:i] + bytes([data[i] ^ rng.randrange(1, 256)]) + data[i + 1 :]


def delete_line(data: bytes, rng: random.Random) -> bytes:
    lines = data.splitlines(keepends=True)
    del lines[rng.randrange(len(lines))]
    return b"".join(lines)


def duplicate_line(data: bytes, rng: random.Random) -> bytes:
    lines = data.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    return b"".join(lines[: i + 1] + lines[i:])


def swap_lines(data: bytes, rng: random.Random) -> bytes:
    lines = data.splitlines(keepends=True)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    lines[i], lines[j] = lines[j], lines[i]
    return b"".join(lines)


def truncate(data: bytes, rng: random.Random) -> bytes:
    return data[: rng.randrange(len(data))]


def replace_token(data: bytes, rng: random.Random) -> bytes:
    tokens = list(TOKEN.finditer(data))
    if not tokens:
        return data
    tok = rng.choice(tokens)
    return data[: tok.start()] + rng.choice(GARBAGE) + data[tok.end() :]


def delete_brace(data: bytes, rng: random.Random) -> bytes:
    braces = [m.start() for m in re.finditer(rb"[{}]", data)]
    if not braces:
        return data
    i = rng.choice(braces)
    return data[:i] + data[i + 1 :]


def insert_garbage(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.randbytes(rng.randrange(1, 9)) + data[i:]


MUTATIONS: list[Callable[[bytes, random.Random], bytes]] = [
    flip_byte, delete_line, duplicate_line, swap_lines, truncate, replace_token,
    replace_token, delete_brace, insert_garbage,
]  # fmt: skip


def mutate(data: bytes, rng: random.Random) -> tuple[bytes, list[str]]:
    applied = []
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        if not data:
            break
        op = rng.choice(MUTATIONS)
        data = op(data, rng)
        applied.append(op.__name__)
    return data, applied


# -- checks ---------------------------------------------------------------------------------
def check_consistent(motion: Motion) -> None:
    skel, (t, j) = motion.skeleton, motion.rotations.shape[:2]
    assert motion.rotations.shape == (t, j, 4) and len(skel) == j
    assert motion.root_translation.shape == (t, 3)
    assert skel.offsets.shape == (j, 3) and len(skel.channels) == j
    arrays = [motion.rotations, motion.root_translation, skel.offsets, *skel.end_sites.values()]
    if motion.local_translations is not None:
        assert motion.local_translations.shape == (t, j, 3)
        arrays.append(motion.local_translations)
    assert all(np.isfinite(a).all() for a in arrays)
    assert np.isfinite(motion.fps) and motion.fps > 0
    np.testing.assert_allclose(np.linalg.norm(motion.rotations, axis=-1), 1.0, atol=1e-9)
    with np.errstate(over="ignore", invalid="ignore"):  # 1e308 cm may overflow in FK
        positions = motion.positions()
    assert positions.shape == (t, j, 3)
    if max(np.abs(a).max(initial=0.0) for a in arrays) < 1e100:
        assert np.isfinite(positions).all()


def check_saves_and_reloads(motion: Motion, path: Path) -> None:
    """What loads must save (or be refused cleanly) and load again with the same shape."""
    try:
        save_bvh(motion, path)
    except MotionFormatError:
        return  # e.g. a joint left with two rotation channels cannot be written
    again = load_bvh(path)
    assert again.rotations.shape == motion.rotations.shape
    assert again.skeleton.names == motion.skeleton.names


def load_or_reject(path: Path) -> Motion | None:
    """The motion, or None for a clean MotionFormatError; warnings count as failures."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return load_bvh(path)
        except MotionFormatError as exc:
            assert path.name in str(exc)
            assert exc.reason
            return None


def test_mutated_files_fail_only_with_motion_format_error(bases, tmp_path):
    rng = random.Random(SEED)
    failures, loaded, rejected = [], 0, 0
    for name, original in bases:
        for k in range(MUTANTS_PER_BASE):
            data, applied = mutate(original, rng)
            path = tmp_path / f"mutant-{k}.bvh"
            path.write_bytes(data)
            try:
                motion = load_or_reject(path)
                if motion is None:
                    rejected += 1
                    continue
                loaded += 1
                check_consistent(motion)
                check_saves_and_reloads(motion, tmp_path / "resaved.bvh")
            except Exception as exc:  # anything but MotionFormatError is a bug
                failures.append(f"{name} #{k} {applied}: {type(exc).__name__}: {exc}")
    assert not failures, "\n".join(failures[:10])
    total = len(bases) * MUTANTS_PER_BASE
    assert rejected > total // 3  # the mutations do break files...
    assert loaded > 0  # ...and some leave valid ones, whose checks then ran


def test_bases_load_unmutated(bases, tmp_path):
    for name, data in bases:
        path = tmp_path / "base.bvh"
        path.write_bytes(data)
        motion = load_bvh(path)
        assert motion.num_frames == FRAMES_KEPT, name
        check_consistent(motion)
