"""Semantics-aware merging (paper Sec. 6, "alignment" there): when
(:mod:`~semgest.merge.when`) and how (:mod:`~semgest.merge.how`) semantic gestures are
merged into the rhythmic motion. Forced alignment of words is :mod:`semgest.audio.align`."""

from semgest.merge.how import (
    RAMP_SECONDS,
    Segment,
    decode_merged,
    keep_idle_arms,
    merge_latents,
    place,
    place_strokes,
    ramp_steps,
    ramp_weights,
    restore_hand_shapes,
)
from semgest.merge.when import (
    BEAT_SEARCH_S,
    LEAD_FRACTION,
    Dropped,
    PlannedGesture,
    merge_time,
    plan_merges,
)

__all__ = [
    "BEAT_SEARCH_S", "LEAD_FRACTION", "RAMP_SECONDS", "Dropped", "PlannedGesture", "Segment",
    "decode_merged", "keep_idle_arms",
    "merge_latents", "merge_time", "place", "place_strokes", "plan_merges", "ramp_steps",
    "ramp_weights", "restore_hand_shapes",
]
