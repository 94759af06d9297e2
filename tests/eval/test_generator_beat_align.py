"""BeatAlign in ``semgest eval generator``: generated vs. ground truth vs. shuffled audio."""

from __future__ import annotations

import json

import numpy as np
import pytest

import fakes.generator  # noqa: F401  (registers the fakepairs reader)
from fakes.tokenizer import synthetic_motion
from semgest.audio.features import FEATURE_LAYOUT
from semgest.generator.evaluate import (
    clip_audio_paths,
    evaluate_generator,
    onset_feature_beats,
)
from semgest.generator.train import train_generator
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.tokenizer import GestureTokenizer, get_preset

DATA = "fakepairs:unused"


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    import torch

    torch.manual_seed(0)
    motion = synthetic_motion(120)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    tok = GestureTokenizer(get_preset("tiny").model, motion.skeleton, stats)
    tok.encode(motion)  # initialises the codebooks
    tok_dir = tok.save_pretrained(tmp_path_factory.mktemp("tok"))
    out = tmp_path_factory.mktemp("gen")
    train_generator(DATA, tok_dir, out, "tiny", max_steps=20, progress=False)
    return out


def test_onset_feature_beats_are_the_onset_peaks():
    audio = np.zeros((40, 48), np.float32)
    col = FEATURE_LAYOUT["onset_peak"].start
    audio[[5, 12, 30], col] = [1.0, 2.0, 1.5]
    audio[13, col] = 0.5  # the falling side of a peak is no beat
    np.testing.assert_allclose(onset_feature_beats(audio, rate=10.0), [0.55, 1.25, 3.05])


def test_evaluate_adds_the_three_beat_aligns_and_keeps_the_token_metrics(trained):
    result = evaluate_generator(trained, DATA)
    assert {"accuracy", "perplexity", "accuracy_mean", "perplexity_mean", "steps"} <= set(result)
    for key in ("beat_align_generated", "beat_align_ground_truth", "beat_align_shuffled_audio"):
        assert result[key] is None or 0.0 <= result[key] <= 1.0
    assert result["audio_beats_from"] == ["onset feature"]  # the fake reader has no wavs
    assert result["beat_align_sigma_s"] == 0.3
    json.dumps(result)
    again = evaluate_generator(trained, DATA)  # seeded: the same numbers again
    assert again["beat_align_shuffled_audio"] == result["beat_align_shuffled_audio"]


def test_evaluate_without_beat_align_is_the_old_result(trained):
    result = evaluate_generator(trained, DATA, beat_align=False)
    assert not [k for k in result if k.startswith("beat_align")]


def test_dataset_clips_are_scored_against_their_wavs(beat2_dir):
    wavs = clip_audio_paths(f"beat2:{beat2_dir}")
    assert wavs["2_scott_0_1_1"].name == "2_scott_0_1_1.wav"
    assert clip_audio_paths(DATA) == {}
