"""Synthesis end to end: speech + transcript -> rhythmic tokens + semantic gestures -> motion.

::

    audio ─> features ─> generator ─> rhythmic tokens ─┐
      └──> beats ───────────────┐                       v
    transcript ─> word times ─> retriever ─> placements ─> when (beats) ─> how (latent blend)
                                                                                 └─> decode

:func:`synthesize` runs the stages, times each and returns a :class:`SynthResult`.
Everything that was dropped or went wrong on the way is listed in its ``warnings`` and
``dropped``.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from semgest.audio.beats import audio_beats
from semgest.audio.features import audio_features
from semgest.audio.io import audio_info
from semgest.audio.transcript import Words, split_sentences
from semgest.merge import Dropped, PlannedGesture, plan_merges
from semgest.motion.motion import Motion
from semgest.retrieval.task import Placement
from semgest.synth.clock import Clock, in_background
from semgest.synth.decode import merge_and_decode
from semgest.synth.models import Models, load_models
from semgest.synth.options import SynthOptions
from semgest.synth.words import check_words_fit, given_words, recognised_words, timed_words
from semgest.tokenizer.tokenizer import Tokens

TIMELINE_FORMAT = "semgest.timeline.v1"
MAX_SENTENCE_WORDS = 40  # the retriever's prompts stay short even without punctuation
RETRIEVAL_BATCH = 16  # sentences the LLM reads at once


@dataclass
class SynthResult:
    motion: Motion
    tokens: Tokens  # the generator's rhythmic tokens
    words: Words
    beats: np.ndarray
    gestures: list[PlannedGesture]
    dropped: list[Dropped]
    duration_s: float
    audio: Path
    options: SynthOptions
    timings_s: dict[str, float]
    warnings: list[str]
    models: dict[str, Any]

    def timeline(self) -> dict[str, Any]:
        return {
            "format": TIMELINE_FORMAT,
            "audio": self.audio.name,
            "duration_s": round(self.duration_s, 4),
            "fps": self.motion.fps,
            "words": [{"index": i, **w} for i, w in enumerate(self.words.to_json())],
            "beats": [round(float(b), 4) for b in self.beats],
            "gestures": [g.as_json() for g in self.gestures],
            "dropped": [d.as_json() for d in self.dropped],
            "warnings": self.warnings,
            "options": self.options.as_json(),
            "timings_s": {k: round(v, 4) for k, v in self.timings_s.items()},
            "models": self.models,
        }


def synthesize(audio: str | Path, *, transcript: str | Path | None = None,
               text: str | None = None, words: Words | None = None, models: Models | None = None,
               library=None, options: SynthOptions | None = None) -> SynthResult:
    """Motion for the speech in ``audio``; word timings from ``transcript`` (any reader of
    :mod:`semgest.audio.transcript`; plain text is force-aligned), ``text`` (aligned) or
    ``words``. Deterministic for ``options.seed``."""
    options = options or SynthOptions()
    models = models or load_models(library=library)
    audio = Path(audio)
    duration = audio_info(audio).duration
    clock = Clock()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # Library deprecation notices are for us, not for the user's timeline.
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        if transcript is None and text is None and words is None and options.asr:
            with clock.stage("recognition"):
                words = recognised_words(audio)
        given = given_words(transcript, text, words, duration)
        motion, tokens, words, beats, planned, dropped = _run_stages(
            models, audio, given, duration, options, clock)
    clock.timings["total"] = time.perf_counter() - clock.started
    notes = list(dict.fromkeys(str(w.message) for w in caught))  # plain sentences, once each
    for note in notes:
        warnings.warn(note, stacklevel=2)
    return SynthResult(motion, tokens, words, beats, planned, dropped, duration, audio,
                       options, clock.timings, notes, models.describe())


def _run_stages(models: Models, audio: Path, given: Words, duration: float,
                options: SynthOptions, clock: Clock):
    """The stages after the words are known: ``(motion, tokens, timed words, beats,
    gestures kept, dropped)``."""
    # The retriever reads only the words, the generator only the audio: the LLM runs in a
    # second thread beside features, alignment and generation (its big matrix products
    # release the GIL, so the two use both cores). Word indices do not change with times.
    pending = in_background(clock.timed, "retrieval", _retrieve, models, given, options)
    with clock.stage("features"):
        feats = audio_features(audio, models.generator.config.token_rate)
        beats = audio_beats(audio)
    with clock.stage("alignment"):
        words = timed_words(audio, given)
        check_words_fit(words, duration, audio)
    with clock.stage("generation"):
        tokens = models.generator.generate(feats, top_k=options.top_k,
                                           temperature=options.temperature, seed=options.seed)
    placements = pending.result()
    with clock.stage("merge"):
        planned, dropped = plan_merges(
            placements, words, beats, duration, models.token_library.seconds,
            beat_snap=options.beat_snap, search_s=options.search_seconds,
            hands_of=models.library.hands)
    motion, planned = merge_and_decode(models, tokens, planned, dropped, duration, options,
                                       clock=clock)
    return motion, tokens, words, beats, planned, dropped


def _retrieve(models: Models, words: Words, options: SynthOptions) -> list[Placement]:
    """Placements over the whole transcript, sentence by sentence (global word indices)."""
    if not len(words) or not options.semantic:
        return []
    retriever = models.retriever(options)
    sentences = split_sentences(words, max_words=MAX_SENTENCE_WORDS)
    texts = [s.text for s in sentences]
    if hasattr(retriever, "retrieve_many"):  # batched: about twice as fast
        # in batches of a fixed size, so a long transcript does not grow the LLM's memory
        answers = [a for i in range(0, len(texts), RETRIEVAL_BATCH)
                   for a in retriever.retrieve_many(texts[i:i + RETRIEVAL_BATCH])]
    else:
        answers = [retriever.retrieve(t) for t in texts]
    return [Placement(sentence.start_index + p.word_index, p.word, p.gesture_id, p.label)
            for sentence, answer in zip(sentences, answers, strict=True)
            for p in answer.placements]
