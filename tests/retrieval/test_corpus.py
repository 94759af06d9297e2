"""Checks on the hand-written instruction corpus for semantic gesture retrieval.

The corpus (``src/semgest/retrieval/data/corpus.jsonl``) holds talk-like sentences annotated with
gestures of the default library at their trigger words: ``word_index`` is the 0-based index into
``text.split()`` and ``word`` is that token with surrounding punctuation stripped.
"""

from __future__ import annotations

import json
import string
from collections import Counter
from pathlib import Path

import pytest

from semgest.library import load_library

CORPUS = (
    Path(__file__).resolve().parents[2] / "src" / "semgest" / "retrieval" / "data" / "corpus.jsonl"
)
PUNCT = string.punctuation + "\u201c\u201d\u2018\u2019\u2014\u2013"
SPLITS = {"train", "dev", "test"}


@pytest.fixture(scope="module")
def rows() -> list[dict]:
    out = []
    with CORPUS.open(encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            assert line.strip(), f"blank line {n}"
            out.append(json.loads(line))
    return out


@pytest.fixture(scope="module")
def library_ids() -> set[str]:
    return {g.id for g in load_library().gestures}


def test_fields_and_unique_ids(rows):
    ids = [r["id"] for r in rows]
    assert len(ids) == len(set(ids))
    for r in rows:
        assert set(r) == {"id", "split", "genre", "text", "gestures"}, r["id"]
        assert isinstance(r["text"], str) and r["text"].strip(), r["id"]
        assert isinstance(r["genre"], str) and r["genre"], r["id"]
        assert r["split"] in SPLITS, r["id"]


def test_no_duplicate_text(rows):
    dup = [t for t, c in Counter(r["text"] for r in rows).items() if c > 1]
    assert not dup


def test_size(rows):
    assert len(rows) >= 600
    splits = Counter(r["split"] for r in rows)
    assert splits["test"] >= 60
    assert splits["dev"] >= 1
    assert splits["train"] >= 0.7 * len(rows)


def assert_annotations_valid(rows, library_ids):
    for r in rows:
        toks = r["text"].split()
        gs = r["gestures"]
        assert len(gs) <= 3, r["id"]
        assert len({g["word_index"] for g in gs}) == len(gs), r["id"]
        for g in gs:
            assert set(g) == {"word_index", "word", "id"}, r["id"]
            assert g["id"] in library_ids, (r["id"], g["id"])
            i = g["word_index"]
            assert isinstance(i, int) and 0 <= i < len(toks), r["id"]
            assert g["word"] == toks[i].strip(PUNCT), (r["id"], g["word"], toks[i])
            assert g["word"], r["id"]
        idx = [g["word_index"] for g in gs]
        assert idx == sorted(idx), r["id"]


def test_annotations_valid(rows, library_ids):
    assert_annotations_valid(rows, library_ids)


def test_many_sentences_without_gesture(rows):
    empty = sum(1 for r in rows if not r["gestures"])
    assert empty >= 0.30 * len(rows)
    assert empty <= 0.50 * len(rows)


def test_density(rows):
    words = sum(len(r["text"].split()) for r in rows)
    n = sum(len(r["gestures"]) for r in rows)
    assert 3.0 <= 100 * n / words <= 8.0


def test_every_gesture_covered(rows, library_ids):
    total = Counter(g["id"] for r in rows for g in r["gestures"])
    train = Counter(g["id"] for r in rows if r["split"] == "train" for g in r["gestures"])
    few = {i: total[i] for i in library_ids if total[i] < 3}
    assert not few, few
    few_train = {i: train[i] for i in library_ids if train[i] < 2}
    assert not few_train, few_train


def test_splits_disjoint_texts(rows):
    by = {s: {r["text"].lower() for r in rows if r["split"] == s} for s in SPLITS}
    assert not by["test"] & by["train"]
    assert not by["dev"] & by["train"]


BENCHMARK_DATA = CORPUS.parents[4] / "benchmarks" / "data"


def read_benchmark_rows(name: str) -> list[dict]:
    path = BENCHMARK_DATA / name
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_more_training_sentences_fit_the_corpus(rows, library_ids):
    """benchmarks/data/retrieval_more_train.jsonl extends the train split only: valid
    annotations, new ids and texts, none of them a dev or test sentence."""
    more = read_benchmark_rows("retrieval_more_train.jsonl")
    assert len(more) > 1000 and {r["split"] for r in more} == {"train"}
    assert_annotations_valid(more, library_ids)
    assert not {r["id"] for r in more} & {r["id"] for r in rows}
    texts = [r["text"].lower() for r in more]
    assert len(set(texts)) == len(texts)
    assert not set(texts) & {r["text"].lower() for r in rows}


@pytest.mark.parametrize("name", ["second", "third"])
def test_blind_annotation_covers_the_held_out_sentences(rows, library_ids, name):
    """benchmarks/annotator_agreement.py scores these against the reference sentence by
    sentence: each must annotate every dev and test sentence, on its exact text."""
    held = {r["id"]: r for r in rows if r["split"] != "train"}
    annotated = read_benchmark_rows(f"{name}_annotation_heldout.jsonl")
    assert sorted(a["id"] for a in annotated) == sorted(held)
    for a in annotated:
        assert (a["text"], a["split"]) == (held[a["id"]]["text"], held[a["id"]]["split"]), a["id"]
        toks = a["text"].split()
        assert len(a["gestures"]) <= 3, a["id"]
        for g in a["gestures"]:
            assert g["id"] in library_ids and 0 <= g["word_index"] < len(toks), a["id"]
