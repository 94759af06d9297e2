"""The embedding nearest-neighbour baseline: no LLM, MiniLM similarity only.

Each word is represented by the phrase around it (``width`` words centred on it); each
gesture by its label + meaning and by each of its example sentences. A word gets the most
similar gesture when the similarity clears ``threshold``; then, nearest first, weaker
placements within ``spacing`` words of a stronger one are dropped (one gesture per idea).
The threshold is fitted on the dev split by :func:`fit_threshold`.
"""

from __future__ import annotations

import time

import numpy as np

from semgest.library.embedding import embed_texts
from semgest.retrieval.scoring import placement_counts
from semgest.retrieval.task import Placement, catalog_from_library, format_answer
from semgest.retrieval.types import Retrieved

DEFAULT_THRESHOLD = 0.55


class EmbeddingRetriever:
    def __init__(self, library, threshold: float | None = None, width: int = 3,
                 spacing: int = 3):
        self.library, self.width, self.spacing = library, width, spacing
        self.threshold = DEFAULT_THRESHOLD if threshold is None else threshold
        self.catalog = catalog_from_library(library)
        gestures = [g for g in library.gestures if g.id in self.catalog.by_id]
        texts, owners = [], []
        for k, g in enumerate(gestures):
            for text in [f"{g.label.lower()}: {g.meaning}", *g.examples]:
                texts.append(text)
                owners.append(k)
        self.gestures = gestures
        self.vectors = embed_texts(texts)
        self.owners = np.array(owners)

    def similarities(self, words: list[str]) -> np.ndarray:
        """``[words, gestures]``: best cosine between each word's phrase and each gesture."""
        half = self.width // 2
        phrases = [" ".join(words[max(0, i - half):i + half + 1]) for i in range(len(words))]
        sims = embed_texts(phrases) @ self.vectors.T  # [words, texts]
        best = np.full((len(words), len(self.gestures)), -1.0, dtype=np.float32)
        for k in range(len(self.gestures)):
            best[:, k] = sims[:, self.owners == k].max(axis=1)
        return best

    def place(self, words: list[str], sims: np.ndarray, threshold: float) -> list[tuple[int, str]]:
        if not words:
            return []
        choice, score = sims.argmax(axis=1), sims.max(axis=1)
        kept: list[int] = []
        for i in np.argsort(-score):
            if score[i] < threshold:
                break
            if all(abs(i - j) > self.spacing for j in kept):
                kept.append(int(i))
        return [(i, self.gestures[choice[i]].id) for i in sorted(kept)]

    def retrieve(self, text: str) -> Retrieved:
        started = time.perf_counter()
        words = text.split()
        placed = self.place(words, self.similarities(words), self.threshold) if words else []
        placements = [Placement(i, words[i], gid, self.catalog.by_id[gid].label)
                      for i, gid in placed]
        answer = format_answer(words, placed, self.catalog)
        n = len(placements)
        return Retrieved(placements, answer, time.perf_counter() - started, n, n)


def fit_threshold(retriever: EmbeddingRetriever, examples, grid=None) -> float:
    """The threshold with the best placement F1 on ``examples`` (the dev split)."""
    grid = np.arange(0.30, 0.86, 0.025) if grid is None else grid
    cached = [(e, retriever.similarities(e.words)) for e in examples if e.words]
    best, best_f1 = retriever.threshold, -1.0
    for threshold in grid:
        tp = n_pred = n_ref = 0
        for example, sims in cached:
            predicted = retriever.place(example.words, sims, float(threshold))
            hits = placement_counts(predicted, example.gestures)
            tp, n_pred, n_ref = tp + hits, n_pred + len(predicted), n_ref + len(example.gestures)
        f1 = 2 * tp / max(1, n_pred + n_ref)
        if f1 > best_f1:
            best, best_f1 = float(threshold), f1
    retriever.threshold = best
    return best
