"""The fast sampler (static KV cache, pre-fetched weights) against the reference module path."""

from __future__ import annotations

import pytest
import torch

from semgest.generator import get_preset
from semgest.generator.model import GeneratorModel, audio_context
from semgest.generator.sampling import FastSampler, SamplingStats, sample_codes

CFG = get_preset("tiny").model


@pytest.fixture(scope="module")
def model() -> GeneratorModel:
    torch.manual_seed(0)
    m = GeneratorModel(CFG).eval()
    with torch.no_grad():  # sharper than the near-uniform init, so codes depend on context
        for p in m.parameters():
            p.mul_(20.0 if p.dim() >= 2 else 1.0)
    return m


def context(steps: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return audio_context(torch.randn(1, steps, CFG.audio_dim, generator=g),
                         CFG.audio_lookahead)[0]


def both(model, ctx, seed_codes=None, **kw):
    stats = SamplingStats(), SamplingStats()
    ref = sample_codes(model, ctx, seed_codes, fast=False, stats=stats[0], **kw)
    fast = sample_codes(model, ctx, seed_codes, fast=True, stats=stats[1], **kw)
    return ref, fast, stats


@pytest.mark.parametrize("use_cache", [True, False])
@pytest.mark.parametrize("options", [
    {}, {"top_k": None}, {"top_k": 1}, {"temperature": 0.0}, {"top_k": 3, "temperature": 0.7},
    {"carry": 3, "seed": 5},
])
def test_fast_path_gives_the_reference_codes_and_stats(model, use_cache, options):
    ctx = context(4 * CFG.block_size + 3)  # several window slides
    ref, fast, (s_ref, s_fast) = both(model, ctx, use_cache=use_cache, **options)
    torch.testing.assert_close(fast, ref, rtol=0, atol=0)
    assert s_fast == s_ref


@pytest.mark.parametrize("n_seed", [1, 5, CFG.block_size + 2, 40])
def test_fast_path_continues_seed_codes_like_the_reference(model, n_seed):
    ctx = context(40, seed=1)
    g = torch.Generator().manual_seed(n_seed)
    seed_codes = torch.randint(0, CFG.codebook_size, (CFG.levels, n_seed), generator=g)
    ref, fast, (s_ref, s_fast) = both(model, ctx, seed_codes, seed=3)
    torch.testing.assert_close(fast, ref, rtol=0, atol=0)
    assert torch.equal(fast[:, :n_seed], seed_codes)
    assert s_fast == s_ref


def test_fast_trunk_is_bit_identical_to_the_model_with_prefill_then_cached_steps(model):
    steps, first = CFG.block_size, 5
    g = torch.Generator().manual_seed(2)
    codes = torch.randint(0, CFG.codebook_size, (CFG.levels, steps), generator=g)
    prev = torch.cat([torch.full_like(codes[:, :1], model.bos), codes[:, :-1]], dim=1)[None]
    ctx = context(steps, seed=2)[None]
    with torch.inference_mode():
        state, cache = model.trunk(prev[..., :first], ctx[:, :first])  # the module path
        expected = [state[0, -1]]
        for p in range(first, steps):
            state, cache = model.trunk(prev[..., p:p + 1], ctx[:, p:p + 1], start=p, cache=cache)
            expected.append(state[0, -1])
        fast = FastSampler(model)
        inputs, audio = fast.code_in[prev[0] + model.in_offsets[:, None]].sum(0), ctx[0]
        states = [fast.trunk(inputs[:first], audio[:first], 0)]  # prefill of 0..first-1
        states += [fast.trunk(inputs[p:p + 1], audio[p:p + 1], p) for p in range(first, steps)]
    # The very same kernels on the same shapes: bit for bit, not just close.
    torch.testing.assert_close(torch.cat(states), torch.stack(expected), rtol=0, atol=0)
    assert fast.layers[0].rows.shape == (CFG.block_size, 3 * CFG.n_embd)  # static cache


def test_fast_path_is_deterministic_per_seed(model):
    ctx = context(50, seed=4)
    a, b = (sample_codes(model, ctx, seed=9) for _ in range(2))
    assert torch.equal(a, b)
    assert not torch.equal(a, sample_codes(model, ctx, seed=10))
