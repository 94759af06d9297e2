"""Autoregressive sampling: top-k with temperature, a KV cache, seed codes, sliding windows.

Windows. The model attends over at most ``block_size`` steps. When a window is full it
slides forward by ``block_size - carry`` steps: the last ``carry`` steps stay as context,
their cache is rebuilt once at the new positions, and generation continues. Memory is
therefore bounded by one window whatever the length; the no-cache path uses the very same
windows, so both give the same codes for the same seed.

Two implementations. The module path (``fast=False``: ``step_state`` + ``sample_levels``)
calls the model's modules and grows the cache with ``torch.cat``; it is the reference. The
fast path (:class:`FastSampler`, the default) does the same arithmetic with the weights
fetched once, a static KV cache written in place and top-k in a few cheap ops: at batch 1
the time goes to per-op overhead and to reading the weights from memory, not to FLOPs.
Both read the same parameters (checkpoints need nothing new) and the same seeded uniform
stream; ``tests/generator/test_fast_sampling.py`` checks that they give the same codes.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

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
                 carry: int | None = None, stats: SamplingStats | None = None,
                 fast: bool = True) -> torch.Tensor:
    """Codes ``[2R, L]`` for audio context ``[L, (k+1)A]``; the first ``S`` steps are
    ``seed_codes`` ``[2R, S]`` (a seed pose), the rest are sampled. ``fast=False`` runs the
    reference module path."""
    cfg = model.cfg
    steps = audio_ctx.shape[0]
    carry = cfg.block_size // 2 if carry is None else carry
    if not 0 < carry < cfg.block_size:
        raise SemgestError(f"carry must lie in (0, {cfg.block_size}), got {carry}")
    n_seed = 0 if seed_codes is None else seed_codes.shape[1]
    if n_seed > steps:
        raise SemgestError(f"{n_seed} seed steps for only {steps} steps of audio")
    stats = stats or SamplingStats()
    if fast:
        return FastSampler(model).sample(audio_ctx, seed_codes, top_k, temperature, seed,
                                         use_cache, carry, stats)
    rng = np.random.default_rng(seed)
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


# -- the fast path -------------------------------------------------------------------------
# The same arithmetic as the module path above, kernel for kernel, with what costs time at
# batch 1 taken out: module calls and Python wrappers (weights, transposed weight views and
# cache views are fetched once; ``torch.addmm``/``torch.layer_norm`` are what ``nn.Linear``
# and ``nn.LayerNorm`` run), ``torch.cat`` of the KV cache (a static per-layer buffer of
# q/k/v rows that the qkv matmul writes into in place), and top-k as one ``topk`` then
# arithmetic on k Python floats, with the uniform numbers drawn up front from the same
# seeded stream. Not done: projecting the audio of all steps in one matmul up front. MKL's
# result for a row depends on how many rows a matmul has (by an ulp), so the states would
# no longer match the module path bit for bit, for a few microseconds a step.


def _linear(layer: torch.nn.Linear) -> tuple[torch.Tensor, torch.Tensor]:
    """``(bias, weight.t())``: ``addmm(bias, x, weight.t())`` is what ``F.linear`` runs."""
    return layer.bias, layer.weight.t()


def _mm(linear: tuple[torch.Tensor, torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    return torch.addmm(linear[0], x, linear[1])


def _norm(layer: torch.nn.LayerNorm) -> tuple:
    return layer.normalized_shape, layer.weight, layer.bias, layer.eps


class _Layer:
    """One block's weights and views of its q/k/v rows, fetched once."""

    def __init__(self, block, rows: torch.Tensor, n_head: int) -> None:
        self.ln1, self.ln2 = _norm(block.ln1), _norm(block.ln2)
        self.qkv, self.proj = _linear(block.attn.qkv), _linear(block.attn.proj)
        self.fc, self.fc2 = _linear(block.mlp[0]), _linear(block.mlp[2])
        self.rows = rows  # [block_size, 3C]: q, k, v of each window position
        size, c = rows.shape[0], rows.shape[1] // 3

        def heads(z: torch.Tensor) -> torch.Tensor:  # [T, C] -> [1, H, T, D]
            return z.view(1, z.shape[0], n_head, c // n_head).transpose(1, 2)

        # Indexed by the end of the attended span: keys/values 0..p, the query of p alone,
        # the queries 0..p (a prefill), and the row slices the qkv matmul writes.
        self.k = [heads(rows[:p + 1, c:2 * c]) for p in range(size)]
        self.v = [heads(rows[:p + 1, 2 * c:]) for p in range(size)]
        self.q_one = [heads(rows[p:p + 1, :c]) for p in range(size)]
        self.q_all = [heads(rows[:p + 1, :c]) for p in range(size)]
        self.row_one = [rows[p:p + 1] for p in range(size)]
        self.row_all = [rows[:p + 1] for p in range(size)]


class FastSampler:
    """Eval-mode generation of one sequence with pre-fetched weights and a static KV cache.

    Each layer keeps a ``[block_size, 3C]`` buffer: row ``p`` holds the query, key and value
    of window position ``p``, written by the qkv matmul itself (``addmm(out=...)``); the
    attention reads keys and values ``0..p`` through views of it made once. Dropout is not
    applied (no preset has any, and generation runs the model in eval mode). The states are
    bit-identical to the module path's: the same kernels on the same shapes.
    """

    def __init__(self, model: GeneratorModel) -> None:
        cfg = model.cfg
        self.cfg, self.c = cfg, cfg.n_embd
        dtype = model.code_in.weight.dtype
        self.layers = [_Layer(b, torch.empty(cfg.block_size, 3 * cfg.n_embd, dtype=dtype),
                              cfg.n_head) for b in model.blocks]
        self.ln_f = _norm(model.ln_f)
        self.code_in = model.code_in.weight
        self.code_out_rows = model.code_out.weight.unbind(0)
        self.in_offsets = model.in_offsets[:, None]
        self.audio_in = _linear(model.audio_in)
        self.pos = model.pos.weight
        self.pos_one = self.pos.split(1)
        self.heads = [(_norm(h.net[0]), _linear(h.net[1]), _linear(h.net[3]))
                      for h in model.heads]
        self.bos = model.bos

    def trunk(self, codes: torch.Tensor, audio: torch.Tensor, first: int) -> torch.Tensor:
        """State ``[1, C]`` of the last of steps at window positions ``first..first+T-1``,
        from their summed previous-code embeddings ``[T, C]`` and audio context ``[T, (k+1)A]``;
        the cache must hold positions ``0..first-1``."""
        t = codes.shape[0]
        last = first + t - 1
        x = codes + _mm(self.audio_in, audio)
        x = x + (self.pos_one[first] if t == 1 else self.pos[first:last + 1])
        for w in self.layers:
            h = torch.layer_norm(x, *w.ln1)
            if first:  # one new query over the cached keys
                torch.addmm(w.qkv[0], h, w.qkv[1], out=w.row_one[last])
                y = F.scaled_dot_product_attention(w.q_one[last], w.k[last], w.v[last])
                y = y.reshape(1, self.c)  # [1, H, 1, D]: already in (head, dim) order
            else:  # a prefill: causal over positions 0..last
                torch.addmm(w.qkv[0], h, w.qkv[1], out=w.row_all[last])
                y = F.scaled_dot_product_attention(w.q_all[last], w.k[last], w.v[last],
                                                   is_causal=t > 1)
                y = y.transpose(1, 2).reshape(t, self.c)
            x.add_(_mm(w.proj, y))
            x.add_(_mm(w.fc2, F.gelu(_mm(w.fc, torch.layer_norm(x, *w.ln2)))))
        return torch.layer_norm(x if t == 1 else x[-1:], *self.ln_f)

    def levels(self, state: torch.Tensor, top_k: int | None, temperature: float,
               draws: list[float], at: int) -> list[int]:
        """The 2R codes of one step from its state ``[1, C]``; ``draws[at + level]`` are its
        uniform numbers."""
        codes, lower, n = [], None, self.cfg.codebook_size
        k = top_k if top_k and top_k < n else None
        for level, (ln, fc, out) in enumerate(self.heads):
            x = state if lower is None else state + lower
            logits = _mm(out, F.gelu(_mm(fc, torch.layer_norm(x, *ln))))  # [1, N]
            if temperature <= 0:
                code = int(logits.argmax())
            elif k is None:
                code = pick(logits[0].numpy(), None, temperature, _Draw(draws[at + level]))
            else:
                values, indices = torch.topk(logits, k)
                code = indices.tolist()[0][_pick_index(values.tolist()[0], temperature,
                                                       draws[at + level])]
            emb = self.code_out_rows[level * n + code]
            lower = emb if lower is None else lower + emb
            codes.append(code)
        return codes

    def sample(self, audio_ctx: torch.Tensor, seed_codes: torch.Tensor | None, top_k: int | None,
               temperature: float, seed: int, use_cache: bool, carry: int,
               stats: SamplingStats) -> torch.Tensor:
        steps, levels = audio_ctx.shape[0], self.cfg.levels
        codes = torch.zeros((levels, steps), dtype=torch.long)
        if seed_codes is not None and seed_codes.shape[1]:
            codes[:, :seed_codes.shape[1]] = seed_codes
        run = SamplerRun(self, seed_codes, top_k, temperature, seed, use_cache, carry, stats)
        sampled = run.extend(audio_ctx)
        if sampled:
            codes[:, steps - len(sampled):] = torch.tensor(sampled).T
        return codes

    def start(self, *, top_k: int | None = 5, temperature: float = 1.0, seed: int = 0,
              carry: int | None = None, seed_codes: torch.Tensor | None = None,
              stats: SamplingStats | None = None) -> SamplerRun:
        """A run that samples step by step as audio context rows arrive (live synthesis)."""
        carry = self.cfg.block_size // 2 if carry is None else carry
        if not 0 < carry < self.cfg.block_size:
            raise SemgestError(f"carry must lie in (0, {self.cfg.block_size}), got {carry}")
        return SamplerRun(self, seed_codes, top_k, temperature, seed, True, carry,
                          stats or SamplingStats())

    def _code_sum(self, prev: torch.Tensor) -> torch.Tensor:
        """``[T, C]``: the summed level embeddings of previous-step codes ``[2R, T]``."""
        return torch.embedding(self.code_in, prev + self.in_offsets).sum(dim=0)


class SamplerRun:
    """One sequence sampled incrementally: :meth:`extend` takes the audio context rows of
    the next steps and returns their codes, continuing the KV cache and the seeded uniform
    stream, so feeding the rows in pieces gives the codes of one :meth:`FastSampler.sample`
    over all of them. Rows before the current window are dropped: memory stays bounded."""

    @torch.inference_mode()
    def __init__(self, sampler: FastSampler, seed_codes: torch.Tensor | None,
                 top_k: int | None, temperature: float, seed: int, use_cache: bool,
                 carry: int, stats: SamplingStats) -> None:
        self.s, self.top_k, self.temperature = sampler, top_k, temperature
        self.use_cache, self.carry, self.stats = use_cache, carry, stats
        levels = sampler.cfg.levels
        self.n_seed = 0 if seed_codes is None else seed_codes.shape[1]
        # Row t of the inputs: the summed embeddings of step t-1's codes (BOS before step 0).
        prev = torch.full((levels, 1), sampler.bos, dtype=torch.long)
        if self.n_seed:
            prev = torch.cat([prev, seed_codes], dim=1)
        self.inputs: list[torch.Tensor] = list(sampler._code_sum(prev).split(1))
        self.audio: list[torch.Tensor] = []
        self.offsets = sampler.in_offsets[:, 0].tolist()
        self.base = 0  # the step of inputs[0] and audio[0]
        self.rng = np.random.default_rng(seed)
        self.steps = 0  # audio rows received
        self.window, self.filled = 0, 0  # filled: cached window positions (0: none)

    @torch.inference_mode()
    def extend(self, audio_ctx: torch.Tensor) -> list[list[int]]:
        """Codes (2R per step) of the sampled steps among the ``[n, (k+1)A]`` new rows."""
        first = self.steps
        self.audio.extend(audio_ctx.split(1))
        self.steps += audio_ctx.shape[0]
        todo = range(max(first, self.n_seed), self.steps)
        levels = self.s.cfg.levels
        draws = (self.rng.random(len(todo) * levels).tolist() if self.temperature > 0 and todo
                 else [])
        sampled = [self._step(t, draws, i * levels) for i, t in enumerate(todo)]
        self._forget_before(self.window)
        return sampled

    def _step(self, t: int, draws: list[float], at: int) -> list[int]:
        s, block, b = self.s, self.s.cfg.block_size, self.base
        while t - self.window >= block:
            self.window += block - self.carry
            self.filled = 0
        p = t - self.window
        if self.filled == 0:
            rows = slice(self.window - b, t + 1 - b)
            state = s.trunk(torch.cat(self.inputs[rows]), torch.cat(self.audio[rows]), 0)
            self.stats.prefills += 1
        else:
            state = s.trunk(self.inputs[t - b], self.audio[t - b], p)
        self.filled = p + 1 if self.use_cache else 0
        self.stats.peak_window = max(self.stats.peak_window, p + 1)
        step = s.levels(state, self.top_k, self.temperature, draws, at)
        rows = torch.tensor([c + o for c, o in zip(step, self.offsets, strict=True)])
        self.inputs.append(torch.sum(torch.embedding(s.code_in, rows), dim=0, keepdim=True))
        return step

    def _forget_before(self, step: int) -> None:
        drop = step - self.base
        if drop > 0:
            del self.inputs[:drop]
            del self.audio[:drop]
            self.base = step


class _Draw:
    """A one-number stand-in for a NumPy generator (``pick`` draws exactly once)."""

    def __init__(self, u: float) -> None:
        self.u = u

    def random(self) -> float:
        return self.u


def _pick_index(values: list[float], temperature: float, u: float) -> int:
    """``pick``'s choice among top-k logits ``values`` (descending), in float64 as there."""
    top = values[0] / temperature
    total, cdf = 0.0, []
    for v in values:
        total += math.exp(v / temperature - top)
        cdf.append(total)
    return min(bisect.bisect_right(cdf, u * total), len(cdf) - 1)
