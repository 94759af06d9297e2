"""Synthesis fixtures shared by the synthesis and the result-editing tests: tiny untrained
models, a 4 s click track with word timings, a fake retriever. A conftest imports them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
import torch

from fakes.synth import WORDS, FakeRetriever
from fakes.tokenizer import synthetic_motion
from semgest.generator import GestureGenerator, get_preset
from semgest.generator.config import GeneratorConfig
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.synth.models import load_models
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer import get_preset as tokenizer_preset

torch.set_num_threads(1)
SR = 16000


def write_tiny_models(root: Path) -> Path:
    """An untrained tiny tokenizer and a generator that fits it, saved under ``root``."""
    torch.manual_seed(0)
    motion = synthetic_motion(120)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    tok = GestureTokenizer(tokenizer_preset("tiny").model, motion.skeleton, stats)
    tok.encode(motion)
    tok.save_pretrained(root / "tokenizer")
    t = tok.config
    cfg = GeneratorConfig(**{**get_preset("tiny").model.to_dict(), "codebooks": t.num_quantizers,
                             "codebook_size": t.codebook_size, "downsample": t.downsample,
                             "fps": t.fps})
    GestureGenerator(cfg).save_pretrained(root / "generator")
    return root


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory) -> Path:
    return write_tiny_models(tmp_path_factory.mktemp("models"))


@pytest.fixture(scope="module")
def speech(tmp_path_factory) -> tuple[Path, Path]:
    """4 s of clicks on a 0.5 s grid (beats) and word timings to go with them."""
    root = tmp_path_factory.mktemp("speech")
    rng = np.random.default_rng(0)
    y = 0.01 * rng.normal(size=4 * SR)
    for k in range(1, 8):
        a = int(k * 0.5 * SR)
        y[a:a + 800] += 0.8 * np.sin(np.arange(800) / 3) * np.exp(-np.arange(800) / 200)
    wav = root / "speech.wav"
    sf.write(wav, y.astype(np.float32), SR)
    words = [{"word": w, "start": 0.3 + 0.35 * i, "end": 0.6 + 0.35 * i} for i, w in
             enumerate(WORDS)]
    transcript = root / "speech.json"
    transcript.write_text(json.dumps(words))
    return wav, transcript


@pytest.fixture()
def models(model_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "cache"))
    m = load_models(model_dir)
    m.retriever = lambda options: FakeRetriever()
    return m


