"""The Live card draws the 3D character: the server offers its rest-pose GLB and the
three.js build, and in headless Chromium the streamed rotations drive its bones."""

from __future__ import annotations

import json
import socket
import threading
import time

import numpy as np
import pytest
import uvicorn
from fastapi.testclient import TestClient

from fakes.browser import browser_page, evaluate, open_page, screenshot
from fakes.live import speech_chunk
from fakes.serve import FakeSynthesizer, fake_speaker
from semgest.live import SpeechChunk
from semgest.live.output import rest_glb, ws_messages
from semgest.live.runner import speech_events
from semgest.serve.app import create_app
from semgest.synth.options import SynthOptions


def test_character_and_three_js_are_served(tmp_path, models):
    skeleton = models.tokenizer.skeleton
    app = create_app(FakeSynthesizer, tmp_path / "r", speak=fake_speaker,
                     live=lambda text: iter(()), live_character=lambda: rest_glb(skeleton))
    with TestClient(app) as client:
        glb = client.get("/api/live/character.glb")
        assert glb.status_code == 200 and glb.content[:4] == b"glTF"
        assert glb.headers["content-type"] == "model/gltf-binary"
        js = client.get("/api/live/three.js")
        assert js.status_code == 200 and "SemgestThree" in js.text[:2000]
    off = create_app(FakeSynthesizer, tmp_path / "r2", speak=fake_speaker)
    with TestClient(off) as client:
        missing = client.get("/api/live/character.glb")
        assert missing.status_code == 404 and "error" in missing.json()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def live_server(tmp_path, models):
    skeleton = models.tokenizer.skeleton
    app = create_app(FakeSynthesizer, tmp_path / "results", speak=fake_speaker,
                     live=_live_source(models), live_character=lambda: rest_glb(skeleton))
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 15
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}/"
    server.should_exit = True
    thread.join(timeout=10)


def _live_source(models):
    def source(text: str):
        chunks = [SpeechChunk(*speech_chunk(2.0, i)[:1], 16000, speech_chunk(2.0, i)[1])
                  for i in range(2)]
        events = speech_events(models, chunks, SynthOptions())
        return ws_messages(events, models.tokenizer.skeleton, models.tokenizer.config.fps)

    return source


def test_live_card_drives_the_3d_character(live_server, models):
    with browser_page(640, 900) as (devtools, session):
        open_page(devtools, session, live_server, ready="window.semgestLive")
        evaluate(devtools, session, "semgestLive.start(); 1")
        deadline = time.monotonic() + 60
        while evaluate(devtools, session, "semgestLive.played") < 30:
            assert time.monotonic() < deadline, evaluate(devtools, session,
                                                         "JSON.stringify(semgestLive)")
            devtools.pump(0.2)
        state = evaluate(devtools, session, "JSON.stringify(semgestLive)")
        assert '"mode":"3d"' in state, state
        assert evaluate(devtools, session, "semgestLive.bones") == len(models.tokenizer.skeleton)
        canvas = evaluate(devtools, session, "(() => { const c = document.getElementById("
                          "'liveCanvas'); c.scrollIntoView({block: 'center'}); "
                          "return JSON.stringify(c.getBoundingClientRect()); })()")
        devtools.pump(0.3)
        image = np.asarray(screenshot(devtools, session))
        assert not devtools.problems(), devtools.problems()
    box = json.loads(canvas)
    crop = image[int(box["top"]) + 5:int(box["bottom"]) - 5,
                 int(box["left"]) + 5:int(box["right"]) - 5]
    assert crop.size and crop.std() > 5  # the character and floor, not a blank canvas
