"""How to merge, then decode (paper Sec. 6): the planned gestures' stroke latents blended
into the rhythmic latents, decoded to motion, the library's hands and arms restored, and
the result smoothed window by window."""

from __future__ import annotations

import numpy as np

from semgest.merge import (
    Dropped,
    PlannedGesture,
    keep_idle_arms,
    merge_latents,
    place_strokes,
    ramp_steps,
    restore_hand_shapes,
)
from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion, smooth_motion
from semgest.synth.clock import Clock, in_background
from semgest.synth.models import Models
from semgest.synth.options import SynthOptions
from semgest.tokenizer.tokenizer import Tokens

POST_WINDOW_FRAMES = 4096  # frames smoothed at a time: bounds the temporaries of long motion


def merge_and_decode(models: Models, tokens: Tokens, planned: list[PlannedGesture],
                     dropped: list[Dropped], duration: float, options: SynthOptions, *,
                     custom: dict[str, dict[str, np.ndarray]] | None = None,
                     clock: Clock | None = None):
    """Merge the planned gestures into the rhythmic ``tokens`` and decode: ``(motion,
    raw_motion or None, the gestures kept)``. ``custom`` maps gesture ids that are not in
    the library (a clip cut from a BVH file) to their stroke latents."""
    clock = clock or Clock()
    custom = custom or {}
    with clock.stage("merge"):
        ramp = ramp_steps(models.generator.config.token_rate, options.ramp_seconds)
        raw = models.tokenizer.latents(tokens)
        segments, planned = _segments(models, planned, dropped, len(tokens), custom)
        merged, weight = merge_latents(raw, segments, ramp=ramp, blend=options.blend)
    with clock.stage("decode"):
        motion, raw_motion = _decode(models, tokens, merged, raw, segments, weight, duration)
        if options.hand_shapes or options.library_arms:
            shapes = [_stroke_motion(models, s.gesture, custom) for s in segments]
            motion = restore_hand_shapes(motion, segments, shapes, weight,
                                         models.tokenizer.config.downsample,
                                         arms=options.library_arms,
                                         fingers=options.hand_shapes)
        motion = smooth_and_untwist(motion, options.smooth_seconds)
    return motion, raw_motion, planned


def smooth_and_untwist(motion: Motion, sigma_seconds: float,
                       window: int = POST_WINDOW_FRAMES) -> Motion:
    """``spread_forearm_twist(smooth_motion(motion, sigma_seconds))``, equal to it to the
    bit, computed ``window`` frames at a time (with the smoothing kernel's reach of context
    each side) so that its temporaries stay the size of one window for any length."""
    n, sigma = motion.num_frames, sigma_seconds * motion.fps
    reach = int(4.0 * sigma + 0.5) if sigma > 0 else 0
    if sigma <= 0 or n <= window + 2 * reach:
        return spread_forearm_twist(smooth_motion(motion, sigma_seconds))
    rotations = np.empty_like(motion.rotations)
    root = np.empty_like(motion.root_translation)
    local = None if motion.local_translations is None else np.empty_like(
        motion.local_translations)
    for start, lo, hi, sign in _windows_with_hemisphere(motion.rotations, window, reach):
        stop = min(n, start + window)
        piece = smooth_motion(motion.slice(lo, hi), sigma_seconds)
        # smooth_motion aligns every quaternion with the hemisphere of the frame before,
        # from the piece's first frame on; the whole motion's alignment differs by ``sign``.
        piece.rotations *= sign[None, :, None]
        piece = spread_forearm_twist(piece).slice(start - lo, stop - lo)
        rotations[start:stop], root[start:stop] = piece.rotations, piece.root_translation
        if local is not None:
            local[start:stop] = piece.local_translations
    return Motion(motion.skeleton, motion.fps, root, rotations, local)


def _windows_with_hemisphere(q: np.ndarray, window: int, reach: int):
    """``(start, lo, hi, sign)`` per window of ``window`` frames read with ``reach`` frames
    of context: ``sign [J]`` is +-1, the product of the hemisphere flips (a quaternion's dot
    with the one before it below 0) from frame 0 to frame ``lo``, as smooth_motion counts
    them over the whole motion."""
    n = len(q)
    sign, done = np.ones(q.shape[1]), 0
    for start in range(0, n, window):
        lo, hi = max(0, start - reach), min(n, start + window + reach)
        if lo > done:  # flips between frames done..lo
            dots = np.sum(q[done + 1:lo + 1] * q[done:lo], axis=-1)
            sign *= np.prod(np.where(dots < 0, -1.0, 1.0), axis=0)
            done = lo
        yield start, lo, hi, sign.copy()


def _segments(models: Models, planned: list[PlannedGesture], dropped: list[Dropped],
              num_steps: int, custom: dict[str, dict[str, np.ndarray]]):
    def stroke_latents(g: PlannedGesture):
        return custom.get(g.gesture_id) or models.token_library.tokens(
            g.gesture_id, g.variant).latents

    return place_strokes(planned, stroke_latents, models.generator.config.token_rate,
                         num_steps, dropped)


def _stroke_motion(models: Models, gesture: PlannedGesture, custom: dict) -> Motion | None:
    """The library clip over the gesture's stroke (None for a clip cut from other motion,
    whose latents are all there is)."""
    if gesture.gesture_id in custom:
        return None
    return models.token_library.stroke_motion(gesture.gesture_id, gesture.variant)


def _decode(models: Models, tokens: Tokens, merged, raw, segments, weight, duration: float):
    tok = models.tokenizer
    frames = min(tokens.num_frames, max(1, round(duration * tok.config.fps)))
    if not any(s.gesture.hands in ("left", "right") for s in segments):
        return tok.decode_latents(merged, frames, tokens.origin), None
    # One-handed gestures keep the idle arm's rhythmic motion: decode both, one per core.
    pending = in_background(tok.decode_latents, raw, frames, tokens.origin)
    motion = tok.decode_latents(merged, frames, tokens.origin)
    raw_motion = pending.result()
    return keep_idle_arms(motion, raw_motion, segments, weight, tok.config.downsample), raw_motion
