"""Word timings from Praat TextGrids and JSON word lists."""

from __future__ import annotations

import json
import math
from pathlib import Path

from semgest.data.clip import Word
from semgest.errors import SemgestError

WORD_SUFFIXES = (".TextGrid", ".json")


def read_words(path: str | Path) -> list[Word]:
    """Words with start and end times (seconds) from a ``.TextGrid`` or ``.json`` file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".textgrid":
        return read_textgrid_words(path)
    if suffix == ".json":
        return read_json_words(path)
    raise SemgestError(f"unknown word-timing file type {path.suffix!r}", path)


def read_textgrid_words(path: str | Path, tier: str = "words") -> list[Word]:
    """The intervals of the ``tier`` tier (else the first tier named like it, else the first
    interval tier), empty intervals dropped."""
    from praatio import textgrid

    path = Path(path)
    if not path.is_file():
        raise SemgestError("file not found", path)
    try:
        grid = textgrid.openTextgrid(str(path), includeEmptyIntervals=False)
    except Exception as exc:  # praatio raises many types for a malformed file
        raise SemgestError(f"not a readable TextGrid ({exc})", path) from None
    name = _pick_tier(grid, tier, path)
    words = [(e.label.strip(), float(e.start), float(e.end)) for e in grid.getTier(name).entries]
    return [w for w in words if w[0]]


def _pick_tier(grid, wanted: str, path: Path) -> str:
    from praatio.utilities.constants import INTERVAL_TIER

    names = [n for n in grid.tierNames if grid.getTier(n).tierType == INTERVAL_TIER]
    for candidates in ([n for n in names if n == wanted],
                       [n for n in names if wanted.lower().rstrip("s") in n.lower()],
                       names):  # fmt: skip
        if candidates:
            return candidates[0]
    raise SemgestError("TextGrid has no interval tier to read words from", path)


def read_json_words(path: str | Path) -> list[Word]:
    """``[{"word": ..., "start": ..., "end": ...}, ...]``, or that list under ``"words"``."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SemgestError("file not found", path) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SemgestError(f"not valid JSON ({exc})", path) from None
    if isinstance(data, dict) and "words" in data:
        data = data["words"]
    if not isinstance(data, list):
        raise SemgestError(
            'expected a list of {"word", "start", "end"} objects (or one under "words")', path
        )
    return [_json_word(item, k, path) for k, item in enumerate(data)]


def _json_word(item, k: int, path: Path) -> Word:
    where = f"item {k}"
    if not isinstance(item, dict):
        raise SemgestError(f"expected an object, got {type(item).__name__}", path, where)
    for key in ("word", "start", "end"):
        if key not in item:
            raise SemgestError(f"missing key {key!r}", path, where)
    word, start, end = item["word"], item["start"], item["end"]
    if not isinstance(word, str):
        raise SemgestError("'word' must be a string", path, where)
    for key, value in (("start", start), ("end", end)):
        if not _is_seconds(value):
            raise SemgestError(f"{key!r} must be a finite number of seconds", path, where)
    if end < start:
        raise SemgestError(f"'end' ({end}) is before 'start' ({start})", path, where)
    return (word, float(start), float(end))


def _is_seconds(value) -> bool:
    number = isinstance(value, int | float) and not isinstance(value, bool)
    return number and math.isfinite(value)
