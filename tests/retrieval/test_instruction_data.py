"""Instruction data built from a library's example sentences, and corpus reading."""

import json

import numpy as np
import pytest

from semgest.errors import SemgestError
from semgest.retrieval import corpus
from semgest.retrieval.corpus import hashed_split, library_examples, load_corpus


class G:
    def __init__(self, gid, label, meaning, examples):
        self.id, self.label, self.description, self.meaning = gid, label, "", meaning
        self.examples = examples


def fake_embed(texts):
    """Words that share their first letter are 'similar'."""
    out = np.zeros((len(texts), 26), dtype=np.float32)
    for i, t in enumerate(texts):
        out[i, (ord(t.strip().lower()[0]) - 97) % 26] = 1.0
    return out


def test_trigger_is_the_closest_content_word(monkeypatch):
    import semgest.library.embedding as embedding

    monkeypatch.setattr(embedding, "embed_texts", fake_embed)
    gestures = [G("big", "BIG", "large", ["It was a very large house."]),
                G("stop", "HALT", "halt", ["Please halt right there."])]
    examples = library_examples(gestures)
    assert [(e.words[e.gestures[0][0]], e.gestures[0][1]) for e in examples] == [
        ("large", "big"), ("halt", "stop")]
    assert {e.split for e in examples} == {"train"}


def test_hashed_split_is_fixed_and_mixed():
    texts = [f"sentence number {i}" for i in range(400)]
    splits = [hashed_split(t) for t in texts]
    assert splits == [hashed_split(t) for t in texts]
    assert 30 < splits.count("test") < 90 and splits.count("dev") > 15


def test_corpus_rows_are_checked(tmp_path):
    path = tmp_path / "c.jsonl"
    row = {"id": "1", "split": "train", "genre": "talk", "text": "I am big.",
           "gestures": [{"word_index": 2, "word": "big", "id": "big"}]}
    path.write_text(json.dumps(row) + "\n")
    assert load_corpus(path, {"big"})[0].gestures == [(2, "big")]
    with pytest.raises(SemgestError, match="unknown gesture"):
        load_corpus(path, {"small"})
    row["gestures"][0]["word_index"] = 9
    path.write_text(json.dumps(row) + "\n")
    with pytest.raises(SemgestError, match="outside"):
        load_corpus(path)


def test_the_shipped_corpus_fits_the_default_library():
    if not corpus.CORPUS_PATH.is_file():
        pytest.skip("corpus not written yet")
    from semgest.library import load_library

    ids = {g.id for g in load_library(check_clips=False).gestures}
    rows = load_corpus(gesture_ids=ids)
    assert {e.split for e in rows} == {"train", "dev", "test"}
