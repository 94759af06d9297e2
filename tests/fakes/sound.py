"""Test sounds: a steady tone as 16-bit PCM WAV (the viewer and the web app embed it)."""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np


def tone_wav(path: Path, seconds: float = 3.0, rate: int = 16000) -> Path:
    t = np.arange(int(seconds * rate)) / rate
    pcm = (0.2 * np.sin(2 * np.pi * 220 * t) * 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())
    return path
