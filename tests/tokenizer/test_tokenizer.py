"""The tokenizer API: shapes, any length and fps, save/load, validation, the loss, FK."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from fakes.tokenizer import synthetic_motion
from semgest.errors import SemgestError
from semgest.motion.features import FeatureStats, features_to_motion, motion_to_features
from semgest.tokenizer import GestureTokenizer, Tokens, get_preset
from semgest.tokenizer.model import part_loss
from semgest.tokenizer.tokenizer import part_layouts


def make_tokenizer(**changes) -> GestureTokenizer:
    torch.manual_seed(0)
    motion = synthetic_motion(200)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    cfg = replace(get_preset("tiny").model, **changes)
    tok = GestureTokenizer(cfg, motion.skeleton, stats)
    tok.encode(motion)  # the first pass initialises the codebooks (k-means)
    return tok


@pytest.fixture(scope="module")
def tok() -> GestureTokenizer:
    return make_tokenizer()


def test_encode_decode_shapes(tok):
    motion = synthetic_motion(120)
    tokens = tok.encode(motion)
    r, d = tok.config.codebooks, tok.config.downsample
    assert tokens.body.shape == tokens.hands.shape == (r, 120 // d)
    assert tokens.body.dtype == np.int64
    out = tok.decode(tokens)
    assert out.num_frames == 120 and out.fps == tok.config.fps
    assert out.skeleton.names == motion.skeleton.names
    latents = tok.latents(tokens)
    pre = tok.encode_latents(motion)
    for part in ("body", "hands"):
        assert latents[part].shape == pre[part].shape == (120 // d, tok.config.code_dim)


@pytest.mark.parametrize("frames", [1, 3, 37, 121])
def test_any_length_is_padded_and_cropped(tok, frames):
    tokens = tok.encode(synthetic_motion(frames))
    assert len(tokens) == -(-frames // tok.config.downsample)
    assert tok.decode(tokens).num_frames == frames


def test_other_frame_rates_are_resampled(tok):
    motion = synthetic_motion(60, fps=30.0)  # two seconds
    tokens = tok.encode(motion)
    assert tokens.fps == 60.0 and tokens.num_frames == 119
    assert tok.decode(tokens).fps == 60.0


def test_decode_keeps_origin_and_latents_decode_the_same(tok):
    motion = synthetic_motion(64)
    motion.root_translation[:, [0, 2]] += [100.0, -50.0]
    tokens = tok.encode(motion)
    out = tok.decode(tokens)
    np.testing.assert_allclose(out.root_translation[0, [0, 2]],
                               motion.root_translation[0, [0, 2]], atol=1e-6)
    again = tok.decode_latents(tok.latents(tokens), tokens.num_frames, tokens.origin)
    np.testing.assert_allclose(again.rotations, out.rotations, atol=1e-6)


def test_save_and_load_round_trip(tok, tmp_path):
    motion = synthetic_motion(90)
    tokens = tok.encode(motion)
    tok.save_pretrained(tmp_path / "model")
    files = sorted(p.name for p in (tmp_path / "model").iterdir())
    assert files == ["config.json", "feature_stats.safetensors", "model.safetensors"]
    json.loads((tmp_path / "model" / "config.json").read_text())
    loaded = GestureTokenizer.from_pretrained(tmp_path / "model")
    again = loaded.encode(motion)
    np.testing.assert_array_equal(again.body, tokens.body)
    np.testing.assert_array_equal(again.hands, tokens.hands)
    np.testing.assert_allclose(loaded.decode(tokens).rotations, tok.decode(tokens).rotations,
                               atol=1e-6)


def test_loading_bad_folders_raises_semgest_errors(tok, tmp_path):
    with pytest.raises(SemgestError, match="not a tokenizer folder"):
        GestureTokenizer.from_pretrained(tmp_path)
    tok.save_pretrained(tmp_path / "m")
    (tmp_path / "m" / "model.safetensors").write_bytes(b"garbage")
    with pytest.raises(SemgestError, match="safetensors"):
        GestureTokenizer.from_pretrained(tmp_path / "m")
    (tmp_path / "m" / "config.json").write_text("{")
    with pytest.raises(SemgestError, match="invalid JSON"):
        GestureTokenizer.from_pretrained(tmp_path / "m")


def test_tokens_are_validated_and_serialise(tok):
    tokens = tok.encode(synthetic_motion(40))
    assert Tokens.from_dict(json.loads(json.dumps(tokens.to_dict()))).to_dict() == \
        tokens.to_dict()
    bad = Tokens(tokens.body[:1], tokens.hands, tokens.num_frames, tokens.fps)
    with pytest.raises(SemgestError, match="shape"):
        tok.decode(bad)
    big = Tokens(tokens.body + tok.config.codebook_size, tokens.hands, 40, 60.0)
    with pytest.raises(SemgestError, match="lie in"):
        tok.decode(big)


def test_skeleton_mismatch_and_empty_motion(tok):
    motion = synthetic_motion(10)
    with pytest.raises(SemgestError, match="frames"):
        tok.encode(motion.slice(0, 0))
    other = motion.skeleton.copy()
    other.names[1] = "Spine"
    other.__post_init__()
    from semgest.motion import Motion

    with pytest.raises(SemgestError, match="retarget"):
        tok.encode(Motion(other, 60.0, motion.root_translation, motion.rotations))


def test_ablation_variants_build():
    vq = make_tokenizer(quantizer="vq")
    assert vq.encode(synthetic_motion(16)).body.shape[0] == 1
    conv = make_tokenizer(transformer_layers=0)
    assert isinstance(conv.model.body.encoder.transformer, torch.nn.Identity)
    assert conv.decode(conv.encode(synthetic_motion(16))).num_frames == 16


def test_parts_split_features_without_overlap(tok):
    layouts = part_layouts(tok.skeleton)
    body, hands = set(layouts["body"].columns), set(layouts["hands"].columns)
    assert not body & hands
    assert len(body | hands) == len(tok.stats.mean)
    assert len(layouts["hands"].joints) == 30


def test_loss_terms_and_zero_error():
    cfg = replace(get_preset("tiny").model, w_positions=0.1)
    tok = make_tokenizer(w_positions=0.1)
    x = torch.randn(2, 16, len(tok.layouts["hands"].columns))
    out = {"recon": x.clone(), "z": torch.zeros(2, 4, 8), "zq": torch.zeros(2, 4, 8)}
    terms = part_loss(x, out, cfg, tok.kinematics("hands"))
    assert set(terms) >= {"pose", "velocity", "acceleration", "commitment", "codebook",
                          "positions_cm", "total"}
    assert float(terms["total"]) == pytest.approx(0.0, abs=1e-6)


def test_kinematics_match_motion_forward_kinematics(tok):
    motion = synthetic_motion(20)
    feats, _ = motion_to_features(motion)
    feats[:, [0, 1, 3]] = 0.0  # root at the origin, no heading: the body FK's frame
    still = features_to_motion(feats, motion.skeleton, 60.0)
    parts = tok.split_parts(tok.stats.normalize(feats).astype(np.float32))
    kin = tok.kinematics("body")
    fk = kin(parts["body"])[0].numpy()
    joints = np.array(tok.layouts["body"].joints)[kin.order]
    expected = still.positions() - still.root_translation[:, None]
    np.testing.assert_allclose(fk, expected[:, joints], atol=1e-3)
