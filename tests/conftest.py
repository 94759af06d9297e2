"""Shared test fixtures. Tests that read the real data in ../shared/data skip without it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("SEMGEST_SHARED_DATA", REPO.parent / "shared" / "data"))


def _data_dir(name: str) -> Path:
    path = SHARED_DATA / name
    if not path.is_dir():
        pytest.skip(f"real data {path} is absent (a fresh clone has no ../shared/data)")
    return path


@pytest.fixture
def seg_dir() -> Path:
    """``../shared/data/seg`` (SeG: bvh/ and SeG_list.xlsx)."""
    return _data_dir("seg")


@pytest.fixture
def bandai_dir() -> Path:
    return _data_dir("bandai")


@pytest.fixture
def beat2_dir() -> Path:
    return _data_dir("beat2")
