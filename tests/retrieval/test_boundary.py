"""Boundary decoding on the tiny random Llama: valid output whatever the logits, the same
margins and gestures as the sequential decoder, batching changes nothing, the density bias
is monotone, and the packed training rows score exactly what plain forwards would."""

import pytest
import torch

from semgest.retrieval.boundary import (
    BoundaryDecoder,
    Scored,
    build_branch_trie,
    calibrate_bias,
    select,
)
from semgest.retrieval.constrained import ConstrainedDecoder
from semgest.retrieval.corpus import Example
from semgest.retrieval.task import parse_answer, prompt_prefix

SENTENCES = ["I am asking you, not anyone else.", "This is a big problem and a small one.",
             "No, stop it. We count one by one, hello there!", "Think."]


def boundary(model, tokenizer, catalog, **kw):
    return BoundaryDecoder(model, tokenizer, catalog, prompt_prefix(catalog), **kw)


def randomise(model, seed):
    torch.manual_seed(seed)
    for p in model.parameters():
        p.data.normal_(0, 0.5)


@pytest.mark.parametrize("fmt", ["paper", "label-first"])
@pytest.mark.parametrize("bias", [-100.0, 0.0, 3.0, 100.0])
def test_output_is_transcript_plus_valid_gestures(tiny_model, tokenizer, catalog, fmt, bias):
    for seed in range(2):
        randomise(tiny_model, seed)
        dec = boundary(tiny_model, tokenizer, catalog, fmt=fmt, radius=0)
        for text, out in zip(SENTENCES, dec.decode_many(SENTENCES, bias), strict=True):
            parsed = parse_answer(out.answer, text, catalog)
            assert parsed.repairs == 0 and parsed.invalid == 0
            assert [p.gesture_id for p in parsed.placements] == [
                p.gesture_id for p in out.placements]
            if bias == 100.0:
                assert len(out.placements) == len(text.split())
            if bias == -100.0:
                assert out.placements == []


def test_margins_and_first_gesture_match_the_sequential_decoder(tiny_model, tokenizer,
                                                                catalog):
    seq = ConstrainedDecoder(tiny_model, tokenizer, catalog, prompt_prefix(catalog))
    fast = boundary(tiny_model, tokenizer, catalog, radius=0)
    scored = fast.score_many(SENTENCES, floor=-1e9)
    for text, s in zip(SENTENCES, scored, strict=True):
        assert s.margins == pytest.approx(seq.boundary_margins(text), abs=1e-4)
        best = max(range(len(s.margins)), key=lambda j: s.margins[j])
        bias = -s.margins[best] + 1e-3  # opens only the strongest boundary
        first = seq.decode(text, bias=bias).placements[0]
        assert first.word_index == best
        assert first.gesture_id == s.chosen[best].gesture_id


def test_batching_changes_nothing(tiny_model, tokenizer, catalog):
    dec = boundary(tiny_model, tokenizer, catalog, fmt="label-first", batch_size=3)
    together = [d.answer for d in dec.decode_many(SENTENCES * 2, 2.0)]
    alone = [dec.decode(t, 2.0).answer for t in SENTENCES * 2]
    assert together == alone


def test_density_bias_is_monotone(tiny_model, tokenizer, catalog):
    dec = boundary(tiny_model, tokenizer, catalog)
    counts = [sum(len(d.placements) for d in dec.decode_many(SENTENCES, b))
              for b in (-5.0, 0.0, 2.0, 5.0, 20.0)]
    assert counts == sorted(counts) and counts[-1] > counts[0]


def test_prefix_state_is_computed_once(tiny_model, tokenizer, catalog):
    dec = boundary(tiny_model, tokenizer, catalog)
    kv = dec.prefix_kv()
    first = dec.decode(SENTENCES[0], 3.0).answer
    assert dec.decode(SENTENCES[0], 3.0).answer == first and dec.prefix_kv() is kv


def test_select_keeps_the_stronger_neighbour(catalog):
    e = catalog.entries
    scored = Scored(["a"] * 5, [1.0, 3.0, 2.0, -1.0, 0.5], {0: e[0], 1: e[1], 2: e[2], 4: e[4]})
    assert [j for j, _ in select(scored, 0.0, radius=1)] == [1, 4]
    assert [j for j, _ in select(scored, 0.0, radius=0)] == [0, 1, 2, 4]
    assert select(scored, -5.0) == []


def test_calibration_finds_the_best_threshold(catalog):
    e = catalog.entries
    # boundary 0 is right (margin 2), boundary 3 is wrong (margin 1)
    scored = [Scored(["w"] * 5, [2.0, -3, -3, 1.0, -3], {0: e[0], 3: e[1]})]
    bias, f1 = calibrate_bias(scored, [[(0, e[0].gesture_id)]])
    assert f1 == 1.0 and 1.0 < -bias < 2.0


def test_calibration_keeps_the_density_near_the_reference(catalog):
    e = catalog.entries
    # Four references; only the surest boundary is right, so F1 alone stops at one
    # placement (F1 0.4) while three placements (F1 0.29) are within 25% of the reference.
    scored = [Scored(["w"] * 9, [4.0, -3, 3.0, -3, 2.0, -3, 1.0, -3, -3],
                     {0: e[0], 2: e[1], 4: e[1], 6: e[1]})]
    refs = [[(0, e[0].gesture_id), (8, e[2].gesture_id), (8, e[3].gesture_id),
             (8, e[4].gesture_id)]]
    free_bias, free_f1 = calibrate_bias(scored, refs, band=None)
    bias, f1 = calibrate_bias(scored, refs, band=0.25)
    assert free_f1 == 0.4 and 3.0 < -free_bias < 4.0  # one placement
    assert len(select(scored[0], bias)) == 3 and f1 == 2 / 7


def test_label_first_trie_decides_by_label(catalog, tokenizer):
    trie = build_branch_trie(catalog, lambda t: tokenizer.encode(t, add_special_tokens=False),
                             "label-first")
    assert trie.size == len(catalog.entries)


def test_packed_training_rows_score_what_plain_forwards_do(tiny_model, tokenizer, catalog):
    from semgest.retrieval.finetune import (
        base_prefix_kv,
        decision_loss,
        decision_row,
        lower_states,
    )

    class Plain:  # decision_loss wants a peft-like model; the tiny Llama is one already
        def __init__(self, m):
            self.m = m

        def get_base_model(self):
            return self.m

        def disable_adapter(self):
            import contextlib

            return contextlib.nullcontext()

    model = Plain(tiny_model)
    enc = lambda t: tokenizer.encode(t, add_special_tokens=False)  # noqa: E731
    trie = build_branch_trie(catalog, enc, "label-first")
    examples = [Example("a", "train", "I am asking you, not anyone else.", [(3, "point_at_you")]),
                Example("b", "train", "This is a big and a small problem.",
                        [(3, "big"), (6, "small")])]
    rows = [decision_row(x, catalog, tokenizer, trie, "label-first", 1.0) for x in examples]
    prefix = enc(prompt_prefix(catalog))
    kv = base_prefix_kv(model, tokenizer, catalog)
    with torch.no_grad():
        packed = decision_loss(model, kv, rows)
        lower = decision_loss(model, kv, rows, lower_states(model, kv, rows, 1), 1)
        total = count = 0.0
        for ids, parents, _, decisions in rows:
            for q, options, target, weight in decisions:
                chain = [q]
                while parents[chain[-1]] >= 0:
                    chain.append(parents[chain[-1]])
                seq = prefix + [ids[k] for k in reversed(chain)]
                hidden = tiny_model.model(input_ids=torch.tensor([seq])).last_hidden_state[0, -1]
                logits = hidden @ tiny_model.lm_head.weight[options].T
                total += weight * float(-logits.log_softmax(-1)[target])
                count += weight
    assert float(packed) == pytest.approx(total / count, abs=1e-4)
    assert float(lower) == pytest.approx(total / count, abs=1e-4)


def test_gesture_confidence_weight_reorders_boundaries(catalog):
    e = catalog.entries
    scored = Scored(["w"] * 4, [2.0, -3.0, 1.5, -3.0], {0: e[0], 2: e[1]},
                    confidence={0: -3.0, 2: -0.1})
    assert [j for j, _ in select(scored, 0.0)] == [0, 2]
    assert [j for j, _ in select(scored, -1.0, weight=1.0)] == [2]  # 0 is unsure which one
