"""The "windows" dead-code rule: usage per training window, re-seeding inside busy cells."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from fakes.tokenizer import synthetic_motion
from semgest.errors import SemgestError
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.tokenizer import GestureTokenizer, get_preset
from semgest.tokenizer.config import PRESETS, Preset, TokenizerConfig
from semgest.tokenizer.evaluate import training_dead_codes
from semgest.tokenizer.model import PartVQVAE
from semgest.tokenizer.train import train_tokenizer
from semgest.tokenizer.upkeep import members_of_busiest_codes

DEMO_TOKENIZER = Path(__file__).parents[2] / "src/semgest/models/demo/tokenizer"


def windows_part(**changes) -> PartVQVAE:
    torch.manual_seed(0)
    cfg = replace(get_preset("tiny").model, dead_code_rule="windows", dead_code_ratio=0.5,
                  **changes)
    part = PartVQVAE(6, cfg)
    part.train()
    return part


def test_the_default_rule_is_the_library_one_and_old_configs_keep_it():
    cfg = TokenizerConfig.from_dict({k: v for k, v in TokenizerConfig().to_dict().items()
                                     if k != "dead_code_rule"})
    assert cfg.dead_code_rule == "tokens"
    part = PartVQVAE(6, replace(get_preset("tiny").model))
    assert part.upkeep is None
    assert part.quantizer.layers[0]._codebook.dead_code_threshold_ratio == pytest.approx(0.1)
    with pytest.raises(SemgestError, match="dead_code_rule"):
        TokenizerConfig(dead_code_rule="sometimes")


@pytest.mark.skipif(not DEMO_TOKENIZER.is_dir(), reason="packaged demo tokenizer not here")
def test_the_packaged_demo_tokenizer_was_trained_with_the_windows_rule():
    tok = GestureTokenizer.from_pretrained(DEMO_TOKENIZER)
    assert tok.config.dead_code_rule == "windows"
    assert tok.model.body.upkeep is not None and tok.model.hands.upkeep is not None


def test_windows_rule_turns_the_library_replacement_off():
    part = windows_part()
    assert part.upkeep is not None
    assert not any(layer._codebook.has_dead_code_replacement for layer in part.quantizer.layers)


def test_a_code_held_in_one_window_counts_once():
    part = windows_part()
    x = torch.randn(3, 16, 6)
    part(x)  # k-means init, usage starts at the mean
    before = part.upkeep.usage.clone()
    codes = torch.zeros(3, 4, part.upkeep.usage.shape[0], dtype=torch.long)
    codes[0, :, :] = 7  # code 7 held for a whole window, once in another
    codes[1, 0, :] = 7
    part.upkeep._track(0, codes[..., 0])
    decay = part.upkeep.decay
    expected = before[0, 7] * decay + 2 * (1 - decay)  # two windows, not five tokens
    assert float(part.upkeep.usage[0, 7]) == pytest.approx(float(expected))


def test_a_rarely_used_code_is_reseeded_halfway_into_the_busiest_cell():
    part = windows_part()
    x = torch.randn(4, 16, 6)
    codes = part(x)["codes"][..., 0].reshape(-1)
    book = part.quantizer.layers[0]._codebook
    busy = int(codes.mode().values)
    dead = (busy + 1) % book.codebook_size
    part.upkeep.usage[0] = 1.0
    part.upkeep.usage[0, busy] = 50.0
    part.upkeep.usage[0, dead] = 0.0
    out = part(x)
    z = out["z"].detach().reshape(-1, out["z"].shape[-1])
    members = z[out["codes"][..., 0].reshape(-1) == busy]
    halfway = 0.5 * (book.embed[0, busy] + members)  # the busy code got only EMA updates
    seed = book.embed[0, dead]
    assert torch.isclose(halfway, seed, atol=1e-5).all(1).any()
    # it restarts at the threshold (0.5 x the mean before it), not near zero
    mean_usage = float(part.upkeep.usage[0].mean())
    assert 0.3 * mean_usage < float(part.upkeep.usage[0, dead]) < 0.5 * mean_usage


def test_busiest_members_come_one_per_code_most_used_first():
    usage = torch.tensor([5.0, 1.0, 9.0, 0.0])
    picked = torch.tensor([0, 0, 1, 2, 2, 2])
    vectors = torch.arange(6.0)[:, None]
    codes, rows = members_of_busiest_codes(usage, picked, vectors, 2)
    assert codes.tolist() == [2, 0] and rows.shape == (2, 1)
    assert float(rows[0]) in (3.0, 4.0, 5.0) and float(rows[1]) in (0.0, 1.0)
    assert len(members_of_busiest_codes(usage, picked, vectors, 0)[1]) == 0


def test_eval_reports_the_training_dead_codes_of_the_windows_rule():
    motion = synthetic_motion(64)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    cfg = replace(get_preset("tiny").model, dead_code_rule="windows", dead_code_ratio=0.5)
    tok = GestureTokenizer(cfg, motion.skeleton, stats)
    tok.model.body.upkeep.usage[:] = 1.0
    tok.model.body.upkeep.usage[0, :4] = 0.0  # 4 of 16 codes under half the mean
    assert training_dead_codes(tok)["body"][0] == pytest.approx(4 / 16)
    assert training_dead_codes(tok)["body"][1] == 0.0


def test_init_from_takes_the_upkeep_from_the_preset(synthetic_spec, tmp_path, monkeypatch):
    first = train_tokenizer(synthetic_spec, tmp_path / "first", "tiny", max_steps=2,
                            progress=False)
    tiny = PRESETS["tiny"]
    windows = replace(tiny.model, dead_code_rule="windows", dead_code_ratio=0.5, width=64)
    monkeypatch.setitem(PRESETS, "tiny", Preset(windows, tiny.train))
    tuned = train_tokenizer(synthetic_spec, tmp_path / "tuned", "tiny", max_steps=2,
                            init_from=first, progress=False)
    before, after = GestureTokenizer.from_pretrained(first), GestureTokenizer.from_pretrained(tuned)
    assert after.config == replace(before.config, dead_code_rule="windows", dead_code_ratio=0.5)
    assert bool(after.model.body.upkeep.started)  # its usage was tracked and saved
    usage = after.model.body.upkeep.usage.numpy()
    assert np.isfinite(usage).all() and usage.sum() > 0
