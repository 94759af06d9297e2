"""What every retriever returns and the interface they share.

A retriever turns a transcript into placements: ``retrieve(text) -> Retrieved``. The few-shot
examples live here too, as both the local and the OpenAI-compatible backends prompt with them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.task import Catalog, Placement, format_answer

DEFAULT_SHOTS = 4


@dataclass
class Retrieved:
    placements: list[Placement]
    answer: str
    seconds: float = 0.0
    tags: int = 0
    exact: int = 0  # tags naming a real gesture with its own label
    repairs: int = 0
    notes: list[str] = field(default_factory=list)


class Retriever(Protocol):
    """A retrieval backend (:func:`semgest.retrieval.retriever.make_retriever`)."""

    def retrieve(self, text: str) -> Retrieved: ...


def few_shot_examples(library, catalog: Catalog, k: int = DEFAULT_SHOTS) -> list[tuple[str, str]]:
    """``k`` fixed training sentences as (transcript, answer): one without a gesture, the
    rest with different gestures, shortest first so the prompt stays small."""
    train = sorted(examples_for(library, "train"), key=lambda e: (len(e.words), e.id))
    train = [e for e in train if len(e.words) >= 6]
    chosen = [e for e in train if not e.gestures][:1]
    seen: set[str] = set()
    for e in train:
        ids = {g for _, g in e.gestures}
        if e.gestures and not ids & seen and len(chosen) < k:
            chosen.append(e)
            seen |= ids
    return [(e.text, format_answer(e.words, e.gestures, catalog)) for e in chosen]
