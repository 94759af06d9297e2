"""Writers for tiny dataset files (wav, TextGrid, BVH) used by the data tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf

from fakes.skeleton import random_motion
from fakes.transcript import WORDS, write_textgrid
from semgest.motion import save_bvh

__all__ = ["WORDS", "write_bvh", "write_textgrid", "write_wav"]


def write_wav(path: Path, seconds: float = 1.5, rate: int = 16000) -> Path:
    t = np.arange(int(seconds * rate)) / rate
    sf.write(path, 0.1 * np.sin(2 * np.pi * 220.0 * t), rate)
    return path


def write_bvh(path: Path, skeleton, frames: int, fps: float, seed: int) -> Path:
    save_bvh(random_motion(skeleton, frames=frames, fps=fps, seed=seed), path)
    return path
