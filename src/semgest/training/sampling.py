"""Training data helpers the stages share: a seeded dev split and random windows."""

from __future__ import annotations

import numpy as np

from semgest.errors import SemgestError


def split_clips(names: list[str], dev_clips: int, seed: int) -> dict[str, list[str]]:
    """Held-out dev clips, chosen by a seeded shuffle of the sorted names."""
    names = sorted(names)
    if len(names) < 2:
        raise SemgestError(f"need at least two clips to hold one out, got {len(names)}")
    n_dev = min(dev_clips, max(1, len(names) // 5)) if len(names) <= dev_clips else dev_clips
    order = np.random.default_rng(seed).permutation(len(names))
    dev = sorted(names[i] for i in order[:n_dev])
    return {"train": sorted(set(names) - set(dev)), "dev": dev}


class WindowSampler:
    """Random fixed-length windows; a clip is picked in proportion to its start positions.

    Sampling is a function of (seed, rank, step), so a resumed run sees the same batches.
    """

    def __init__(self, clips: list[np.ndarray], length: int, seed: int, rank: int = 0):
        self.clips, self.length, self.seed, self.rank = clips, length, seed, rank
        starts = np.array([max(len(c) - length + 1, 1) for c in clips], dtype=np.float64)
        self.weights = starts / starts.sum()

    def batch(self, size: int, step: int) -> np.ndarray:
        rng = np.random.default_rng([self.seed, self.rank, step])
        picks = rng.choice(len(self.clips), size=size, p=self.weights)
        return np.stack([self.window(self.clips[i], rng) for i in picks])

    def window(self, clip: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        start = int(rng.integers(0, max(len(clip) - self.length, 0) + 1))
        part = clip[start:start + self.length]
        if len(part) < self.length:  # short clip: hold its last frame
            part = np.concatenate([part, np.repeat(part[-1:], self.length - len(part), 0)])
        return part
