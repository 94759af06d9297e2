"""FGD: the Frechet distance, the tiny autoencoder's training, saving and scoring."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fakes.eval import stop_motion
from semgest.errors import SemgestError
from semgest.eval.data import iter_clips
from semgest.eval.fgd import FGDEncoder, fgd, frechet_distance, train_fgd_encoder
from semgest.motion.features import features_to_motion, motion_to_features


def jittered(motion, scale: float, seed: int):
    """The motion with Gaussian noise on every feature (rotations and root)."""
    feats, origin = motion_to_features(motion)
    noise = np.random.default_rng(seed).normal(0, scale, feats.shape)
    return features_to_motion(feats + noise, motion.skeleton, motion.fps, origin)


@pytest.fixture(scope="module")
def encoder_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fgd")
    train_fgd_encoder("library", out, "tiny", max_clips=14, progress=False)
    return out


@pytest.fixture(scope="module")
def clips():
    return [c.motion for c in iter_clips("library", max_clips=14)]


def test_frechet_distance_of_shifted_gaussians_is_the_squared_shift():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(4000, 3))
    b = rng.normal(size=(4000, 3)) + np.array([2.0, 0.0, 0.0])
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-6)
    assert frechet_distance(a, b) == pytest.approx(4.0, rel=0.05)
    wide = rng.normal(size=(4000, 3)) * 2.0  # trace term: 3 * (1 + 4 - 2 * 2) = 3
    assert frechet_distance(a, wide) == pytest.approx(3.0, rel=0.08)


def test_frechet_distance_refuses_too_few_or_mismatched_features():
    with pytest.raises(SemgestError):
        frechet_distance(np.zeros((1, 3)), np.zeros((5, 3)))
    with pytest.raises(SemgestError):
        frechet_distance(np.zeros((5, 3)), np.zeros((5, 4)))


def test_training_writes_a_safetensors_json_folder_that_loads(encoder_dir):
    names = sorted(p.name for p in encoder_dir.iterdir())
    assert {"config.json", "model.safetensors", "feature_stats.safetensors",
            "train_log.jsonl"} <= set(names)
    assert not [n for n in names if n.endswith((".pt", ".pkl", ".bin"))]
    meta = json.loads((encoder_dir / "config.json").read_text())
    assert meta["format"] == "semgest.fgd_encoder.v1" and meta["step"] == 30
    log = [json.loads(line) for line in (encoder_dir / "train_log.jsonl").read_text().splitlines()]
    losses = [r["loss"] for r in log if "loss" in r]
    assert losses[-1] < losses[0]  # it learns to reconstruct
    enc = FGDEncoder.from_pretrained(encoder_dir)
    assert enc.embed([stop_motion(np.array([0.5]), 1.0)]).shape == (1, enc.config.latent_dim)


def test_fgd_is_zero_for_the_same_motion_and_grows_with_noise(encoder_dir, clips):
    enc = FGDEncoder.from_pretrained(encoder_dir)
    real = clips[:7]
    same = fgd(enc, real, [m.copy() for m in real])
    other_real = fgd(enc, real, clips[7:])
    light = fgd(enc, real, [jittered(m, 0.05, k) for k, m in enumerate(real)])
    heavy = fgd(enc, real, [jittered(m, 0.5, k) for k, m in enumerate(real)])
    assert same == pytest.approx(0.0, abs=1e-6)
    assert same < light < heavy
    assert other_real < heavy


def test_fgd_accepts_a_folder_and_segments_of_any_length(encoder_dir, clips):
    short = [m.slice(0, 20) for m in clips[:4]]
    assert np.isfinite(fgd(encoder_dir, short, clips[4:8]))


def test_loading_a_folder_that_is_not_an_encoder_fails_clearly(tmp_path):
    with pytest.raises(SemgestError, match=r"config\.json"):
        FGDEncoder.from_pretrained(tmp_path)


def test_seg_clips_load_on_the_default_skeleton(seg_dir):
    (clip,) = list(iter_clips(f"seg:{seg_dir}", max_clips=1))
    from semgest.motion.skeletons import default_skeleton

    assert clip.motion.skeleton.names == default_skeleton().names
    assert clip.meta["label"]


def test_encoder_input_holds_frozen_features_and_clips_outliers():
    from semgest.eval.encoder import MAX_ABS_Z, encoder_input
    from semgest.motion.features import FeatureStats

    train = np.random.default_rng(0).normal(size=(500, 3))
    train[:, 1] = 95.0  # never moves in the training data (like the root height)
    stats = FeatureStats.fit([train])
    moved = np.array([[0.5, 97.0, 0.0], [1e3, 95.0, -1e3]])
    z = encoder_input(stats, moved)
    assert z.dtype == np.float32
    assert z[0, 1] == 0.0  # 2 cm would be 2e4 std at the 1e-4 floor
    assert z[1, 0] == MAX_ABS_Z and z[1, 2] == -MAX_ABS_Z
    assert z[0, 0] == pytest.approx(stats.normalize(moved)[0, 0], rel=1e-5)
