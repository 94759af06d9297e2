"""Timing the stages of a synthesis, and running one stage beside another."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future
from contextlib import contextmanager


def in_background(fn, *args) -> Future:
    """``fn(*args)`` in a daemon thread: Ctrl-C in the main thread ends the process at once
    instead of waiting for it (a pool's worker would be joined at exit)."""
    future: Future = Future()

    def run() -> None:
        try:
            future.set_result(fn(*args))
        except BaseException as exc:  # handed to whoever waits for the result
            future.set_exception(exc)

    threading.Thread(target=run, daemon=True).start()
    return future


class Clock:
    """Seconds per stage; stages may run in two threads, so ``total`` is the wall time."""

    def __init__(self):
        self.timings: dict[str, float] = {}
        self.started = time.perf_counter()

    def timed(self, name: str, fn, *args):
        with self.stage(name):
            return fn(*args)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        yield
        self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - t0
