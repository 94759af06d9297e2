"""Forced alignment without an acoustic model: speak the transcript, then warp time.

1. The transcript is synthesised with :mod:`semgest.audio.tts`, which knows exactly when
   each of its words is said. By default the reference voice is espeak-ng's library,
   phrase by phrase, far cheaper than piper's neural voice (``engine="piper"``), the
   fallback (figures in docs/decisions.md).
2. Both recordings become frames of spectral features (log energy, MFCC 1-8 for piper,
   1-5 for espeak, whose formant spectra match real voices only coarsely, and their
   deltas at half weight, 20 ms hop), each normalised per utterance (mean 0, std 1 per
   column) so that speaker and channel differences matter less than what is said.
3. Long pauses (silence runs of at least :data:`MIN_PAUSE_S`) are cut out of both frame
   sequences before matching: the synthetic voice pauses where the text has punctuation,
   the speaker wherever they like, and silence matches silence too cheaply to anchor
   anything. Word starts and ends therefore land on speech, never inside a pause.
4. Dynamic time warping (a numba kernel equal, value for value, to
   :func:`librosa.sequence.dtw` with our steps, but faster and free of the GIL)
   aligns the two in blocks of :data:`BLOCK_S` of synthetic speech against a window of
   the real one, each block starting where the previous one's path left off and free to
   end anywhere, so memory stays bounded however long the recording is: 17 bytes per
   cell of a block's window (librosa's DTW took 28), for the path and its null model
   (below), which are warped on two threads at once; ~130 MB at ordinary speaking rates,
   at most ~420 MB when the speaker is four times slower than the voice.
5. Each synthetic word boundary is carried across the warping path.

The returned :class:`Alignment` has a ``confidence`` in [0, 1]: how much cheaper the
warping path is than the path found for a null reference, the same synthetic speech cut
into half-second pieces and shuffled (same voice and sounds, wrong order). Below
:data:`LOW_CONFIDENCE` the transcript probably does not match the audio, and a warning
says so.
"""

from __future__ import annotations

import functools
import math
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import librosa
import numba
import numpy as np
import scipy.fft
import soxr

from semgest.audio.io import ANALYSIS_SR, SILENCE_PEAK, frame_features_chunked
from semgest.audio.transcript import Word, Words, read_transcript
from semgest.audio.tts import (
    SENTENCE_PAUSE_S,
    espeak_library_available,
    iter_espeak_phrases,
    iter_speech,
    pick_engine,
    piper_available,
)
from semgest.errors import SemgestError

HOP = 320  # 20 ms frames
FPS = ANALYSIS_SR / HOP
N_FFT = 512
N_MELS, MEL_FMIN, MEL_FMAX = 40, 60.0, 7600.0
_MEL_LOG_STEP = math.log(6.4) / 27.0  # Slaney: 27 mel steps per factor 6.4 above 1 kHz
MIN_PAUSE_S = 0.15
REFERENCE_LENGTH_SCALE = 1.0  # piper reference's speaking rate (1 = the voice's own)
# espeak reference: slower than BEAT2 speakers (~200 wpm) and with 30 ms between words,
# which keeps short words apart as real speakers' are (tuned on BEAT2: 140-175 wpm and
# gaps of 20-50 ms score alike, 0 ms is worse; but any of them, 150 and 30 ms included,
# can now and then lose the path on a clip, scoring confidence ~0: see align())
ESPEAK_REFERENCE_WPM = 150
ESPEAK_REFERENCE_WORD_GAP = 3  # 10 ms units
DELTA_WEIGHT = 0.5  # the deltas vary more between voices than the cepstra do
BLOCK_S = 20.0  # synthetic seconds per DTW block
LOOKAHEAD_S = 8.0  # extra synthetic context each block sees beyond what it commits
WINDOW_SLACK_S = 5.0  # real seconds a block's window reaches beyond the expected length
# Against espeak the true transcript's path is less distinct from the null model's: on
# BEAT2 the ratio is 0.87-0.89 for whole clips, 0.93-0.96 for 20 s excerpts, 0.97-1.0 for
# another clip's transcript (0.89-0.95 with half of it swapped, which this cannot flag).
CONFIDENCE_SPAN_ESPEAK = 0.06
LOW_CONFIDENCE = 0.4  # half of a BEAT2 transcript swapped for another clip's scores ~0.3
NULL_SEGMENT_S = 0.5
MAX_LENGTH_RATIO = 4.0  # synthetic speech this many times longer than real: refuse
CHARS_PER_SECOND = 25.0  # faster than the voice (~20): the early check errs on the lenient side


@dataclass(frozen=True)
class _Reference:
    """How one reference voice is matched against real speech."""

    engine: str  # "espeak-lib" (phrases, libespeak-ng), "piper", "espeak" (word by word)
    n_mfcc: int  # MFCC 1..n_mfcc - 1: the smooth spectral envelope; finer detail is speaker
    confidence_span: float  # path/null cost ratio 1 - this maps to confidence 1


_REFERENCES = {
    "espeak-lib": _Reference("espeak-lib", n_mfcc=6, confidence_span=CONFIDENCE_SPAN_ESPEAK),
    "piper": _Reference("piper", n_mfcc=9, confidence_span=0.15),
    "espeak": _Reference("espeak", n_mfcc=9, confidence_span=0.15),
}


def _reference(engine: str) -> _Reference:
    """The reference voice for ``engine`` (auto, piper, espeak): espeak's library when
    it loads (much the cheapest), else what :func:`~semgest.audio.tts.pick_engine` picks."""
    if engine in ("auto", "espeak") and espeak_library_available():
        return _REFERENCES["espeak-lib"]
    return _REFERENCES[pick_engine(engine)]


@dataclass
class Alignment:
    words: Words
    confidence: float
    warnings: list[str] = field(default_factory=list)
    reference: str = ""  # the reference voice the words were aligned against


# --- frames ------------------------------------------------------------------------------


def _frames(y: np.ndarray, n_mfcc: int) -> np.ndarray:
    """``[2 n_mfcc - 1, T]``: log energy (dB), MFCC 1..n_mfcc - 1, and their deltas. The
    energy is both the pause detector's input and, normalised, a matching feature.

    The values of librosa's melspectrogram, power_to_db, mfcc and delta (a test checks
    them), computed here because importing ``librosa.feature`` (scipy.signal, scipy.stats,
    numba ufuncs) cost a fresh ``semgest align`` ~2 s of CPU, more than aligning a minute.
    """
    mel = _mel_basis() @ _power_spectrum(y)
    log_mel = 10.0 * np.log10(np.maximum(mel, 1e-10))
    mfcc = scipy.fft.dct(log_mel, axis=0, type=2, norm="ortho")[1:n_mfcc]
    energy = 10.0 * np.log10(np.maximum(mel.sum(axis=0), 1e-10))[None]
    return np.concatenate([energy, mfcc, _delta(mfcc)])


def _frames_librosa(y: np.ndarray, n_mfcc: int) -> np.ndarray:
    """:func:`_frames` with librosa: the reference it must equal."""
    mel = librosa.feature.melspectrogram(y=y, sr=ANALYSIS_SR, n_fft=N_FFT, hop_length=HOP,
                                         n_mels=N_MELS, fmin=MEL_FMIN, fmax=MEL_FMAX)
    log_mel = librosa.power_to_db(mel, ref=1.0, amin=1e-10, top_db=None)
    mfcc = librosa.feature.mfcc(S=log_mel, n_mfcc=n_mfcc)[1:]
    delta = librosa.feature.delta(mfcc, width=5, mode="nearest")
    energy = librosa.power_to_db(np.maximum(mel.sum(axis=0), 1e-10), ref=1.0)[None]
    return np.concatenate([energy, mfcc, delta])


def _power_spectrum(y: np.ndarray) -> np.ndarray:
    """``|librosa.stft(y, n_fft=N_FFT, hop_length=HOP)| ** 2``: centred Hann frames,
    zero-padded at the ends; float32 like librosa's."""
    padded = np.pad(y.astype(np.float32), N_FFT // 2)
    n = 1 + (len(padded) - N_FFT) // HOP
    step = padded.strides[0]
    frames = np.lib.stride_tricks.as_strided(padded, (n, N_FFT), (step * HOP, step),
                                             writeable=False)
    spectrum = scipy.fft.rfft(frames * _hann_window(), axis=1)
    return (spectrum.real**2 + spectrum.imag**2).T


@functools.lru_cache(maxsize=1)
def _hann_window() -> np.ndarray:
    return (0.5 - 0.5 * np.cos(2 * np.pi * np.arange(N_FFT) / N_FFT)).astype(np.float32)


def _hz_to_mel(hz: np.ndarray) -> np.ndarray:
    """Slaney's mel scale, librosa's default: linear up to 1 kHz, logarithmic above."""
    hz = np.asarray(hz, np.float64)
    log = 15.0 + np.log(np.maximum(hz, 1e-10) / 1000.0) / _MEL_LOG_STEP
    return np.where(hz >= 1000.0, log, hz / (200.0 / 3))


def _mel_to_hz(mel: np.ndarray) -> np.ndarray:
    mel = np.asarray(mel, np.float64)
    return np.where(mel >= 15.0, 1000.0 * np.exp(_MEL_LOG_STEP * (mel - 15.0)),
                    mel * (200.0 / 3))


@functools.lru_cache(maxsize=1)
def _mel_basis() -> np.ndarray:
    """``librosa.filters.mel`` for our settings: triangles on the Slaney scale, each
    normalised to unit area."""
    fft_hz = np.linspace(0, ANALYSIS_SR / 2, N_FFT // 2 + 1)
    edges = _mel_to_hz(np.linspace(_hz_to_mel(MEL_FMIN), _hz_to_mel(MEL_FMAX), N_MELS + 2))
    width = np.diff(edges)
    rising = (fft_hz[None] - edges[:-2, None]) / width[:-1, None]
    falling = (edges[2:, None] - fft_hz[None]) / width[1:, None]
    weights = np.maximum(0.0, np.minimum(rising, falling))
    return (weights * (2.0 / (edges[2:] - edges[:-2]))[:, None]).astype(np.float32)


def _delta(x: np.ndarray) -> np.ndarray:
    """``librosa.feature.delta(x, width=5, mode="nearest")``: the slope of the
    least-squares line through 5 frames, the edge frames repeated."""
    p = np.pad(x, ((0, 0), (2, 2)), mode="edge")
    n = x.shape[1]
    return (2 * (p[:, 4:] - p[:, :n]) + (p[:, 3 : n + 3] - p[:, 1 : n + 1])) / 10.0


def _speech_mask(energy_db: np.ndarray) -> np.ndarray:
    """Frames loud enough to be speech, relative to this recording's own levels."""
    floor, level = np.percentile(energy_db, [5, 95])
    threshold = max(floor + 0.3 * (level - floor), level - 45.0)
    return energy_db > threshold


def _keep_mask(speech: np.ndarray, min_pause_frames: int) -> np.ndarray:
    """Drop silence runs of at least ``min_pause_frames``, keeping one frame at each edge
    so that the boundary between speech and pause stays visible."""
    keep = np.ones(len(speech), bool)
    i = 0
    while i < len(speech):
        if speech[i]:
            i += 1
            continue
        j = i
        while j < len(speech) and not speech[j]:
            j += 1
        if j - i >= min_pause_frames:
            keep[i + 1 : j - 1] = False
        i = j
    return keep


def _normalise(feats: np.ndarray) -> np.ndarray:
    mean, std = feats.mean(axis=0), feats.std(axis=0)
    return (feats - mean) / np.maximum(std, 1e-6)


@dataclass
class _Side:
    """One recording's frames: features of the kept frames and their original indices."""

    feats: np.ndarray  # [K, D] normalised
    index: np.ndarray  # [K] original frame index of each kept frame
    n_frames: int
    speech_s: float


def _side(frames: np.ndarray, n_mfcc: int) -> _Side:
    energy = frames[:, 0]
    speech = _speech_mask(energy)
    keep = _keep_mask(speech, round(MIN_PAUSE_S * FPS))
    if keep.sum() < 2:
        keep[:] = True
    index = np.flatnonzero(keep)
    feats = _normalise(frames[index])
    feats[:, n_mfcc:] *= DELTA_WEIGHT  # columns: energy, n_mfcc - 1 cepstra, their deltas
    return _Side(feats.astype(np.float32), index, len(frames), speech.sum() / FPS)


# --- synthetic reference -------------------------------------------------------------------


def _reference_speech(words: Words, reference: _Reference):
    if reference.engine == "espeak-lib":
        return iter_espeak_phrases(words, ESPEAK_REFERENCE_WPM, ESPEAK_REFERENCE_WORD_GAP)
    return iter_speech(words, engine=reference.engine, length_scale=REFERENCE_LENGTH_SCALE)


def _synthetic_reference(words: Words, reference: _Reference
                         ) -> tuple[np.ndarray, list[Word]]:
    """Frames of the transcript spoken by the TTS, and each word's synthetic times."""
    frames, out, offset = [], [], 0
    for piece in _reference_speech(words, reference):
        pause = np.zeros(round(SENTENCE_PAUSE_S * piece.sample_rate), np.float32)
        # what librosa.resample(res_type="soxr_hq") calls, without importing librosa.core
        y = soxr.resample(np.concatenate([piece.audio, pause]), piece.sample_rate,
                          ANALYSIS_SR, quality="soxr_hq")
        n = len(y) // HOP
        frames.append(_frames(y[: n * HOP], reference.n_mfcc)[:, :n].T)
        t0 = offset / FPS
        out += [Word(w.word, w.start + t0, w.end + t0) for w in piece.words]
        offset += n
    return np.concatenate(frames), out


# --- warping ---------------------------------------------------------------------------------

_STEPS = np.array([[1, 1], [0, 1], [1, 0]])
# A diagonal step costs as much as two plain ones (so path costs compare across lengths),
# plus a small surcharge on stretching either side, which keeps the path from idling in
# one place (tuned on BEAT2: 1.35-1.5 is best, 1.0 and 2.0 are clearly worse).
_WEIGHTS = np.array([2.0, 1.5, 1.5])


@numba.jit(nopython=True, nogil=True, cache=True)
def _accumulate(cost: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Accumulated cost ``acc`` and the step taken into each cell (0 diagonal, 1 along the
    real axis, 2 along the synthetic one) for the steps of :data:`_STEPS` and their
    weights, from (0, 0). Equal, value for value, to ``librosa.sequence.dtw`` with these
    steps (the first step wins a tie), but specialised to them, and without the GIL, so
    the path and its null model can be computed at once."""
    n, m = cost.shape
    acc = np.empty((n, m), np.float64)
    step = np.zeros((n, m), np.int8)
    w_diag, w_right, w_down = weights[0], weights[1], weights[2]
    acc[0, 0] = cost[0, 0]
    for j in range(1, m):
        acc[0, j] = acc[0, j - 1] + w_right * cost[0, j]
        step[0, j] = 1
    for i in range(1, n):
        acc[i, 0] = acc[i - 1, 0] + w_down * cost[i, 0]
        step[i, 0] = 2
        for j in range(1, m):
            c = cost[i, j]
            best = acc[i - 1, j - 1] + w_diag * c
            k = 0
            right = acc[i, j - 1] + w_right * c
            if right < best:
                best, k = right, 1
            down = acc[i - 1, j] + w_down * c
            if down < best:
                best, k = down, 2
            acc[i, j] = best
            step[i, j] = k
    return acc, step


@numba.jit(nopython=True, nogil=True, cache=True)
def _backtrack(step: np.ndarray, end: int) -> np.ndarray:
    """The path ``[(row, col), ...]`` from the last row's column ``end`` back until it
    reaches row 0 (subsequence style: wherever in row 0 that is)."""
    n = step.shape[0]
    path = np.empty((n + step.shape[1], 2), np.int64)
    i, j, k = n - 1, end, 0
    path[0, 0], path[0, 1] = i, j
    while i > 0:
        s = step[i, j]
        if s != 1:
            i -= 1
        if s != 2:
            j -= 1
        if j < 0:
            break
        k += 1
        path[k, 0], path[k, 1] = i, j
    return path[: k + 1]


def _block_path(cost: np.ndarray) -> tuple[np.ndarray, float]:
    """Path from (0, 0) through all synthetic rows, ending at the best real column."""
    acc, steps = _accumulate(cost, _WEIGHTS)
    per_step = acc[-1] / (cost.shape[0] + np.arange(1, cost.shape[1] + 1))
    end = int(np.argmin(per_step))
    return _backtrack(steps, end)[::-1], float(per_step[end] / 2)


def _block_path_librosa(cost: np.ndarray) -> tuple[np.ndarray, float]:
    """:func:`_block_path` with ``librosa.sequence.dtw``: the reference it must equal."""
    acc, steps = librosa.sequence.dtw(C=cost, step_sizes_sigma=_STEPS, weights_mul=_WEIGHTS,
                                      backtrack=False, return_steps=True)
    per_step = acc[-1] / (cost.shape[0] + np.arange(1, cost.shape[1] + 1))
    end = int(np.argmin(per_step))
    path = librosa.sequence.dtw_backtracking(steps, step_sizes_sigma=_STEPS, subseq=True,
                                             start=end)
    return path[::-1], float(per_step[end] / 2)


def warp(synth: np.ndarray, real: np.ndarray, block: int, lookahead: int
         ) -> tuple[np.ndarray, float]:
    """For every synthetic frame, the first real frame it maps to; and the mean path
    cost per frame.

    Block by block: ``block`` synthetic frames plus ``lookahead`` more (so the path near
    the block's end is not forced) meet a window of real frames starting at the previous
    block's exit; the first ``block`` rows of the path are kept. The window's width
    follows the overall length ratio, capped, so memory is bounded whatever the length.
    """
    n_s, n_r = len(synth), len(real)
    ratio = min(MAX_LENGTH_RATIO, max(1.0 / MAX_LENGTH_RATIO, n_r / max(n_s, 1)))
    first_real = np.zeros(n_s, np.int64)
    s0 = r0 = 0
    total_cost = 0.0
    while s0 < n_s:
        s1 = min(n_s, s0 + block)
        s_end = min(n_s, s1 + lookahead)
        r_end = min(n_r, r0 + math.ceil((s_end - s0) * ratio * 1.5) + round(WINDOW_SLACK_S * FPS))
        path, mean_cost = _block_path(_pair_cost(synth[s0:s_end], real[r0:r_end]))
        total_cost += mean_cost * (s1 - s0)
        rows, firsts = np.unique(path[:, 0], return_index=True)  # path covers every row
        first_real[s0 + rows[: s1 - s0]] = r0 + path[firsts[: s1 - s0], 1]
        if s1 < n_s:
            r0 += int(path[firsts[s1 - s0], 1])  # the next block starts where this one left
        s0 = s1
    return np.minimum(first_real, n_r - 1), total_cost / max(n_s, 1)


def _pair_cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between all frame pairs, as float64 for librosa's DTW."""
    sq = (a**2).sum(1)[:, None] + (b**2).sum(1)[None, :] - 2.0 * (a @ b.T)
    return np.sqrt(np.maximum(sq, 0.0), dtype=np.float64)


def _shuffled(feats: np.ndarray, segment: int, seed: int = 0) -> np.ndarray:
    """The frames cut into ``segment``-frame pieces put in random order: speech with the
    same voice and sounds but other words, the null model for the confidence."""
    n = len(feats) // segment * segment
    if n < 2 * segment:
        return feats[::-1].copy()
    pieces = feats[:n].reshape(-1, segment, feats.shape[1])
    order = np.random.default_rng(seed).permutation(len(pieces))
    return pieces[order].reshape(n, feats.shape[1])


def _confidence(path_cost: float, null_cost: float, span: float) -> float:
    """1 - path cost / null path cost, rescaled by ``span``: with piper, the true
    transcript of BEAT2 clips scores ~0.9 (ratio ~0.87), another clip's ~0.0 (~1.0)."""
    ratio = path_cost / max(null_cost, 1e-9)
    return float(np.clip((1.0 - ratio) / span, 0.0, 1.0))


# --- mapping back ------------------------------------------------------------------------------


def _to_kept(index: np.ndarray, frame: float) -> int:
    """Position of the first kept frame at or after ``frame`` (original frame units)."""
    return int(min(len(index) - 1, np.searchsorted(index, frame)))


def _map_words(words: list[Word], synth: _Side, real: _Side, first_real: np.ndarray
               ) -> Words:
    gap_after = np.diff(real.index, append=real.index[-1] + 1) > 1  # kept frame before a cut
    gap_before = np.diff(real.index, prepend=real.index[0] - 1) > 1
    out, last = [], 0.0
    for w in words:
        k0 = _to_kept(synth.index, w.start * FPS)
        k1 = _to_kept(synth.index, w.end * FPS)
        r0, r1 = first_real[k0], first_real[k1]
        # A boundary that lands on the edge of a cut pause goes to the speech side of it.
        if gap_after[r0]:
            r0 = min(r0 + 1, len(real.index) - 1)
        if gap_before[r1] and r1 > r0:
            r1 -= 1
        start = max(real.index[r0] / FPS, last)
        end = max(start, real.index[r1] / FPS if k1 > k0 else start)
        out.append(Word(w.word, round(float(start), 3), round(float(end), 3)))
        last = end
    return Words(out)


# --- public API ----------------------------------------------------------------------------------


def _transcript_words(transcript: str | Path | Words) -> Words:
    if isinstance(transcript, Words):
        words = Words(Word(w.word) for w in transcript)
    elif isinstance(transcript, Path):
        words = read_transcript(transcript)
    else:
        words = Words.from_text(transcript)
    if not words:
        raise SemgestError("the transcript is empty: nothing to align")
    return words


def _check_lengths(n_words: int, spoken_s: float, real_s: float, path) -> list[str]:
    """Error when the transcript cannot fit in the speech; a note when it fills little."""
    ratio = spoken_s / max(real_s, 1.0 / FPS)
    if ratio > MAX_LENGTH_RATIO:
        raise SemgestError(
            f"the transcript ({n_words} words, ~{spoken_s:.1f} s of speech when spoken) is "
            f"far longer than the speech in the recording (~{real_s:.1f} s)", path=path)
    if ratio < 1.0 / MAX_LENGTH_RATIO:
        return [f"the transcript (~{spoken_s:.1f} s when spoken) covers only a small part "
                f"of the speech in the recording (~{real_s:.1f} s)"]
    return []


def align(audio_path: str | Path, transcript: str | Path | Words, engine: str = "auto"
          ) -> Alignment:
    """Word timings of ``transcript`` (plain text, a transcript file, or :class:`Words`;
    any times it carries are ignored) in the recording ``audio_path``. ``engine`` picks
    the reference voice: ``auto`` (espeak-ng's library when it loads, else piper),
    ``espeak`` (the same), or ``piper``. An espeak alignment with low confidence is
    redone against piper, when installed: espeak occasionally loses the path (and is
    the weaker judge of a mismatched transcript), piper is slow but rarely does.

    Raises :class:`SemgestError` for unreadable or silent audio, an empty transcript, or
    one far too long to be spoken in the recording; warns (and says so in
    ``Alignment.warnings``) when the transcript seems not to match the audio.
    """
    words = _transcript_words(transcript)
    reference = _reference(engine)
    result = _align_with(reference, audio_path, words)
    if (result.confidence < LOW_CONFIDENCE and reference.engine == "espeak-lib"
            and engine == "auto" and piper_available()):
        result = _align_with(_REFERENCES["piper"], audio_path, words)
    for note in result.warnings:
        warnings.warn(f"{audio_path}: {note}", stacklevel=2)
    return result


def _align_with(reference: _Reference, audio_path: str | Path, words: Words) -> Alignment:
    """:func:`align` against one reference voice, its warnings not yet issued."""
    frame_fn = functools.partial(_frames, n_mfcc=reference.n_mfcc)
    real_frames, _, peak = frame_features_chunked(audio_path, frame_fn, hop=HOP)
    if peak < SILENCE_PEAK:
        raise SemgestError("the recording is silent: there is no speech to align",
                           path=audio_path)
    real = _side(real_frames, reference.n_mfcc)
    # Refuse hopeless cases before spending minutes synthesising them.
    _check_lengths(len(words), len(words.text) / CHARS_PER_SECOND, real.speech_s, audio_path)
    synth_frames, synth_words = _synthetic_reference(words, reference)
    synth = _side(synth_frames, reference.n_mfcc)
    notes = _check_lengths(len(words), synth.speech_s, real.speech_s, audio_path)
    block, lookahead = round(BLOCK_S * FPS), round(LOOKAHEAD_S * FPS)
    shuffled = _shuffled(synth.feats, round(NULL_SEGMENT_S * FPS))
    # the path and its null model at once: the DTW kernel runs without the GIL
    with ThreadPoolExecutor(1) as pool:
        null = pool.submit(warp, shuffled, real.feats, block, lookahead)
        first_real, path_cost = warp(synth.feats, real.feats, block, lookahead)
        _, null_cost = null.result()
    confidence = _confidence(path_cost, null_cost, reference.confidence_span)
    if confidence < LOW_CONFIDENCE:
        notes.append(f"low alignment confidence {confidence:.2f}: the transcript may not "
                     "match the audio")
    return Alignment(_map_words(synth_words, synth, real, first_real), confidence, notes,
                     reference.engine)


def align_files(audio_path: str | Path, transcript_path: str | Path,
                out_path: str | Path | None = None, engine: str = "auto") -> Alignment:
    """``semgest align AUDIO TRANSCRIPT [-o words.json]``: align and write the words."""
    result = align(audio_path, Path(transcript_path), engine=engine)
    if out_path is not None:
        result.words.save_json(out_path)
    return result
