"""viewer.html: self-contained, its data decodes back to the motion, and in headless
Chromium it draws the skinned character with three.js, animated on the page's clock."""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import re
import shutil
import socket
import struct
import subprocess
import tempfile
import time
import wave
from pathlib import Path

import numpy as np
import pytest

from semgest.errors import SemgestError
from semgest.motion import Motion
from semgest.motion.gltf import load_glb
from semgest.motion.skeletons import default_skeleton, neutral_pose
from semgest.render import write_viewer
from semgest.render.viewer import decode_glb, three_bundle
from sound_fakes import tone_wav

TIMELINE = {
    "duration_s": 3.0,
    "words": [
        {"word": "look", "start": 0.1, "end": 0.4},
        {"word": "at", "start": 0.45, "end": 0.55},
        {"word": "you", "start": 0.6, "end": 0.9},
        {"word": "</script>", "start": 1.0, "end": 1.3},  # must not break the page
        {"word": "no-times"},  # tolerated: dropped
    ],
    "beats": [0.5, 1.0, 1.5, 2.0],
    "gestures": [
        {"id": "point_you", "label": "POINT AT YOU", "trigger_word": "you", "word_index": 2,
         "merge_time": 1.0, "start": 0.4, "end": 2.2},
        {"id": "shrug", "label": "SHRUG", "merge_time": 2.6},  # no start/end: a default bar
    ],
}
# Namespace names that three.js passes to createElementNS: identifiers, never fetched.
NAMESPACE_URIS = {"http://www.w3.org/1999/xhtml"}


def tiny_motion(frames: int = 12, fps: float = 60.0) -> Motion:
    """The default skeleton standing in its neutral pose, the right arm swinging up."""
    skel = default_skeleton()
    rot = np.tile(neutral_pose(skel), (frames, 1, 1))
    angle = np.linspace(0.0, 0.8, frames)
    j = skel.index("RightShoulder")
    rot[:, j] = np.stack([np.zeros(frames), np.zeros(frames), np.sin(angle / 2),
                          np.cos(angle / 2)], axis=1)
    root = np.tile(skel.offsets[0], (frames, 1))
    return Motion(skel, fps, root, rot)


def embedded_data(html: str) -> dict:
    m = re.search(r'<script type="application/json" id="semgest-data">(.*?)</script>', html,
                  re.DOTALL)
    assert m, "no data block"
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def viewer_file(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("viewer")
    return write_viewer(folder / "viewer.html", tiny_motion(), audio=tone_wav(folder / "a.wav"),
                        timeline=TIMELINE, title="tiny <test>")


# -- the file -----------------------------------------------------------------------------
def test_the_file_is_self_contained(viewer_file):
    html = viewer_file.read_text(encoding="utf-8")
    urls = set(re.findall(r"\b(?:https?|wss?)://[^\s\"'`)<>]*", html))
    assert urls <= NAMESPACE_URIS, urls - NAMESPACE_URIS
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.IGNORECASE)
    assert not re.search(r"<link[^>]*stylesheet", html, re.IGNORECASE)
    assert not re.search(r"\b(importScripts|WebSocket|EventSource|sendBeacon)\s*\(", html)
    assert not re.search(r"\bimport\s*\(|^\s*import\s", html, re.MULTILINE)
    bundle = three_bundle()
    assert bundle in html and "SemgestThree" in bundle  # three.js inlined, not referenced
    assert html.count("</script>") == 3  # data, three.js, the page: none closes early
    assert "<title>tiny &lt;test&gt;</title>" in html
    assert not list(viewer_file.parent.glob(".*.part*"))  # written atomically


def test_the_vendored_three_js_keeps_its_licence():
    vendor = Path(__file__).parents[2] / "src" / "semgest" / "render" / "vendor"
    licence = (vendor / "LICENSE-three.txt").read_text(encoding="utf-8")
    assert "MIT License" in licence and "three.js authors" in licence
    assert re.match(r"/\* three\.js r\d+ \(npm three@[\d.]+\)", three_bundle())


def test_the_glb_inside_decodes_back_to_the_motion(viewer_file, tmp_path):
    data = embedded_data(viewer_file.read_text(encoding="utf-8"))
    glb = decode_glb(data)
    assert glb[:4] == b"glTF"
    glb_file = tmp_path / "character.glb"
    glb_file.write_bytes(glb)
    shown = load_glb(glb_file)
    motion = tiny_motion()
    expected = motion.positions()[::2]  # 60 fps shown at 30
    assert shown.skeleton.names == motion.skeleton.names
    assert data["motion"]["fps"] == 30.0 and data["motion"]["num_frames"] == len(expected)
    assert shown.num_frames == len(expected)
    assert np.abs(shown.positions() - expected).max() < 0.05  # cm


def test_the_timeline_and_audio_are_embedded(viewer_file):
    data = embedded_data(viewer_file.read_text(encoding="utf-8"))
    tl = data["timeline"]
    assert [w["word"] for w in tl["words"]] == ["look", "at", "you", "</script>"]
    assert tl["beats"] == [0.5, 1.0, 1.5, 2.0]
    point, shrug = tl["gestures"]
    assert point == {"id": "point_you", "label": "POINT AT YOU", "trigger_word": "you",
                     "word_index": 2, "merge_time": 1.0, "start": 0.4, "end": 2.2}
    assert shrug["start"] == pytest.approx(1.85) and shrug["end"] == pytest.approx(2.85)
    audio = base64.b64decode(data["audio"]["data"])
    assert data["audio"]["mime"] in ("audio/mpeg", "audio/wav") and len(audio) > 1000


def test_no_audio_no_timeline_and_raw_audio(tmp_path):
    plain = write_viewer(tmp_path / "v.html", tiny_motion(4))
    data = embedded_data(plain.read_text(encoding="utf-8"))
    assert data["audio"] is None and data["timeline"]["gestures"] == []
    rate = 8000
    samples = 0.1 * np.sin(np.arange(rate) / rate * 2 * np.pi * 300)
    raw = write_viewer(tmp_path / "w.html", tiny_motion(4), audio=(samples, rate),
                       compress_audio=False)
    audio = embedded_data(raw.read_text(encoding="utf-8"))["audio"]
    assert audio["mime"] == "audio/wav"
    with wave.open(io.BytesIO(base64.b64decode(audio["data"]))) as w:
        assert w.getframerate() == rate and w.getnframes() == rate


def test_a_frame_rate_that_does_not_divide_is_resampled(tmp_path):
    page = write_viewer(tmp_path / "v.html", tiny_motion(50, fps=50.0), fps=30.0)
    data = embedded_data(page.read_text(encoding="utf-8"))["motion"]
    assert data["fps"] == 30.0 and data["source_fps"] == 50.0
    assert data["num_frames"] == 30 and data["duration_s"] == pytest.approx(49 / 50, abs=0.04)


def test_without_ffmpeg_the_wav_itself_is_embedded(tmp_path, monkeypatch):
    import semgest.render.viewer as viewer

    monkeypatch.setattr(viewer, "ffmpeg_binary", lambda: None)
    wav = tone_wav(tmp_path / "a.wav", seconds=0.5)
    page = write_viewer(tmp_path / "v.html", tiny_motion(4), audio=wav)
    audio = embedded_data(page.read_text(encoding="utf-8"))["audio"]
    assert audio["mime"] == "audio/wav" and base64.b64decode(audio["data"]) == wav.read_bytes()


def test_bad_input_is_a_clear_error(tmp_path):
    with pytest.raises(SemgestError, match="audio file not found"):
        write_viewer(tmp_path / "v.html", tiny_motion(4), audio=tmp_path / "missing.wav")
    (tmp_path / "t.json").write_text("{nope", encoding="utf-8")
    with pytest.raises(SemgestError, match="not JSON"):
        write_viewer(tmp_path / "v.html", tiny_motion(4), timeline=tmp_path / "t.json")
    with pytest.raises(SemgestError, match="folder"):
        write_viewer(tmp_path, tiny_motion(4))
    bad = tiny_motion(4)
    bad.rotations[0, 3] = np.nan
    with pytest.raises(SemgestError, match="non-finite"):
        write_viewer(tmp_path / "v.html", bad)
    assert not (tmp_path / "v.html").exists()


# -- in a browser ---------------------------------------------------------------------------
def find_chromium() -> str | None:
    override = os.environ.get("SEMGEST_CHROMIUM")
    if override:
        return shutil.which(override)
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


class DevTools:
    """Just enough of the Chrome DevTools protocol over a websocket (RFC 6455), stdlib only."""

    def __init__(self, url: str, timeout: float = 30.0):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
        assert m, url
        self.timeout = timeout
        self.sock = socket.create_connection((m.group(1), int(m.group(2))), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            f"GET {m.group(3)} HTTP/1.1\r\nHost: {m.group(1)}:{m.group(2)}\r\n"
            f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
            "Sec-WebSocket-Version: 13\r\n\r\n".encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            assert chunk, "devtools closed the connection during the handshake"
            head += chunk
        assert head.startswith(b"HTTP/1.1 101"), head[:80]
        self.buffer = head.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0
        self.events: list[dict] = []

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.sock.close()

    def _read(self, n: int) -> bytes:
        while len(self.buffer) < n:
            chunk = self.sock.recv(1 << 16)
            if not chunk:
                raise ConnectionError("devtools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + masked)

    def _message(self) -> dict:
        parts = []
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            opcode = b0 & 0x0F
            if opcode == 9:  # ping
                self._send_frame(10, payload)
                continue
            if opcode == 8:
                raise ConnectionError("devtools closed the connection")
            if opcode in (0, 1, 2):
                parts.append(payload)
                if b0 & 0x80:
                    return json.loads(b"".join(parts))

    def call(self, method: str, session: str | None = None, **params) -> dict:
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        self._send_frame(1, json.dumps(msg).encode())
        self.sock.settimeout(self.timeout)  # wait_for may have left a short one
        while True:
            reply = self._message()
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float) -> dict | None:
        deadline = time.monotonic() + timeout
        for e in self.events:
            if e.get("method") == method:
                return e
        while time.monotonic() < deadline:
            self.sock.settimeout(max(0.05, deadline - time.monotonic()))
            try:
                e = self._message()
            except TimeoutError:
                break
            self.events.append(e)
            if e.get("method") == method:
                return e
        return None

    def pump(self, seconds: float) -> None:
        """Collect events for ``seconds`` (console messages arrive asynchronously)."""
        self.wait_for("__never__", seconds)

    def problems(self) -> list[str]:
        out = []
        for e in self.events:
            method, p = e.get("method"), e.get("params", {})
            if method == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.append("exception: " + str(d.get("exception", {}).get("description")
                                                or d.get("text")))
            elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console.error: " + " ".join(str(a.get("value", a.get("description")))
                                                          for a in p.get("args", [])))
            elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append("log: " + p["entry"].get("text", ""))
        return out


@contextlib.contextmanager
def browser_page(width: int = 1000, height: int = 760):
    """A headless Chromium tab driven over DevTools: yields ``(devtools, session)``.
    WebGL runs on SwiftShader (software), so no GPU is needed."""
    exe = find_chromium()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install chromium), or set SEMGEST_CHROMIUM")
    profile = tempfile.mkdtemp(prefix="semgest-chromium-")
    log = open(os.path.join(profile, "stderr.log"), "wb")  # noqa: SIM115 (closed below)
    proc = subprocess.Popen(
        [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--no-first-run", "--no-default-browser-check",
         "--disable-extensions", "--mute-audio", "--autoplay-policy=no-user-gesture-required",
         "--remote-debugging-port=0", f"--user-data-dir={profile}",
         f"--window-size={width},{height}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=log)
    devtools = None
    try:
        port_file = Path(profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and proc.poll() is None:
            if port_file.exists() and len(port_file.read_text().splitlines()) >= 2:
                break
            time.sleep(0.05)
        else:
            tail = Path(log.name).read_text(errors="replace")[-800:]
            pytest.fail(f"chromium did not start: {tail}")
        port, path = port_file.read_text().splitlines()[:2]
        devtools = DevTools(f"ws://127.0.0.1:{port}{path}")
        target = devtools.call("Target.createTarget", url="about:blank")["targetId"]
        session = devtools.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Runtime", "Log", "Page", "Network"):
            devtools.call(f"{domain}.enable", session)
        devtools.call("Emulation.setDeviceMetricsOverride", session, width=width, height=height,
                      deviceScaleFactor=1, mobile=False)
        yield devtools, session
    finally:
        if devtools is not None:
            with contextlib.suppress(Exception):
                devtools.call("Browser.close")
            devtools.close()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
        log.close()
        shutil.rmtree(profile, ignore_errors=True)


def evaluate(devtools: DevTools, session: str, expression: str):
    result = devtools.call("Runtime.evaluate", session, expression=expression,
                           returnByValue=True, userGesture=True, awaitPromise=True)
    if "exceptionDetails" in result:
        raise AssertionError(f"{expression}: {result['exceptionDetails']}")
    return result["result"].get("value")


def open_page(devtools, session, url: str, ready: str = "window.semgestViewer && "
              "semgestViewer.ready", timeout: float = 20.0) -> None:
    """Navigate and wait until ``ready`` (a JS expression) holds."""
    devtools.events = [e for e in devtools.events if e.get("method") != "Page.loadEventFired"]
    devtools.call("Page.navigate", session, url=url)
    assert devtools.wait_for("Page.loadEventFired", 15), "the page did not load"
    deadline = time.monotonic() + timeout
    while not evaluate(devtools, session, f"!!({ready})"):
        assert time.monotonic() < deadline, f"not ready in {timeout} s: {ready}"
        devtools.pump(0.05)


def requested_urls(devtools) -> list[str]:
    return [e["params"]["request"]["url"] for e in devtools.events
            if e.get("method") == "Network.requestWillBeSent"]


def open_and_play(devtools, session, url: str, seconds: float = 1.0) -> dict:
    """Load the page, press its play button, let it play, and report its state."""
    open_page(devtools, session, url)
    assert evaluate(devtools, session, "semgestViewer.loaded"), "the character did not load"
    evaluate(devtools, session, "document.getElementById('play').click(), true")
    devtools.pump(seconds)
    return evaluate(devtools, session, """({
        time: semgestViewer.time, playing: semgestViewer.playing,
        frames: semgestViewer.framesDrawn, audio: semgestViewer.audioTime,
        caption: document.getElementById('caption').innerText,
        captionOn: document.getElementById('caption').classList.contains('on') })""")


def screenshot(devtools, session):
    from PIL import Image

    png = devtools.call("Page.captureScreenshot", session, format="png")["data"]
    return Image.open(io.BytesIO(base64.b64decode(png))).convert("RGB")


def shot_at(devtools, session, t: float, character: bool = True) -> np.ndarray:
    """The page paused at time ``t``, with or without the character, as an RGB array; the
    caption and subtitle hidden (they fade in and out)."""
    evaluate(devtools, session, f"""semgestViewer.pause(), semgestViewer.seek({t}),
        ["caption", "subtitle"].forEach(id => document.getElementById(id).hidden = true),
        semgestViewer.three.character.visible = {str(character).lower()},
        semgestViewer.render(), true""")
    devtools.pump(0.15)
    return np.asarray(screenshot(devtools, session)).astype(int)


def changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).sum(axis=-1) > 30


def rect(devtools, session, element_id: str) -> list[float]:
    return evaluate(devtools, session, f"""(() => {{
        const r = document.getElementById({json.dumps(element_id)}).getBoundingClientRect();
        return [r.left, r.top, r.right, r.bottom]; }})()""")


def click_gesture_bar(devtools, session, gesture_id: str) -> float:
    """Pause, click the middle of a gesture's bar in the timeline; the time it went to."""
    evaluate(devtools, session, "semgestViewer.pause(), semgestViewer.seek(0), true")
    devtools.pump(0.1)
    bar, left, top = evaluate(devtools, session, f"""(() => {{
        const r = document.getElementById('timeline').getBoundingClientRect();
        return [semgestViewer.bars.find(b => b.id === {json.dumps(gesture_id)}), r.left, r.top];
    }})()""")
    assert bar, f"no bar for {gesture_id} in the timeline"
    x, y = left + bar["x"] + bar["w"] / 2, top + bar["y"] + bar["h"] / 2
    for kind in ("mousePressed", "mouseReleased"):
        devtools.call("Input.dispatchMouseEvent", session, type=kind, x=x, y=y, button="left",
                      clickCount=1, buttons=1 if kind == "mousePressed" else 0)
    devtools.pump(0.1)
    return evaluate(devtools, session, "semgestViewer.time")


def test_plays_in_headless_chromium_and_draws_the_character(viewer_file, tmp_path):
    silent = write_viewer(tmp_path / "silent.html", tiny_motion(40))  # no audio, no timeline
    with browser_page() as (devtools, session):
        state = open_and_play(devtools, session, viewer_file.as_uri(), seconds=1.0)
        view = rect(devtools, session, "view")
        bones = evaluate(devtools, session, """(() => { let n = 0;
            semgestViewer.three.character.traverse(o => { if (o.isBone) n++; }); return n; })()""")
        start, end = shot_at(devtools, session, 0.0), shot_at(devtools, session, 0.2)
        empty = shot_at(devtools, session, 0.0, character=False)
        seeked = click_gesture_bar(devtools, session, "shrug")
        silent_state = open_and_play(devtools, session, silent.as_uri(), seconds=0.5)
        devtools.pump(0.2)
        problems, urls = devtools.problems(), requested_urls(devtools)
    assert not problems, problems
    assert all(u.startswith(("file:", "data:", "blob:")) for u in urls), urls  # no network
    assert bones == 51
    assert silent_state["time"] > 0.2, silent_state  # its own clock
    assert state["playing"] and 0.5 < state["time"] < 2.5, state
    assert state["frames"] >= 2, state  # redrawn while playing (software WebGL is slow)
    if state["audio"] and state["audio"] > 0.3:  # the sound plays: the animation follows it
        assert abs(state["audio"] - state["time"]) < 0.15, state
    assert seeked == pytest.approx(1.85, abs=1e-3)  # clicking a bar seeks to its start
    assert state["captionOn"] and "POINT AT YOU" in state["caption"], state  # t is in 0.4..2.2
    # The character: pixels that change when it is hidden, around the middle of the view.
    x0, y0, x1, y1 = (round(v) for v in view)
    body = changed(start, empty)[y0:y1, x0:x1]
    ys, xs = np.nonzero(body)
    assert len(xs) > 3000, f"only {len(xs)} character pixels"
    assert abs(xs.mean() - (x1 - x0) / 2) < 0.15 * (x1 - x0)
    assert ys.min() > 0.05 * (y1 - y0) and ys.max() < 0.97 * (y1 - y0)  # the whole body, feet in
    # It animates: the right arm swings between 0 and 0.2 s.
    moved = changed(start, end)[y0:y1, x0:x1]
    assert moved.sum() > 300, moved.sum()


def test_the_layout_fits_narrow_and_wide_screens(viewer_file):
    """At 400 px wide and at 1280 px: the caption stays above the head, the body is inside
    the view, and every control is on screen."""
    with browser_page(400, 720) as (devtools, session):
        for width, height in ((400, 720), (1280, 800)):
            devtools.call("Emulation.setDeviceMetricsOverride", session, width=width,
                          height=height, deviceScaleFactor=1, mobile=False)
            open_page(devtools, session, viewer_file.as_uri())
            check_layout(devtools, session, width, height)
        problems = devtools.problems()
    assert not problems, problems


def check_layout(devtools, session, width: int, height: int) -> None:
    full = shot_at(devtools, session, 1.0)  # POINT AT YOU is captioned at 1 s
    empty = shot_at(devtools, session, 1.0, character=False)
    evaluate(devtools, session, "document.getElementById('caption').hidden = false")
    caption, view = rect(devtools, session, "caption"), rect(devtools, session, "view")
    assert evaluate(devtools, session,
                    "document.getElementById('caption').classList.contains('on')")
    ys = np.nonzero(changed(full, empty))[0]
    assert caption[3] < ys.min(), (width, caption, ys.min())  # the caption clears the head
    assert view[1] < ys.min() and ys.max() < view[3]  # head and feet inside the view
    for name in ("play", "scrub", "rate", "loop", "viewFull", "viewUpper"):
        left, top, right, bottom = rect(devtools, session, name)
        assert left >= 0 and right <= width and top >= 0 and bottom <= height, (name, width)
