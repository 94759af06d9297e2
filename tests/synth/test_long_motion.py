"""Long motion is post-processed, decoded and written window by window, equal to the bit
to the whole-motion computation."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.motion.bvh import bvh_pieces, format_bvh, load_bvh, save_bvh
from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion, smooth_motion
from semgest.motion.skeletons import default_skeleton
from semgest.synth.decode import smooth_and_untwist


def _random_motion(frames: int, seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    skeleton = default_skeleton()
    q = rng.normal(size=(frames, len(skeleton), 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return Motion(skeleton, 60.0, rng.normal(size=(frames, 3)) * 10, q)


@pytest.mark.parametrize("window", [7, 50, 64])
def test_windowed_smoothing_equals_whole(window):
    motion = _random_motion(300)
    whole = spread_forearm_twist(smooth_motion(motion, 0.033))
    windowed = smooth_and_untwist(motion, 0.033, window=window)
    # random quaternions flip hemisphere often: the sign bookkeeping is exercised
    assert np.array_equal(windowed.rotations, whole.rotations)
    assert np.array_equal(windowed.root_translation, whole.root_translation)


def test_windowed_smoothing_leaves_input_alone():
    motion = _random_motion(200)
    before = motion.rotations.copy()
    smooth_and_untwist(motion, 0.0, window=16)
    smooth_and_untwist(motion, 0.05, window=16)
    assert np.array_equal(motion.rotations, before)


def test_bvh_streamed_in_pieces_is_the_same_text(tmp_path):
    motion = _random_motion(50, seed=1)
    pieces = list(bvh_pieces(motion, frames_per_piece=7))
    assert len(pieces) == 1 + 8  # the header, then 50 frames 7 at a time
    text = "".join(pieces)
    assert text == "".join(bvh_pieces(motion, frames_per_piece=1000)) == format_bvh(motion)
    frames = text.split("Frame Time: ")[1].splitlines()[1:]
    assert len(frames) == 50 and all(len(f.split()) == 3 + 3 * 51 for f in frames)
    save_bvh(motion, tmp_path / "m.bvh")
    assert (tmp_path / "m.bvh").read_bytes() == text.encode("utf-8")
    back = load_bvh(tmp_path / "m.bvh")
    assert np.allclose(back.root_translation, motion.root_translation, atol=1e-5)


def test_bvh_of_no_frames_ends_with_its_header():
    motion = _random_motion(0)
    text = format_bvh(motion)
    assert text.endswith("Frame Time: 0.01666667\n")
