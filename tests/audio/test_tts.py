import numpy as np
import pytest
import soundfile as sf

from semgest.audio import tts
from semgest.audio.transcript import read_transcript
from semgest.audio.tts import espeak_available, piper_available, synthesize, tts_to_files
from semgest.errors import SemgestError

needs_piper = pytest.mark.skipif(not piper_available(), reason="piper-tts / joe voice absent")
needs_espeak = pytest.mark.skipif(not espeak_available(), reason="espeak-ng absent")
needs_espeak_library = pytest.mark.skipif(not tts.espeak_library_available(),
                                          reason="libespeak-ng absent or failed to load")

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


@needs_espeak_library
def test_espeak_library_phrase_timings(tmp_path):
    piece = tts.espeak_phrase(TEXT.split(), rate_wpm=150, word_gap=3)
    sf.write(tmp_path / "p.wav", piece.audio, piece.sample_rate)
    _check_timings(tmp_path / "p.wav", piece.words, TEXT)
    assert piece.words[12].end == piece.words[12].start  # the dash makes no sound
    # "1990" is said as several words: its span covers them all, up to "it"
    assert piece.words[10].start - piece.words[9].start > 0.8
    # nearly deterministic: only its pauses vary, by up to ~15 ms, less than a DTW frame
    again = tts.espeak_phrase(TEXT.split(), 150, 3).words
    assert max(abs(a.start - b.start) for a, b in zip(again, piece.words, strict=True)) < 0.02
    faster = tts.espeak_phrase(TEXT.split(), rate_wpm=300, word_gap=0)
    assert faster.words[-1].end < 0.75 * piece.words[-1].end


def test_espeak_word_events_go_to_the_right_tokens():
    tokens = ["Most", "of", "the", "time", "in", "1990", "it", "was", "—", "fine"]
    starts = list(tts._token_starts(tokens))
    assert starts == [1, 6, 9, 13, 18, 21, 26, 29, 33, 35]
    # espeak's positions: "of" and "was" (said with the word before) and the second
    # word of "1990" all come as the previous position + 1; the dash has no word
    positions = [1, 2, 9, 13, 18, 21, 22, 26, 27, 35]
    assert tts._word_event_owners(tokens, positions) == [0, 1, 2, 3, 4, 5, 5, 6, 7, 9]
    # a number before a dash keeps its second word: the dash cannot take it
    assert tts._word_event_owners(["2021", "—", "then"], [1, 2, 8]) == [0, 0, 2]


def test_silent_espeak_words_are_dropped():
    word, phone = tts._EVENT_WORD, tts._EVENT_PHONEME
    events = [(word, 1, 0, b"\x01"), (phone, 1, 10, b"f"), (phone, 1, 90, b"_:"),
              (word, 6, 100, b"\x02"), (phone, 6, 100, b"_"),  # a dash: no sound
              (word, 8, 100, b"\x03"), (phone, 8, 120, b"k")]
    assert tts._sounding_word_events(events) == [(1, 0), (8, 100)]
    words = tts._words_from_events(["fine", "—", "cafe"], events, 200, 100)
    assert [(w.start, w.end) for w in words] == [(0.0, 0.9), (0.9, 0.9), (1.0, 2.0)]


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
