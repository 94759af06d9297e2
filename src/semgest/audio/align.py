"""Forced alignment without an acoustic model: speak the transcript, then warp time.

1. The transcript is synthesised with :mod:`semgest.audio.tts`, which knows exactly when
   each of its words is said.
2. Both recordings become frames of spectral features (log energy, MFCC 1-8 and their
   deltas at half weight, 20 ms hop), each normalised per utterance (mean 0, std 1 per
   column) so that speaker and channel differences matter less than what is said.
3. Long pauses (silence runs of at least :data:`MIN_PAUSE_S`) are cut out of both frame
   sequences before matching: the synthetic voice pauses where the text has punctuation,
   the speaker wherever they like, and silence matches silence too cheaply to anchor
   anything. Word starts and ends therefore land on speech, never inside a pause.
4. Dynamic time warping (a numba kernel equal, value for value, to
   :func:`librosa.sequence.dtw` with our steps, but ~4x faster and free of the GIL)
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

import math
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import librosa
import numba
import numpy as np

from semgest.audio.io import ANALYSIS_SR, SILENCE_PEAK, frame_features_chunked
from semgest.audio.transcript import Word, Words, read_transcript
from semgest.audio.tts import SENTENCE_PAUSE_S, iter_speech
from semgest.errors import SemgestError

HOP = 320  # 20 ms frames
FPS = ANALYSIS_SR / HOP
N_FFT = 512
N_MFCC = 9  # MFCC 1-8: the smooth spectral envelope; finer detail is more speaker than speech
MIN_PAUSE_S = 0.15
REFERENCE_LENGTH_SCALE = 1.0  # speaking rate of the synthetic reference (1 = the voice's own)
DELTA_WEIGHT = 0.5  # the deltas vary more between voices than the cepstra do
BLOCK_S = 20.0  # synthetic seconds per DTW block
LOOKAHEAD_S = 8.0  # extra synthetic context each block sees beyond what it commits
WINDOW_SLACK_S = 5.0  # real seconds a block's window reaches beyond the expected length
LOW_CONFIDENCE = 0.4  # half of a BEAT2 transcript swapped for another clip's scores ~0.3
CONFIDENCE_SPAN = 0.15  # path/null cost ratio 1 - this maps to confidence 1
NULL_SEGMENT_S = 0.5
MAX_LENGTH_RATIO = 4.0  # synthetic speech this many times longer than real: refuse
CHARS_PER_SECOND = 25.0  # faster than the voice (~20): the early check errs on the lenient side


@dataclass
class Alignment:
    words: Words
    confidence: float
    warnings: list[str] = field(default_factory=list)


# --- frames ------------------------------------------------------------------------------


def _frames(y: np.ndarray) -> np.ndarray:
    """``[17, T]``: log energy (dB), MFCC 1-8, and their deltas. The energy is both the
    pause detector's input and, normalised, a matching feature."""
    mel = librosa.feature.melspectrogram(y=y, sr=ANALYSIS_SR, n_fft=N_FFT, hop_length=HOP,
                                         n_mels=40, fmin=60.0, fmax=7600.0)
    log_mel = librosa.power_to_db(mel, ref=1.0, amin=1e-10, top_db=None)
    mfcc = librosa.feature.mfcc(S=log_mel, n_mfcc=N_MFCC)[1:]
    delta = librosa.feature.delta(mfcc, width=5, mode="nearest")
    energy = librosa.power_to_db(np.maximum(mel.sum(axis=0), 1e-10), ref=1.0)[None]
    return np.concatenate([energy, mfcc, delta])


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


def _side(frames: np.ndarray) -> _Side:
    energy = frames[:, 0]
    speech = _speech_mask(energy)
    keep = _keep_mask(speech, round(MIN_PAUSE_S * FPS))
    if keep.sum() < 2:
        keep[:] = True
    index = np.flatnonzero(keep)
    feats = _normalise(frames[index])
    feats[:, N_MFCC:] *= DELTA_WEIGHT  # columns: energy, N_MFCC - 1 cepstra, their deltas
    return _Side(feats.astype(np.float32), index, len(frames), speech.sum() / FPS)


# --- synthetic reference -------------------------------------------------------------------


def _synthetic_reference(words: Words, engine: str) -> tuple[np.ndarray, list[Word]]:
    """Frames of the transcript spoken by the TTS, and each word's synthetic times."""
    frames, out, offset = [], [], 0
    for piece in iter_speech(words, engine=engine, length_scale=REFERENCE_LENGTH_SCALE):
        pause = np.zeros(round(SENTENCE_PAUSE_S * piece.sample_rate), np.float32)
        y = librosa.resample(np.concatenate([piece.audio, pause]), orig_sr=piece.sample_rate,
                             target_sr=ANALYSIS_SR, res_type="soxr_hq")
        n = len(y) // HOP
        frames.append(_frames(y[: n * HOP])[:, :n].T)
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


def _confidence(path_cost: float, null_cost: float) -> float:
    """1 - path cost / null path cost, rescaled: the true transcript of BEAT2 clips scores
    ~0.9 (ratio ~0.87), another clip's transcript ~0.0 (ratio ~1.0)."""
    ratio = path_cost / max(null_cost, 1e-9)
    return float(np.clip((1.0 - ratio) / CONFIDENCE_SPAN, 0.0, 1.0))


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
    any times it carries are ignored) in the recording ``audio_path``.

    Raises :class:`SemgestError` for unreadable or silent audio, an empty transcript, or
    one far too long to be spoken in the recording; warns (and says so in
    ``Alignment.warnings``) when the transcript seems not to match the audio.
    """
    words = _transcript_words(transcript)
    real_frames, _, peak = frame_features_chunked(audio_path, _frames, hop=HOP)
    if peak < SILENCE_PEAK:
        raise SemgestError("the recording is silent: there is no speech to align",
                           path=audio_path)
    real = _side(real_frames)
    # Refuse hopeless cases before spending minutes synthesising them.
    _check_lengths(len(words), len(words.text) / CHARS_PER_SECOND, real.speech_s, audio_path)
    synth_frames, synth_words = _synthetic_reference(words, engine)
    synth = _side(synth_frames)
    notes = _check_lengths(len(words), synth.speech_s, real.speech_s, audio_path)
    block, lookahead = round(BLOCK_S * FPS), round(LOOKAHEAD_S * FPS)
    shuffled = _shuffled(synth.feats, round(NULL_SEGMENT_S * FPS))
    # the path and its null model at once: the DTW kernel runs without the GIL
    with ThreadPoolExecutor(1) as pool:
        null = pool.submit(warp, shuffled, real.feats, block, lookahead)
        first_real, path_cost = warp(synth.feats, real.feats, block, lookahead)
        _, null_cost = null.result()
    confidence = _confidence(path_cost, null_cost)
    if confidence < LOW_CONFIDENCE:
        notes.append(f"low alignment confidence {confidence:.2f}: the transcript may not "
                     "match the audio")
    for note in notes:
        warnings.warn(f"{audio_path}: {note}", stacklevel=2)
    return Alignment(_map_words(synth_words, synth, real, first_real), confidence, notes)


def align_files(audio_path: str | Path, transcript_path: str | Path,
                out_path: str | Path | None = None, engine: str = "auto") -> Alignment:
    """``semgest align AUDIO TRANSCRIPT [-o words.json]``: align and write the words."""
    result = align(audio_path, Path(transcript_path), engine=engine)
    if out_path is not None:
        result.words.save_json(out_path)
    return result
