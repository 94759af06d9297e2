"""Reading speech audio: validation, mono mix-down, resampling, and bounded-memory chunks.

Everything downstream works on mono float32 at :data:`ANALYSIS_SR`. Long recordings are
never decoded whole: :func:`frame_features_chunked` reads them in chunks with a margin of
context on each side, so a two-hour file costs the memory of one chunk plus the (small)
per-frame result.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import librosa
import numpy as np
import soundfile as sf

from semgest.errors import SemgestError

ANALYSIS_SR = 16_000  # speech has little energy above 8 kHz; 16 kHz keeps features cheap
SILENCE_PEAK = 1e-4  # a recording whose peak stays below this is treated as silent
MIN_SAMPLE_RATE, MAX_SAMPLE_RATE = 1_000, 768_000
MAX_CHANNELS = 64
MAX_DURATION_S = 6 * 3600.0


@dataclass(frozen=True)
class AudioInfo:
    path: Path
    sample_rate: int
    channels: int
    num_frames: int

    @property
    def duration(self) -> float:
        return self.num_frames / self.sample_rate


def audio_info(path: str | Path) -> AudioInfo:
    """Check that ``path`` is a readable, non-empty recording and describe it."""
    path = Path(path)
    if not path.exists():
        raise SemgestError("audio file does not exist", path=path)
    if path.is_dir():
        raise SemgestError("expected an audio file, got a directory", path=path)
    if path.stat().st_size == 0:
        raise SemgestError("audio file is empty (0 bytes)", path=path)
    try:
        info = sf.info(str(path))
    except (sf.LibsndfileError, RuntimeError, OSError, ValueError, TypeError) as err:
        raise SemgestError(
            f"not a readable audio file (wav, flac, ogg, mp3 are supported): {err}", path=path
        ) from None
    if info.frames <= 0 or info.samplerate <= 0:
        raise SemgestError("audio file holds no samples (zero length)", path=path)
    _check_layout(info, path)
    return AudioInfo(path, int(info.samplerate), int(info.channels), int(info.frames))


def _check_layout(info, path: Path) -> None:
    """Rates, channel counts and lengths that speech can have, before anything is read."""
    if not MIN_SAMPLE_RATE <= info.samplerate <= MAX_SAMPLE_RATE:
        raise SemgestError(f"sample rate {info.samplerate} Hz is outside the supported "
                           f"{MIN_SAMPLE_RATE}-{MAX_SAMPLE_RATE} Hz", path=path)
    if not 1 <= info.channels <= MAX_CHANNELS:
        raise SemgestError(f"{info.channels} channels (at most {MAX_CHANNELS})", path=path)
    duration = info.frames / info.samplerate
    if duration > MAX_DURATION_S:
        raise SemgestError(f"{duration / 3600:.1f} hours of audio, more than the "
                           f"{MAX_DURATION_S / 3600:g} supported", path=path)


def _read_native(info: AudioInfo, start: int, stop: int) -> np.ndarray:
    """Samples [start, stop) of the file, mono float32 at its own rate."""
    try:
        with sf.SoundFile(str(info.path)) as f:
            f.seek(start)
            data = f.read(stop - start, dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError, OSError, ValueError) as err:
        raise SemgestError(f"corrupt audio data: {err}", path=info.path) from None
    if not np.isfinite(data).all():
        raise SemgestError("corrupt audio data: NaN or infinite samples", path=info.path)
    return data.mean(axis=1)  # mono: average the channels


def read_segment(info: AudioInfo, start: int, stop: int, sr: int = ANALYSIS_SR) -> np.ndarray:
    """Samples [start, stop) counted at rate ``sr``, read from the file and resampled."""
    ratio = info.sample_rate / sr
    native_start = max(0, math.floor(start * ratio))
    native_stop = min(info.num_frames, math.ceil(stop * ratio))
    y = _read_native(info, native_start, native_stop)
    if info.sample_rate != sr and len(y):
        y = librosa.resample(y, orig_sr=info.sample_rate, target_sr=sr, res_type="soxr_hq")
    want = stop - start
    y = y[:want]
    return np.pad(y, (0, want - len(y))).astype(np.float32, copy=False)


def num_samples_at(info: AudioInfo, sr: int = ANALYSIS_SR) -> int:
    return round(info.num_frames * sr / info.sample_rate)


def load_audio(path: str | Path, sr: int = ANALYSIS_SR) -> np.ndarray:
    """The whole recording, mono float32 at ``sr``. For long files prefer the chunked API."""
    info = audio_info(path)
    return read_segment(info, 0, num_samples_at(info, sr), sr)


def frame_features_chunked(
    path: str | Path,
    frame_fn: Callable[[np.ndarray], np.ndarray],
    hop: int,
    sr: int = ANALYSIS_SR,
    chunk_s: float = 60.0,
    margin_s: float = 4.0,
) -> tuple[np.ndarray, AudioInfo, float]:
    """Apply ``frame_fn(y) -> [C, frames]`` (centred frames, ``hop`` samples apart) to the
    whole file, chunk by chunk, and stitch the frames.

    Each chunk is read with ``margin_s`` of context either side so that windowed features
    (STFT, CQT, tempogram, deltas) near a chunk seam equal those of a one-shot computation.
    Returns ``(frames [N, C] float32, info, peak)`` where frame ``i`` is centred at
    ``i * hop / sr`` seconds and ``peak`` is the largest absolute sample seen.
    """
    info = audio_info(path)
    total = num_samples_at(info, sr)
    n_frames = 1 + total // hop
    chunk = max(1, round(chunk_s * sr / hop)) * hop  # whole frames, so seams fall on frames
    margin = round(margin_s * sr / hop) * hop
    pieces, peak = [], 0.0
    for core_start in range(0, total, chunk):
        core_stop = min(total, core_start + chunk)
        read_start, read_stop = max(0, core_start - margin), min(total, core_stop + margin)
        y = read_segment(info, read_start, read_stop, sr)
        peak = max(peak, float(np.abs(y).max(initial=0.0)))
        with warnings.catch_warnings():  # librosa warns on clips shorter than a window
            warnings.filterwarnings("ignore", message="n_fft=.* is too large")
            frames = np.asarray(frame_fn(y))
        first = (core_start - read_start) // hop
        last_global = n_frames if core_stop == total else core_stop // hop
        count = last_global - core_start // hop
        piece = frames[:, first : first + count]
        if piece.shape[1] < count:  # frame_fn may return one frame short at the very end
            piece = np.pad(piece, ((0, 0), (0, count - piece.shape[1])), mode="edge")
        pieces.append(piece.T.astype(np.float32))
    return np.concatenate(pieces, axis=0), info, peak


def warn_if_silent(peak: float, path: str | Path) -> bool:
    """Warn (do not fail) on an all-silent recording; return whether it is silent."""
    silent = peak < SILENCE_PEAK
    if silent:
        warnings.warn(f"{path}: the recording is silent (peak {peak:.2g})", stacklevel=3)
    return silent
