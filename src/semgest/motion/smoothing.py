"""The post-processing of decoded motion, window by window: a Gaussian low-pass
(:func:`semgest.motion.motion.smooth_motion`) then the forearm twist spread
(:func:`semgest.motion.limits.spread_forearm_twist`), equal to the bit to the
whole-motion computation, with temporaries the size of one window for any length.
"""

from __future__ import annotations

import numpy as np

from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion, smooth_motion

POST_WINDOW_FRAMES = 1024  # frames smoothed at a time: its temporaries are a few MB


def smooth_and_untwist(motion: Motion, sigma_seconds: float, window: int = POST_WINDOW_FRAMES,
                       *, in_place: bool = False) -> Motion:
    """``spread_forearm_twist(smooth_motion(motion, sigma_seconds))``, computed ``window``
    frames at a time with the smoothing kernel's reach of context each side. ``in_place``
    writes the result into ``motion``'s own arrays (and returns a Motion on them), so a
    long motion is never held twice."""
    n, sigma = motion.num_frames, sigma_seconds * motion.fps
    reach = int(4.0 * sigma + 0.5) if sigma > 0 else 0
    if sigma <= 0 or n <= window + 2 * reach:
        out = spread_forearm_twist(smooth_motion(motion, sigma_seconds))
        return _into(motion, out) if in_place else out
    target = motion if in_place else Motion(
        motion.skeleton, motion.fps, np.empty_like(motion.root_translation),
        np.empty_like(motion.rotations),
        None if motion.local_translations is None else np.empty_like(motion.local_translations))
    sources = _arrays(motion)
    sign = np.ones(motion.rotations.shape[1])
    context: list[np.ndarray] | None = None  # the original frames [lo, start) of a window
    for start in range(0, n, window):
        stop, lo, hi = min(n, start + window), max(0, start - reach), min(n, start + window + reach)
        pieces = [a[start:hi] if context is None else np.concatenate([c, a[start:hi]])
                  for a, c in zip(sources, context or [None] * len(sources), strict=True)]
        original = _motion_like(motion, pieces)
        next_lo = max(0, stop - reach)
        # Copies of the next window's left context and its hemisphere sign, taken from the
        # original frames before this window's output overwrites them (in place).
        context = [a[next_lo - lo:stop - lo].copy() for a in pieces]
        next_sign = sign * _flips(motion.rotations, original.rotations, lo, next_lo, hi)
        piece = smooth_motion(original, sigma_seconds)
        # smooth_motion aligns every quaternion with the hemisphere of the frame before,
        # from the piece's first frame on; the whole motion's alignment differs by ``sign``.
        piece.rotations *= sign[None, :, None]
        piece = spread_forearm_twist(piece).slice(start - lo, stop - lo)
        for out, part in zip(_arrays(target), _arrays(piece), strict=True):
            out[start:stop] = part
        sign = next_sign
    return target


def _flips(whole: np.ndarray, piece: np.ndarray, lo: int, upto: int, hi: int) -> np.ndarray:
    """``[J]`` +-1: the product of the hemisphere flips (a quaternion's dot with the one
    before it below 0) of frames ``lo + 1 .. upto`` of the original motion, read from
    ``piece`` (its frames ``lo .. hi - 1``) and, past it, from ``whole`` (not yet written)."""
    q = piece[:upto + 1 - lo]
    if upto >= hi:
        q = np.concatenate([q, whole[hi:upto + 1]])
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    return np.prod(np.where(dots < 0, -1.0, 1.0), axis=0)


def _arrays(motion: Motion) -> list[np.ndarray]:
    arrays = [motion.root_translation, motion.rotations]
    return arrays if motion.local_translations is None else [*arrays, motion.local_translations]


def _motion_like(motion: Motion, arrays: list[np.ndarray]) -> Motion:
    local = arrays[2] if len(arrays) > 2 else None
    return Motion(motion.skeleton, motion.fps, arrays[0], arrays[1], local)


def _into(motion: Motion, result: Motion) -> Motion:
    """``result``'s values in ``motion``'s arrays."""
    for out, part in zip(_arrays(motion), _arrays(result), strict=True):
        out[...] = part
    return motion
