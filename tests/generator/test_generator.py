"""Sampling and the GestureGenerator API: cache = no cache, seeds, windows, save/load."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from semgest.audio.features import AudioFeatureStats
from semgest.errors import SemgestError
from semgest.generator import GestureGenerator, get_preset
from semgest.generator.sampling import SamplingStats
from semgest.tokenizer import Tokens

CFG = get_preset("tiny").model


@pytest.fixture(scope="module")
def gen() -> GestureGenerator:
    torch.manual_seed(0)
    g = GestureGenerator(CFG)
    with torch.no_grad():  # sharper than the near-uniform init, so codes depend on context
        for p in g.model.parameters():
            p.mul_(20.0 if p.dim() >= 2 else 1.0)
    return g


def audio(steps: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(steps, 48)).astype(np.float32)


def test_generate_returns_tokens_for_every_audio_row(gen):
    tokens = gen.generate(audio(20))
    assert tokens.body.shape == tokens.hands.shape == (CFG.codebooks, 20)
    assert tokens.num_frames == 20 * CFG.downsample and tokens.fps == CFG.fps
    assert tokens.body.min() >= 0 and tokens.hands.max() < CFG.codebook_size


def test_kv_cache_gives_the_same_codes_as_no_cache_across_windows(gen):
    feats = audio(3 * CFG.block_size + 5)  # several window slides
    seed = Tokens(np.full((CFG.codebooks, 3), 2), np.full((CFG.codebooks, 3), 5), 12, CFG.fps)
    cached = gen.generate(feats, seed, seed=7)
    plain = gen.generate(feats, seed, seed=7, use_cache=False)
    np.testing.assert_array_equal(cached.body, plain.body)
    np.testing.assert_array_equal(cached.hands, plain.hands)


def test_same_seed_same_tokens_other_seed_other_tokens(gen):
    feats = audio(30)
    a, b, c = (gen.generate(feats, seed=s) for s in (1, 1, 2))
    np.testing.assert_array_equal(a.body, b.body)
    np.testing.assert_array_equal(a.hands, b.hands)
    assert not np.array_equal(a.body, c.body)


def test_top_1_is_greedy_and_ignores_the_seed(gen):
    feats = audio(20)
    a, b = gen.generate(feats, top_k=1, seed=1), gen.generate(feats, top_k=1, seed=2)
    np.testing.assert_array_equal(a.body, b.body)
    g = gen.generate(feats, temperature=0.0)
    np.testing.assert_array_equal(a.body, g.body)


def test_audio_conditions_the_codes(gen):
    a = gen.generate(audio(20, seed=0), top_k=1)
    b = gen.generate(audio(20, seed=1), top_k=1)
    assert not np.array_equal(a.body, b.body)


def test_prefix_tokens_start_the_result_and_change_what_follows(gen):
    feats = audio(20)
    r = CFG.codebooks
    prefix = Tokens(np.array([[3, 4, 5]] * r), np.array([[6, 7, 8]] * r), 12, CFG.fps)
    out = gen.generate(feats, prefix_tokens=prefix, top_k=1)
    np.testing.assert_array_equal(out.body[:, :3], prefix.body)
    np.testing.assert_array_equal(out.hands[:, :3], prefix.hands)
    assert not np.array_equal(out.body[:, 3:], gen.generate(feats, top_k=1).body[:, 3:])
    with pytest.warns(DeprecationWarning, match="prefix_tokens"):
        old = gen.generate(feats, seed_tokens=prefix, top_k=1)
    np.testing.assert_array_equal(old.body, out.body)


def test_long_generation_slides_windows_with_bounded_attention(gen):
    steps = 12 * CFG.block_size
    stats = SamplingStats()
    tokens = gen.generate(audio(steps), stats=stats)
    assert len(tokens) == steps
    assert stats.peak_window == CFG.block_size  # never more than one window attended
    slide = CFG.block_size - CFG.block_size // 2
    assert stats.prefills == 1 + (steps - CFG.block_size + slide - 1) // slide


def test_bad_inputs_raise_semgest_errors(gen):
    with pytest.raises(SemgestError, match="audio features"):
        gen.generate(np.zeros((10, 47), np.float32))
    with pytest.raises(SemgestError, match="seed steps"):
        seed = Tokens(np.zeros((CFG.codebooks, 30), int), np.zeros((CFG.codebooks, 30), int),
                      120, CFG.fps)
        gen.generate(audio(10), seed)
    with pytest.raises(SemgestError, match="lie in"):
        bad = Tokens(np.full((CFG.codebooks, 2), 99), np.zeros((CFG.codebooks, 2), int), 8, 60.0)
        gen.generate(audio(10), bad)


def test_save_load_round_trip_without_pickles(gen, tmp_path):
    stats = AudioFeatureStats.from_features([audio(50)], CFG.token_rate)
    g = GestureGenerator(CFG, gen.model, stats, meta={"note": "x"})
    g.save_pretrained(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "audio_stats.json", "config.json", "model.safetensors"]
    loaded = GestureGenerator.from_pretrained(tmp_path)
    assert loaded.config == CFG and loaded.meta["note"] == "x"
    np.testing.assert_allclose(loaded.audio_stats.mean, stats.mean)
    feats = audio(25)
    np.testing.assert_array_equal(g.generate(feats, seed=3).body,
                                  loaded.generate(feats, seed=3).body)


def test_loading_a_wrong_folder_fails_clearly(tmp_path):
    with pytest.raises(SemgestError, match=r"no config\.json"):
        GestureGenerator.from_pretrained(tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(SemgestError, match=r"semgest\.generator\.v1"):
        GestureGenerator.from_pretrained(tmp_path)
