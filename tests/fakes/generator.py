"""A fake ``fakepairs:`` reader of learnable (audio, codes) pairs, also for torchrun runs."""

from __future__ import annotations

import numpy as np

from semgest.generator.train import TokenPair, register_pair_reader
from semgest.tokenizer import GestureTokenizer

READER_CALLS = {"count": 0}


def fake_pairs(folder: str, tokenizer: GestureTokenizer, max_clips: int | None):
    """Six clips whose codes follow the audio: a loud step shifts a fixed code pattern."""
    READER_CALLS["count"] += 1
    r, n = tokenizer.config.codebooks, tokenizer.config.codebook_size
    for k in range(6)[:max_clips]:
        rng = np.random.default_rng(k)
        steps = 40 + 7 * k
        audio = rng.normal(size=(steps, 48)).astype(np.float32)
        phase = np.arange(steps) + k
        codes = np.stack([(phase * (j + 1) + (audio[:, 0] > 0)) % n for j in range(2 * r)])
        yield TokenPair(f"fake{k}", audio, codes.astype(np.int64))


register_pair_reader("fakepairs", fake_pairs)
