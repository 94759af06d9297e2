"""Fuzz fixtures: the tally table at the end of a run, bounded memory, tiny models."""

from __future__ import annotations

from pathlib import Path

import pytest
from fuzz_tools import MAX_RSS_GROWTH_GB, TALLY, peak_rss_gb

from fakes.synthesis import write_tiny_models


def pytest_terminal_summary(terminalreporter):
    if not TALLY:
        return
    cols = ("tried", "clean errors", "accepted", "crashes", "hangs")
    terminalreporter.write_line("")
    terminalreporter.write_line("fuzz: " + " | ".join(["reader", *cols]))
    for reader in sorted(TALLY):
        row = [str(TALLY[reader][c]) for c in cols]
        terminalreporter.write_line("fuzz: " + " | ".join([reader, *row]))
    terminalreporter.write_line(f"fuzz: peak RSS {peak_rss_gb():.2f} GB")


@pytest.fixture(autouse=True)
def _bounded_memory():
    # The peak is the process's: in a whole-suite run other tests' models count too, so a
    # test is held to what it adds to the peak so far.
    before = peak_rss_gb()
    yield
    grown = peak_rss_gb() - before
    assert grown < MAX_RSS_GROWTH_GB, f"peak RSS grew {grown:.2f} GB in one test"


# -- tiny models --------------------------------------------------------------------------


@pytest.fixture(scope="session")
def tiny_models(tmp_path_factory) -> Path:
    """An untrained tiny tokenizer and generator saved under one folder."""
    return write_tiny_models(tmp_path_factory.mktemp("models"))
