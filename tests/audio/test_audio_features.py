import json
import math

import numpy as np
import pytest
import soundfile as sf

from semgest.audio.features import (
    FEATURE_DIM,
    FEATURE_LAYOUT,
    AudioFeatureStats,
    _frame_features,
    audio_features,
)
from semgest.audio.io import frame_features_chunked, load_audio
from semgest.errors import SemgestError


def _tone(sr: int, seconds: float, freq: float = 440.0) -> np.ndarray:
    t = np.arange(round(sr * seconds)) / sr
    return (0.3 * np.sin(2 * np.pi * freq * t)).astype(np.float32)


@pytest.mark.parametrize(
    ("sr", "suffix", "subtype"),
    [(16000, ".wav", "PCM_16"), (44100, ".wav", "PCM_24"), (22050, ".wav", "PCM_32"),
     (48000, ".wav", "FLOAT"), (8000, ".flac", "PCM_16"), (24000, ".ogg", "VORBIS")],
)
def test_one_row_per_token_any_format(tmp_path, sr, suffix, subtype):
    path = tmp_path / f"tone{suffix}"
    seconds = 2.05
    sf.write(path, _tone(sr, seconds), sr, subtype=subtype)
    feats = audio_features(path)
    assert feats.dtype == np.float32
    assert feats.shape == (math.ceil(seconds * 7.5), FEATURE_DIM)
    assert np.isfinite(feats).all()
    # a 440 Hz tone is pitch class A (index 9 from C)
    chroma = feats[:, FEATURE_LAYOUT["chroma"]].mean(axis=0)
    assert chroma.argmax() == 9


@pytest.mark.parametrize("rate", [7.5, 15.0, 30.0, 100.0])
def test_any_token_rate(tmp_path, rate):
    path = tmp_path / "tone.wav"
    sf.write(path, _tone(16000, 1.3), 16000)
    feats = audio_features(path, rate_hz=rate)
    assert feats.shape == (math.ceil(1.3 * rate), FEATURE_DIM)
    assert np.isfinite(feats).all()


def test_stereo_is_mixed_to_mono(tmp_path):
    left, right = _tone(16000, 1.0, 300), _tone(16000, 1.0, 500)
    sf.write(tmp_path / "st.wav", np.stack([left, right], axis=1), 16000, subtype="FLOAT")
    sf.write(tmp_path / "mono.wav", (left + right) / 2, 16000, subtype="FLOAT")
    np.testing.assert_allclose(
        audio_features(tmp_path / "st.wav"), audio_features(tmp_path / "mono.wav"), atol=1e-4
    )


def test_chunked_analysis_matches_one_shot(tmp_path):
    rng = np.random.default_rng(0)
    y = (rng.normal(0, 0.1, 16000 * 9) * np.sin(np.arange(16000 * 9) / 3000) ** 2)
    path = tmp_path / "noise.wav"
    sf.write(path, y.astype(np.float32), 16000, subtype="FLOAT")
    small, _, _ = frame_features_chunked(path, _frame_features, hop=256, chunk_s=2.0)
    whole = _frame_features(load_audio(path)).T
    assert small.shape == whole.shape
    # everything but the tempogram (3 s window > margin-free seams) matches closely
    np.testing.assert_allclose(small[:, :39], whole[:, :39], rtol=1e-3, atol=1e-2)
    np.testing.assert_allclose(small[:, 39:], whole[:, 39:], atol=0.05)


def test_onset_peaks_at_clicks(tmp_path):
    sr = 16000
    y = np.zeros(sr * 3, np.float32)
    for t in (0.5, 1.5, 2.5):
        y[int(t * sr) : int(t * sr) + 200] = np.random.default_rng(1).normal(0, 0.5, 200)
    sf.write(tmp_path / "clicks.wav", y, sr)
    onset = audio_features(tmp_path / "clicks.wav")[:, FEATURE_LAYOUT["onset_peak"]][:, 0]
    top = sorted(np.argsort(onset)[-3:])
    assert top == [int(0.5 * 7.5), int(1.5 * 7.5), int(2.5 * 7.5)]


def test_beat2_float_clip(beat2_dir):
    path = beat2_dir / "2_scott_0_1_1.wav"
    feats = audio_features(path)
    assert feats.shape == (math.ceil(sf.info(path).duration * 7.5), FEATURE_DIM)
    assert feats[:, FEATURE_LAYOUT["mfcc"]].std(axis=0).min() > 0.1  # real speech varies


@pytest.mark.parametrize("kind", ["missing", "empty", "text", "truncated", "zero", "dir"])
def test_bad_files_name_the_file(tmp_path, kind):
    path = tmp_path / f"{kind}.wav"
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "text":
        path.write_text("this is not audio\n" * 20)
    elif kind == "truncated":
        sf.write(path, _tone(16000, 1.0), 16000)
        path.write_bytes(path.read_bytes()[:30])
    elif kind == "zero":
        sf.write(path, np.zeros(0, np.float32), 16000)
    elif kind == "dir":
        path.mkdir()
    with pytest.raises(SemgestError) as err:
        audio_features(path)
    assert str(path) in str(err.value)


def test_silent_recording_warns_but_works(tmp_path):
    path = tmp_path / "silent.wav"
    sf.write(path, np.zeros(16000, np.float32), 16000)
    with pytest.warns(UserWarning, match="silent"):
        feats = audio_features(path)
    assert feats.shape == (8, FEATURE_DIM) and np.isfinite(feats).all()


def test_stats_round_trip_and_normalise(tmp_path):
    rng = np.random.default_rng(0)
    clips = [rng.normal(3.0, 2.0, (50, FEATURE_DIM)) for _ in range(4)]
    stats = AudioFeatureStats.from_features(clips)
    normed = stats.normalize(np.concatenate(clips))
    np.testing.assert_allclose(normed.mean(axis=0), 0, atol=1e-4)
    np.testing.assert_allclose(normed.std(axis=0), 1, atol=1e-3)
    stats.save(tmp_path / "audio_stats.json")
    loaded = AudioFeatureStats.load(tmp_path / "audio_stats.json")
    np.testing.assert_array_equal(loaded.mean, stats.mean)
    np.testing.assert_array_equal(loaded.std, stats.std)
    np.testing.assert_allclose(loaded.denormalize(normed[:5]), np.concatenate(clips)[:5],
                               rtol=1e-4)


def test_stats_reject_bad_files(tmp_path):
    path = tmp_path / "stats.json"
    path.write_text(json.dumps({"kind": "semgest.audio_feature_stats", "version": 1,
                                "mean": [0.0] * 3, "std": [1.0] * 3}))
    with pytest.raises(SemgestError, match="mean"):
        AudioFeatureStats.load(path)
    path.write_text("{not json")
    with pytest.raises(SemgestError, match=r"stats\.json"):
        AudioFeatureStats.load(path)
    with pytest.raises(SemgestError):
        AudioFeatureStats.from_features([np.zeros((3, 5))])


def test_very_short_and_non_finite_audio(tmp_path):
    sf.write(tmp_path / "blip.wav", _tone(16000, 0.01), 16000)
    assert audio_features(tmp_path / "blip.wav").shape == (1, FEATURE_DIM)
    y = _tone(16000, 1.0)
    y[100] = np.nan
    sf.write(tmp_path / "nan.wav", y, 16000, subtype="FLOAT")
    with pytest.raises(SemgestError, match="NaN") as err:
        audio_features(tmp_path / "nan.wav")
    assert "nan.wav" in str(err.value)


def test_cached_frame_features_equal_the_plain_librosa_computation():
    """The cached mel and constant-Q bases must not change a single value: generators
    trained on the plain computation's features keep working."""
    from semgest.audio.features import _frame_features_reference

    rng = np.random.default_rng(3)
    y = (_tone(16000, 3.0, 220.0) + 0.05 * rng.normal(size=48000)).astype(np.float32)
    y[20000:26000] *= 4.0  # an onset for the flux and the tempogram
    fast, plain = _frame_features(y), _frame_features_reference(y)
    assert fast.shape == plain.shape
    np.testing.assert_allclose(fast, plain, rtol=0, atol=1e-5)


@pytest.mark.filterwarnings("ignore:n_fft=.* is too large")  # a short clip's low octaves
def test_chroma_matches_librosa_and_its_plan_is_built_once():
    import librosa

    from semgest.audio.features import HOP, _chroma_cqt, _cqt_plan

    y = _tone(16000, 1.5, 330.0)
    expect = librosa.feature.chroma_cqt(y=y, sr=16000, hop_length=HOP, tuning=0.0)
    got = _chroma_cqt(y, 16000)
    assert got.shape == expect.shape
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-6)
    assert _cqt_plan(16000) is _cqt_plan(16000)
    with pytest.raises(SemgestError, match="constant-Q"):
        _cqt_plan(4000)  # the top octave would pass Nyquist
