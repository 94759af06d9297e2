"""Helpers for the similar-gesture tests: a tiny tokenizer, synthetic motion, pasted clips."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fakes.skeleton import sinusoidal_rotations
from semgest.motion import Motion
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.skeletons import default_skeleton
from semgest.tokenizer import GestureTokenizer, get_preset

GESTURE = "thumbs_up"
PASTE_AT = 160  # frames: a whole number of window strides (2 tokens of 4 frames)


def wobble(frames: int, seed: int, fps: float = 60.0) -> Motion:
    """Smooth random joint rotations on the default skeleton, standing still."""
    sk = default_skeleton()
    root = np.zeros((frames, 3))
    root[:, 1] = sk.offsets[0, 1] if sk.offsets[0, 1] > 1 else 95.0
    return Motion(sk, fps, root, sinusoidal_rotations(frames, fps, seed, 0.25))


def paste(base: Motion, clip: Motion, at: int) -> Motion:
    """``base`` with ``clip`` written over its frames from ``at`` (root moved to meet it)."""
    out = base.copy()
    n = clip.num_frames
    out.rotations[at:at + n] = clip.rotations
    shift = base.root_translation[at] - clip.root_translation[0]
    shift[1] = 0.0
    out.root_translation[at:at + n] = clip.root_translation + shift
    return out


def tiny_tokenizer(motions: list[Motion], seed: int = 0) -> GestureTokenizer:
    """The ``tiny`` preset with statistics from ``motions`` and random weights."""
    import torch

    torch.manual_seed(seed)
    stats = FeatureStats.fit([motion_to_features(m)[0] for m in motions])
    tok = GestureTokenizer(replace(get_preset("tiny").model), motions[0].skeleton, stats)
    tok.encode(motions[0])  # initialises the codebooks
    return tok
