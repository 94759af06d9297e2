"""Fixtures: a tiny untrained tokenizer folder; the fake ``fakepairs:`` reader is registered."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

import fakes.generator  # noqa: F401  (registers the fakepairs reader)
from fakes.tokenizer import synthetic_motion
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.tokenizer import GestureTokenizer, get_preset

# The CPU is shared and busy: extra OpenMP threads only wait at barriers (10x slower here).
torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tokenizer_dir(tmp_path_factory) -> Path:
    torch.manual_seed(0)
    motion = synthetic_motion(120)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    tok = GestureTokenizer(get_preset("tiny").model, motion.skeleton, stats)
    tok.encode(motion)  # initialises the codebooks
    return tok.save_pretrained(tmp_path_factory.mktemp("tokenizer"))
