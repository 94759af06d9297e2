"""Where semgest keeps what it can recompute (decoded LLM weights, embeddings, tokens)."""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    """``$SEMGEST_CACHE``, else ``$XDG_CACHE_HOME/semgest``, else ``~/.cache/semgest``."""
    root = os.environ.get("SEMGEST_CACHE")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "semgest"
