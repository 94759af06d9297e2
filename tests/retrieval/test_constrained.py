"""The constrained decoder on the real code path with a tiny random Llama: whatever the
logits, the answer is the transcript and every inserted gesture is a library entry."""

import pytest
import torch

from semgest.retrieval.constrained import ConstrainedDecoder, build_trie
from semgest.retrieval.task import parse_answer, prompt_prefix

SENTENCES = ["I am asking you, not anyone else.", "This is a big problem and a small one.",
             "No, stop it. We count one by one, hello there!", "Think."]


def decoder(model, tokenizer, catalog, **kw):
    return ConstrainedDecoder(model, tokenizer, catalog, prompt_prefix(catalog), **kw)


def test_trie_holds_every_gesture(catalog, tokenizer):
    trie = build_trie(catalog, lambda t: tokenizer.encode(t, add_special_tokens=False))
    found = []

    def walk(node):
        if node.entry is not None:
            found.append(node.entry.code)
        for child in node.children.values():
            walk(child)

    walk(trie)
    assert sorted(found) == sorted(e.code for e in catalog.entries)


@pytest.mark.parametrize("bias", [-100.0, 0.0, 3.0, 100.0])
def test_output_is_transcript_plus_valid_gestures(tiny_model, tokenizer, catalog, bias):
    dec = decoder(tiny_model, tokenizer, catalog, window=5)
    for seed in range(3):
        torch.manual_seed(seed)
        for p in tiny_model.parameters():
            p.data.normal_(0, 0.5)  # a new random model: new logits every time
        dec._prefix_kv = None
        for text in SENTENCES:
            out = dec.decode(text, bias=bias)
            parsed = parse_answer(out.answer, text, catalog)
            assert parsed.repairs == 0 and parsed.invalid == 0
            assert parsed.exact == parsed.tags == len(out.placements)
            assert [p.gesture_id for p in parsed.placements] == [
                p.gesture_id for p in out.placements]
            stripped = out.answer
            for e in catalog.entries:
                stripped = stripped.replace(" " + e.tag, "")
            assert stripped == text
            if bias == 100.0:
                assert len(out.placements) == len(text.split())  # one after every word
            if bias == -100.0:
                assert out.placements == []


def test_decoding_matches_stepwise_greedy(tiny_model, tokenizer, catalog):
    """The windowed draft-and-verify shortcut gives what one token at a time would."""
    wide = decoder(tiny_model, tokenizer, catalog, window=64)
    narrow = decoder(tiny_model, tokenizer, catalog, window=1)
    for text in SENTENCES:
        assert wide.decode(text, bias=2.0).answer == narrow.decode(text, bias=2.0).answer


def test_prefix_state_is_reused(tiny_model, tokenizer, catalog):
    dec = decoder(tiny_model, tokenizer, catalog)
    first = dec.decode(SENTENCES[0]).answer
    kv = dec.prefix_kv()
    assert dec.decode(SENTENCES[0]).answer == first
    assert dec.prefix_kv() is kv


def test_generate_free_runs(tiny_model, tokenizer, catalog):
    text, seconds = decoder(tiny_model, tokenizer, catalog).generate_free(SENTENCES[3], 8)
    assert isinstance(text, str) and seconds >= 0


def test_boundary_margins_predict_the_bias_threshold(tiny_model, tokenizer, catalog):
    dec = decoder(tiny_model, tokenizer, catalog)
    text = SENTENCES[1]
    margins = dec.decode(text).placements, dec.boundary_margins(text)
    assert len(margins[1]) == len(text.split())
    first = max(range(len(margins[1])), key=lambda i: margins[1][i])
    # a bias just above minus the best margin opens a gesture there first
    out = dec.decode(text, bias=-margins[1][first] + 1e-3)
    assert first in [p.word_index for p in out.placements]


def test_whole_gesture_rescoring_stays_valid(tiny_model, tokenizer, catalog):
    dec = decoder(tiny_model, tokenizer, catalog, rescore=True)
    for text in SENTENCES:
        out = dec.decode(text, bias=3.0)
        parsed = parse_answer(out.answer, text, catalog)
        assert parsed.invalid == 0 and parsed.repairs == 0 and out.placements
