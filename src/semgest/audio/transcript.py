"""Transcripts as one type, :class:`Words`, read from the formats speech tools write.

``read_transcript(path)`` dispatches on the extension:

* ``.TextGrid``: Praat, the interval tier named ``words`` (any case); empty intervals
  (pauses) are dropped.
* ``.json``: a list of ``{"word", "start", "end"}``, the same under a ``"words"`` key, or
  the Whisper / WhisperX layout ``{"segments": [{"words": [{"word", "start", "end"}]}]}``
  (a segment without word times has its text spread over the segment; a word without
  times is placed between its neighbours).
* ``.srt`` / ``.vtt``: each cue's text split into words, spread over the cue in
  proportion to their character counts.
* anything else (``.txt``): plain text, words without times.

Words keep their punctuation as written ("world."); :func:`normalize_word` gives the bare
lowercase form for comparisons.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from praatio import textgrid

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic


@dataclass(frozen=True)
class Word:
    word: str
    start: float | None = None  # seconds
    end: float | None = None

    @property
    def has_time(self) -> bool:
        return self.start is not None and self.end is not None

    @property
    def mid(self) -> float | None:
        return None if not self.has_time else 0.5 * (self.start + self.end)


class Words(Sequence[Word]):
    """An immutable sequence of :class:`Word`, in speaking order."""

    def __init__(self, words: Sequence[Word] = ()):
        self._words = tuple(words)

    def __getitem__(self, i):
        return Words(self._words[i]) if isinstance(i, slice) else self._words[i]

    def __len__(self) -> int:
        return len(self._words)

    def __eq__(self, other) -> bool:
        return isinstance(other, Words) and self._words == other._words

    def __repr__(self) -> str:
        return f"Words({list(self._words)!r})"

    @classmethod
    def from_text(cls, text: str) -> Words:
        return cls(Word(w) for w in text.split())

    @property
    def text(self) -> str:
        return " ".join(w.word for w in self._words)

    @property
    def has_times(self) -> bool:
        return bool(self._words) and all(w.has_time for w in self._words)

    def to_json(self) -> list[dict]:
        return [{"word": w.word, "start": _round(w.start), "end": _round(w.end)}
                for w in self._words]

    def save_json(self, path: str | Path) -> None:
        write_text_atomic(path, json.dumps(self.to_json(), indent=1, ensure_ascii=False) + "\n")


def _round(t: float | None) -> float | None:
    return None if t is None else round(float(t), 4)


_PUNCT = re.compile(r"[^\w']+")


def normalize_word(word: str) -> str:
    """Lowercase, without surrounding punctuation: ``"World!"`` -> ``"world"``."""
    return _PUNCT.sub("", word.lower()).strip("'")


# --- sentences ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Sentence:
    """Words ``[start_index, end_index)`` of the transcript it was split from."""

    start_index: int
    end_index: int
    words: Words

    @property
    def text(self) -> str:
        return self.words.text


_SENTENCE_END = re.compile(r"[.!?…]+[\"'”’)\]]*$")


def split_sentences(words: Words, max_pause_s: float = 0.7, max_words: int | None = None
                    ) -> list[Sentence]:
    """Split after a word ending in ``.``/``!``/``?``, at a pause longer than ``max_pause_s``
    (when times are known: transcripts like TextGrids carry no punctuation), and, with
    ``max_words``, before a sentence grows longer than that."""
    sentences, start = [], 0
    for i, w in enumerate(words):
        nxt = words[i + 1] if i + 1 < len(words) else None
        ends = nxt is None or bool(_SENTENCE_END.search(w.word))
        if nxt is not None and w.end is not None and nxt.start is not None:
            ends = ends or nxt.start - w.end > max_pause_s
        if max_words is not None and i + 1 - start >= max_words:
            ends = True
        if ends:
            sentences.append(Sentence(start, i + 1, words[start : i + 1]))
            start = i + 1
    return sentences


# --- limits --------------------------------------------------------------------------------

MAX_TRANSCRIPT_BYTES = 20_000_000  # some 3 million words: days of speech
MAX_WORD_CHARS = 100  # longer than any word; a URL or a run of text without spaces
MAX_WORDS_PER_SECOND = 10.0  # fast speech is 4 to 6; lists and numbers reach 8
MIN_AUDIO_WORDS = 20  # any recording may hold this many words
TIME_SLACK_S = 1.0  # word times may pass the end of the audio by this much


def check_words(words: Words, path: str | Path | None = None) -> Words:
    """``words`` if every word is at most :data:`MAX_WORD_CHARS` long and their times run
    in order; overlaps between neighbours are trimmed with a warning. Raises
    :class:`SemgestError` for a too-long word or a word that starts before the one before."""
    for i, w in enumerate(words):
        if len(w.word) > MAX_WORD_CHARS:
            raise SemgestError(f"word {i + 1} is {len(w.word)} characters long (at most "
                               f"{MAX_WORD_CHARS}): is the text missing its spaces?",
                               path=path, where=f"word {i + 1}")
    return _trim_overlaps(words, path)


def _trim_overlaps(words: Words, path) -> Words:
    out, trimmed = list(words), []
    for i in range(1, len(out)):
        prev, cur = out[i - 1], out[i]
        if not (prev.has_time and cur.has_time):
            continue
        if cur.start < prev.start:
            raise SemgestError(
                f"word {i + 1} {cur.word[:30]!r} starts at {cur.start:g} s, before word {i} "
                f"{prev.word[:30]!r} ({prev.start:g} s): word times must be in speaking order",
                path=path, where=f"word {i + 1}")
        if cur.start < prev.end:
            out[i - 1] = Word(prev.word, prev.start, cur.start)
            trimmed.append(i)
    if trimmed:
        warnings.warn(f"{path or 'transcript'}: {len(trimmed)} word(s) overlap the next word "
                      f"(first: word {trimmed[0]}); their ends were trimmed", stacklevel=3)
    return Words(out)


def check_against_audio(words: Words, duration_s: float, path: str | Path | None = None
                        ) -> Words:
    """Refuse a transcript that cannot belong to ``duration_s`` seconds of audio: more
    than :data:`MAX_WORDS_PER_SECOND` words a second (beyond a few), or a first word
    after the end. Call it before any model runs: its cost grows with the word count."""
    allowed = max(MIN_AUDIO_WORDS, math.ceil(MAX_WORDS_PER_SECOND * duration_s))
    if len(words) > allowed:
        raise SemgestError(f"{len(words)} words for {duration_s:.1f} s of audio (at most "
                           f"{allowed}): is this the transcript of that recording?", path=path)
    # Words past the end are dropped later with a warning, keeping the rest; a transcript
    # that starts after the audio ends cannot be this recording's.
    first = words[0] if len(words) else None
    if first is not None and first.start is not None and first.start > duration_s + TIME_SLACK_S:
        raise SemgestError(f"the first word starts at {first.start:g} s, after the "
                           f"{duration_s:.1f} s of audio: is this the transcript of that "
                           "recording?", path=path, where="word 1")
    return words


# --- readers -------------------------------------------------------------------------------


def read_transcript(path: str | Path, audio_duration_s: float | None = None) -> Words:
    """Read a transcript file, choosing the reader by extension (see the module doc).

    With ``audio_duration_s`` the words are also checked against that recording
    (:func:`check_against_audio`). Every problem is a :class:`SemgestError`."""
    path = Path(path)
    if not path.is_file():
        raise SemgestError("transcript file does not exist", path=path)
    suffix = path.suffix.lower()
    reader = {".textgrid": read_textgrid, ".json": read_json, ".srt": read_subtitles,
              ".vtt": read_subtitles}.get(suffix, read_text)
    words = check_words(reader(path), path)
    if not words:
        raise SemgestError("transcript holds no words", path=path)
    if audio_duration_s is not None:
        check_against_audio(words, audio_duration_s, path)
    return words


def _read_text_file(path: Path) -> str:
    try:
        size = path.stat().st_size
        if size > MAX_TRANSCRIPT_BYTES:
            raise SemgestError(f"transcript is {size} bytes, more than the "
                               f"{MAX_TRANSCRIPT_BYTES} supported", path=path)
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as err:
        raise SemgestError(f"transcript is not UTF-8 text (byte {err.start})",
                           path=path) from None
    except OSError as err:
        raise SemgestError(f"transcript cannot be read ({err.strerror or err})",
                           path=path) from None


def read_text(path: str | Path) -> Words:
    return Words.from_text(_read_text_file(Path(path)))


def read_textgrid(path: str | Path, tier: str = "words") -> Words:
    path = Path(path)
    _read_text_file(path)  # size and encoding checks before praatio parses it
    try:
        tg = textgrid.openTextgrid(str(path), includeEmptyIntervals=False)
        names = {name.lower(): name for name in tg.tierNames}
        if tier.lower() not in names:
            raise SemgestError(f"no tier named {tier!r} (tiers: {list(tg.tierNames)[:10]})",
                               path=path)
        entries = tg.getTier(names[tier.lower()]).entries
    except SemgestError:
        raise
    except Exception as err:  # praatio raises assorted types for malformed files
        raise SemgestError(f"not a readable Praat TextGrid: {str(err)[:200]}",
                           path=path) from None
    words = []
    for k, e in enumerate(entries):
        start, end = float(e.start), float(e.end)
        if not (math.isfinite(start) and math.isfinite(end) and 0 <= start <= end):
            raise SemgestError(f"interval {k + 1} {e.label[:30]!r} has times {start} to {end}",
                               path=path, where=f"tier {tier!r}")
        if e.label.strip():
            words.append(Word(e.label.strip(), start, end))
    return Words(words)


def read_json(path: str | Path) -> Words:
    path = Path(path)
    try:
        doc = json.loads(_read_text_file(path))
    except json.JSONDecodeError as err:
        raise SemgestError(f"not valid JSON: {err}", path=path) from None
    except RecursionError:
        raise SemgestError("JSON nested too deeply", path=path) from None
    if isinstance(doc, dict) and "segments" in doc:
        return _whisper_words(doc["segments"], path)
    if isinstance(doc, dict) and "words" in doc:
        doc = doc["words"]
    if not isinstance(doc, list):
        raise SemgestError("expected a list of {word, start, end}, an object with 'words', "
                           "or a Whisper object with 'segments'", path=path)
    return _fill_missing_times(_json_word_list(doc, path, "$"))


def _time(value, path: Path, where: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SemgestError(f"time must be a finite number of seconds, got {value!r}",
                           path=path, where=where)
    return float(value)


def _json_word_list(items: list, path: Path, where: str) -> list[Word]:
    words = []
    for i, item in enumerate(items):
        at = f"{where}[{i}]"
        if not isinstance(item, dict) or not isinstance(item.get("word", item.get("text")), str):
            raise SemgestError("expected an object with a string 'word'", path=path, where=at)
        text = item.get("word", item.get("text")).strip()
        start, end = _time(item.get("start"), path, at + ".start"), _time(
            item.get("end"), path, at + ".end")
        if start is not None and end is not None and end < start:
            raise SemgestError(f"word ends ({end}) before it starts ({start})",
                               path=path, where=at)
        if text:
            words.append(Word(text, start, end))
    return words


def _whisper_words(segments, path: Path) -> Words:
    if not isinstance(segments, list):
        raise SemgestError("'segments' must be a list", path=path, where="segments")
    words: list[Word] = []
    for i, seg in enumerate(segments):
        at = f"segments[{i}]"
        if not isinstance(seg, dict):
            raise SemgestError("expected a segment object", path=path, where=at)
        if isinstance(seg.get("words"), list) and seg["words"]:
            words += _json_word_list(seg["words"], path, at + ".words")
        elif isinstance(seg.get("text"), str):
            start, end = _time(seg.get("start"), path, at), _time(seg.get("end"), path, at)
            words += _spread(seg["text"].split(), start, end)
    return _fill_missing_times(words)


def _fill_missing_times(words: list[Word]) -> Words:
    """Place untimed words (WhisperX leaves numbers untimed) evenly between timed
    neighbours; a wholly untimed list stays untimed."""
    timed = [i for i, w in enumerate(words) if w.has_time]
    if not timed or len(timed) == len(words):
        return Words(words)
    out = list(words)
    i = 0
    while i < len(out):
        if out[i].has_time:
            i += 1
            continue
        j = i
        while j < len(out) and not out[j].has_time:
            j += 1
        left = out[i - 1].end if i > 0 else out[j].start
        right = out[j].start if j < len(out) else out[i - 1].end
        out[i:j] = _spread([w.word for w in out[i:j]], left, right)
        i = j
    return Words(out)


def _spread(tokens: list[str], start: float | None, end: float | None) -> list[Word]:
    """Words over [start, end], each given time in proportion to its character count."""
    if start is None or end is None:
        return [Word(t) for t in tokens]
    total = sum(len(t) for t in tokens) or 1
    out, t = [], start
    for tok in tokens:
        dt = (end - start) * len(tok) / total
        out.append(Word(tok, t, t + dt))
        t += dt
    return out


_CUE_TIME = re.compile(
    r"^\s*(?:(\d+):)?(\d{1,2}):(\d{1,2})(?:[.,](\d{1,3}))?\s*-->\s*"
    r"(?:(\d+):)?(\d{1,2}):(\d{1,2})(?:[.,](\d{1,3}))?(?:\s.*)?$"
)
_TAG = re.compile(r"<[^>]*>|\{\\[^}]*\}")


def _seconds(h, m, s, frac) -> float:
    return int(h or 0) * 3600 + int(m) * 60 + int(s) + int((frac or "0").ljust(3, "0")) / 1000


def read_subtitles(path: str | Path) -> Words:
    """SRT or WebVTT: cue timing lines ``start --> end`` followed by text lines, up to a
    blank line. A timing line that does not parse is an error naming its line: its words
    would otherwise be lost."""
    path = Path(path)
    words: list[Word] = []
    lines = _read_text_file(path).replace("\r\n", "\n").replace("\r", "\n").split("\n")
    i, cues = 0, 0
    while i < len(lines):
        line = lines[i]
        if "-->" not in line:
            i += 1
            continue
        m = _CUE_TIME.match(line)
        if not m:
            raise SemgestError(f"cue timing not understood: {line.strip()[:60]!r} "
                               "(expected e.g. 00:00:03,000 --> 00:00:04,500)",
                               path=path, where=f"line {i + 1}")
        start, end = _seconds(*m.groups()[:4]), _seconds(*m.groups()[4:])
        if end < start:
            raise SemgestError(f"cue ends before it starts: {line.strip()[:60]!r}",
                               path=path, where=f"line {i + 1}")
        text, i = [], i + 1
        while i < len(lines) and lines[i].strip() and "-->" not in lines[i]:
            text.append(lines[i])
            i += 1
        cues += 1
        words += _spread(_TAG.sub("", " ".join(text)).split(), start, end)
    if not cues:
        raise SemgestError("no subtitle cues (lines 'start --> end') found", path=path)
    return Words(words)
