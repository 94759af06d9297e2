"""Fixtures: a toy task for the loop; the stages' tiny data (synthetic BVH clips, a tiny
tokenizer, the ``fakepairs:`` reader) for the kill and resume tests."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

import fakes.generator  # noqa: F401  (registers the fakepairs reader)
from fakes.tokenizer import synthetic_motion
from semgest.motion import save_bvh
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.tokenizer import GestureTokenizer, get_preset

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def synthetic_spec(tmp_path_factory) -> str:
    folder = tmp_path_factory.mktemp("synthetic_bvh")
    for k in range(8):
        save_bvh(synthetic_motion(100 + 13 * k, seed=k), folder / f"clip{k}.bvh")
    return f"folder:{folder}"


@pytest.fixture(scope="session")
def tokenizer_dir(tmp_path_factory) -> Path:
    torch.manual_seed(0)
    motion = synthetic_motion(120)
    stats = FeatureStats.fit([motion_to_features(motion)[0]])
    tok = GestureTokenizer(get_preset("tiny").model, motion.skeleton, stats)
    tok.encode(motion)  # initialises the codebooks
    return tok.save_pretrained(tmp_path_factory.mktemp("tokenizer"))
