"""Fixtures: a folder of synthetic BVH clips, a dataset for the ``folder:`` reader."""

from __future__ import annotations

from pathlib import Path

import pytest

from fakes.tokenizer import synthetic_motion
from semgest.motion import save_bvh


@pytest.fixture(scope="session")
def synthetic_folder(tmp_path_factory) -> Path:
    """Eight short BVH clips of synthetic motion; a dataset for ``folder:``."""
    folder = tmp_path_factory.mktemp("synthetic_bvh")
    for k in range(8):
        save_bvh(synthetic_motion(100 + 13 * k, seed=k), folder / f"clip{k}.bvh")
    return folder


@pytest.fixture(scope="session")
def synthetic_spec(synthetic_folder) -> str:
    return f"folder:{synthetic_folder}"
