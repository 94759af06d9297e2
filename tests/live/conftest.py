"""Fixtures: tiny untrained models (as in tests/synth), a fake retriever, speech chunks."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from fakes.synth import FakeRetriever
from fakes.synthesis import write_tiny_models
from semgest.synth.models import load_models

torch.set_num_threads(1)
SR = 16000


@pytest.fixture(scope="session")
def model_dir(tmp_path_factory) -> Path:
    return write_tiny_models(tmp_path_factory.mktemp("models"))


@pytest.fixture(scope="session")
def models(model_dir, tmp_path_factory):
    m = load_models(model_dir)
    m.retriever = lambda options: FakeRetriever()
    return m
