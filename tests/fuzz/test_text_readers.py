"""Transcript (TextGrid, JSON, SRT, VTT, text) and library YAML readers under bad input."""

from __future__ import annotations

import json
import warnings

import pytest
import yaml
from fuzz_tools import attempt, bvh_text, mutate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from semgest.audio.transcript import MAX_WORD_CHARS, read_transcript
from semgest.errors import SemgestError, printable
from semgest.library import list_text, load_library, show_text

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
AUDIO_S = 5.0

VALID = {
    ".json": json.dumps([{"word": "hello", "start": 0.1, "end": 0.4},
                         {"word": "world", "start": 0.5, "end": 0.9}]),
    ".srt": "1\n00:00:00,100 --> 00:00:01,000\nhello there\n\n2\n00:00:01,200 --> "
            "00:00:02,000\n<i>general</i> kenobi\n",
    ".vtt": "WEBVTT\n\n00:00.100 --> 00:01.000\nhello there\n\n00:01.200 --> 00:02.000\nyou\n",
    ".TextGrid": 'File type = "ooTextFile"\nObject class = "TextGrid"\n\nxmin = 0\nxmax = 2\n'
                'tiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = '
                '"IntervalTier"\n        name = "words"\n        xmin = 0\n        xmax = 2\n'
                '        intervals: size = 2\n        intervals [1]:\n            xmin = 0\n'
                '            xmax = 1\n            text = "hello"\n        intervals [2]:\n'
                '            xmin = 1\n            xmax = 2\n            text = "world"\n',
    ".txt": "hello world, this is plain text.\n",
}


def read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # overlap repairs warn; they are not failures
        return read_transcript(path, audio_duration_s=AUDIO_S)


@pytest.mark.parametrize("suffix", sorted(VALID))
def test_valid_transcripts_read(tmp_path, suffix):
    path = tmp_path / f"t{suffix}"
    path.write_text(VALID[suffix])
    assert len(attempt(f"transcript {suffix}", read, path)) >= 2


@pytest.mark.parametrize("suffix", sorted(VALID))
@FUZZ
@given(seed=st.integers(0, 2**32 - 1))
def test_transcripts_mutated(tmp_path_factory, suffix, seed):
    path = tmp_path_factory.mktemp("t") / f"t{suffix}"
    path.write_bytes(mutate(VALID[suffix].encode(), seed))
    words = attempt(f"transcript {suffix}", read, path)
    if not isinstance(words, SemgestError):
        assert all(len(w.word) <= MAX_WORD_CHARS for w in words)
        starts = [w.start for w in words if w.start is not None]
        assert starts == sorted(starts)


HAND_MADE = {
    "deep.json": "[" * 100_000 + "]" * 100_000,
    "huge-word.txt": "a" * 1_000_000,
    "too-many-words.txt": "word " * 50_000,
    "late.json": json.dumps([{"word": "late", "start": 100.0, "end": 101.0}]),
    "nan.json": '[{"word": "x", "start": NaN, "end": 1}]',
    "string-time.json": json.dumps([{"word": "x", "start": "0", "end": 1}]),
    "unsorted.json": json.dumps([{"word": "b", "start": 2.0, "end": 2.5},
                                 {"word": "a", "start": 0.0, "end": 0.5}]),
    "not-utf8.srt": b"1\n00:00:01,000 --> 00:00:02,000\n\xff\xfe bad\n",
    "bad-cue.srt": "1\n00:00:3,000 --> 00:00:04,000\nthree\n\n2\n00:0a:05,000 --> "
                   "00:00:06,000\nlost words\n",
    "backwards.vtt": "WEBVTT\n\n00:02.000 --> 00:01.000\nback\n",
    "no-cues.srt": "just text\n",
    "bad.TextGrid": 'File type = "ooTextFile"\nObject class = "TextGrid"\nxmin = 0\n',
    "whisper-bad.json": json.dumps({"segments": [{"words": [{"word": 3}]}]}),
    "empty.txt": "",
    "controls.txt": "\x00\x1b[2J \u202e",
}


@pytest.mark.parametrize("name", sorted(HAND_MADE))
def test_transcripts_hand_made(tmp_path, name):
    path = tmp_path / name
    data = HAND_MADE[name]
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    result = attempt("transcript " + path.suffix, read, path)
    assert isinstance(result, SemgestError) or name == "controls.txt", name


def test_srt_cue_with_one_digit_seconds_keeps_its_words(tmp_path):
    path = tmp_path / "t.srt"
    path.write_text("1\n00:00:3,000 --> 00:00:04,000\nthree words here\n")
    assert [w.word for w in read_transcript(path)] == ["three", "words", "here"]


def test_srt_cue_that_cannot_be_parsed_names_its_line(tmp_path):
    path = tmp_path / "t.srt"
    path.write_text("1\n00:00:01,000 --> 00:00:02,000\nok\n\n2\n0:x:05 --> 00:00:06,000\nb\n")
    with pytest.raises(SemgestError, match="line 6"):
        read_transcript(path)


def test_overlapping_words_are_trimmed_with_a_warning(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(json.dumps([{"word": "a", "start": 0.0, "end": 1.0},
                                {"word": "b", "start": 0.5, "end": 1.5}]))
    with pytest.warns(UserWarning, match="overlap"):
        words = read_transcript(path)
    assert words[0].end == 0.5 and words[1].start == 0.5


# -- library YAML ----------------------------------------------------------------------------
GESTURE = {"id": "wave", "label": "WAVE", "description": "a wave", "meaning": "hello",
           "examples": ["hi there"], "source": "ours", "clips": [{"bvh": "clips/w.bvh"}]}


def library(tmp_path, text: str | bytes, clip: bool = True):
    (tmp_path / "clips").mkdir(parents=True, exist_ok=True)
    if clip:
        (tmp_path / "clips" / "w.bvh").write_text(bvh_text())
    (tmp_path / "inventory.yaml").write_bytes(text if isinstance(text, bytes) else text.encode())
    return tmp_path


def list_and_show(folder):
    lib = load_library(folder)
    return list_text(lib) + "\n".join(show_text(lib, g) for g in lib.ids)


def inventory(**gesture) -> str:
    return yaml.safe_dump({"name": "t", "gestures": [{**GESTURE, **gesture}]})


HAND_MADE_LIBRARIES = {
    "unsafe tag": "!!python/object/apply:os.system ['touch /tmp/semgest-pwned']\n",
    "billion laughs": "a: &a [x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
                      "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c]\n"
                      "e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n",
    "wrong types": yaml.safe_dump({"gestures": [{**GESTURE, "examples": 3, "clips": "x"}]}),
    "deep": "[" * 50_000 + "]" * 50_000,
    "not utf-8": b"name: \xff\xfe\ngestures: []\n",
    "climbs out": inventory(clips=[{"bvh": "../../../../../etc/passwd"}]),
    "absolute": inventory(clips=[{"bvh": "/etc/passwd"}]),
    "authored out": inventory(clips=[{"authored": "../../../etc/hostname#x"}]),
    "tempo string": inventory(clips=[{"bvh": "clips/w.bvh", "tempo": "fast"}]),
    "stroke nan": inventory(clips=[{"bvh": "clips/w.bvh", "stroke": [float("nan"), 1]}]),
    "not a mapping": "- 1\n- 2\n",
}


@pytest.mark.parametrize("name", sorted(HAND_MADE_LIBRARIES))
def test_library_hand_made(tmp_path, name):
    folder = library(tmp_path, HAND_MADE_LIBRARIES[name])
    err = attempt("library YAML", list_and_show, folder)
    assert isinstance(err, SemgestError), name
    assert "root:" not in str(err)  # never echoes a file outside the library


def test_symlinked_clip_out_of_the_library_is_refused(tmp_path):
    outside = tmp_path / "secret.bvh"
    outside.write_text("SECRET first line\n")
    folder = library(tmp_path / "lib", inventory(), clip=False)
    (folder / "clips" / "w.bvh").symlink_to(outside)
    err = attempt("library YAML", list_and_show, folder)
    assert isinstance(err, SemgestError) and "outside" in str(err)
    assert "SECRET" not in str(err)


def test_labels_with_terminal_escapes_are_printed_escaped(tmp_path):
    folder = library(tmp_path, inventory(label="RED\x1b[31m \u202eEVIL",
                                         description="line\rover"))
    text = list_and_show(folder)
    assert "\x1b" not in text and "\u202e" not in text and "\r" not in text
    assert "\\x1b[31m" in text and "\\u202e" in text
    assert printable("plain é 手") == "plain é 手"


@FUZZ
@given(st.integers(0, 2**32 - 1))
def test_library_mutated(tmp_path_factory, seed):
    folder = library(tmp_path_factory.mktemp("lib"), mutate(inventory().encode(), seed))
    attempt("library YAML", list_and_show, folder)


def test_assign_ids_keeps_comments_and_refuses_a_read_only_folder(tmp_path):
    import os

    from semgest.library.identifiers import assign_ids_in_folder

    body = yaml.safe_dump({"gestures": [GESTURE]}, sort_keys=False)
    text = "# our gestures, hand-made\nname: t  # the name\n" + body
    folder = library(tmp_path, text)
    assign_ids_in_folder(folder, "naive")
    written = (folder / "inventory.yaml").read_text()
    assert "# our gestures, hand-made" in written and "# the name" in written
    assert load_library(folder).gestures[0].semantic_id == "00"
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    folder.chmod(0o500)
    try:
        with pytest.raises(SemgestError, match="unchanged"):
            assign_ids_in_folder(folder, "naive")
    finally:
        folder.chmod(0o700)
