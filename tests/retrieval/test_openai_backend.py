"""The OpenAI-compatible backend against a fake chat server on 127.0.0.1."""

import json
import threading
from http.server import BaseHTTPRequestHandler, HTTPServer
from typing import ClassVar

import pytest

from semgest.errors import SemgestError
from semgest.retrieval import openai_backend
from semgest.retrieval.openai_backend import OpenAIRetriever


class FakeChat(BaseHTTPRequestHandler):
    replies: ClassVar[list] = []  # (status, answer) per request, in order
    seen: ClassVar[list] = []

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        FakeChat.seen.append((self.path, self.headers.get("Authorization"), body))
        status, answer = FakeChat.replies.pop(0)
        payload = json.dumps({"choices": [{"message": {"role": "assistant",
                                                       "content": answer}}]}).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(payload)))
        self.end_headers()
        self.wfile.write(payload)

    def log_message(self, *args):
        pass


@pytest.fixture
def server():
    httpd = HTTPServer(("127.0.0.1", 0), FakeChat)
    httpd.timeout = 5
    FakeChat.replies, FakeChat.seen = [], []
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/v1"
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture
def retriever(server, catalog, monkeypatch):
    monkeypatch.setattr(openai_backend, "catalog_from_library", lambda lib: catalog)
    monkeypatch.setenv("SEMGEST_OPENAI_API_KEY", "sk-test")
    return OpenAIRetriever(None, base_url=server, model="fake", mode="zero", timeout=5,
                           retries=2, backoff=0.01)


def test_answer_is_validated_and_repaired(retriever):
    text = "I am asking you, not anyone else, about a big thing."
    FakeChat.replies = [(200, "I am asking you, (00 POINT AT YOU) not anyone else, about a "
                              "huge (01 SMALL) thing (77 MADE UP).")]
    out = retriever.retrieve(text)
    assert [(p.word_index, p.gesture_id) for p in out.placements] == [(3, "point_at_you"),
                                                                      (9, "small")]
    assert out.tags == 3 and out.exact == 1  # 01 is BIG: the label wins; 77 is dropped
    assert out.repairs >= 2  # the mismatched label, the changed word
    path, auth, body = FakeChat.seen[0]
    assert path == "/v1/chat/completions" and auth == "Bearer sk-test"
    assert body["model"] == "fake" and body["messages"][-1]["content"] == text
    assert "00 POINT AT YOU" in body["messages"][0]["content"]


def test_retries_then_succeeds(retriever):
    FakeChat.replies = [(503, ""), (429, ""), (200, "Think. (20 THINK)")]
    out = retriever.retrieve("Think.")
    assert [p.gesture_id for p in out.placements] == ["think"] and len(FakeChat.seen) == 3


def test_gives_up_with_a_clear_error(retriever):
    FakeChat.replies = [(500, "")] * 3
    with pytest.raises(SemgestError, match="failed after 3 tries"):
        retriever.retrieve("Think.")
    FakeChat.replies = [(400, "")]
    with pytest.raises(SemgestError, match="HTTP 400"):
        retriever.retrieve("Think.")  # a client error is not retried
