"""Boundary decoding: one teacher-forced pass decides where gestures go, then only the
opened gestures are decoded, all at once.

The constrained answer copies the transcript, so the only real choices are at word
boundaries (open a gesture or go on) and inside an opened gesture (which one). Here every
boundary is scored from ONE forward over the prompt and the *gesture-free* answer (a group
of sentences packed into one row after the cached instruction prefix, each attending only
to the prefix and itself, so the prefix state is not copied per sentence): the margin of the best
gesture opener over the next word. Boundaries whose margin plus the density bias is above
zero open a gesture (of two neighbouring ones the stronger wins). The opened gestures are
then decoded through the trie side by side as *branches* of that pass: each branch's tokens
attend to the prefix, the answer up to its trigger word and its own earlier tokens (a 4-D
attention mask), so a sentence's gestures are chosen in a few small forwards and the cache
is never cut back. Decoding stops where the trie leaves one gesture; the rest is forced.

Each decision sees the transcript and the answer without the gestures before it; the
fine-tuning of :mod:`semgest.retrieval.finetune` (objective ``decisions``) trains exactly
these decisions, with the same packed branches. Because the gesture chosen at a boundary
does not depend on the threshold, calibrating the threshold on dev is one pass.

Answer formats: ``paper`` is ``(ID LABEL)``; ``label-first`` (`` ( label words ID)``) lets a
small model choose a gesture by its words, the identifier following by force. Either way the
answer shown and parsed is the paper's ``(ID LABEL)``.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import torch
from transformers import DynamicCache

from semgest.errors import SemgestError
from semgest.retrieval.constrained import (
    Decoded,
    PrefixedDecoder,
    TrieNode,
    fresh_cache,
    unwrap,
)
from semgest.retrieval.scoring import placement_counts
from semgest.retrieval.task import (
    Catalog,
    Entry,
    Placement,
    gesture_segment,
    prompt_middle,
    word_segment,
)

FORMATS = ("paper", "label-first")
NEG = -1e9


def branch_segment(entry: Entry, fmt: str = "paper") -> str:
    """The tokens the model produces for a gesture, in answer format ``fmt``."""
    if fmt == "paper":
        return gesture_segment(entry)
    if fmt == "label-first":
        return f" ( {entry.label.lower()} {entry.code})"
    raise SemgestError(f"unknown answer format {fmt!r} (choose from {', '.join(FORMATS)})")


def build_branch_trie(catalog: Catalog, encode, fmt: str = "paper") -> TrieNode:
    """Prefix trie of the gestures' token sequences; ``node.entries`` counts the subtree."""
    root = TrieNode()
    for entry in catalog.entries:
        node = root
        for token in encode(branch_segment(entry, fmt)):
            node = node.children.setdefault(token, TrieNode())
        if node.entry is not None or node.children:
            raise SemgestError(f"gesture {entry.tag} is a token prefix of another")
        node.entry = entry
    _count(root)
    return root


def _count(node: TrieNode) -> int:
    node.size = (node.entry is not None) + sum(_count(c) for c in node.children.values())
    return node.size


def only_entry(node: TrieNode) -> Entry:
    while node.entry is None:
        node = next(iter(node.children.values()))
    return node.entry


def branch_decisions(tokens: list[int], trie: TrieNode):
    """For one gesture's tokens: the tokens to feed and the choices inside the gesture, as
    ``(fed index, candidates, target)``: the state after fed token ``k`` picks the next
    token among the trie node's children. Feeding stops where the gesture is determined."""
    node, decisions, fed = trie.children[tokens[0]], [], 1
    for k in range(1, len(tokens)):
        if node.size == 1:
            break
        if len(node.children) > 1:
            decisions.append((k - 1, list(node.children), tokens[k]))
            fed = k
        node = node.children[tokens[k]]
    return tokens[:fed], decisions


@dataclass
class Sentence:
    """One transcript laid out for the boundary pass."""

    words: list[str]
    ids: list[int]  # user transcript + middle + gesture-free answer + end
    boundaries: list[int]  # index in ids of each word's last answer token
    following: list[int]  # the token after each word (next word's first, or the end)


def lay_out(text: str, encode, end_token: int) -> Sentence:
    words = text.split()
    ids = encode(text + prompt_middle())
    boundaries, following = [], []
    segments = [encode(word_segment(w, i)) for i, w in enumerate(words)]
    for j, seg in enumerate(segments):
        ids += seg
        boundaries.append(len(ids) - 1)
        following.append(segments[j + 1][0] if j + 1 < len(segments) else end_token)
    ids.append(end_token)
    return Sentence(words, ids, boundaries, following)


@dataclass
class Scored:
    """A sentence's boundary margins and, at the boundaries that were expanded, the
    gesture the model picks there (independent of the threshold)."""

    words: list[str]
    margins: list[float]
    chosen: dict[int, Entry] = field(default_factory=dict)
    seconds: float = 0.0
    confidence: dict[int, float] = field(default_factory=dict)  # log p(chosen | opened)

    def score(self, j: int, weight: float = 0.0) -> float:
        return self.margins[j] + weight * self.confidence.get(j, 0.0)


def select(scored: Scored, bias: float, radius: int = 1,
           weight: float = 0.0) -> list[tuple[int, Entry]]:
    """Boundaries with ``score + bias > 0``, strongest first, none within ``radius`` words
    of a stronger one; only boundaries that were expanded can be picked. The score is the
    opening margin plus ``weight`` times the log-probability of the gesture chosen there
    (how sure the model is *which* gesture, given that one opens)."""
    order = sorted((j for j in scored.chosen if scored.score(j, weight) + bias > 0),
                   key=lambda j: -scored.score(j, weight))
    kept: list[int] = []
    for j in order:
        if all(abs(j - k) > radius for k in kept):
            kept.append(j)
    return sorted((j, scored.chosen[j]) for j in kept)


def render(words: list[str], placed: list[tuple[int, Entry]]) -> str:
    after = dict(placed)
    return " ".join(w + (f" {after[i].tag}" if i in after else "") for i, w in enumerate(words))


def packed_mask(prefix_len: int, rows: list[list[int]], width: int) -> torch.Tensor:
    """``[B, 1, width, prefix_len + width]`` boolean attention: each query sees the prefix
    and the row's ``visible`` query positions (``rows[b][q]`` is the parent of query ``q``:
    its visible set is its parent's plus itself; -1 = a root, -2 = padding)."""
    batch = len(rows)
    mask = torch.zeros(batch, 1, width, prefix_len + width, dtype=torch.bool)
    mask[..., :prefix_len] = True
    for b, parents in enumerate(rows):
        sees = mask[b, 0, :, prefix_len:]
        for q, parent in enumerate(parents):
            if parent >= 0:
                sees[q] = sees[parent]
            if parent != -2:
                sees[q, q] = True
    return mask


class BoundaryDecoder(PrefixedDecoder):
    """Retrieval by boundary scoring (see the module text); same inputs as the sequential
    :class:`~semgest.retrieval.constrained.ConstrainedDecoder`."""

    def __init__(self, model, tokenizer, catalog: Catalog, prefix_text: str, *,
                 fmt: str = "paper", bias: float = 0.0, prefix_context=None,
                 batch_size: int = 8, radius: int = 1, weight: float = 0.0):
        self.model, self.tokenizer, self.catalog = model, tokenizer, catalog
        self.lm = unwrap(model)
        self.prefix_text, self.fmt, self.bias = prefix_text, fmt, bias
        self.batch_size, self.radius, self.weight = batch_size, radius, weight
        self.prefix_context = prefix_context or contextlib.nullcontext
        self.trie = build_branch_trie(catalog, self.encode, fmt)
        self.openers = list(self.trie.children)
        self.end_token = tokenizer.convert_tokens_to_ids("<|im_end|>")
        self._prefix_kv = None
        self.forwards = 0

    def prefix_kv(self):
        if self._prefix_kv is None:
            cache = DynamicCache()
            with torch.no_grad(), self.prefix_context():
                self.lm.model(input_ids=torch.tensor([self.prefix_ids()]),
                              past_key_values=cache, use_cache=True)
            self._prefix_kv = [(layer.keys, layer.values) for layer in cache.layers]
        return self._prefix_kv

    def _scores(self, hidden: torch.Tensor, tokens: list[int]) -> torch.Tensor:
        return hidden @ self.lm.lm_head.weight[tokens].T

    # -- public -----------------------------------------------------------------------------
    def decode(self, transcript: str, bias: float | None = None) -> Decoded:
        return self.decode_many([transcript], bias)[0]

    def decode_many(self, texts: list[str], bias: float | None = None) -> list[Decoded]:
        bias = self.bias if bias is None else bias
        out = []
        # a gesture's log-probability is <= 0, so only margins above -bias can pass
        for scored in self.score_many(texts, floor=-bias):
            placed = select(scored, bias, self.radius, self.weight)
            placements = [Placement(i, scored.words[i], e.gesture_id, e.label) for i, e in placed]
            out.append(Decoded(placements, render(scored.words, placed), scored.seconds))
        return out

    @torch.no_grad()
    def score_many(self, texts: list[str], floor: float | None = None,
                   top_fraction: float = 0.0) -> list[Scored]:
        """Margins of every boundary; the gesture picked at each boundary whose margin is
        above ``floor`` (and, with ``top_fraction``, at each sentence's best boundaries)."""
        sentences = [lay_out(t, self.encode, self.end_token) for t in texts]
        results: list[Scored | None] = [None] * len(texts)
        order = sorted(range(len(texts)), key=lambda i: len(sentences[i].ids))
        for start in range(0, len(order), self.batch_size):
            group = order[start:start + self.batch_size]
            began = time.perf_counter()
            scored = self._score_group([sentences[i] for i in group], floor, top_fraction)
            share = (time.perf_counter() - began) / max(1, sum(len(s.words) for s in scored))
            for i, s in zip(group, scored, strict=True):
                s.seconds = share * len(s.words)
                results[i] = s
        return results

    def _score_group(self, group: list[Sentence], floor, top_fraction) -> list[Scored]:
        """One forward for the whole group, packed into ONE row (each sentence attends to
        the prefix and itself only), so the prefix state is never copied per sentence."""
        kv = self.prefix_kv()
        prefix_len = kv[0][0].shape[2]
        ids, parents, positions, offsets = [], [], [], []
        for s in group:
            offsets.append(len(ids))
            parents += [-1] + [len(ids) + k for k in range(len(s.ids) - 1)]
            ids += s.ids
            positions += range(len(s.ids))
        cache = fresh_cache(kv)
        hidden = self._forward(torch.tensor([ids]), packed_mask(prefix_len, [parents], len(ids)),
                               torch.tensor([positions]) + prefix_len, cache)[0]
        results, branches = [], []
        for s, offset in zip(group, offsets, strict=True):
            margins, openers = [], []
            for j, pos in enumerate(s.boundaries):
                scores = self._scores(hidden[offset + pos], [s.following[j], *self.openers])
                best = int(scores[1:].argmax())
                margins.append(float(scores[1 + best] - scores[0]))
                openers.append(self.openers[best])
            scored = Scored(s.words, margins)
            results.append(scored)
            expand = {j for j, m in enumerate(margins) if floor is not None and m > floor}
            if top_fraction > 0 and margins:
                count = max(1, round(top_fraction * len(margins)))
                expand |= set(sorted(range(len(margins)), key=lambda j: -margins[j])[:count])
            for j in sorted(expand):
                branches.append(_Branch(0, offset + s.boundaries[j], j, openers[j], scored,
                                        start=offset, local=s.boundaries[j]))
        if branches:
            self._decode_branches(branches, cache, prefix_len, len(ids), 1)
        return results

    def _forward(self, ids, mask, positions, cache) -> torch.Tensor:
        start = cache.get_seq_length()
        out = self.lm.model(input_ids=ids, attention_mask=mask, position_ids=positions,
                            past_key_values=cache, use_cache=True,
                            cache_position=torch.arange(start, start + ids.shape[1]))
        self.forwards += 1
        return out.last_hidden_state

    def _decode_branches(self, branches, cache, prefix_len: int, width: int, batch: int):
        """Greedy walk of the trie for every branch at once; each step feeds every live
        branch's pending tokens (a forced stretch and the last choice) in one forward."""
        for br in branches:
            br.node = self.trie.children[br.opener]
            br.pending = [br.opener]
        live = [br for br in branches if not self._settle(br)]
        while live:
            rows: list[list[tuple[int, int, _Branch | None]]] = [[] for _ in range(batch)]
            for br in live:
                for k, token in enumerate(br.pending):
                    rows[br.row].append((token, k, br))
            q = max(len(r) for r in rows)
            past = cache.get_seq_length()
            ids = torch.full((batch, q), self.end_token)
            positions = torch.full((batch, q), prefix_len)
            mask = torch.zeros(batch, 1, q, past + q, dtype=torch.bool)
            mask[..., :prefix_len] = True
            last: list[tuple[_Branch, int, int]] = []
            for b, row in enumerate(rows):
                for slot, (token, k, br) in enumerate(row):
                    ids[b, slot] = token
                    positions[b, slot] = prefix_len + br.local + 1 + len(br.columns) + k
                    mask[b, 0, slot, prefix_len + br.start:prefix_len + br.pos + 1] = True
                    mask[b, 0, slot, br.columns] = True
                    mask[b, 0, slot, past + slot - k:past + slot + 1] = True
                    if k == len(br.pending) - 1:
                        last.append((br, b, slot))
            hidden = self._forward(ids, mask, positions, cache)
            for br, b, slot in last:
                start = past + slot - len(br.pending) + 1
                br.columns += list(range(start, past + slot + 1))
                options = list(br.node.children)
                logp = self._scores(hidden[b, slot], options).log_softmax(-1)
                best = int(logp.argmax())
                br.logp += float(logp[best])
                br.node, br.pending = br.node.children[options[best]], [options[best]]
            live = [br for br in live if not self._settle(br)]

    @staticmethod
    def _settle(br) -> bool:
        """Follow forced tokens; True (and the gesture recorded) once it is determined."""
        while br.node.size > 1 and len(br.node.children) == 1:
            token, br.node = next(iter(br.node.children.items()))
            br.pending.append(token)
        if br.node.size == 1:
            br.scored.chosen[br.word] = only_entry(br.node)
            br.scored.confidence[br.word] = br.logp
            return True
        return False


@dataclass
class _Branch:
    row: int  # row of the batch (0: the group is packed into one row)
    pos: int  # column of the trigger word's last token (after the prefix)
    word: int
    opener: int
    scored: Scored
    start: int = 0  # column of the sentence's first token
    local: int = 0  # position of the trigger word's last token within its sentence
    node: TrieNode | None = None
    pending: list[int] = field(default_factory=list)
    columns: list[int] = field(default_factory=list)  # cache columns of fed branch tokens
    logp: float = 0.0  # of the choices made inside the gesture


# -- calibration ---------------------------------------------------------------------------
DENSITY_BAND = 0.2  # calibration keeps the dev density within +-20% of the reference's


def calibrate_bias(scored: list[Scored], references: list[list[tuple[int, str]]],
                   radius: int = 1, weight: float = 0.0,
                   band: float | None = DENSITY_BAND) -> tuple[float, float]:
    """The bias with the best placement F1 on ``scored`` sentences (dev): ``(bias, f1)``.

    With ``band``, only biases whose number of placements lies within ``band`` of the
    reference's compete (when any does): the F1 optimum alone tends to under-place, as a
    missed gesture costs less than a wrong one, and the paper's goal is the reference's
    density. Ties go to the density nearest the reference's."""
    cuts = sorted({s.score(j, weight) for s in scored for j in s.chosen}, reverse=True)
    n_ref = sum(len(r) for r in references)
    candidates = []  # (f1, distance from the reference's count, bias)
    for k, cut in enumerate(cuts):
        lower = cuts[k + 1] if k + 1 < len(cuts) else cut - 1.0
        bias = -(cut + lower) / 2  # opens every margin >= cut
        tp = n_pred = 0
        for s, ref in zip(scored, references, strict=True):
            placed = [(j, e.gesture_id) for j, e in select(s, bias, radius, weight)]
            tp += placement_counts(placed, ref)
            n_pred += len(placed)
        candidates.append((2 * tp / max(1, n_pred + n_ref), abs(n_pred - n_ref), bias))
    if not candidates:
        return 0.0, 0.0
    inside = [c for c in candidates if band is not None and c[1] <= band * n_ref]
    f1, _, bias = max(inside or candidates, key=lambda c: (c[0], -c[1]))
    return bias, max(0.0, f1)


def calibrate(scored: list[Scored], references: list[list[tuple[int, str]]], radius: int = 1,
              weights=(0.0, 0.25, 0.5, 1.0), band: float | None = DENSITY_BAND
              ) -> tuple[float, float, float]:
    """The ``(bias, weight, f1)`` with the best placement F1 on dev over ``weights``
    (within the density ``band``, see :func:`calibrate_bias`)."""
    best = max(((*calibrate_bias(scored, references, radius, w, band), w) for w in weights),
               key=lambda t: (t[1], -t[2]))
    return best[0], best[2], best[1]
