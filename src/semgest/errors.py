"""The one exception family that may reach a user.

Every error caused by bad input is raised as a :class:`SemgestError` (or a subclass)
whose message names the file, the line or key, and what is wrong. The CLI prints that
message on one line and exits with code 2; anything else is a bug.
"""

from __future__ import annotations

import unicodedata
from pathlib import Path


class SemgestError(Exception):
    """Bad input or a failed precondition, with a message meant for the user."""

    def __init__(self, message: str, path: str | Path | None = None, where: str | None = None):
        self.path = None if path is None else str(path)
        self.where = where
        self.reason = message
        prefix = ""
        if self.path is not None:
            prefix = self.path + (f":{where}" if where else "") + ": "
        elif where:
            prefix = f"{where}: "
        super().__init__(prefix + message)


class MotionFormatError(SemgestError):
    """A motion file (BVH, npz, ...) that cannot be read as motion."""


def printable(text: object) -> str:
    """``text`` safe to print on a terminal: control characters (ANSI escapes, carriage
    returns, ...), bidirectional overrides and other invisible format characters are shown
    as ``\\x1b`` / ``\\u202e`` escapes instead of acting. For any text read from a file."""
    return "".join(_escaped(ch) for ch in str(text))


def _escaped(ch: str) -> str:
    if unicodedata.category(ch) not in _HIDDEN_CATEGORIES:
        return ch
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 \
        else f"\\U{code:08x}"


# Cc: C0/C1 controls, Cf: format (bidi overrides, zero-width), Zl/Zp: line and paragraph
# separators, Cs/Co/Cn: surrogates, private use and unassigned code points.
_HIDDEN_CATEGORIES = frozenset({"Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn"})
