"""Autoregressive sampling: top-k with temperature, a KV cache, seed codes, sliding windows.

Windows. The model attends over at most ``block_size`` steps. When a window is full it
slides forward by ``block_size - carry`` steps: the last ``carry`` steps stay as context,
their cache is rebuilt once at the new positions, and generation continues. Memory is
therefore bounded by one window whatever the length; the no-cache path uses the very same
windows, so both give the same codes for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from semgest.errors import SemgestError
from semgest.generator.model import GeneratorModel, KVCache


@dataclass
class SamplingStats:
    """What a run did: the largest window it attended over and how often it re-filled."""

    peak_window: int = 0
    prefills: int = 0


def sample_levels(model: GeneratorModel, state: torch.Tensor, top_k: int | None,
                  temperature: float, rng: np.random.Generator) -> torch.Tensor:
    """The 2R codes of one step from its state ``[C]``, level by level."""
    codes, lower = [], None
    n = model.cfg.codebook_size
    for level in range(model.cfg.levels):
        logits = model.level_logits(state, level, lower).numpy()
        code = pick(logits, top_k, temperature, rng)
        emb = model.code_out.weight[level * n + code]  # what the next level head reads
        lower = emb if lower is None else lower + emb
        codes.append(code)
    return torch.tensor(codes)


def pick(logits: np.ndarray, top_k: int | None, temperature: float,
         rng: np.random.Generator) -> int:
    """One code from ``[N]`` logits. NumPy: per-call overhead here is a few microseconds,
    a tenth of torch's, and generation makes 2R of these calls per step."""
    if temperature <= 0:  # greedy
        return int(logits.argmax())
    if top_k and top_k < len(logits):
        indices = np.argpartition(logits, -top_k)[-top_k:]
        indices = indices[np.argsort(-logits[indices], kind="stable")]
    else:
        indices = np.arange(len(logits))
    z = logits[indices].astype(np.float64) / temperature
    probs = np.exp(z - z.max())
    cdf = np.cumsum(probs)
    return int(indices[min(np.searchsorted(cdf, rng.random() * cdf[-1], side="right"),
                           len(cdf) - 1)])


def previous_codes(codes: torch.Tensor, first: int, stop: int, bos: int) -> torch.Tensor:
    """Model inputs ``[1, 2R, stop - first]`` of steps ``first..stop-1``: the codes of the
    step before each (BOS before step 0)."""
    prev = codes[:, max(first - 1, 0):stop - 1]
    if first == 0:
        prev = torch.cat([torch.full_like(codes[:, :1], bos), prev], dim=1)
    return prev[None]


@torch.inference_mode()
def sample_codes(model: GeneratorModel, audio_ctx: torch.Tensor,
                 seed_codes: torch.Tensor | None = None, *, top_k: int | None = 5,
                 temperature: float = 1.0, seed: int = 0, use_cache: bool = True,
                 carry: int | None = None, stats: SamplingStats | None = None) -> torch.Tensor:
    """Codes ``[2R, L]`` for audio context ``[L, (k+1)A]``; the first ``S`` steps are
    ``seed_codes`` ``[2R, S]`` (a seed pose), the rest are sampled."""
    cfg = model.cfg
    steps = audio_ctx.shape[0]
    carry = cfg.block_size // 2 if carry is None else carry
    if not 0 < carry < cfg.block_size:
        raise SemgestError(f"carry must lie in (0, {cfg.block_size}), got {carry}")
    n_seed = 0 if seed_codes is None else seed_codes.shape[1]
    if n_seed > steps:
        raise SemgestError(f"{n_seed} seed steps for only {steps} steps of audio")
    rng = np.random.default_rng(seed)
    stats = stats or SamplingStats()
    codes = torch.zeros((cfg.levels, steps), dtype=torch.long)
    if n_seed:
        codes[:, :n_seed] = seed_codes
    window, cache = 0, None
    for t in range(steps):
        while t - window >= cfg.block_size:
            window += cfg.block_size - carry
            cache = None
        if t < n_seed:
            continue
        state, cache = step_state(model, codes, audio_ctx, window, t, cache, stats)
        codes[:, t] = sample_levels(model, state, top_k, temperature, rng)
        if not use_cache:
            cache = None
    return codes


def step_state(model: GeneratorModel, codes: torch.Tensor, audio_ctx: torch.Tensor,
               window: int, t: int, cache: KVCache | None, stats: SamplingStats):
    """State of step ``t`` in the window starting at ``window``, and the updated cache."""
    if cache is None:  # (re)fill: the whole window up to t in one causal pass
        state, cache = model.trunk(previous_codes(codes, window, t + 1, model.bos),
                                   audio_ctx[None, window:t + 1])
        stats.prefills += 1
    else:
        state, cache = model.trunk(previous_codes(codes, t, t + 1, model.bos),
                                   audio_ctx[None, t:t + 1], start=t - window, cache=cache)
    stats.peak_window = max(stats.peak_window, cache[0][0].shape[2])
    return state[0, -1], cache
