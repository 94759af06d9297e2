"""Text in, live events out: our TTS speaks sentence by sentence while gestures stream.

Three threads: the reader splits incoming text (a string, or lines as an LLM writes them)
into sentences and starts each sentence's retrieval at once (one worker, in order; from
the second sentence on only once the first sentence's motion is out, so that on two cores
the first frames do not share them with work that can wait); the speaker synthesises
them one after another; the caller's thread runs the
:class:`~semgest.live.engine.LiveSession` on each spoken sentence as soon as it and its
placements are ready, and yields the events.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor, wait
from dataclasses import dataclass

import numpy as np

from semgest.audio.transcript import Word, Words, split_sentences
from semgest.audio.tts import SENTENCE_PAUSE_S, iter_speech
from semgest.errors import SemgestError
from semgest.live.engine import LiveSession

MAX_SENTENCE_WORDS = 30  # as our TTS cuts unpunctuated text
_END = object()


@dataclass
class SpeechChunk:
    """Speech from an outside TTS: samples, their rate and word times within the chunk."""

    audio: np.ndarray
    sample_rate: int
    words: list[Word]


def sentences_of(lines: Iterable[str]) -> Iterator[str]:
    """Sentences as soon as they are complete: a line's last words wait for the next line
    unless they end a sentence (an LLM may stop a line mid-sentence)."""
    pending: list[str] = []
    for line in lines:
        pending += line.split()
        if not pending:
            continue
        found = split_sentences(Words.from_text(" ".join(pending)), max_words=MAX_SENTENCE_WORDS)
        last_done = found[-1].text.rstrip().endswith((".", "!", "?", "…")) or \
            len(found[-1].words) >= MAX_SENTENCE_WORDS
        for sentence in found if last_done else found[:-1]:
            yield sentence.text
        pending = [] if last_done else [w.word for w in found[-1].words]
    if pending:
        yield " ".join(pending)


def _retrieve(models, options, text: str) -> list:
    if not options.semantic:
        return []
    retriever = models.retriever(options)
    if hasattr(retriever, "retrieve_many"):
        return retriever.retrieve_many([text])[0].placements
    return retriever.retrieve(text).placements


def _speak(text: str, engine: str):
    """One sentence: audio, rate and words (several TTS pieces joined with its pause)."""
    audio, words, rate = [], [], None
    t = 0.0
    for i, piece in enumerate(iter_speech(text, engine)):
        rate = piece.sample_rate
        if i:
            gap = np.zeros(round(SENTENCE_PAUSE_S * rate), np.float32)
            audio.append(gap)
            t += len(gap) / rate
        audio.append(piece.audio)
        words += [Word(w.word, w.start + t, w.end + t) for w in piece.words]
        t += len(piece.audio) / rate
    return np.concatenate(audio), rate, words


def _put_all(target: queue.Queue, items: Iterable, stop: threading.Event) -> None:
    try:
        for item in items:
            if stop.is_set():
                return
            target.put(item)
    except BaseException as exc:  # handed to the consumer, which raises it
        target.put(exc)
    target.put(_END)


def live_events(models, text_or_lines: str | Iterable[str], options, *,
                tts_engine: str = "auto", record_seams: bool = False) -> Iterator:
    """Speech and frame events for ``text_or_lines`` as our TTS speaks it (with
    ``record_seams``, the session keeps the seamless frames around each boundary)."""
    lines = [text_or_lines] if isinstance(text_or_lines, str) else text_or_lines
    stop = threading.Event()
    spoken: queue.Queue = queue.Queue(maxsize=4)  # bounded: memory stays bounded
    texts: queue.Queue = queue.Queue()
    first_done = threading.Event()  # the first sentence's motion is out
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="semgest-retrieval") as pool:
        def read() -> Iterator[tuple[str, Future]]:
            for i, sentence in enumerate(sentences_of(lines)):
                if i == 1:  # two cores: the first frames go before the next sentence's work
                    first_done.wait()
                yield sentence, pool.submit(_retrieve, models, options, sentence)

        def speak() -> Iterator:
            previous = None
            while (item := texts.get()) is not _END:
                if isinstance(item, BaseException):
                    raise item
                if previous is not None:  # two cores: the retrieval that is due goes first
                    wait([previous])
                yield (*item, *_speak(item[0], tts_engine))
                previous = item[1]

        threads = [threading.Thread(target=_put_all, args=(texts, read(), stop), daemon=True),
                   threading.Thread(target=_put_all, args=(spoken, speak(), stop), daemon=True)]
        for thread in threads:
            thread.start()
        session = LiveSession(models, options, pause_s=SENTENCE_PAUSE_S,
                              record_seams=record_seams)
        try:
            while (item := spoken.get()) is not _END:
                if isinstance(item, BaseException):
                    raise item
                text, placements, audio, rate, words = item
                events = session.add(audio, rate, words, placements, text)
                first_done.set()
                yield from events
            yield from session.finish()
        finally:
            stop.set()
            first_done.set()
            while not spoken.empty():
                spoken.get_nowait()
        yield session


def speech_events(models, chunks: Iterable[SpeechChunk], options) -> Iterator:
    """Events for speech from an outside TTS, chunk by chunk (each chunk's words are
    retrieved when it arrives; no pause is added between chunks)."""
    session = LiveSession(models, options)
    for chunk in chunks:
        if not isinstance(chunk, SpeechChunk):
            raise SemgestError("speech chunks need audio, a sample rate and word times")
        text = " ".join(w.word for w in chunk.words)
        placements = _retrieve(models, options, text) if text else []
        yield from session.add(chunk.audio, chunk.sample_rate, chunk.words, placements, text)
    yield from session.finish()
    yield session
