import numpy as np
import pytest
import soundfile as sf

from semgest.audio.beats import audio_beats


def _clicks(path, times, sr=16000, seconds=4.0):
    y = np.zeros(int(sr * seconds), np.float32)
    burst = np.random.default_rng(0).normal(0, 0.5, 160).astype(np.float32)
    for t in times:
        y[int(t * sr) : int(t * sr) + 160] += burst
    sf.write(path, y, sr)


def test_beats_found_at_clicks(tmp_path):
    times = [0.5, 1.1, 1.9, 2.4, 3.3]
    _clicks(tmp_path / "c.wav", times)
    beats = audio_beats(tmp_path / "c.wav")
    assert len(beats) == len(times)
    np.testing.assert_allclose(beats, times, atol=0.03)


def test_minimum_spacing(tmp_path):
    _clicks(tmp_path / "c.wav", [1.0, 1.2, 2.0])
    assert len(audio_beats(tmp_path / "c.wav", min_spacing_s=0.3)) == 2
    assert len(audio_beats(tmp_path / "c.wav", min_spacing_s=0.1)) == 3


def test_silence_has_no_beats(tmp_path):
    sf.write(tmp_path / "s.wav", np.zeros(16000, np.float32), 16000)
    with pytest.warns(UserWarning, match="silent"):
        assert audio_beats(tmp_path / "s.wav").size == 0


def test_real_speech_beats(beat2_dir):
    beats = audio_beats(beat2_dir / "2_scott_0_2_2.wav")
    rate = len(beats) / sf.info(beat2_dir / "2_scott_0_2_2.wav").duration
    assert 0.5 < rate < 4.0  # speech syllable-ish stress rate, not noise
    assert np.diff(beats).min() >= 0.25 - 1e-9
