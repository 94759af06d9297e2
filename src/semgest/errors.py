"""The one exception family that may reach a user.

Every error caused by bad input is raised as a :class:`SemgestError` (or a subclass)
whose message names the file, the line or key, and what is wrong. The CLI prints that
message on one line and exits with code 2; anything else is a bug.
"""

from __future__ import annotations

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
