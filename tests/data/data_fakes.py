"""Writers for tiny dataset files (wav, TextGrid, BVH) used by the data tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf
from praatio import textgrid

from semgest.motion import save_bvh
from skeleton_fakes import random_motion

WORDS = [(0.10, 0.35, "hello"), (0.50, 0.80, "big"), (0.85, 1.20, "world")]


def write_wav(path: Path, seconds: float = 1.5, rate: int = 16000) -> Path:
    t = np.arange(int(seconds * rate)) / rate
    sf.write(path, 0.1 * np.sin(2 * np.pi * 220.0 * t), rate)
    return path


def write_textgrid(path: Path, words=WORDS, seconds: float = 1.5) -> Path:
    grid = textgrid.Textgrid()
    grid.addTier(textgrid.IntervalTier("words", list(words), 0.0, seconds))
    phones = [(s, e, "AH0") for s, e, _ in words]
    grid.addTier(textgrid.IntervalTier("phones", phones, 0.0, seconds))
    grid.save(str(path), format="long_textgrid", includeBlankSpaces=True)
    return path


def write_bvh(path: Path, skeleton, frames: int, fps: float, seed: int) -> Path:
    save_bvh(random_motion(skeleton, frames=frames, fps=fps, seed=seed), path)
    return path
