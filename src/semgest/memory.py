"""Freed heap memory handed back to the system between the stages of a long run.

glibc keeps memory that Python and numpy free in its arenas (one per thread): after a
large block is freed it raises its mmap threshold (up to 32 MB), so later temporaries of
that size come from the arenas, where their pages stay resident once freed and a long
run's peak grows with its length. :func:`release_freed_memory` returns the free pages
(``malloc_trim``) and fixes the threshold, so that blocks from 4 MB up are mapped and
unmapped on their own. Elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter
MMAP_THRESHOLD_BYTES = 4 * 1024 * 1024


@functools.lru_cache(maxsize=1)
def _libc():
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
        if libc is not None and libc.malloc_trim and libc.mallopt:
            # once per process: a fixed threshold turns glibc's adjustment off
            libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
        return libc
    except (OSError, AttributeError):  # not glibc
        return None


def release_freed_memory() -> None:
    """Give the allocator's free pages back to the system (glibc ``malloc_trim``)."""
    libc = _libc()
    if libc is not None:
        libc.malloc_trim(0)
