"""Gesture search in other motion (paper Sec. 7.4): find windows of a motion base like a
library gesture, and add them to a library as new clips of it.

``match`` is the low-level matching by averaged tokenizer latents; ``vision`` the optional
high-level filtering by a vision chat model; ``run`` one search from a gesture id and a
dataset spec to its matches; ``sheet`` a contact sheet of matches.
"""

from semgest.similar.match import (
    Match,
    MotionBase,
    add_matches_as_variants,
    encode_base,
    find_similar,
    gesture_query,
    search,
)

__all__ = [
    "Match",
    "MotionBase",
    "add_matches_as_variants",
    "encode_base",
    "find_similar",
    "gesture_query",
    "search",
]
