"""Helpers for the web app's tests: a fake synthesizer that writes small files, tone wavs,
and the app served by uvicorn on 127.0.0.1 at a free port."""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from fakes.sound import tone_wav
from semgest.audio.transcript import Word, Words
from semgest.errors import SemgestError
from semgest.motion import Motion
from semgest.motion.skeletons import default_skeleton, neutral_pose
from semgest.render import write_viewer
from semgest.serve import create_app

# Without the web stack (the serve extra) every test that imports this module is skipped.
uvicorn = pytest.importorskip("uvicorn", reason="semgest serve needs uvicorn (pip install "
                              "'semgest[serve]')")
TestClient = pytest.importorskip("fastapi.testclient", reason="semgest serve needs FastAPI "
                                 "(pip install 'semgest[serve]')").TestClient


def wav_bytes(tmp_path: Path, seconds: float = 1.0) -> bytes:
    return tone_wav(tmp_path / "tone.wav", seconds).read_bytes()


def standing_motion(frames: int = 8) -> Motion:
    skeleton = default_skeleton()
    rotations = np.tile(neutral_pose(skeleton), (frames, 1, 1))
    return Motion(skeleton, 30.0, np.tile(skeleton.offsets[0], (frames, 1)), rotations)


class FakeResult:
    def __init__(self, synth: FakeSynthesizer, audio: Path):
        self.synth = synth
        self.audio = audio

    def save(self, folder, *, video=True, viewer=True, progress=False):
        folder = Path(folder)
        staged = folder.with_name(folder.name + ".staged")
        staged.mkdir(parents=True)
        (staged / "motion.bvh").write_text("HIERARCHY\nROOT Hips\n", encoding="utf-8")
        (staged / "motion.glb").write_bytes(b"glTF" + bytes(16))
        (staged / "timeline.json").write_text(json.dumps({"audio": self.audio.name}))
        if viewer:
            self.synth.write_viewer(staged / "viewer.html", self.audio)
        if video:
            (staged / "preview.mp4").write_bytes(bytes(32))
        staged.rename(folder)
        return folder


class FakeSynthesizer:
    """Records its calls; checks it is never run by two threads at once; can be held."""

    def __init__(self, seconds: float = 0.0, fail: Exception | None = None,
                 real_viewer: bool = False):
        self.seconds = seconds
        self.fail = fail
        self.real_viewer = real_viewer
        self.calls: list[dict] = []
        self.threads: set[int] = set()
        self.hold = threading.Event()
        self.hold.set()
        self._busy = threading.Lock()

    def synthesize(self, audio, transcript=None, *, text=None, words=None):
        if not self._busy.acquire(blocking=False):
            raise AssertionError("synthesize ran in two threads at once")
        try:
            self.threads.add(threading.get_ident())
            self.calls.append({"audio": Path(audio), "transcript": transcript, "text": text,
                               "words": words, "at": time.monotonic()})
            assert self.hold.wait(20), "the test never released the synthesizer"
            time.sleep(self.seconds)
            if self.fail is not None:
                raise self.fail
            return FakeResult(self, Path(audio))
        finally:
            self._busy.release()

    def write_viewer(self, path: Path, audio: Path) -> None:
        if not self.real_viewer:
            path.write_text("<!doctype html><title>viewer</title><p>fake viewer</p>")
            return
        write_viewer(path, standing_motion(), audio=audio, title="served")


def fake_speaker(text: str, wav_path: Path) -> Words:
    if text == "unspeakable":
        raise SemgestError("no voice for that")
    tone_wav(wav_path, 0.5)
    return Words([Word(w, 0.1 * i, 0.1 * i + 0.08) for i, w in enumerate(text.split())])


def build_app(tmp_path: Path, synth: FakeSynthesizer | None = None, **options):
    """The app around ``synth`` (a fresh fake by default), its results in ``tmp_path``;
    ``options`` go to :func:`create_app`, plus ``factory`` to replace the loader."""
    synth = synth or FakeSynthesizer()
    factory = options.pop("factory", lambda: synth)
    options.setdefault("speak", fake_speaker)
    return create_app(factory, tmp_path / "results", **options)


@contextlib.contextmanager
def served(app):
    """Serve ``app`` with uvicorn on 127.0.0.1 at a free port; yields the base URL."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="on"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 10
        while not server.started:
            assert time.monotonic() < deadline and thread.is_alive(), "uvicorn did not start"
            time.sleep(0.02)
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(10)
        sock.close()


def wait_until_finished(get_status, timeout: float = 20.0, interval: float = 0.02) -> dict:
    """Poll ``get_status()`` until the job is done or failed, at most ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        status = get_status()
        if status["status"] in ("done", "failed"):
            return status
        assert time.monotonic() < deadline, f"not finished in {timeout} s: {status}"
        time.sleep(interval)
