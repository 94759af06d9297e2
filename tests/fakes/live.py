"""Speech chunks for the live tests."""

from __future__ import annotations

import numpy as np

from fakes.synth import WORDS
from semgest.audio.transcript import Word

SR = 16000


def speech_chunk(seconds: float, seed: int):
    """Clicks on a 0.5 s grid in noise, and the test words spread over it."""
    rng = np.random.default_rng(seed)
    y = 0.01 * rng.normal(size=round(seconds * SR))
    for k in range(1, int(seconds / 0.5)):
        a = int(k * 0.5 * SR)
        y[a:a + 800] += 0.8 * np.sin(np.arange(800) / 3) * np.exp(-np.arange(800) / 200)
    step = (seconds - 0.4) / len(WORDS)
    words = [Word(w, 0.2 + step * i, 0.2 + step * (i + 0.8)) for i, w in enumerate(WORDS)]
    return y.astype(np.float32), words
