"""Headless Chromium over the DevTools protocol, for the tests that load a page: the
viewer file and the live card."""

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
from pathlib import Path

import numpy as np
import pytest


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
