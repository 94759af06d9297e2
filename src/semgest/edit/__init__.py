"""Gesture editing (paper Sec. 7.4): find motion like a library gesture in other motion.

``similar`` is the low-level matching by averaged tokenizer latents; ``vision`` the
optional high-level filtering by a vision chat model; ``commands`` what the CLI calls.
"""

from semgest.edit.similar import (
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
