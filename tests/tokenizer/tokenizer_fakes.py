"""Synthetic motion on the default skeleton (SeG joint names), for tokenizer tests."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from semgest.motion import Motion
from semgest.motion.skeletons import default_skeleton


def synthetic_motion(frames: int = 150, fps: float = 60.0, seed: int = 0) -> Motion:
    """Smooth sinusoidal joint rotations and a swaying root, different per seed."""
    rng = np.random.default_rng(seed)
    sk = default_skeleton()
    t = np.arange(frames)[:, None, None] / fps
    freq = rng.uniform(0.3, 1.5, (1, len(sk), 3))
    phase = rng.uniform(0, 2 * np.pi, (1, len(sk), 3))
    rotvec = 0.3 * np.sin(2 * np.pi * freq * t + phase)
    quats = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, len(sk), 4)
    root = np.zeros((frames, 3))
    root[:, 0] = 5 * np.sin(t[:, 0, 0])
    root[:, 1] = 95 + np.sin(3 * t[:, 0, 0])
    return Motion(sk, fps, root, quats)
