"""A dataset clip: motion, optionally its speech audio and word timings, and metadata."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semgest.audio.transcript import Words
from semgest.motion.motion import Motion


@dataclass
class Clip:
    """One motion clip with what belongs to it.

    ``meta`` always has ``name`` (the file stem), ``dataset`` (the reader) and
    ``source_file``; readers add what their layout tells (speaker, style, label, ...).
    """

    motion: Motion
    audio: Path | None = None
    words: Words | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.meta.get("name", ""))
