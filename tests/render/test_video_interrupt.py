"""The MP4 writer's ffmpeg child dies with its parent; Ctrl-C leaves no partial output."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

psutil = pytest.importorskip("psutil")
pytest.importorskip("imageio_ffmpeg")

SRC = Path(os.environ.get("MEMTEST_SRC", Path(__file__).resolve().parents[2] / "src"))
RENDER_LONG_VIDEO = textwrap.dedent("""
    import signal
    import sys
    import numpy as np
    from semgest.motion.motion import Motion
    from semgest.motion.skeletons import default_skeleton
    from semgest.render.video import render_video

    # Ctrl-C as in a terminal, even when this test runs in a background job, whose
    # children inherit SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sk = default_skeleton()
    q = np.zeros((30000, len(sk), 4)); q[..., 3] = 1.0
    render_video(Motion(sk, 30.0, np.zeros((30000, 3)), q), sys.argv[1], size=(64, 64),
                 progress=False)
""")


def _start_render(out: Path) -> tuple[subprocess.Popen, psutil.Process]:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.Popen([sys.executable, "-c", RENDER_LONG_VIDEO, str(out)], env=env,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        children = [c for c in psutil.Process(proc.pid).children() if _is_encoder(c)]
        if children:
            time.sleep(0.5)  # frames are flowing
            return proc, children[0]
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.05)
    proc.kill()
    pytest.fail("ffmpeg never started")


def _is_encoder(child: psutil.Process) -> bool:
    """The ffmpeg reading frames (not a short ``ffmpeg -version`` probe)."""
    try:
        return "rawvideo" in child.cmdline()
    except psutil.Error:
        return False


def _gone(child: psutil.Process, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            if child.status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def test_ctrl_c_stops_the_video_and_leaves_nothing(tmp_path):
    out = tmp_path / "preview.mp4"
    proc, ffmpeg = _start_render(out)
    began = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=10)
    stopped_s = time.monotonic() - began
    assert proc.returncode != 0
    assert stopped_s < 5.0  # well under 2 s on an idle machine
    assert _gone(ffmpeg, 5.0)
    assert list(tmp_path.iterdir()) == []  # neither the video nor its temporary file


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_ffmpeg_dies_when_its_parent_is_killed(tmp_path):
    proc, ffmpeg = _start_render(tmp_path / "preview.mp4")
    ffmpeg.suspend()  # a stopped ffmpeg cannot see its input close: only a signal ends it
    proc.kill()
    proc.wait(timeout=10)
    alive = not _gone(ffmpeg, 5.0)
    if alive:
        with contextlib.suppress(psutil.NoSuchProcess):
            ffmpeg.kill()
    assert not alive, "ffmpeg outlived its killed parent"
    assert not (tmp_path / "preview.mp4").exists()
