"""Audio alone: the words come from offline speech recognition, or rhythm only with one
clear warning when the recogniser is not installed or switched off."""

from __future__ import annotations

from fakes.synth import WORDS
from semgest.audio import asr
from semgest.audio.transcript import Words, read_transcript
from semgest.synth.options import SynthOptions
from semgest.synth.run import synthesize


def recognised(speech) -> Words:
    return read_transcript(speech[1])


def test_audio_alone_is_transcribed_and_gets_semantic_gestures(models, speech, monkeypatch):
    heard = []
    monkeypatch.setattr(asr, "available", lambda: True)
    monkeypatch.setattr(asr, "transcribe", lambda audio: heard.append(audio) or recognised(speech))
    result = synthesize(speech[0], models=models)
    assert heard == [speech[0]]
    assert [w.word for w in result.words] == WORDS
    assert [g.gesture_id for g in result.gestures] == ["thumbs_up"]
    assert "recognition" in result.timings_s and not result.warnings


def test_without_a_recogniser_one_clear_warning_and_rhythm_only(models, speech, monkeypatch):
    monkeypatch.setattr(asr, "available", lambda: False)
    result = synthesize(speech[0], models=models)
    assert not len(result.words) and not result.gestures
    (warning,) = result.warnings
    assert "speech recognition is not installed" in warning and "semgest[asr]" in warning
    assert "Warning:" not in warning  # a sentence, not a Python class name


def test_asr_off_means_no_recognition(models, speech, monkeypatch):
    def must_not_run(audio):
        raise AssertionError("the recogniser ran with asr=False")

    monkeypatch.setattr(asr, "available", lambda: True)
    monkeypatch.setattr(asr, "transcribe", must_not_run)
    result = synthesize(speech[0], models=models, options=SynthOptions(asr=False))
    assert not result.gestures and "recognition" not in result.timings_s
    assert any("no transcript" in w for w in result.warnings)


def test_a_transcript_given_skips_recognition(models, speech, monkeypatch):
    monkeypatch.setattr(asr, "transcribe", lambda audio: (_ for _ in ()).throw(AssertionError))
    result = synthesize(speech[0], transcript=speech[1], models=models)
    assert [w.word for w in result.words] == WORDS
