"""Synthetic motion on the default skeleton (SeG joint names), for tokenizer tests."""

from __future__ import annotations

import numpy as np

from fakes.skeleton import sinusoidal_rotations
from semgest.motion import Motion
from semgest.motion.skeletons import default_skeleton


def synthetic_motion(frames: int = 150, fps: float = 60.0, seed: int = 0) -> Motion:
    """Smooth sinusoidal joint rotations and a swaying root, different per seed."""
    t = np.arange(frames) / fps
    root = np.zeros((frames, 3))
    root[:, 0] = 5 * np.sin(t)
    root[:, 1] = 95 + np.sin(3 * t)
    return Motion(default_skeleton(), fps, root, sinusoidal_rotations(frames, fps, seed, 0.3))
