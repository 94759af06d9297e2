"""The words of a synthesis and their times: as given (a transcript file, a text or words),
recognised from the audio, or force-aligned to it."""

from __future__ import annotations

import warnings
from pathlib import Path

from semgest.audio import asr
from semgest.audio.align import align
from semgest.audio.transcript import Words, check_against_audio, check_words, read_transcript
from semgest.errors import SemgestError


def given_words(transcript, text: str | None, words: Words | None,
                duration_s: float | None = None) -> Words:
    """The transcript's words as given (times or not), checked against ``duration_s`` of
    audio when known; empty, with a warning, when none."""
    if sum(x is not None for x in (transcript, text, words)) > 1:
        raise SemgestError("give one of a transcript file, a text or words, not several")
    if transcript is not None:
        words = read_transcript(transcript, audio_duration_s=duration_s)
    elif text is not None:
        words = Words.from_text(text)
        if not len(words):
            raise SemgestError("the --text is empty")
        words = check_words(words)
        if duration_s is not None:
            words = check_against_audio(words, duration_s)
    if words is None:
        warnings.warn("no transcript: rhythmic gestures only (give --transcript or --text "
                      "for semantic gestures)", stacklevel=3)
        return Words()
    return words


def recognised_words(audio: Path) -> Words:
    """The words spoken in ``audio`` by offline speech recognition; none, with a warning,
    when the recogniser is not installed or hears no words."""
    if not asr.available():
        warnings.warn("no transcript, and speech recognition is not installed (pip install "
                      "'semgest[asr]'): rhythmic gestures only; give --transcript or --text "
                      "for semantic gestures", stacklevel=3)
        return Words()
    words = asr.transcribe(audio)
    if not len(words):
        warnings.warn("no transcript, and no words were recognised in the audio: rhythmic "
                      "gestures only", stacklevel=3)
    return words


def timed_words(audio: Path, words: Words) -> Words:
    """``words`` with times: as given, or force-aligned to ``audio`` (same words, in order)."""
    if not len(words) or words.has_times:
        return words
    timed = align(audio, words).words
    if len(timed) != len(words):
        raise SemgestError(f"forced alignment returned {len(timed)} words for {len(words)}",
                           audio)
    return timed


def check_words_fit(words: Words, duration: float, audio: Path) -> None:
    """A warning when the words run well past the end of the audio."""
    ends = [w.end for w in words if w.end is not None]
    if ends and max(ends) > duration + 0.5:
        late = sum(1 for w in words if w.start is not None and w.start >= duration)
        warnings.warn(f"the transcript runs {max(ends) - duration:.1f} s past the end of "
                      f"{audio.name} ({late} words start after it): does it belong to this "
                      "audio?", stacklevel=3)
