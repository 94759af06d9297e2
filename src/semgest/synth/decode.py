"""How to merge, then decode (paper Sec. 6): the planned gestures' stroke latents blended
into the rhythmic latents, decoded window by window (the rhythmic decode only where an idle
arm needs it), the library's hands and arms restored, and the result smoothed window by
window, all in place so that a long motion is held once."""

from __future__ import annotations

import numpy as np

from semgest.merge import (
    Dropped,
    PlannedGesture,
    decode_merged,
    merge_latents,
    place_strokes,
    ramp_steps,
    restore_hand_shapes,
)
from semgest.motion.motion import Motion
from semgest.motion.smoothing import smooth_and_untwist
from semgest.synth.clock import Clock
from semgest.synth.models import Models
from semgest.synth.options import SynthOptions
from semgest.tokenizer.tokenizer import Tokens


def merge_and_decode(models: Models, tokens: Tokens, planned: list[PlannedGesture],
                     dropped: list[Dropped], duration: float, options: SynthOptions, *,
                     custom: dict[str, dict[str, np.ndarray]] | None = None,
                     clock: Clock | None = None) -> tuple[Motion, list[PlannedGesture]]:
    """Merge the planned gestures into the rhythmic ``tokens`` and decode: ``(motion, the
    gestures kept)``. ``custom`` maps gesture ids that are not in the library (a clip cut
    from a BVH file) to their stroke latents."""
    clock = clock or Clock()
    custom = custom or {}
    with clock.stage("merge"):
        ramp = ramp_steps(models.generator.config.token_rate, options.ramp_seconds)
        raw = models.tokenizer.latents(tokens)
        segments, planned = _segments(models, planned, dropped, len(tokens), custom)
        merged, weight = merge_latents(raw, segments, ramp=ramp, blend=options.blend)
    with clock.stage("decode"):
        tok = models.tokenizer
        frames = min(tokens.num_frames, max(1, round(duration * tok.config.fps)))
        motion = decode_merged(tok, merged, raw, segments, weight, frames, tokens.origin)
        if options.hand_shapes or options.library_arms:
            shapes = [_stroke_motion(models, s.gesture, custom) for s in segments]
            restore_hand_shapes(motion, segments, shapes, weight, tok.config.downsample,
                                arms=options.library_arms, fingers=options.hand_shapes,
                                in_place=True)
        # in place: a long motion is never held twice
        motion = smooth_and_untwist(motion, options.smooth_seconds, in_place=True)
    return motion, planned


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
