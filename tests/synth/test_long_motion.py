"""Long motion is post-processed, decoded and written window by window, equal to the bit
to the whole-motion computation."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.merge import PlannedGesture, Segment, decode_merged, keep_idle_arms
from semgest.motion.bvh import bvh_pieces, format_bvh, load_bvh, save_bvh
from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion, smooth_motion
from semgest.motion.skeletons import default_skeleton
from semgest.motion.smoothing import smooth_and_untwist
from semgest.synth.clock import in_background
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.tokenizer import DECODE_WINDOW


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


@pytest.mark.parametrize("window", [7, 64, 1000])
def test_smoothing_in_place_equals_whole(window):
    motion = _random_motion(300, seed=2)
    whole = spread_forearm_twist(smooth_motion(motion, 0.033))
    rotations = motion.rotations
    out = smooth_and_untwist(motion, 0.033, window=window, in_place=True)
    assert out.rotations is rotations  # written into the input's own array
    assert np.array_equal(out.rotations, whole.rotations)
    assert np.array_equal(out.root_translation, whole.root_translation)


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


def test_decode_merged_equals_whole_decodes_with_idle_arms(model_dir):
    tok = GestureTokenizer.from_pretrained(model_dir / "tokenizer")
    steps, d = 2 * DECODE_WINDOW + 100, tok.config.downsample  # three decode windows
    rng = np.random.default_rng(3)
    raw = {p: rng.normal(size=(steps, tok.config.code_dim)).astype(np.float32)
           for p in ("body", "hands")}
    merged = {p: v + 0.5 for p, v in raw.items()}
    weight = np.zeros(steps)
    segments = []
    for start, hands in ((10, "right"), (DECODE_WINDOW - 3, "left"), (900, "both")):
        t = start / 15.0
        g = PlannedGesture("0001", "X", 0, "w", t, t, t, t + 0.5, False, hands=hands)
        segments.append(Segment(g, start, {p: v[start:start + 8] for p, v in merged.items()}))
        weight[start:start + 8] = 1.0
        weight[start - 2:start] = weight[start + 8:start + 10] = 0.5
    frames = steps * d - 5
    # the rhythmic decode in a second thread, as the windowed one runs it: torch's thread
    # count is per thread (OpenMP), and with it the last bits of a matrix product
    raw_motion = in_background(tok.decode_latents, raw, frames).result()
    whole = keep_idle_arms(tok.decode_latents(merged, frames), raw_motion, segments, weight, d)
    windowed = decode_merged(tok, merged, raw, segments, weight, frames)
    assert np.array_equal(windowed.rotations, whole.rotations)
    assert np.array_equal(windowed.root_translation, whole.root_translation)
    untouched = tok.decode_latents(merged, frames)
    left = tok.skeleton.names.index("LeftElbow")
    assert not np.array_equal(windowed.rotations[40:70, left], untouched.rotations[40:70, left])
