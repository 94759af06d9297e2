import json

import numpy as np
import pytest
import soundfile as sf

from semgest.audio import align as align_mod
from semgest.audio import tts
from semgest.audio.align import align, align_files, warp
from semgest.audio.transcript import Words, read_transcript
from semgest.audio.tts import espeak_library_available, piper_available, synthesize
from semgest.errors import SemgestError

needs_piper = pytest.mark.skipif(not piper_available(), reason="piper-tts / joe voice absent")
needs_espeak_library = pytest.mark.skipif(not espeak_library_available(),
                                          reason="libespeak-ng absent or failed to load")
# the reference voices: espeak-ng's library (the default) and piper (the fallback)
REFERENCES = [pytest.param("auto", marks=needs_espeak_library, id="espeak-lib"),
              pytest.param("piper", marks=needs_piper, id="piper")]


def _stretch(x: np.ndarray, factor: float) -> tuple[np.ndarray, np.ndarray]:
    """Nearest-frame time stretch; returns the stretched frames and their source frame."""
    src = np.minimum((np.arange(round(len(x) * factor)) / factor).astype(int), len(x) - 1)
    return x[src], src


def test_warp_recovers_a_time_stretch():
    rng = np.random.default_rng(0)
    synth = np.cumsum(rng.normal(size=(600, 8)), axis=0).astype(np.float32)  # smooth "speech"
    real, src = _stretch(synth, 1.3)
    mapped, cost = warp(synth, real, block=150, lookahead=60)  # several blocks
    expected = np.searchsorted(src, np.arange(len(synth)))  # first real frame of each
    assert np.median(np.abs(mapped - expected)) <= 1
    assert np.percentile(np.abs(mapped - expected), 95) <= 3
    assert cost < 0.5


def test_warp_memory_is_bounded_by_block(monkeypatch):
    shapes = []
    real_pair_cost = align_mod._pair_cost
    monkeypatch.setattr(align_mod, "_pair_cost",
                        lambda a, b: shapes.append((len(a), len(b))) or real_pair_cost(a, b))
    rng = np.random.default_rng(1)
    synth = rng.normal(size=(3000, 4)).astype(np.float32)
    warp(synth, _stretch(synth, 1.1)[0], block=200, lookahead=50)
    assert len(shapes) == 15
    slack = round(align_mod.WINDOW_SLACK_S * align_mod.FPS)
    assert max(r for r, _ in shapes) <= 250
    assert max(c for _, c in shapes) <= 250 * 1.1 * 1.5 + slack + 1


@pytest.mark.parametrize(("rows", "cols", "ties"), [(1, 1, False), (1, 7, False), (6, 1, False),
                                                (30, 45, True), (120, 200, False)])
def test_dtw_kernel_equals_librosa(rows, cols, ties):
    """The GIL-free DTW must give librosa's path and cost exactly, ties included."""
    rng = np.random.default_rng(rows * 1000 + cols)
    a = rng.normal(size=(rows, 5)).astype(np.float32)
    b = rng.normal(size=(cols, 5)).astype(np.float32)
    cost = align_mod._pair_cost(a, b)
    if ties:
        cost = np.round(cost)
    path, mean_cost = align_mod._block_path(cost)
    ref_path, ref_cost = align_mod._block_path_librosa(cost)
    np.testing.assert_array_equal(path, ref_path)
    assert mean_cost == ref_cost


@pytest.mark.parametrize("n_mfcc", [6, 9])
def test_frames_equal_librosa(n_mfcc):
    """The librosa-free features give librosa's values (float32 rounding aside)."""
    rng = np.random.default_rng(3)
    t = np.arange(3 * 16000) / 16000
    bursts = (np.sin(2 * np.pi * 3 * t) > 0.3) * (0.3 * np.sin(2 * np.pi * 220 * t * (1 + t)))
    y = (bursts + 0.01 * rng.normal(size=len(t))).astype(np.float32)
    ours, ref = align_mod._frames(y, n_mfcc), align_mod._frames_librosa(y, n_mfcc)
    assert ours.shape == ref.shape == (2 * n_mfcc - 1, 151)
    np.testing.assert_allclose(ours[0], ref[0], atol=0.01)  # dB
    np.testing.assert_allclose(ours[1:], ref[1:], atol=2e-3)
    assert np.abs(ours[1:]).max() > 1  # not trivially small


def test_warp_with_either_dtw_is_the_same(monkeypatch):
    rng = np.random.default_rng(2)
    synth = np.cumsum(rng.normal(size=(500, 6)), axis=0).astype(np.float32)
    real = _stretch(synth, 0.8)[0]
    new = warp(synth, real, block=120, lookahead=40)
    monkeypatch.setattr(align_mod, "_block_path", align_mod._block_path_librosa)
    old = warp(synth, real, block=120, lookahead=40)
    np.testing.assert_array_equal(new[0], old[0])
    assert new[1] == old[1]


def _excerpt(beat2_dir, tmp_path, clip="2_scott_0_2_2", seconds=20.0):
    """The first ``seconds`` of a BEAT2 clip and the words wholly inside it."""
    y, sr = sf.read(beat2_dir / f"{clip}.wav")
    wav = tmp_path / "excerpt.wav"
    sf.write(wav, y[: int(seconds * sr)], sr)
    truth = read_transcript(beat2_dir / f"{clip}.TextGrid")
    return wav, Words([w for w in truth if w.end < seconds - 0.2])


def test_reference_voice_choice(monkeypatch):
    if espeak_library_available():
        assert align_mod._reference("auto").engine == "espeak-lib"
        assert align_mod._reference("espeak").engine == "espeak-lib"
    monkeypatch.setattr(align_mod, "espeak_library_available", lambda: False)
    if piper_available():
        assert align_mod._reference("auto").engine == "piper"
    assert align_mod._reference("piper").n_mfcc == 9  # piper's matching is unchanged
    with pytest.raises(SemgestError, match="unknown TTS engine"):
        align_mod._reference("festival")


def test_espeak_library_from_the_pip_package_comes_first():
    espeakng_loader = pytest.importorskip("espeakng_loader")
    locations = tts.espeak_library_locations()
    assert locations[0] == (espeakng_loader.get_library_path(), espeakng_loader.get_data_path())
    assert all(data is None for _, data in locations[1:])  # the system's: its own data
    # loaded with its bundled voice data (speaking here would shift later alignments'
    # confidence: the library keeps state between phrases)
    library = tts._espeak_library()
    assert library is not None and library.path == espeakng_loader.get_library_path()
    assert library.sample_rate == 22050


def test_low_espeak_confidence_falls_back_to_piper(monkeypatch):
    def fake_align_with(reference, audio_path, words):
        confidence = 0.1 if reference.engine == "espeak-lib" else 0.9
        return align_mod.Alignment(words, confidence, [], reference.engine)

    monkeypatch.setattr(align_mod, "espeak_library_available", lambda: True)
    monkeypatch.setattr(align_mod, "piper_available", lambda: True)
    monkeypatch.setattr(align_mod, "_align_with", fake_align_with)
    assert align("x.wav", "hello there").reference == "piper"
    assert align("x.wav", "hello there", engine="espeak").reference == "espeak-lib"
    monkeypatch.setattr(align_mod, "piper_available", lambda: False)
    assert align("x.wav", "hello there").reference == "espeak-lib"


@pytest.mark.parametrize("engine", REFERENCES)
def test_aligns_real_speech(beat2_dir, tmp_path, engine):
    wav, truth = _excerpt(beat2_dir, tmp_path)
    result = align(wav, Words.from_text(truth.text), engine=engine)
    err = np.abs([p.start - t.start for p, t in zip(result.words, truth, strict=True)])
    assert np.median(err) < 0.06
    assert np.percentile(err, 90) < 0.25
    assert result.confidence > 0.6 and not result.warnings
    assert result.reference == ("piper" if engine == "piper" else "espeak-lib")  # no fallback
    # the uniform spread it must beat by far
    assert np.median(err) < 0.25 * np.median(np.abs(
        np.linspace(truth[0].start, truth[-1].end, len(truth), endpoint=False)
        - [t.start for t in truth]))


@pytest.mark.parametrize("engine", REFERENCES)
def test_wrong_transcript_warns(beat2_dir, tmp_path, engine):
    wav, _ = _excerpt(beat2_dir, tmp_path)
    other = read_transcript(beat2_dir / "2_scott_0_3_3.TextGrid")[60:110]
    with pytest.warns(UserWarning, match="may not match"):
        result = align(wav, Words.from_text(other.text), engine=engine)
    assert result.confidence < 0.4


@needs_piper
@pytest.mark.parametrize("engine", ["auto", "piper"])
def test_realigning_synthetic_speech(tmp_path, engine):
    text = ("So I went down to the market this morning, and honestly, the prices were "
            "higher than I expected. Still, I bought apples, bread and some cheese.")
    truth = synthesize(text, tmp_path / "s.wav", length_scale=1.25)  # slower than the aligner
    out = tmp_path / "s.aligned.json"
    (tmp_path / "t.txt").write_text(text)
    result = align_files(tmp_path / "s.wav", tmp_path / "t.txt", out, engine=engine)
    err = np.abs([p.start - t.start for p, t in zip(result.words, truth, strict=True)])
    assert np.median(err) < 0.03
    assert [w["word"] for w in json.loads(out.read_text())] == text.split()


def test_silent_audio_and_empty_transcript(tmp_path):
    sf.write(tmp_path / "quiet.wav", np.zeros(16000, np.float32), 16000)
    with pytest.raises(SemgestError, match="silent") as err:
        align(tmp_path / "quiet.wav", "hello there")
    assert "quiet.wav" in str(err.value)
    with pytest.raises(SemgestError, match="empty"):
        align(tmp_path / "quiet.wav", "  ")
    with pytest.raises(SemgestError, match="does not exist"):
        align(tmp_path / "none.wav", "hello")


@needs_piper
def test_transcript_far_longer_than_audio(tmp_path):
    t = np.arange(16000) / 16000
    sf.write(tmp_path / "short.wav", 0.3 * np.sin(2 * np.pi * 220 * t), 16000)
    with pytest.raises(SemgestError, match="far longer") as err:
        align(tmp_path / "short.wav", "this sentence is much too long " * 6)
    assert "short.wav" in str(err.value)


@needs_piper
def test_transcript_covering_little_of_the_audio_warns(beat2_dir, tmp_path):
    wav, truth = _excerpt(beat2_dir, tmp_path)
    with pytest.warns(UserWarning, match="small part"):
        result = align(wav, Words.from_text(" ".join(w.word for w in truth[:4])))
    assert result.warnings and len(result.words) == 4
