"""High-level filtering against a local fake OpenAI-compatible vision endpoint."""

from __future__ import annotations

import base64
import io
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
from PIL import Image

from fakes.similar import GESTURE, wobble
from semgest.commands.library import similar_command
from semgest.errors import SemgestError
from semgest.similar import Match
from semgest.similar.vision import VisionFilter, chat_url, parse_yes, window_frames


class FakeVision:
    """A threaded HTTP server answering chat completions from a list of replies.

    A reply is a string (the answer text), an int (an HTTP error status) or ``("sleep", s)``.
    """

    def __init__(self, replies):
        self.replies = list(replies)
        self.requests: list[dict] = []
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                fake.requests.append({"path": self.path, "body": body,
                                      "auth": self.headers.get("Authorization")})
                reply = fake.replies.pop(0) if len(fake.replies) > 1 else fake.replies[0]
                if isinstance(reply, tuple):
                    time.sleep(reply[1])
                    reply = "yes"
                if isinstance(reply, int):
                    self.send_response(reply)
                    self.end_headers()
                    self.wfile.write(b'{"error": "overloaded"}')
                    return
                data = json.dumps({"choices": [{"message": {"role": "assistant",
                                                            "content": reply}}]}).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.server.shutdown()
        self.server.server_close()


def _matches() -> tuple[list[Match], dict]:
    motions = {"one": wobble(120, 1), "two": wobble(120, 2)}
    matches = [Match("one", 0.2, 1.2, 0.5, "one"), Match("two", 0.5, 1.5, 0.7, "two")]
    return matches, motions


def _filter(url, **kw) -> VisionFilter:
    return VisionFilter(url, "fake-vision", api_key="sk-test", size=(64, 64), backoff=0.0, **kw)


def test_keeps_the_windows_answered_yes(library):
    gesture = library.get(GESTURE)
    matches, motions = _matches()
    with FakeVision(["Yes. A fist with the thumb up.", "**No**, both hands are down."]) as fake:
        vision = _filter(fake.url)
        kept = vision.filter(matches, gesture, load=lambda m: motions[m.file])
    assert kept == [matches[0]]
    assert [v.keep for v in vision.verdicts] == [True, False]
    first = fake.requests[0]
    assert first["path"] == "/v1/chat/completions"
    assert first["auth"] == "Bearer sk-test"
    assert first["body"]["model"] == "fake-vision"
    content = first["body"]["messages"][-1]["content"]
    text = content[0]["text"]
    for words in (gesture.label, gesture.description, gesture.meaning):
        assert words in text
    images = [c["image_url"]["url"] for c in content if c["type"] == "image_url"]
    assert len(images) == 5
    header, data = images[0].split(",", 1)
    assert header == "data:image/png;base64"
    assert Image.open(io.BytesIO(base64.b64decode(data))).size == (64, 64)


def test_five_frames_spread_over_the_window():
    motion = wobble(120, 0)
    assert window_frames(motion, 0.5, 1.5) == [30, 45, 60, 75, 90]
    assert window_frames(motion, 1.5, 9.0) == [90, 97, 104, 112, 119]  # clipped to the motion


def test_server_error_is_a_clear_semgest_error(library):
    matches, motions = _matches()
    with FakeVision([500]) as fake:
        vision = _filter(fake.url, retries=1)
        with pytest.raises(SemgestError) as err:
            vision.filter(matches, library.get(GESTURE), load=lambda m: motions[m.file])
    message = str(err.value)
    assert "HTTP 500" in message and "2 tries" in message
    assert fake.url in message
    assert len(fake.requests) == 2  # a 5xx is retried


def test_client_error_is_not_retried(library):
    matches, motions = _matches()
    with FakeVision([401]) as fake, pytest.raises(SemgestError, match="HTTP 401"):
        _filter(fake.url, retries=3).filter(matches, library.get(GESTURE),
                                            load=lambda m: motions[m.file])
    assert len(fake.requests) == 1


def test_timeout_is_a_clear_semgest_error(library):
    matches, motions = _matches()
    with FakeVision([("sleep", 1.5)]) as fake:
        vision = _filter(fake.url, retries=0, timeout=0.3)
        with pytest.raises(SemgestError, match=r"no answer within 0.3 s \(timeout\)"):
            vision.filter(matches[:1], library.get(GESTURE), load=lambda m: motions[m.file])


def test_unreachable_endpoint_and_missing_url(monkeypatch):
    monkeypatch.delenv("SEMGEST_VISION_URL", raising=False)
    with pytest.raises(SemgestError, match="SEMGEST_VISION_URL"):
        VisionFilter()
    monkeypatch.setenv("SEMGEST_VISION_URL", "http://127.0.0.1:9")
    vision = VisionFilter(retries=0, timeout=2)
    assert vision.url == "http://127.0.0.1:9/v1/chat/completions"
    with pytest.raises(SemgestError, match=r"cannot connect|connection failed"):
        vision._post({"model": "x", "messages": []})


def test_urls_and_answers():
    assert chat_url("http://h:8000") == "http://h:8000/v1/chat/completions"
    assert chat_url("http://h:8000/v1/") == "http://h:8000/v1/chat/completions"
    assert chat_url("https://x/v1/chat/completions") == "https://x/v1/chat/completions"
    assert parse_yes("Yes, it does.") and parse_yes('"yes"') and parse_yes("**YES**")
    assert not parse_yes("No.") and not parse_yes("") and not parse_yes("Maybe yes")


def test_command_with_the_vision_filter(tokenizer, base_folder, tmp_path, monkeypatch):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "cache"))
    tok_dir = tokenizer.save_pretrained(tmp_path / "tok")
    with FakeVision(["yes", "no", "yes"]) as fake:
        out = json.loads(similar_command(GESTURE, f"folder:{base_folder}", tokenizer_dir=tok_dir,
                                         top=3, json_out=True, vision_url=fake.url,
                                         vision_model="fake-vision"))
    assert out["candidates"] == 3
    assert [v["keep"] for v in out["vision"]] == [True, False, True]
    assert len(out["matches"]) == 2
    assert len(fake.requests) == 3
