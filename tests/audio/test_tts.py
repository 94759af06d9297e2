import numpy as np
import pytest
import soundfile as sf

from semgest.audio.transcript import read_transcript
from semgest.audio.tts import espeak_available, piper_available, synthesize, tts_to_files
from semgest.errors import SemgestError

needs_piper = pytest.mark.skipif(not piper_available(), reason="piper-tts / joe voice absent")
needs_espeak = pytest.mark.skipif(not espeak_available(), reason="espeak-ng absent")

TEXT = "Hello there, my friend. Most of the time in 1990 it was — fine!"


def _rms_db(y: np.ndarray) -> float:
    return 10 * np.log10(np.mean(y.astype(np.float64) ** 2) + 1e-12)


def _check_timings(wav, words, text):
    y, sr = sf.read(wav)
    assert [w.word for w in words] == text.split()
    starts, ends = np.array([w.start for w in words]), np.array([w.end for w in words])
    assert (ends >= starts).all() and (starts[1:] >= ends[:-1] - 1e-9).all()
    assert ends[-1] <= len(y) / sr + 1e-6
    spoken = [w for w in words if w.word != "—"]
    assert all(w.end - w.start > 0.04 for w in spoken)
    # words are where the sound is: every word is loud, the gap after "there," is quiet
    for w in spoken:
        assert _rms_db(y[int(w.start * sr) : int(w.end * sr)]) > -40, w
    comma_gap = y[int(words[1].end * sr) + 200 : int(words[2].start * sr) - 200]
    assert len(comma_gap) > 0.05 * sr and _rms_db(comma_gap) < -45
    return y, sr


@needs_piper
def test_piper_timings_fit_the_audio(tmp_path):
    words = synthesize(TEXT, tmp_path / "s.wav", engine="piper")
    _, sr = _check_timings(tmp_path / "s.wav", words, TEXT)
    assert sr == 22050
    assert words[12].end == words[12].start  # the dash makes no sound
    assert synthesize(TEXT, tmp_path / "t.wav", engine="piper") == words  # deterministic


@needs_espeak
def test_espeak_fallback_timings(tmp_path):
    words = synthesize(TEXT, tmp_path / "s.wav", engine="espeak")
    _check_timings(tmp_path / "s.wav", words, TEXT)


@pytest.mark.skipif(not (piper_available() or espeak_available()), reason="no TTS engine")
def test_tts_writes_wav_and_words_json(tmp_path):
    wav, words_json = tts_to_files("Good morning to you.", tmp_path / "out" / "speech.wav")
    assert words_json == tmp_path / "out" / "speech.words.json"
    words = read_transcript(words_json)
    assert [w.word for w in words] == ["Good", "morning", "to", "you."]
    assert sf.info(wav).duration >= words[-1].end
    assert not list((tmp_path / "out").glob("*.part*"))  # no temp files left behind


def test_bad_requests(tmp_path):
    with pytest.raises(SemgestError, match="empty"):
        synthesize("   ", tmp_path / "s.wav")
    with pytest.raises(SemgestError, match="unknown TTS engine"):
        synthesize("hi", tmp_path / "s.wav", engine="festival")
    assert not (tmp_path / "s.wav").exists()
