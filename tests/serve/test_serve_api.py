"""The JSON API: jobs queue and complete in order, the queue and uploads are bounded, bad
requests get a 4xx with a message, and only the result files can be fetched."""

from __future__ import annotations

import http.client
import itertools
import json
import threading
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from fakes.serve import (
    FakeSynthesizer,
    TestClient,
    build_app,
    served,
    wait_until_finished,
    wav_bytes,
)
from semgest.errors import SemgestError


def post_audio(client, data: bytes, name: str = "talk.wav", mime: str = "audio/wav", **extra):
    return client.post("/api/jobs", files={"audio": (name, data, mime), **extra})


def finished(client, job_id: str) -> dict:
    return wait_until_finished(lambda: client.get(f"/api/jobs/{job_id}").json())


def test_a_job_runs_and_its_files_are_served(tmp_path):
    synth = FakeSynthesizer()
    with TestClient(build_app(tmp_path, synth)) as client:
        reply = post_audio(client, wav_bytes(tmp_path), name="my talk.WAV")
        assert reply.status_code == 202, reply.text
        job_id = reply.json()["id"]
        assert reply.json()["status_url"] == f"/api/jobs/{job_id}"
        assert len(job_id) == 24 and int(job_id, 16) >= 0  # a random hex token
        status = finished(client, job_id)
        assert status["status"] == "done" and status["progress"] == 1.0, status
        names = [f["name"] for f in status["files"]]
        assert names == ["motion.bvh", "motion.glb", "preview.mp4", "timeline.json",
                         "viewer.html"]
        bvh = client.get(status["files"][0]["url"])
        assert bvh.status_code == 200 and bvh.text.startswith("HIERARCHY")
        assert client.get(f"/api/jobs/{job_id}/files/motion.glb").content.startswith(b"glTF")
        viewer = client.get(f"/api/jobs/{job_id}/files/viewer.html")
        assert viewer.headers["content-type"].startswith("text/html")
        assert viewer.headers["x-content-type-options"] == "nosniff"
    saved = synth.calls[0]["audio"]
    assert saved.name == "speech.wav" and saved.parent.name == "upload"  # not "my talk.WAV"
    assert saved.parent.parent.name == job_id


def test_health_says_loading_until_the_models_are_in(tmp_path):
    synth, loaded = FakeSynthesizer(), threading.Event()

    def slow_factory():
        assert loaded.wait(10)
        return synth

    with TestClient(build_app(tmp_path, factory=slow_factory)) as client:
        assert client.get("/api/health").json()["status"] == "loading"
        job_id = post_audio(client, wav_bytes(tmp_path)).json()["id"]  # accepted meanwhile
        waiting = client.get(f"/api/jobs/{job_id}").json()
        assert waiting["status"] == "queued" and waiting["stage"] == "loading", waiting
        loaded.set()
        assert finished(client, job_id)["status"] == "done"
        health = client.get("/api/health").json()
        assert health["status"] == "ready" and health["jobs"]["done"] == 1, health
        assert health["limits"]["max_upload_mb"] == 50


def test_five_jobs_at_once_all_complete_one_at_a_time(tmp_path):
    """Five clients post at the same moment to a real uvicorn; one worker runs them all."""
    synth = FakeSynthesizer(seconds=0.05)
    audio = wav_bytes(tmp_path)

    def submit(i: int) -> tuple[int, dict, float]:
        body, boundary = multipart({"audio": (f"talk{i}.wav", audio, "audio/wav")})
        request = urllib.request.Request(
            f"{base}/api/jobs", data=body, method="POST",
            headers={"Content-Type": f"multipart/form-data; boundary={boundary}"})
        t0 = time.monotonic()
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, json.load(response), time.monotonic() - t0

    def status(job_id: str) -> dict:
        with urllib.request.urlopen(f"{base}/api/jobs/{job_id}", timeout=10) as response:
            return json.load(response)

    with served(build_app(tmp_path, synth, max_queue=5)) as base:
        wait_until_finished(lambda: {"status": "done"} if json.load(urllib.request.urlopen(
            f"{base}/api/health", timeout=5))["status"] == "ready" else {"status": "-"})
        t0 = time.monotonic()
        with ThreadPoolExecutor(5) as pool:
            replies = list(pool.map(submit, range(5)))
        done = [wait_until_finished(lambda i=r[1]["id"]: status(i)) for r in replies]
        total = time.monotonic() - t0
    assert [r[0] for r in replies] == [202] * 5
    assert [d["status"] for d in done] == ["done"] * 5, done
    assert len({d["id"] for d in done}) == 5
    assert len(synth.calls) == 5 and len(synth.threads) == 1  # one worker thread, never two
    starts = [c["at"] for c in synth.calls]
    assert all(b - a >= 0.05 for a, b in itertools.pairwise(starts))  # one at a time
    post_s = max(r[2] for r in replies)
    print(f"\nfive jobs at once: slowest POST {post_s * 1000:.0f} ms, all done in {total:.2f} s, "
          f"waits {[d['waited_s'] for d in done]} s")
    assert post_s < 5 and total < 15


def multipart(files: dict[str, tuple[str, bytes, str]]) -> tuple[bytes, str]:
    boundary = "semgestboundary7d1f"
    parts = []
    for field, (name, data, mime) in files.items():
        parts.append(f'--{boundary}\r\nContent-Disposition: form-data; name="{field}"; '
                     f'filename="{name}"\r\nContent-Type: {mime}\r\n\r\n'.encode() + data + b"\r\n")
    return b"".join(parts) + f"--{boundary}--\r\n".encode(), boundary


def test_the_queue_bound_holds(tmp_path):
    synth = FakeSynthesizer()
    synth.hold.clear()  # the first job blocks in the worker until released
    audio = wav_bytes(tmp_path)
    with TestClient(build_app(tmp_path, synth, max_queue=2)) as client:
        first, second = (post_audio(client, audio) for _ in range(2))
        assert first.status_code == second.status_code == 202
        full = post_audio(client, audio)
        assert full.status_code == 429, full.text
        assert "queue is full" in full.json()["error"] and "2 jobs" in full.json()["error"]
        assert full.headers["retry-after"]
        synth.hold.set()
        for reply in (first, second):
            assert finished(client, reply.json()["id"])["status"] == "done"
        again = post_audio(client, audio)  # places free up once jobs finish
        assert again.status_code == 202
        assert finished(client, again.json()["id"])["status"] == "done"
    assert len(synth.calls) == 3


def test_queued_jobs_report_their_place(tmp_path):
    synth = FakeSynthesizer()
    synth.hold.clear()
    audio = wav_bytes(tmp_path)
    with TestClient(build_app(tmp_path, synth)) as client:
        ids = [post_audio(client, audio).json()["id"] for _ in range(3)]
        wait_until_finished(lambda: {"status": "done"} if synth.calls else {"status": "-"})
        states = [client.get(f"/api/jobs/{i}").json() for i in ids]
        synth.hold.set()
        for i in ids:
            finished(client, i)
    assert [s["status"] for s in states] == ["running", "queued", "queued"]
    assert [s["queue_position"] for s in states] == [None, 1, 2]
    assert states[0]["stage"] == "synthesizing" and 0 < states[0]["progress"] < 1


@pytest.mark.parametrize(("files", "data", "status", "message"), [
    ({"audio": ("notes.wav", b"this is not audio at all", "audio/wav")}, None, 422,
     "notes.wav: not a readable audio file"),
    ({"audio": ("empty.wav", b"", "audio/wav")}, None, 422, "empty"),
    ({"audio": ("notes.txt", b"hello", "text/plain")}, None, 415, "WAV, FLAC, OGG or MP3"),
    ({"audio": ("evil.exe", b"MZ\x90\x00", "application/octet-stream")}, None, 415,
     "'evil.exe'"),
    ({"audio": ("a.wav", b"WAV", "audio/wav"), "transcript": ("t.docx", b"x", "x/y")}, None,
     415, "the transcript must be"),
    ({"transcript": ("t.txt", b"hello", "text/plain")}, None, 422, "needs its audio"),
    ({}, {"nothing": "here"}, 422, "unknown form fields"),
    ({}, {"text": "   "}, 422, "send an audio file"),
    ({}, {"text": "x" * 5001}, 413, "5000-character limit"),
])
def test_a_bad_upload_gets_a_4xx_with_a_message(tmp_path, files, data, status, message):
    synth = FakeSynthesizer()
    with TestClient(build_app(tmp_path, synth)) as client:
        reply = client.post("/api/jobs", files=files or None, data=data)
        assert reply.status_code == status, reply.text
        assert message in reply.json()["error"], reply.json()
        assert client.get("/api/health").json()["jobs"]["queued"] == 0
    assert not synth.calls
    assert list((tmp_path / "results").iterdir()) == []  # its folder is gone, no place taken
    assert str(tmp_path) not in reply.text  # the server's folders stay private


def test_a_broken_transcript_is_refused_before_queueing(tmp_path):
    with TestClient(build_app(tmp_path)) as client:
        reply = post_audio(client, wav_bytes(tmp_path),
                           transcript=("words.json", b"{not json", "application/json"))
    assert reply.status_code == 422 and "words.json" in reply.json()["error"], reply.text


def test_an_upload_over_the_size_limit_is_413(tmp_path):
    audio = wav_bytes(tmp_path, seconds=2.0)  # 64 kB
    with TestClient(build_app(tmp_path, max_upload_mb=0.05)) as client:
        declared = post_audio(client, audio)
        streamed = client.post("/api/jobs", content=iter([audio[:30000], audio[30000:]]),
                               headers={"Content-Type": "multipart/form-data; boundary=x"})
        small = post_audio(client, audio[:20000])  # under the limit (a cut wav still decodes)
    for reply in (declared, streamed):
        assert reply.status_code == 413, reply.text
        assert reply.json()["error"] == "the upload is larger than the 0.05 MB limit"
    assert small.status_code == 202, small.text


def test_an_audio_over_the_duration_limit_is_refused(tmp_path):
    with TestClient(build_app(tmp_path, max_audio_s=0.5)) as client:
        reply = post_audio(client, wav_bytes(tmp_path, seconds=1.0))
    assert reply.status_code == 413 and "0.5 s limit" in reply.json()["error"], reply.text


def test_text_alone_is_spoken_first(tmp_path):
    synth = FakeSynthesizer()
    with TestClient(build_app(tmp_path, synth)) as client:
        reply = client.post("/api/jobs", data={"text": "  three good reasons "})
        status = finished(client, reply.json()["id"])
        bad = finished(client, client.post("/api/jobs", data={"text": "unspeakable"}).json()["id"])
    assert status["status"] == "done", status
    call = synth.calls[0]
    assert call["audio"].name == "speech.wav" and call["audio"].is_file()
    assert [w.word for w in call["words"]] == ["three", "good", "reasons"]
    assert call["text"] is None  # the words come with their TTS times
    assert bad["status"] == "failed" and bad["error"] == "no voice for that"
    assert bad["stage"] == "speaking"


def test_audio_with_text_or_a_transcript_keeps_fixed_names(tmp_path):
    synth = FakeSynthesizer()
    audio = wav_bytes(tmp_path)
    with TestClient(build_app(tmp_path, synth)) as client:
        with_text = client.post("/api/jobs", files={"audio": ("a.wav", audio, "audio/wav")},
                                data={"text": "hello there"})
        with_file = post_audio(client, audio, name="../../up.wav",
                               transcript=("../../../etc/cron.d/x.srt",
                                           b"1\n00:00:00,000 --> 00:00:01,000\nhello\n",
                                           "text/plain"))
        for reply in (with_text, with_file):
            assert finished(client, reply.json()["id"])["status"] == "done"
    assert synth.calls[0]["text"] == "hello there" and synth.calls[0]["transcript"] is None
    transcript = synth.calls[1]["transcript"]
    assert transcript.name == "transcript.srt" and transcript.parent == synth.calls[1][
        "audio"].parent
    made = sorted(p.relative_to(tmp_path).parts[0] for p in tmp_path.rglob("*"))
    assert set(made) == {"results", "tone.wav"}  # nothing written outside the results


def test_a_failing_synthesis_is_a_failed_job_with_its_message(tmp_path):
    audio = wav_bytes(tmp_path)
    for error, message in [(SemgestError("speech too quiet"), "speech too quiet"),
                           (RuntimeError("boom"), "internal error: RuntimeError: boom")]:
        with TestClient(build_app(tmp_path, FakeSynthesizer(fail=error))) as client:
            status = finished(client, post_audio(client, audio).json()["id"])
            assert status["status"] == "failed" and status["error"] == message, status
            assert status["files"] == []
            fetch = client.get(f"/api/jobs/{status['id']}/files/motion.bvh")
            assert fetch.status_code == 404


def test_models_that_fail_to_load_are_reported(tmp_path):
    def broken():
        raise OSError("no model folder")

    with TestClient(build_app(tmp_path, factory=broken)) as client:
        wait_until_finished(lambda: {"status": "done" if client.get("/api/health").json()[
            "status"] != "loading" else "-"})
        reply = post_audio(client, wav_bytes(tmp_path))
        health = client.get("/api/health").json()
    assert health["status"] == "failed" and "no model folder" in health["error"]
    assert reply.status_code == 503 and "no model folder" in reply.json()["error"]


TRAVERSALS = ["../../etc/passwd", "..%2F..%2Fetc%2Fpasswd", "%2e%2e%2f%2e%2e%2fetc%2fpasswd",
              "..", ".", "upload", "speech.wav", "tokens.json", "motion.bvh%00.png",
              "MOTION.BVH", "motion.bvh/", "motion.bvh%2f..%2f..%2fspeech.wav", "x" * 300]


def test_traversal_and_odd_names_are_404(tmp_path):
    """Raw request lines (no client-side normalising) to a real server."""
    synth = FakeSynthesizer()
    with served(build_app(tmp_path, synth)) as base:
        host, port = base.removeprefix("http://").split(":")
        body, boundary = multipart({"audio": ("a.wav", wav_bytes(tmp_path), "audio/wav")})
        conn = http.client.HTTPConnection(host, int(port), timeout=10)
        conn.request("POST", "/api/jobs", body,
                     {"Content-Type": f"multipart/form-data; boundary={boundary}"})
        job_id = json.loads(conn.getresponse().read())["id"]

        def get(path: str) -> tuple[int, str]:
            conn.request("GET", path)
            response = conn.getresponse()
            return response.status, response.read().decode("utf-8", "replace")

        wait_until_finished(lambda: json.loads(get(f"/api/jobs/{job_id}")[1]))
        assert get(f"/api/jobs/{job_id}/files/motion.bvh")[0] == 200
        answers = {name: get(f"/api/jobs/{job_id}/files/{name}") for name in TRAVERSALS}
        for bad_id in ("..", "..%2F..%2Fetc", "0" * 24, job_id.upper(), job_id + "0"):
            answers[bad_id] = get(f"/api/jobs/{bad_id}/files/motion.bvh")
        conn.close()
    for name, (status, text) in answers.items():
        assert status in (404, 400), (name, status, text)
        assert "root:" not in text and "error" in json.loads(text), (name, text)
    (_, text) = answers["speech.wav"]
    assert "it offers motion.bvh, motion.glb" in text  # says what there is
    assert Path(synth.calls[0]["audio"]).is_file()  # the upload exists, yet is not served


def test_unknown_routes_and_methods_are_json(tmp_path):
    with TestClient(build_app(tmp_path)) as client:
        missing = client.get("/nope")
        wrong = client.delete("/api/health")
        not_form = client.post("/api/jobs", json={"text": "hi"})
        page = client.get("/")
    assert missing.status_code == 404 and missing.json() == {"error": "nothing at /nope"}
    assert wrong.status_code == 405 and "error" in wrong.json()
    assert not_form.status_code == 415 and "multipart/form-data" in not_form.json()["error"]
    assert page.status_code == 200 and "<title>semgest" in page.text
    assert "http://" not in page.text and "https://" not in page.text  # no CDN: works offline



def test_a_results_folder_that_is_a_file_is_a_clear_error(tmp_path):
    (tmp_path / "results").write_text("not a folder")
    with pytest.raises(SemgestError, match="cannot use it as the results folder"):
        build_app(tmp_path)


def test_models_load_once_when_two_threads_ask_at_the_same_time():
    import threading
    import time

    from semgest.serve.app import load_once

    calls = []

    def slow_load():
        calls.append(threading.get_ident())
        time.sleep(0.2)
        return object()

    get = load_once(slow_load)
    got = []
    threads = [threading.Thread(target=lambda: got.append(get())) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(got) == 3 and got[0] is got[1] is got[2]

    failing = load_once(lambda: calls.append("x") or 1 / 0)
    for _ in range(2):
        with pytest.raises(ZeroDivisionError):
            failing()
    assert calls.count("x") == 2  # a failed load is tried again, not cached
