"""Audio beats: onsets likely to carry gesture strokes (paper Sec. 6.1, "when to merge").

Peaks of the onset-strength envelope (spectral flux of the log-mel spectrogram, 16 kHz,
16 ms hop), picked with :func:`librosa.util.peak_pick`. Parameters, in seconds so that
they do not depend on the analysis hop:

* ``min_spacing_s`` (0.25): no two beats closer than this; strokes rarely come faster
  than four per second.
* ``peak_window_s`` (0.1): a beat is the largest envelope value within +-this.
* ``mean_window_s`` (0.3): ... and exceeds the local mean over +-this by ``delta``.
* ``delta`` (0.07): threshold above the local mean, in units of the envelope normalised
  to [0, 1] over the whole recording.
"""

from __future__ import annotations

from pathlib import Path

import librosa
import numpy as np

from semgest.audio.io import ANALYSIS_SR, frame_features_chunked, warn_if_silent

BEAT_HOP = 256


def _onset_envelope(y: np.ndarray) -> np.ndarray:
    return librosa.onset.onset_strength(y=y, sr=ANALYSIS_SR, hop_length=BEAT_HOP)[None]


def audio_beats(
    wav_path: str | Path,
    min_spacing_s: float = 0.25,
    peak_window_s: float = 0.1,
    mean_window_s: float = 0.3,
    delta: float = 0.07,
) -> np.ndarray:
    """Beat times in seconds (float64, increasing). Empty for a silent recording."""
    env, _, peak = frame_features_chunked(wav_path, _onset_envelope, hop=BEAT_HOP)
    if warn_if_silent(peak, wav_path):
        return np.zeros(0)
    env = env[:, 0].astype(np.float64)
    span = env.max() - env.min()
    if span <= 0:
        return np.zeros(0)
    env = (env - env.min()) / span
    fps = ANALYSIS_SR / BEAT_HOP
    peak_w = max(1, round(peak_window_s * fps))
    mean_w = max(1, round(mean_window_s * fps))
    frames = librosa.util.peak_pick(
        env, pre_max=peak_w, post_max=peak_w + 1, pre_avg=mean_w, post_avg=mean_w + 1,
        delta=delta, wait=max(1, round(min_spacing_s * fps)),
    )
    return frames.astype(np.float64) / fps
