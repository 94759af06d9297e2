"""Speech features at the motion-token rate (paper Sec. 4.2) and their normalisation.

``audio_features(path, rate_hz)`` returns one row per motion token, ``L = ceil(duration *
rate_hz)`` rows; row ``l`` summarises the audio in ``[l / rate_hz, (l + 1) / rate_hz)``.
The default 7.5 Hz is 60 fps motion downsampled 8x by the tokenizer.

Column layout (``FEATURE_LAYOUT``; ``FEATURE_DIM`` = 48 columns):

====================  =======  =====================================================
name                  columns  what
====================  =======  =====================================================
``mfcc``              0-12     13 MFCCs (40 mel bands, 64 ms window), token mean
``mfcc_delta``        13-25    their first time derivative (9-frame window), mean
``chroma``            26-37    constant-Q chromagram, 12 pitch classes, mean
``onset``             38       onset strength (spectral flux), token mean
``onset_peak``        39       onset strength, token maximum (keeps short strokes)
``tempogram``         40-47    autocorrelation tempogram (3 s window) pooled into 8
                               log-spaced tempo bands from 300 down to 30 BPM
====================  =======  =====================================================

Frame-level analysis runs at 16 kHz with a 256-sample hop (62.5 frames/s), chunked so
memory stays bounded for long recordings. :class:`AudioFeatureStats` holds the per-column
mean and std computed on training data; it is saved beside a model as JSON and loaded,
never recomputed, at inference.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import librosa
import numpy as np
import scipy.fft

from semgest.audio.io import ANALYSIS_SR, frame_features_chunked, warn_if_silent
from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic

HOP = 256  # multiple of 2**6 as the 7-octave CQT requires
N_MFCC = 13
N_MELS = 40
N_FFT = 1024
TEMPO_WIN = 192  # frames (~3 s) in the tempogram's autocorrelation window
TEMPO_BANDS = 8
TEMPO_BPM_RANGE = (30.0, 300.0)

FEATURE_LAYOUT: dict[str, slice] = {
    "mfcc": slice(0, 13),
    "mfcc_delta": slice(13, 26),
    "chroma": slice(26, 38),
    "onset": slice(38, 39),
    "onset_peak": slice(39, 40),
    "tempogram": slice(40, 48),
}
FEATURE_DIM = 48
FEATURE_VERSION = 1  # bump when the layout or the analysis changes


def _tempo_band_edges(fps: float) -> np.ndarray:
    """Lag (in frames) boundaries of the tempogram bands, fastest tempo first."""
    slow, fast = TEMPO_BPM_RANGE
    bpm_edges = np.geomspace(fast, slow, TEMPO_BANDS + 1)
    lags = np.round(60.0 * fps / bpm_edges).astype(int)
    return np.clip(lags, 1, TEMPO_WIN - 1)


CHROMA_BINS_PER_OCTAVE = 36  # librosa's chroma_cqt defaults: 7 octaves of 36 bins from C1
CHROMA_OCTAVES = 7


@functools.lru_cache(maxsize=4)
def _mel_basis(sr: int) -> np.ndarray:
    return librosa.filters.mel(sr=sr, n_fft=N_FFT, n_mels=N_MELS, fmax=sr / 2)


@dataclass(frozen=True)
class _CqtPlan:
    """What ``librosa.feature.chroma_cqt(y, sr, hop_length=HOP, tuning=0)`` rebuilds on
    every call, built once: per octave (top first) its sparse FFT filter basis and FFT
    size, the length normalisation of all bins, and the bins-to-chroma map."""

    bases: tuple  # scipy.sparse matrices [bins_per_octave, n_fft // 2 + 1], top octave first
    n_ffts: tuple[int, ...]
    sqrt_lengths: np.ndarray  # [n_bins, 1]
    to_chroma: np.ndarray  # [12, n_bins]


@functools.lru_cache(maxsize=4)
def _cqt_plan(sr: int) -> _CqtPlan:
    """The constant-Q transform as librosa's ``vqt`` computes it for our parameters (Hann
    wavelets, filter scale 1, L1 norm, sparsity 0.01, tuning 0, no early downsampling at
    16 kHz): octave ``i`` is analysed at ``sr / 2**i``, its basis scaled by
    ``sqrt(2**i)``."""
    bpo, n_oct = CHROMA_BINS_PER_OCTAVE, CHROMA_OCTAVES
    n_bins = bpo * n_oct
    freqs = librosa.interval_frequencies(n_bins=n_bins, fmin=librosa.note_to_hz("C1"),
                                         intervals="equal", bins_per_octave=bpo, sort=True)
    # relative bandwidth of each bin from its neighbours' log-frequency spacing
    log_f = np.log2(freqs)
    per_octave = np.empty_like(freqs)
    per_octave[0] = 1.0 / (log_f[1] - log_f[0])
    per_octave[-1] = 1.0 / (log_f[-1] - log_f[-2])
    per_octave[1:-1] = 2.0 / (log_f[2:] - log_f[:-2])
    alpha = (2.0 ** (2.0 / per_octave) - 1.0) / (2.0 ** (2.0 / per_octave) + 1.0)
    lengths, cutoff = librosa.filters.wavelet_lengths(freqs=freqs, sr=sr, window="hann",
                                                      filter_scale=1, gamma=0, alpha=alpha)
    nyquist = sr / 2
    if not cutoff <= nyquist or np.ceil(np.log2(nyquist / cutoff)) > 2:
        # above Nyquist, or far enough below it that librosa would downsample first
        raise SemgestError(f"constant-Q chroma plan does not support {sr} Hz analysis")
    bases, n_ffts = [], []
    for i in range(n_oct):
        sl = slice(n_bins - bpo * (i + 1), n_bins - bpo * i)
        oct_sr = sr / 2.0**i
        basis, oct_lengths = librosa.filters.wavelet(
            freqs=freqs[sl], sr=oct_sr, window="hann", filter_scale=1, norm=1, pad_fft=True,
            gamma=0, alpha=alpha[sl])
        n_fft = basis.shape[1]
        basis *= oct_lengths[:, None] / float(n_fft)
        spectrum = scipy.fft.fft(basis, n=n_fft, axis=1)[:, : n_fft // 2 + 1]
        sparse = librosa.util.sparsify_rows(spectrum, quantile=0.01, dtype=np.complex64)
        sparse *= np.sqrt(sr / oct_sr)
        bases.append(sparse)
        n_ffts.append(n_fft)
    to_chroma = librosa.filters.cq_to_chroma(n_bins, bins_per_octave=bpo, n_chroma=12)
    return _CqtPlan(tuple(bases), tuple(n_ffts), np.sqrt(lengths)[:, None], to_chroma)


def _chroma_cqt(y: np.ndarray, sr: int) -> np.ndarray:
    """``[12, frames]`` constant-Q chromagram, equal (to float rounding) to
    ``librosa.feature.chroma_cqt(y=y, sr=sr, hop_length=HOP, tuning=0.0)`` but without
    rebuilding the filter bases on every call (they were half its cost)."""
    plan = _cqt_plan(sr)
    responses, hop = [], HOP
    for i, (basis, n_fft) in enumerate(zip(plan.bases, plan.n_ffts, strict=True)):
        if i:  # the next octave down: half the rate, half the hop
            y = librosa.resample(y, orig_sr=2, target_sr=1, res_type="soxr_hq", scale=True)
            hop //= 2
        spectrum = librosa.stft(y, n_fft=n_fft, hop_length=hop, window="ones",
                                pad_mode="constant", dtype=np.complex64)
        responses.append(basis.dot(spectrum))
    n = min(r.shape[1] for r in responses)
    cqt = np.concatenate([r[:, :n] for r in reversed(responses)])  # lowest octave first
    cqt /= plan.sqrt_lengths
    chroma = np.einsum("cf,...ft->...ct", plan.to_chroma, np.abs(cqt), optimize=True)
    return librosa.util.normalize(chroma, norm=np.inf, axis=-2)


def _frame_features(y: np.ndarray, sr: int = ANALYSIS_SR) -> np.ndarray:
    """``[41 + TEMPO_BANDS, frames]``: mfcc, delta, chroma, onset, tempogram bands
    (onset appears once here; the token pooling makes mean and peak of it)."""
    power = np.abs(librosa.stft(y, n_fft=N_FFT, hop_length=HOP)) ** 2
    mel = np.einsum("...ft,mf->...mt", power, _mel_basis(sr), optimize=True)
    log_mel = librosa.power_to_db(mel, ref=1.0, amin=1e-10, top_db=None)
    mfcc = librosa.feature.mfcc(S=log_mel, n_mfcc=N_MFCC)
    delta = librosa.feature.delta(mfcc, width=9, mode="nearest")
    with warnings.catch_warnings():  # the CQT warns about clips shorter than its filters
        warnings.simplefilter("ignore", UserWarning)
        chroma = _chroma_cqt(y, sr)  # tuning 0: an estimate would differ between chunks
    return _with_rhythm(log_mel, mfcc, delta, chroma, sr)


def _with_rhythm(log_mel: np.ndarray, mfcc: np.ndarray, delta: np.ndarray,
                 chroma: np.ndarray, sr: int) -> np.ndarray:
    """The onset strength and tempogram bands from the log-mel, stacked after the spectral
    features, all cut to the shortest."""
    # n_fft tells librosa how far to shift the flux back to the frame centres
    onset = librosa.onset.onset_strength(S=log_mel, sr=sr, hop_length=HOP, n_fft=N_FFT)[None]
    tempo = librosa.feature.tempogram(
        onset_envelope=onset[0], sr=sr, hop_length=HOP, win_length=TEMPO_WIN
    )
    edges = _tempo_band_edges(sr / HOP)
    bands = np.stack([tempo[a:b].mean(axis=0) for a, b in itertools.pairwise(edges)])
    n = min(m.shape[1] for m in (mfcc, chroma, onset, bands))
    return np.concatenate([m[:, :n] for m in (mfcc, delta, chroma, onset, bands)])


def _frame_features_reference(y: np.ndarray, sr: int = ANALYSIS_SR) -> np.ndarray:
    """:func:`_frame_features` the plain librosa way (every basis rebuilt per call); kept
    as the reference that the tests and the speed benchmark compare against."""
    mel = librosa.feature.melspectrogram(
        y=y, sr=sr, n_fft=N_FFT, hop_length=HOP, n_mels=N_MELS, fmax=sr / 2
    )
    log_mel = librosa.power_to_db(mel, ref=1.0, amin=1e-10, top_db=None)
    mfcc = librosa.feature.mfcc(S=log_mel, n_mfcc=N_MFCC)
    delta = librosa.feature.delta(mfcc, width=9, mode="nearest")
    with warnings.catch_warnings():  # the CQT warns about clips shorter than its filters
        warnings.simplefilter("ignore", UserWarning)
        chroma = librosa.feature.chroma_cqt(y=y, sr=sr, hop_length=HOP, tuning=0.0)
    return _with_rhythm(log_mel, mfcc, delta, chroma, sr)


def pool_to_tokens(
    frames: np.ndarray, frame_rate: float, duration: float, rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and max of the frames falling in each token interval; ``L = ceil(dur * rate)``.

    A token that no frame centre falls in (rate above the frame rate) takes the linearly
    interpolated value at its centre instead.
    """
    n_tokens = max(1, math.ceil(duration * rate_hz - 1e-9))
    times = np.arange(len(frames)) / frame_rate
    token = np.minimum((times * rate_hz).astype(np.int64), n_tokens - 1)
    counts = np.bincount(token, minlength=n_tokens)
    sums = np.zeros((n_tokens, frames.shape[1]), np.float64)
    np.add.at(sums, token, frames)
    peaks = np.full((n_tokens, frames.shape[1]), -np.inf)
    np.maximum.at(peaks, token, frames)
    mean = sums / np.maximum(counts, 1)[:, None]
    empty = counts == 0
    if empty.any():
        centres = (np.arange(n_tokens) + 0.5) / rate_hz
        for c in range(frames.shape[1]):
            interp = np.interp(centres[empty], times, frames[:, c])
            mean[empty, c] = interp
            peaks[empty, c] = interp
    return mean.astype(np.float32), peaks.astype(np.float32)


def audio_features(wav_path: str | Path, rate_hz: float = 7.5) -> np.ndarray:
    """``[L, FEATURE_DIM]`` float32 speech features, one row per motion token.

    Reads any mono or multi-channel file soundfile can (wav, flac, ogg; int or float
    samples; any sample rate). Raises :class:`SemgestError` for a missing, empty,
    zero-length or unreadable file; warns on an all-silent one.
    """
    if not rate_hz > 0:
        raise SemgestError(f"feature rate must be positive, got {rate_hz}")
    frames, info, peak = frame_features_chunked(wav_path, _frame_features, hop=HOP)
    warn_if_silent(peak, wav_path)
    mean, peaks = pool_to_tokens(frames, ANALYSIS_SR / HOP, info.duration, rate_hz)
    onset_col = FEATURE_LAYOUT["onset"].start
    return np.concatenate(
        [mean[:, : onset_col + 1], peaks[:, onset_col : onset_col + 1], mean[:, onset_col + 1 :]],
        axis=1,
    )


@dataclass
class AudioFeatureStats:
    """Per-column mean and std of the training features; saved beside a model."""

    mean: np.ndarray
    std: np.ndarray
    rate_hz: float = 7.5
    version: int = FEATURE_VERSION

    @classmethod
    def from_features(cls, features: Iterable[np.ndarray], rate_hz: float = 7.5,
                      min_std: float = 1e-4) -> AudioFeatureStats:
        """Streamed over clips: only running sums are kept."""
        n, total, total_sq = 0, np.zeros(FEATURE_DIM), np.zeros(FEATURE_DIM)
        for f in features:
            f = np.asarray(f, np.float64)
            if f.ndim != 2 or f.shape[1] != FEATURE_DIM:
                raise SemgestError(f"expected features [L, {FEATURE_DIM}], got {f.shape}")
            n += len(f)
            total += f.sum(axis=0)
            total_sq += (f**2).sum(axis=0)
        if n == 0:
            raise SemgestError("no feature rows to compute normalisation statistics from")
        mean = total / n
        std = np.sqrt(np.maximum(total_sq / n - mean**2, 0.0))
        # Constant columns (e.g. silence-only data) must not blow up on division.
        return cls(mean.astype(np.float32), np.maximum(std, min_std).astype(np.float32), rate_hz)

    def normalize(self, features: np.ndarray) -> np.ndarray:
        return ((features - self.mean) / self.std).astype(np.float32)

    def denormalize(self, features: np.ndarray) -> np.ndarray:
        return (features * self.std + self.mean).astype(np.float32)

    def save(self, path: str | Path) -> None:
        doc = {
            "kind": "semgest.audio_feature_stats",
            "version": self.version,
            "rate_hz": self.rate_hz,
            "layout": {k: [s.start, s.stop] for k, s in FEATURE_LAYOUT.items()},
            "mean": [float(v) for v in self.mean],
            "std": [float(v) for v in self.std],
        }
        write_text_atomic(path, json.dumps(doc, indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> AudioFeatureStats:
        path = Path(path)
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError as err:
            raise SemgestError("feature statistics file does not exist", path=path) from err
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise SemgestError(f"not a JSON feature statistics file: {err}", path=path) from err
        if not isinstance(doc, dict) or doc.get("kind") != "semgest.audio_feature_stats":
            raise SemgestError("not a semgest audio feature statistics file", path=path)
        if doc.get("version") != FEATURE_VERSION:
            raise SemgestError(
                f"feature statistics version {doc.get('version')} does not match this "
                f"semgest's {FEATURE_VERSION}; recompute them", path=path, where="version")
        mean, std = (np.asarray(doc.get(k, []), np.float32) for k in ("mean", "std"))
        for key, arr in (("mean", mean), ("std", std)):
            if arr.shape != (FEATURE_DIM,):
                raise SemgestError(f"expected {FEATURE_DIM} values, got {arr.shape}",
                                   path=path, where=key)
        if not (std > 0).all():
            raise SemgestError("std values must be positive", path=path, where="std")
        return cls(mean, std, float(doc.get("rate_hz", 7.5)))
