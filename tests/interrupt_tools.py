"""Ctrl-C of a ``semgest`` command in a child process: how long it takes to stop, and what
it leaves behind. Shared by the interrupt tests and ``benchmarks/ctrl_c.py``."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


@dataclass
class Interrupted:
    stop_s: float  # from SIGINT to the process's exit
    returncode: int
    stderr: str
    busy: bool  # it was still working when the signal came
    leftovers: list[str]  # new entries in the watched folders (temp folder included)


def _sigint_as_in_a_terminal() -> None:
    """In the child before exec: SIGINT at its default, so that Python installs its
    KeyboardInterrupt handler even when the parent (a background job) ignores SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _listing(folders: list[Path]) -> set[str]:
    return {str(p) for f in folders if f.is_dir() for p in f.rglob("*")}


def interrupt(args: list[str], *, wait_s: float, watch: list[Path], tmp: Path,
              ready=None, limit_s: float = 60.0, src: Path = SRC) -> Interrupted:
    """Run ``semgest ARGS``; once ``ready()`` is true (or ``wait_s`` has passed, if no
    ``ready``) plus ``wait_s``, send SIGINT and time the exit. ``tmp`` is the child's
    private temporary folder: it must be empty afterwards, as the ``watch`` folders must be
    as they were."""
    tmp.mkdir(parents=True, exist_ok=True)
    before = _listing([*watch, tmp])
    env = {**os.environ, "PYTHONPATH": str(src), "TMPDIR": str(tmp),
           "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "semgest", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=_sigint_as_in_a_terminal)
    try:
        deadline = time.monotonic() + limit_s
        while ready is not None and not ready() and time.monotonic() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        time.sleep(wait_s)
        busy = proc.poll() is None
        began = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=limit_s)
        stop_s = time.monotonic() - began
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    stderr = proc.stderr.read().decode("utf-8", "replace")
    proc.stderr.close()
    left = sorted(_listing([*watch, tmp]) - before)
    return Interrupted(stop_s, proc.returncode, stderr, busy, left)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int):
    """A ``ready`` test: something accepts connections on ``port``."""
    def ready() -> bool:
        with socket.socket() as s:
            s.settimeout(0.2)
            return s.connect_ex(("127.0.0.1", port)) == 0
    return ready


def exists(path: Path):
    """A ``ready`` test: ``path`` (or, with a glob, something matching it) exists."""
    def ready() -> bool:
        return any(path.parent.glob(path.name)) if any(c in path.name for c in "*?[") \
            else path.exists()
    return ready
