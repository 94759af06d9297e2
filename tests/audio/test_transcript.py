import itertools
import json

import pytest

from semgest.audio.transcript import (
    Word,
    Words,
    normalize_word,
    read_transcript,
    split_sentences,
)
from semgest.errors import SemgestError

TEXTGRID = """File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2.0
tiers? <exists>
size = 1
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 2.0
        intervals: size = 4
        intervals [1]:
            xmin = 0
            xmax = 0.5
            text = ""
        intervals [2]:
            xmin = 0.5
            xmax = 0.9
            text = "hello"
        intervals [3]:
            xmin = 0.9
            xmax = 1.5
            text = "world"
        intervals [4]:
            xmin = 1.5
            xmax = 2.0
            text = ""
"""


def test_textgrid_drops_empty_intervals(tmp_path):
    (tmp_path / "a.TextGrid").write_text(TEXTGRID)
    words = read_transcript(tmp_path / "a.TextGrid")
    assert words == Words([Word("hello", 0.5, 0.9), Word("world", 0.9, 1.5)])


def test_textgrid_without_words_tier(tmp_path):
    (tmp_path / "a.TextGrid").write_text(TEXTGRID.replace('"words"', '"phones"'))
    with pytest.raises(SemgestError, match="phones"):
        read_transcript(tmp_path / "a.TextGrid")


def test_beat2_textgrid(beat2_dir):
    words = read_transcript(beat2_dir / "2_scott_0_1_1.TextGrid")
    assert len(words) > 150 and words.has_times
    assert words[0] == Word("the", 1.42, 1.52)
    assert all(a.end <= b.start + 1e-9 for a, b in itertools.pairwise(words))


def test_json_list_and_round_trip(tmp_path):
    words = Words([Word("Hi,", 0.1, 0.3), Word("there.", 0.35, 0.8)])
    words.save_json(tmp_path / "w.json")
    assert json.loads((tmp_path / "w.json").read_text())[0] == {
        "word": "Hi,", "start": 0.1, "end": 0.3}
    assert read_transcript(tmp_path / "w.json") == words


def test_whisper_and_whisperx_layouts(tmp_path):
    doc = {"text": " One two 3.", "segments": [
        {"start": 0.0, "end": 2.0, "text": " One two 3.", "words": [
            {"word": " One", "start": 0.0, "end": 0.4, "probability": 0.9},
            {"word": " two", "start": 0.5, "end": 0.9},
            {"word": "3."},  # WhisperX leaves numerals untimed
            {"word": "four", "start": 1.5, "end": 2.0}]},
        {"start": 2.0, "end": 3.0, "text": "ab abcd"}]}  # a segment without words
    (tmp_path / "w.json").write_text(json.dumps(doc))
    words = read_transcript(tmp_path / "w.json")
    assert [w.word for w in words] == ["One", "two", "3.", "four", "ab", "abcd"]
    assert words[2].start == pytest.approx(0.9) and words[2].end == pytest.approx(1.5)
    assert words[4].end == pytest.approx(2 + 1 / 3)
    assert words.has_times


@pytest.mark.parametrize("doc", ['{"words": 3}', '[{"start": 1}]',
                                 '[{"word": "a", "start": "x", "end": 1}]',
                                 '[{"word": "a", "start": 2, "end": 1}]', "[1, 2"])
def test_bad_json(tmp_path, doc):
    (tmp_path / "w.json").write_text(doc)
    with pytest.raises(SemgestError, match=r"w\.json"):
        read_transcript(tmp_path / "w.json")


SRT = """1
00:00:01,000 --> 00:00:02,000
<i>ab</i> abc

2
00:00:03,500 --> 00:00:04,000
Yes!
"""

VTT = """WEBVTT

NOTE a comment

intro
00:01.000 --> 00:02.000 align:start
ab abc

00:00:03.500 --> 00:00:04.000
Yes!
"""


@pytest.mark.parametrize(("name", "text"), [("s.srt", SRT), ("s.vtt", VTT)])
def test_subtitles_spread_by_characters(tmp_path, name, text):
    (tmp_path / name).write_text(text)
    words = read_transcript(tmp_path / name)
    assert [w.word for w in words] == ["ab", "abc", "Yes!"]
    assert words[0].start == pytest.approx(1.0) and words[0].end == pytest.approx(1.4)
    assert words[1].end == pytest.approx(2.0)
    assert (words[2].start, words[2].end) == (pytest.approx(3.5), pytest.approx(4.0))


def test_plain_text_and_sentences(tmp_path):
    (tmp_path / "t.txt").write_text("Hello there, world. How are you?\nFine!  Thanks")
    words = read_transcript(tmp_path / "t.txt")
    assert not words.has_times and len(words) == 8
    sentences = split_sentences(words)
    assert [(s.start_index, s.end_index) for s in sentences] == [(0, 3), (3, 6), (6, 7), (7, 8)]
    assert sentences[1].text == "How are you?"
    assert [len(s.words) for s in split_sentences(words, max_words=2)] == [2, 1, 2, 1, 1, 1]


def test_sentences_split_at_long_pauses():
    words = Words([Word("a", 0, 0.2), Word("b", 0.3, 0.5), Word("c", 1.5, 1.7)])
    assert [(s.start_index, s.end_index) for s in split_sentences(words)] == [(0, 2), (2, 3)]


def test_empty_or_missing_transcripts(tmp_path):
    (tmp_path / "e.txt").write_text("  \n ")
    with pytest.raises(SemgestError, match="no words"):
        read_transcript(tmp_path / "e.txt")
    with pytest.raises(SemgestError, match="does not exist"):
        read_transcript(tmp_path / "none.srt")
    (tmp_path / "b.txt").write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(SemgestError, match="UTF-8"):
        read_transcript(tmp_path / "b.txt")


def test_normalize_word():
    assert normalize_word("World!") == "world"
    assert normalize_word("don't") == "don't"
    assert normalize_word("'quoted'") == "quoted"
