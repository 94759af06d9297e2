"""Word timings for tests, and a Praat TextGrid of them as the datasets publish it."""

from __future__ import annotations

from pathlib import Path

from praatio import textgrid

WORDS = [(0.10, 0.35, "hello"), (0.50, 0.80, "big"), (0.85, 1.20, "world")]


def write_textgrid(path: Path, words=WORDS, seconds: float = 1.5) -> Path:
    grid = textgrid.Textgrid()
    grid.addTier(textgrid.IntervalTier("words", list(words), 0.0, seconds))
    phones = [(s, e, "AH0") for s, e, _ in words]
    grid.addTier(textgrid.IntervalTier("phones", phones, 0.0, seconds))
    grid.save(str(path), format="long_textgrid", includeBlankSpaces=True)
    return path
