"""Word timings from TextGrid and JSON, as the dataset readers see them."""

from __future__ import annotations

import json

import pytest

from fakes.transcript import WORDS, write_textgrid
from semgest.audio.transcript import read_transcript
from semgest.errors import SemgestError


def read_words(path):
    return [(w.word, w.start, w.end) for w in read_transcript(path)]


def test_textgrid_words_tier_drops_empty_intervals(tmp_path):
    path = write_textgrid(tmp_path / "a.TextGrid")
    assert read_words(path) == [(w, s, e) for s, e, w in WORDS]


def test_real_beat2_textgrid(beat2_dir):
    words = read_words(beat2_dir / "2_scott_0_1_1.TextGrid")
    assert len(words) > 150 and words[0] == ("the", 1.42, 1.52)
    assert all(s <= e for _, s, e in words)


def test_broken_textgrid_names_the_file(tmp_path):
    (tmp_path / "bad.TextGrid").write_text("File type = nonsense\n")
    with pytest.raises(SemgestError, match=r"bad\.TextGrid"):
        read_words(tmp_path / "bad.TextGrid")


def test_json_words_as_a_list_or_under_words(tmp_path):
    items = [{"word": "hi", "start": 0.1, "end": 0.3}, {"word": "there", "start": 0.3, "end": 1}]
    (tmp_path / "a.json").write_text(json.dumps(items))
    (tmp_path / "b.json").write_text(json.dumps({"words": items}))
    expected = [("hi", 0.1, 0.3), ("there", 0.3, 1.0)]
    assert read_words(tmp_path / "a.json") == expected == read_words(tmp_path / "b.json")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "not valid JSON"),
        ('{"frames": []}', "expected a list"),
        ('[{"word": "a", "start": 0, "end": 1}, 3]', r"\$\[1\]: expected an object"),
        ('[{"word": "a", "start": "x", "end": 1}]', r"\$\[0\]\.start: time must be a finite"),
        ('[{"word": 5, "start": 0, "end": 1}]', r"\$\[0\]: expected an object with a string"),
        ('[{"word": "a", "start": 2, "end": 1}]', "ends .* before it starts"),
    ],
)
def test_json_word_errors_name_file_and_item(tmp_path, content, message):
    path = tmp_path / "w.json"
    path.write_text(content)
    with pytest.raises(SemgestError, match=message) as info:
        read_words(path)
    assert "w.json" in str(info.value)
