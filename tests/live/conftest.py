"""Fixtures: tiny untrained models (as in tests/pipeline), a fake retriever, speech chunks."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tokenizer"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pipeline"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from pipeline_fakes import FakeRetriever
from tokenizer_fakes import synthetic_motion

from semgest.generator import GestureGenerator, get_preset
from semgest.generator.config import GeneratorConfig
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.pipeline import load_models
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer import get_preset as tokenizer_preset

torch.set_num_threads(1)
SR = 16000


@pytest.fixture(scope="session")
def model_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("models")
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


@pytest.fixture(scope="session")
def models(model_dir, tmp_path_factory):
    m = load_models(model_dir)
    m.retriever = lambda options: FakeRetriever()
    return m
