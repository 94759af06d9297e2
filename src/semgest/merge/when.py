"""When to merge (paper Sec. 6.1): the merge time of each retrieved gesture.

A placement names a trigger word. Its merge time is the audio beat nearest to the word's
midpoint when one lies within ``search_s`` (0.35 s: about the length of a stressed
syllable, so the beat belongs to that word or its neighbour); otherwise the midpoint
itself. The gesture's stroke of ``stroke_s`` seconds is placed so that the merge time
falls three quarters of the way through it (the 0.4 s planning lead of Sec. 6.2), so it
occupies ``[merge - 0.75 S, merge + 0.25 S]``.

Conflicts. Gestures are taken in speaking order and a gesture whose stroke would overlap
one already kept (or come closer than ``margin_s``) is dropped: the earlier gesture wins,
since the retriever gives no confidence to rank by and the earlier one is already under
way when the later one would start. Blend ramps of neighbours may overlap; the merge keeps
the stronger semantic weight there. A stroke that would start before the
audio or end after it is shifted inside; one longer than the audio is dropped. Every drop
is reported, never silent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from semgest.audio.transcript import Words

BEAT_SEARCH_S = 0.35
LEAD_FRACTION = 0.75  # the merge time sits this far through the stroke


@dataclass
class PlannedGesture:
    gesture_id: str
    label: str
    word_index: int
    trigger_word: str
    word_mid: float
    merge_time: float
    start: float
    end: float
    snapped_to_beat: bool
    variant: int = 0
    hands: str = "both"

    @property
    def id(self) -> str:
        return self.gesture_id

    def as_json(self) -> dict:
        d = asdict(self)
        d["id"] = d.pop("gesture_id")
        for key in ("word_mid", "merge_time", "start", "end"):
            d[key] = round(d[key], 4)
        return d


@dataclass
class Dropped:
    gesture_id: str
    word_index: int
    reason: str

    def as_json(self) -> dict:
        return {"id": self.gesture_id, "word_index": self.word_index, "reason": self.reason}


def merge_time(word_mid: float, beats: np.ndarray, search_s: float = BEAT_SEARCH_S,
               beat_snap: bool = True) -> tuple[float, bool]:
    """The beat nearest ``word_mid`` within ``search_s``, else the midpoint; and whether
    it snapped."""
    if beat_snap and len(beats):
        nearest = float(beats[np.argmin(np.abs(beats - word_mid))])
        if abs(nearest - word_mid) <= search_s:
            return nearest, True
    return word_mid, False


def plan_merges(placements: Sequence, words: Words, beats: np.ndarray, duration_s: float,
                stroke_s: float = 1.0, *, beat_snap: bool = True,
                search_s: float = BEAT_SEARCH_S, margin_s: float = 0.0,
                hands_of=None) -> tuple[list[PlannedGesture], list[Dropped]]:
    """Merge intervals for ``placements`` (objects with ``word_index``, ``gesture_id``,
    ``label`` and optionally ``variant``); ``margin_s`` is the least gap between two
    strokes. ``hands_of(gesture_id, variant)`` says who carries it."""
    beats = np.asarray(beats, dtype=np.float64)
    kept: list[PlannedGesture] = []
    dropped: list[Dropped] = []
    candidates = []
    for p in placements:
        reason = _word_problem(p.word_index, words, duration_s)
        if reason:
            dropped.append(Dropped(p.gesture_id, p.word_index, reason))
            continue
        if stroke_s > duration_s:
            dropped.append(Dropped(p.gesture_id, p.word_index,
                                   f"the stroke ({stroke_s:.2f} s) is longer than the audio"))
            continue
        mid = words[p.word_index].mid
        t, snapped = merge_time(mid, beats, search_s, beat_snap)
        start = min(max(t - LEAD_FRACTION * stroke_s, 0.0), duration_s - stroke_s)
        variant = getattr(p, "variant", 0) or 0
        hands = hands_of(p.gesture_id, variant) if hands_of else "both"
        candidates.append(PlannedGesture(
            p.gesture_id, p.label, p.word_index, words[p.word_index].word, mid,
            start + LEAD_FRACTION * stroke_s, start, start + stroke_s, snapped, variant, hands))
    for g in sorted(candidates, key=lambda g: (g.merge_time, g.word_index)):
        clash = next((k for k in kept if g.start < k.end + margin_s), None)
        if clash is not None:
            dropped.append(Dropped(g.gesture_id, g.word_index,
                                   f"overlaps the earlier {clash.gesture_id!r} at word "
                                   f"{clash.word_index}"))
            continue
        kept.append(g)
    return kept, dropped


def _word_problem(index: int, words: Words, duration_s: float) -> str | None:
    if not 0 <= index < len(words):
        return f"word index {index} is outside the transcript ({len(words)} words)"
    w = words[index]
    if not w.has_time:
        return f"word {index} {w.word!r} has no time"
    if w.start >= duration_s:
        return f"word {index} {w.word!r} starts at {w.start:.2f} s, after the audio ends"
    return None
