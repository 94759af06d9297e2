"""Constrained decoding: the answer copies the transcript and inserts only real gestures.

The answer is a sequence of segments (``task.answer_segments``): each word's tokens are
*forced*; after a word the model chooses between the next word (or the end) and opening a
gesture; an opened gesture continues only along a prefix trie of the library's
``" (ID LABEL)"`` token sequences, so the digits are chosen one by one (the semantic
identifiers make that a walk down the clustering tree) and the label and ``)`` follow.
Invalid output cannot be produced, rather than being filtered afterwards.

Speed: forced tokens need no sampling, so a window of words is fed in one forward and
every word boundary in it is scored at once (a deterministic draft, verified in parallel).
If the model opens a gesture at a boundary, the cache is cut back there, the gesture is
decoded, and copying resumes. The instruction prefix (the ~100-line library listing) is
run once and its KV state reused by every call. Only the few candidate tokens of a choice
are projected through the output head, not the whole vocabulary.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import torch
from transformers import DynamicCache

from semgest.errors import SemgestError
from semgest.retrieval.task import (
    Catalog,
    Entry,
    Placement,
    gesture_segment,
    prompt_middle,
    word_segment,
)


@dataclass
class TrieNode:
    children: dict[int, TrieNode] = field(default_factory=dict)
    entry: Entry | None = None  # set where a gesture's token sequence ends


def build_trie(catalog: Catalog, encode) -> TrieNode:
    """A prefix trie over each gesture's ``" (ID LABEL)"`` tokens."""
    root = TrieNode()
    for entry in catalog.entries:
        node = root
        for token in encode(gesture_segment(entry)):
            node = node.children.setdefault(token, TrieNode())
        if node.entry is not None or node.children:
            raise SemgestError(f"gesture {entry.tag} is a token prefix of another")
        node.entry = entry
    return root


@dataclass
class Decoded:
    placements: list[Placement]
    answer: str
    seconds: float = 0.0
    tokens_fed: int = 0
    forwards: int = 0


def unwrap(model):
    """The causal LM under a peft wrapper (LoRA layers stay injected and active)."""
    return model.get_base_model() if hasattr(model, "get_base_model") else model


def truncate(cache, length: int) -> None:
    extra = cache.get_seq_length() - length
    if extra > 0:
        cache.crop(-extra)


def fresh_cache(prefix_kv, batch: int = 1):
    """A new cache holding the prefix state (the stored tensors are never mutated)."""
    if batch == 1:
        return DynamicCache(ddp_cache_data=prefix_kv)
    return DynamicCache(ddp_cache_data=[(k.expand(batch, -1, -1, -1),
                                         v.expand(batch, -1, -1, -1)) for k, v in prefix_kv])


class PrefixedDecoder:
    """What both decoders share: tokenising without special tokens, and the instruction
    prefix whose KV state they compute once (``prefix_kv``) or adopt from the disk cache."""

    tokenizer = None
    prefix_text = ""
    _prefix_kv = None

    def encode(self, text: str) -> list[int]:
        return self.tokenizer.encode(text, add_special_tokens=False)

    def prefix_ids(self) -> list[int]:
        return self.encode(self.prefix_text)

    def use_prefix_kv(self, kv) -> None:
        """Adopt a prefix state computed elsewhere (e.g. read from the disk cache)."""
        self._prefix_kv = kv


class ConstrainedDecoder(PrefixedDecoder):
    """Greedy constrained retrieval with a cached instruction prefix.

    ``prefix_context`` is entered while the prefix is run (a fine-tuned model computes the
    prefix with its adapter off, exactly as in training); ``window`` caps the tokens fed per
    speculative copy step; ``bias`` is added to the score of opening a gesture (density).
    """

    def __init__(self, model, tokenizer, catalog: Catalog, prefix_text: str, *,
                 window: int = 48, bias: float = 0.0, prefix_context=None,
                 rescore: bool = False):
        self.model, self.tokenizer, self.catalog = model, tokenizer, catalog
        self.lm = unwrap(model)
        self.prefix_text, self.window, self.bias = prefix_text, window, bias
        self.rescore = rescore  # score whole gestures (labels too) instead of the trie walk
        self.prefix_context = prefix_context or contextlib.nullcontext
        self.trie = build_trie(catalog, self.encode)
        self.end_token = tokenizer.convert_tokens_to_ids("<|im_end|>")
        self._prefix_kv = None
        self.forwards = self.tokens_fed = 0

    # -- model calls ------------------------------------------------------------------------
    @torch.no_grad()
    def _feed(self, ids: list[int], cache) -> torch.Tensor:
        """Run ``ids`` after the cache; the last layer's states ``[len(ids), H]``."""
        start = cache.get_seq_length()
        out = self.lm.model(input_ids=torch.tensor([ids]), past_key_values=cache,
                            use_cache=True,
                            cache_position=torch.arange(start, start + len(ids)))
        self.forwards += 1
        self.tokens_fed += len(ids)
        return out.last_hidden_state[0]

    def _scores(self, hidden: torch.Tensor, tokens: list[int]) -> torch.Tensor:
        """Logits of only ``tokens`` (the candidates of one choice)."""
        weight = self.lm.lm_head.weight[tokens]
        return hidden @ weight.T

    def prefix_kv(self):
        if self._prefix_kv is None:
            cache = DynamicCache()
            with self.prefix_context():
                self._feed(self.prefix_ids(), cache)
            self._prefix_kv = [(layer.keys, layer.values) for layer in cache.layers]
        return self._prefix_kv

    # -- decoding ---------------------------------------------------------------------------
    @torch.no_grad()
    def decode(self, transcript: str, bias: float | None = None) -> Decoded:
        started = time.perf_counter()
        bias = self.bias if bias is None else bias
        words = transcript.split()
        if not words:
            return Decoded([], "")
        segments = [self.encode(word_segment(w, i)) for i, w in enumerate(words)]
        cache = fresh_cache(self.prefix_kv())
        self._feed(self.encode(transcript + prompt_middle()), cache)
        placed: list[tuple[int, Entry]] = []
        pos, carry = 0, []
        while pos < len(words):
            opened = self._copy_until_gesture(segments, pos, cache, bias, carry)
            if opened is None:
                break
            word_index, hidden = opened
            entry, carry = self._decode_gesture(hidden, cache)
            placed.append((word_index, entry))
            pos = word_index + 1
        placements = [Placement(i, words[i], e.gesture_id, e.label) for i, e in placed]
        answer = _render(words, placed)
        return Decoded(placements, answer, time.perf_counter() - started)

    def _copy_until_gesture(self, segments, pos, cache, bias, carry=()):
        """Feed words from ``pos`` window by window; at the first boundary where opening
        a gesture beats going on, cut the cache back to it and return (word, state).

        ``carry``: forced tokens not fed yet (the end of the last gesture), fed first."""
        opener = list(self.trie.children)
        while pos < len(segments):
            end = self._window_end(segments, pos)
            start_len = cache.get_seq_length()
            hidden = self._feed([*carry, *(t for s in segments[pos:end] for t in s)], cache)
            offset, carry = len(carry) - 1, ()
            for j in range(pos, end):
                offset += len(segments[j])
                following = segments[j + 1][0] if j + 1 < len(segments) else self.end_token
                scores = self._scores(hidden[offset], [following, *opener])
                if scores[1:].max() + bias > scores[0]:
                    truncate(cache, start_len + offset + 1)
                    return j, hidden[offset]
            pos = end
        return None

    def _window_end(self, segments, pos) -> int:
        end, size = pos, 0
        while end < len(segments) and (end == pos or size + len(segments[end]) <= self.window):
            size += len(segments[end])
            end += 1
        return end

    def _score_all_gestures(self, cache) -> tuple[Entry, list[int]]:
        """Whole-sequence choice: every gesture's ``" (ID LABEL)"`` scored at once (sum of
        token log-probabilities, labels included) in one batched forward, so the label's
        words count as evidence, not only the digits. Experimental and off by default: it
        copies the cache once per gesture, which is slow (docs/decisions.md)."""
        entries = self.catalog.entries
        sequences = [self.encode(gesture_segment(e)) for e in entries]
        width, past = max(map(len, sequences)), cache.get_seq_length()
        ids = torch.full((len(entries), width), self.end_token)
        for row, seq in enumerate(sequences):
            ids[row, :len(seq)] = torch.tensor(seq)
        kv = [(layer.keys, layer.values) for layer in cache.layers]
        batch_cache = fresh_cache(kv, len(entries))
        mask = torch.ones(len(entries), past + width, dtype=torch.long)
        hidden = self.lm.model(input_ids=ids, attention_mask=mask, past_key_values=batch_cache,
                               use_cache=True,
                               cache_position=torch.arange(past, past + width)).last_hidden_state
        self.forwards += 1
        # the first token is scored from the state before it: the trigger word's last
        first = self.lm.lm_head(self._last_hidden)[None].log_softmax(-1)[0, ids[:, 0]]
        logp = self.lm.lm_head(hidden[:, :-1]).log_softmax(-1)
        later = logp.gather(-1, ids[:, 1:, None])[..., 0]
        valid = torch.tensor([[k + 1 < len(s) for k in range(width - 1)] for s in sequences])
        total = first + (later * valid).sum(-1)
        best = int(total.argmax())
        return entries[best], sequences[best]

    def _decode_gesture(self, hidden: torch.Tensor, cache) -> tuple[Entry, list[int]]:
        """Walk the trie greedily from the state after the trigger word; forced stretches
        (a single child) are fed together, each real choice needs the state before it.
        Returns the gesture and its forced tail, left to be fed with the next words."""
        if self.rescore:
            self._last_hidden = hidden
            return self._score_all_gestures(cache)
        node, pending = self.trie, []
        while node.entry is None:
            options = list(node.children)
            if len(options) == 1:
                token = options[0]
            else:
                if pending:
                    hidden = self._feed(pending, cache)[-1]
                    pending = []
                token = options[int(self._scores(hidden, options).argmax())]
            pending.append(token)
            node = node.children[token]
        return node.entry, pending

    @torch.no_grad()
    def boundary_margins(self, transcript: str) -> list[float]:
        """Per word, how much opening a gesture after it beats going on (no gestures
        placed: one copy pass). Calibrates ``bias`` to a wanted density."""
        words = transcript.split()
        segments = [self.encode(word_segment(w, i)) for i, w in enumerate(words)]
        cache = fresh_cache(self.prefix_kv())
        self._feed(self.encode(transcript + prompt_middle()), cache)
        hidden = self._feed([t for s in segments for t in s], cache)
        opener, margins, offset = list(self.trie.children), [], -1
        for j in range(len(words)):
            offset += len(segments[j])
            following = segments[j + 1][0] if j + 1 < len(words) else self.end_token
            scores = self._scores(hidden[offset], [following, *opener])
            margins.append(float(scores[1:].max() - scores[0]))
        return margins

    # -- the unconstrained baseline -------------------------------------------------------
    @torch.no_grad()
    def generate_free(self, transcript: str,
                      max_new_tokens: int | None = None) -> tuple[str, float]:
        """Plain greedy ``generate`` with the same prompt and prefix cache: (text, seconds)."""
        started = time.perf_counter()
        ids = self.encode(self.prefix_text) + self.encode(transcript + prompt_middle())
        limit = max_new_tokens or 2 * len(self.encode(transcript)) + 32
        out = self.model.generate(input_ids=torch.tensor([ids]),
                                  attention_mask=torch.ones(1, len(ids), dtype=torch.long),
                                  past_key_values=fresh_cache(self.prefix_kv()),
                                  max_new_tokens=limit, do_sample=False,
                                  eos_token_id=self.end_token, pad_token_id=self.end_token)
        text = self.tokenizer.decode(out[0, len(ids):], skip_special_tokens=True)
        return text.strip(), time.perf_counter() - started


def _render(words: list[str], placed: list[tuple[int, Entry]]) -> str:
    after = dict(placed)
    return " ".join(w + (f" {after[i].tag}" if i in after else "") for i, w in enumerate(words))
