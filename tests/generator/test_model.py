"""The network: shapes, causality over steps and levels, the audio look-ahead, overfitting."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from semgest.generator import get_preset
from semgest.generator.model import GeneratorModel, audio_context, cross_entropy

CFG = get_preset("tiny").model


def make_model(**changes) -> GeneratorModel:
    torch.manual_seed(0)
    return GeneratorModel(replace(CFG, **changes)).eval()


def random_inputs(steps: int, batch: int = 2, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    codes = torch.randint(0, CFG.codebook_size, (batch, CFG.levels, steps), generator=g)
    prev = torch.cat([torch.full_like(codes[..., :1], CFG.codebook_size), codes[..., :-1]], -1)
    audio = torch.randn(batch, steps, CFG.audio_dim, generator=g)
    return prev, audio, codes


def test_logit_shape_and_initial_loss():
    model = make_model()
    prev, audio, codes = random_inputs(12)
    logits = model(prev, audio_context(audio, CFG.audio_lookahead), codes)
    assert logits.shape == (2, 12, CFG.levels, CFG.codebook_size)
    # Small initial weights: close to uniform, loss ~ ln N.
    loss = cross_entropy(logits, codes)
    assert abs(loss.item() - torch.log(torch.tensor(CFG.codebook_size)).item()) < 0.1


def test_audio_context_appends_future_rows_and_pads_with_zeros():
    audio = torch.arange(5.0)[None, :, None]  # one feature, rows 0..4
    ctx = audio_context(audio, 2)
    assert ctx.shape == (1, 5, 3)
    assert ctx[0, 1].tolist() == [1, 2, 3]
    assert ctx[0, 4].tolist() == [4, 0, 0]


def test_future_codes_do_not_change_earlier_logits():
    model = make_model()
    prev, audio, codes = random_inputs(12)
    ctx = audio_context(audio, CFG.audio_lookahead)
    base = model(prev, ctx, codes)
    t = 5
    prev2, codes2 = prev.clone(), codes.clone()
    codes2[..., t + 1:] = (codes2[..., t + 1:] + 3) % CFG.codebook_size
    prev2[..., t + 2:] = codes2[..., t + 1:-1]  # the inputs carry the changed codes
    out = model(prev2, ctx, codes2)
    # Steps up to t predict codes that did not change and see none of the changed ones.
    assert torch.allclose(out[:, :t + 1], base[:, :t + 1], atol=1e-6)
    assert not torch.allclose(out[:, t + 2:], base[:, t + 2:], atol=1e-4)


def test_audio_beyond_the_lookahead_is_invisible_and_within_it_visible():
    model = make_model()
    prev, audio, codes = random_inputs(12)
    k, t = CFG.audio_lookahead, 4
    base = model(prev, audio_context(audio, k), codes)
    far = audio.clone()
    far[:, t + k + 1:] += 5.0
    out = model(prev, audio_context(far, k), codes)
    assert torch.allclose(out[:, :t + 1], base[:, :t + 1], atol=1e-6)
    near = audio.clone()
    near[:, t + k] += 5.0  # the last row step t may see
    out = model(prev, audio_context(near, k), codes)
    assert not torch.allclose(out[:, t], base[:, t], atol=1e-4)


def test_a_level_sees_lower_levels_of_its_step_but_not_its_own_or_higher():
    model = make_model()
    prev, audio, codes = random_inputs(8)
    ctx = audio_context(audio, CFG.audio_lookahead)
    base = model(prev, ctx, codes)
    j = 1
    changed = codes.clone()
    changed[:, j] = (changed[:, j] + 1) % CFG.codebook_size  # level j of every step
    out = model(prev, ctx, changed)
    assert torch.allclose(out[:, :, :j + 1], base[:, :, :j + 1], atol=1e-6)
    assert not torch.allclose(out[:, :, j + 1:], base[:, :, j + 1:], atol=1e-4)


def test_window_longer_than_block_size_is_refused():
    model = make_model()
    prev, audio, codes = random_inputs(CFG.block_size + 1, batch=1)
    with pytest.raises(ValueError, match="block_size"):
        model(prev, audio_context(audio, CFG.audio_lookahead), codes)


def test_tiny_model_overfits_a_short_sequence():
    torch.manual_seed(0)
    model = GeneratorModel(CFG).train()
    prev, audio, codes = random_inputs(CFG.block_size, batch=1, seed=3)
    ctx = audio_context(audio, CFG.audio_lookahead)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(150):
        loss = cross_entropy(model(prev, ctx, codes), codes)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.1 * losses[0]


def test_cross_entropy_mask_ignores_steps():
    logits = torch.zeros(1, 3, CFG.levels, CFG.codebook_size)
    logits[0, 2] = 100.0  # huge loss only where masked out... except the true code
    targets = torch.zeros(1, CFG.levels, 3, dtype=torch.long)
    logits[0, 2, :, 0] = -100.0
    mask = torch.tensor([[True, True, False]])
    assert abs(cross_entropy(logits, targets, mask).item()
               - torch.log(torch.tensor(float(CFG.codebook_size))).item()) < 1e-5
