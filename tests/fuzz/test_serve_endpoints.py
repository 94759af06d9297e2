"""Fuzz of ``semgest serve``'s endpoints: bad uploads, odd file names, malformed forms,
jobs past the queue bound and path traversal get a 4xx with a JSON message, never a 500,
a traceback, or a file outside the results folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fuzz_tools import TALLY, rng_bytes

serve_fakes = pytest.importorskip("fakes.serve")
FakeSynthesizer, TestClient = serve_fakes.FakeSynthesizer, serve_fakes.TestClient
build_app, wav_bytes = serve_fakes.build_app, serve_fakes.wav_bytes

READER = "serve endpoints"
ODD_NAMES = ["../../../../etc/passwd.wav", "/etc/passwd.wav", "a\0b.wav", "\u00fcnic\u00f8de.wav",
             "\u202egnp.wav", "CON.wav", "x" * 5000 + ".wav", "a\r\nX-Evil: 1.wav", "", ".wav",
             "a.WAV;.exe", "..", "C:\\Windows\\system32\\x.wav", "%2e%2e%2fx.wav",
             "\x1b[31mred.wav"]
TRAVERSALS = ["..%2f..%2f..%2fetc%2fpasswd", "%2e%2e%2f%2e%2e%2fetc%2fpasswd", "..\\..\\x",
              "%252e%252e%252fetc", "motion.bvh%00.txt", "/etc/passwd", "..", ".",
              "upload%2fspeech.wav", "../upload/speech.wav", "motion.bvh/..", "%c0%ae%c0%ae",
              "\u2025", "viewer.html?x=../../", "timeline.json%2f..%2f..%2f"]


def check(reply, *, accepted: tuple[int, ...] = ()) -> int:
    """Tally one reply: a 2xx it was allowed to give, or a 4xx with a JSON message."""
    tally = TALLY[READER]
    tally["tried"] += 1
    if reply.status_code in accepted:
        tally["accepted"] += 1
        return reply.status_code
    if reply.status_code >= 500 or reply.status_code < 400:
        tally["crashes"] += 1
        pytest.fail(f"{reply.request.method} {reply.request.url}: {reply.status_code} "
                    f"{reply.text[:300]}")
    body = reply.json()
    assert isinstance(body.get("error"), str) and body["error"].strip(), body
    assert "Traceback" not in reply.text
    tally["clean errors"] += 1
    return reply.status_code


def outside_results(tmp_path: Path) -> list[Path]:
    """Files the app wrote anywhere in ``tmp_path`` except its results folder."""
    return [p for p in tmp_path.rglob("*") if p.is_file()
            and "results" not in p.relative_to(tmp_path).parts and p.name != "tone.wav"]


@pytest.fixture()
def client(tmp_path):
    synth = FakeSynthesizer()
    synth.hold.clear()  # jobs wait: the queue fills and stays full
    app = build_app(tmp_path, synth, max_queue=64, max_upload_mb=1)
    with TestClient(app, raise_server_exceptions=False) as c:
        yield c
        synth.hold.set()


def test_upload_sizes_and_contents(client, tmp_path):
    good = wav_bytes(tmp_path, 0.2)
    bodies = [b"", b"R", good[:44], good[:100], b"RIFF" + bytes(40), rng_bytes(1, 5000),
              b"fLaC" + rng_bytes(2, 500), b"OggS" + rng_bytes(3, 500), b"ID3" + bytes(500),
              b"MZ" + rng_bytes(4, 2000), good.replace(b"WAVE", b"WAVX"),
              b"<?xml version='1.0'?><!DOCTYPE x [<!ENTITY a 'a'>]><x>&a;</x>"]
    for body in bodies:
        check(client.post("/api/jobs", files={"audio": ("a.wav", body, "audio/wav")}),
              accepted=(202,))
    # over the 1 MB limit: declared, and streamed without a length
    check(client.post("/api/jobs", files={"audio": ("a.wav", bytes(2 * 1024 * 1024))}))
    chunks = (bytes(64 * 1024) for _ in range(40))
    check(client.post("/api/jobs", content=chunks,
                      headers={"content-type": "multipart/form-data; boundary=x"}))
    check(client.post("/api/jobs", content=b"x", headers={"content-length": "99999999999",
                                                          "content-type": "multipart/form-data"}))
    assert outside_results(tmp_path) == []


def test_wrong_types_and_fields(client, tmp_path):
    good = wav_bytes(tmp_path, 0.2)
    cases = [
        {"data": {"audio": "not a file"}},
        {"files": {"text": ("t.txt", b"hello", "text/plain")}},
        {"files": {"transcript": ("t.txt", b"hello", "text/plain")}},
        {"files": {"audio": ("a.exe", good, "application/x-msdownload")}},
        {"files": {"audio": ("a.wav", good, "audio/wav"),
                   "transcript": ("t.pdf", b"%PDF", "application/pdf")}},
        {"files": {"audio": ("a.wav", good, "audio/wav"),
                   "transcript": ("t.json", b"[" * 5000, "application/json")}},
        {"files": {"audio": ("a.wav", good, "audio/wav"),
                   "transcript": ("t.txt", b"\xff\xfe\x00bad", "text/plain")}},
        {"files": {"audio": ("a.wav", good, "audio/wav"),
                   "transcript": ("t.srt", b"1\n00:00:3,000 --> x\nhi\n", "text/plain")}},
        {"files": [("audio", ("a.wav", good, "audio/wav")), ("audio", ("b.wav", good,
                                                                        "audio/wav"))]},
        {"files": [(f"f{k}", (f"{k}.wav", b"x", "audio/wav")) for k in range(5)]},
        {"data": {f"field{k}": "x" for k in range(20)}},
        {"data": {"text": "x" * 6000}},
        {"data": {"text": "   "}},
        {"data": {"nonsense": "1"}},
        {"data": {}},
        {"json": {"text": "hello"}},
        {"content": b"text=hello", "headers": {"content-type": "text/plain"}},
        {"content": b"", "headers": {}},
        {"content": b"text=%zz%ff%00", "headers": {"content-type":
                                                   "application/x-www-form-urlencoded"}},
    ]
    for case in cases:
        check(client.post("/api/jobs", **case), accepted=(202,))
    check(client.post("/api/jobs", data={"text": "hello \u202e\u0000 w\u00f6rld"}),
          accepted=(202,))
    assert outside_results(tmp_path) == []


def test_odd_file_names_stay_inside_the_job_folder(client, tmp_path):
    good = wav_bytes(tmp_path, 0.2)
    for name in ODD_NAMES:
        for mime in ("audio/wav", "application/octet-stream"):
            check(client.post("/api/jobs", files={"audio": (name, good, mime)}),
                  accepted=(202,))
    saved = [p for p in (tmp_path / "results").rglob("*") if p.is_file()]
    assert saved and all(p.name in ("speech.wav",) or p.suffix == ".json" for p in saved), saved
    assert outside_results(tmp_path) == []


def test_malformed_multipart_bodies(client):
    rng = np.random.default_rng(0)
    heads = [b"--x\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"a.wav\"\r\n\r\n",
             b"--x\r\nContent-Disposition: form-data; name=\"text\"\r\n\r\nhi\r\n--x--\r\n",
             b"--x\r\n\r\n\r\n--x--", b"--y\r\nContent-Disposition: form-data; name=text\r\n",
             b"--x\r\nContent-Disposition: \xff\xfe\r\n\r\nx\r\n--x--\r\n", b"--x--\r\n", b""]
    types = ["multipart/form-data; boundary=x", "multipart/form-data",
             "multipart/form-data; boundary=", "multipart/form-data; boundary=" + "x" * 3000,
             "application/x-www-form-urlencoded", "multipart/mixed; boundary=x"]
    for head in heads:
        for kind in types:
            check(client.post("/api/jobs", content=head, headers={"content-type": kind}),
                  accepted=(202,))
    for seed in range(60):  # random bytes and random cuts of a real form
        body = heads[int(rng.integers(len(heads)))] + rng_bytes(seed, int(rng.integers(0, 3000)))
        cut = body[: int(rng.integers(0, len(body) + 1))]
        check(client.post("/api/jobs", content=cut, headers={"content-type": types[0]}),
              accepted=(202,))


def test_jobs_past_the_queue_bound_get_429(tmp_path):
    synth = FakeSynthesizer()
    synth.hold.clear()
    with TestClient(build_app(tmp_path, synth, max_queue=2),
                    raise_server_exceptions=False) as client:
        codes = [check(client.post("/api/jobs", data={"text": f"job {k}"}), accepted=(202,))
                 for k in range(8)]
        assert codes.count(202) == 2 and codes.count(429) == 6, codes
        synth.hold.set()


def test_no_path_traversal_on_the_file_routes(client, tmp_path):
    (tmp_path / "secret.txt").write_text("secret")
    job = client.post("/api/jobs", data={"text": "hello"}).json()["id"]
    for bad in TRAVERSALS:
        for url in (f"/api/jobs/{job}/files/{bad}", f"/api/jobs/{bad}",
                    f"/api/jobs/{bad}/files/motion.bvh", f"/api/live/{bad}", f"/{bad}"):
            reply = client.get(url)
            if check(reply, accepted=(200,)) == 200:
                # the client removes dot segments: "files/.." is the job's status, "/." the
                # upload page; nothing else may answer
                is_page = reply.headers["content-type"].startswith("text/html")
                assert is_page or reply.json().get("id") == job, url
            assert "secret" not in reply.text and "root:" not in reply.text
    for method in ("PUT", "DELETE", "PATCH"):
        check(client.request(method, f"/api/jobs/{job}"))
    check(client.get("/api/jobs/" + "f" * 10000))
    check(client.get(f"/api/jobs/{job}/files/motion.bvh"))  # not done yet: 404


def test_the_live_socket_answers_bad_messages_with_an_error(client):
    for message in ("not json", "[1, 2]", "{\"text\": 5}", "{}", "{\"text\": \"hi\"}",
                    "{" * 10000):
        with client.websocket_connect("/api/live") as socket:
            socket.send_text(message)
            reply = socket.receive_json()
            TALLY[READER]["tried"] += 1
            assert reply["type"] == "error" and reply["error"].strip(), reply
            assert "Traceback" not in reply["error"]
            TALLY[READER]["clean errors"] += 1
