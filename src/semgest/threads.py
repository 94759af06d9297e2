"""How many CPU threads torch uses: set once per process by the command line (``--threads``,
else ``$SEMGEST_THREADS``, else 1), and by each batch worker process for itself.

One thread is the default because generation, decoding and the retriever's forwards are many
small operations: on a shared 2-core machine extra threads mostly busy-wait on each other.
"""

from __future__ import annotations

import os
import queue
import threading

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


class Prefetched:
    """The items of ``iterable`` made in a daemon thread, at most ``depth`` ahead of the
    reader: two producers and consumers share the cores while only a few items are alive.
    Use as a context manager, so that a reader that stops early also stops the thread."""

    _DONE = object()

    def __init__(self, iterable, depth: int = 1) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._fill, args=(iter(iterable),), daemon=True)
        self._thread.start()

    def _fill(self, items) -> None:
        try:
            for item in items:
                if not self._offer((True, item)):
                    return
        except BaseException as exc:  # handed to the reader
            self._offer((False, exc))
            return
        self._offer((True, self._DONE))

    def _offer(self, entry) -> bool:
        while not self._stop.is_set():
            try:
                self._queue.put(entry, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def __iter__(self):
        while True:
            ok, item = self._queue.get()
            if not ok:
                raise item
            if item is self._DONE:
                return
            yield item

    def __enter__(self) -> Prefetched:
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
