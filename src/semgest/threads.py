"""How many CPU threads torch uses: set once per process by the command line (``--threads``,
else ``$SEMGEST_THREADS``, else 1), and by each batch worker process for itself.

One thread is the default because generation, decoding and the retriever's forwards are many
small operations: on a shared 2-core machine extra threads mostly busy-wait on each other.
"""

from __future__ import annotations

import os

from semgest.errors import SemgestError

DEFAULT_THREADS = 1
THREADS_ENV = "SEMGEST_THREADS"
_chosen: dict[str, int] = {}  # the count this process set, once it has


def configured_threads(threads: int | None = None) -> int:
    """``threads`` if given, else ``$SEMGEST_THREADS``, else :data:`DEFAULT_THREADS`."""
    if threads is None:
        text = os.environ.get(THREADS_ENV, "").strip()
        if not text:
            return DEFAULT_THREADS
        try:
            threads = int(text)
        except ValueError:
            raise SemgestError(f"${THREADS_ENV} must be a whole number, not {text!r}") from None
    if threads < 1:
        raise SemgestError(f"the thread count must be 1 or more, not {threads}")
    return threads


def set_threads(threads: int | None = None) -> int:
    """Set torch's intra-op thread count (see :func:`configured_threads`); returns it."""
    import torch  # here, so that importing this module (the CLI does) stays cheap

    count = configured_threads(threads)
    torch.set_num_threads(count)
    _chosen["threads"] = count
    return count


def ensure_threads() -> int:
    """For library entry points (model loading): :func:`set_threads` with the configured
    default, unless this process (the CLI, a batch worker) has already chosen a count."""
    return _chosen["threads"] if "threads" in _chosen else set_threads()
