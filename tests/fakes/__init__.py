"""Fakes and fixtures shared by the tests, importable as ``fakes.<name>`` (pytest puts
``tests/`` on the path: ``pythonpath`` in pyproject.toml; child processes get ``PYTHONPATH``)."""

from __future__ import annotations

import os
from pathlib import Path

TESTS_DIR = Path(__file__).resolve().parents[1]
SOURCE_DIR = TESTS_DIR.parent / "src"


def child_env(**variables: str) -> dict[str, str]:
    """This process's environment for a child Python that imports ``semgest`` from this tree
    and ``fakes``, with ``variables`` set."""
    paths = [str(SOURCE_DIR), str(TESTS_DIR), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, **variables, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}
