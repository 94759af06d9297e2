"""Word timings from TextGrid and JSON."""

from __future__ import annotations

import json

import pytest
from data_fakes import WORDS, write_textgrid
from praatio import textgrid

from semgest.data import read_words
from semgest.errors import SemgestError


def test_textgrid_words_tier_drops_empty_intervals(tmp_path):
    path = write_textgrid(tmp_path / "a.TextGrid")
    assert read_words(path) == [(w, s, e) for s, e, w in WORDS]


def test_textgrid_falls_back_to_a_tier_named_like_words(tmp_path):
    grid = textgrid.Textgrid()
    grid.addTier(textgrid.IntervalTier("Word", [(0.0, 0.5, "yes"), (0.5, 0.6, " ")], 0.0, 1.0))
    grid.save(str(tmp_path / "b.TextGrid"), format="short_textgrid", includeBlankSpaces=True)
    assert read_words(tmp_path / "b.TextGrid") == [("yes", 0.0, 0.5)]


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
        ('[{"word": "a", "start": 0}]', "item 0.*missing key 'end'"),
        ('[{"word": "a", "start": 0, "end": 1}, 3]', "item 1.*expected an object"),
        ('[{"word": "a", "start": "x", "end": 1}]', "'start' must be a finite number"),
        ('[{"word": 5, "start": 0, "end": 1}]', "'word' must be a string"),
        ('[{"word": "a", "start": 2, "end": 1}]', "before 'start'"),
    ],
)
def test_json_word_errors_name_file_and_item(tmp_path, content, message):
    path = tmp_path / "w.json"
    path.write_text(content)
    with pytest.raises(SemgestError, match=message) as info:
        read_words(path)
    assert "w.json" in str(info.value)


def test_unknown_word_file_type(tmp_path):
    with pytest.raises(SemgestError, match=r"'\.srt'"):
        read_words(tmp_path / "a.srt")
