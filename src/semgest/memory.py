"""Freed heap memory handed back to the system between the stages of a long run.

glibc keeps memory that Python and numpy free in its arenas (one per thread), where pages
of small freed blocks stay resident; a stage that then allocates a long motion adds to
them. ``malloc_trim(0)`` returns those free pages. Elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.lru_cache(maxsize=1)
def _trim():
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):  # not glibc
        return None


def release_freed_memory() -> None:
    """Give the allocator's free pages back to the system (glibc ``malloc_trim``)."""
    trim = _trim()
    if trim is not None:
        trim(0)
