"""``WS /api/live`` streams header, speech, frames and end messages; bad requests get an
error message, not a traceback."""

from __future__ import annotations

from fastapi.testclient import TestClient

from fakes.live import speech_chunk
from fakes.serve import FakeSynthesizer, fake_speaker
from semgest.live import SpeechChunk
from semgest.live.output import ws_messages
from semgest.live.runner import speech_events
from semgest.serve.app import create_app
from semgest.synth.options import SynthOptions


def app_with_live(tmp_path, models, live=True):
    def source(text: str):
        chunks = [SpeechChunk(*speech_chunk(2.0 + i, i)[:1], 16000, speech_chunk(2.0 + i, i)[1])
                  for i in range(len(text.split(".")) - 1)]
        events = speech_events(models, chunks, SynthOptions())
        return ws_messages(events, models.tokenizer.skeleton, models.tokenizer.config.fps)

    synth = FakeSynthesizer()
    return create_app(lambda: synth, tmp_path / "results", speak=fake_speaker,
                      live=source if live else None)


def test_websocket_streams_speech_then_frames(tmp_path, models):
    with TestClient(app_with_live(tmp_path, models)) as client, \
            client.websocket_connect("/api/live") as ws:
        ws.send_json({"text": "One sentence. And another."})
        kinds, frames = [], 0
        while True:
            message = ws.receive_json()
            kinds.append(message["type"])
            if message["type"] == "frames":
                assert message["start_frame"] == frames
                frames += message["count"]
            if message["type"] in ("end", "error"):
                break
    assert kinds[0] == "header" and kinds[-1] == "end"
    assert kinds.count("speech") == 2 and kinds.index("speech") < kinds.index("frames")
    assert frames == round(5.0 * 60)


def test_websocket_refuses_empty_text_and_missing_live(tmp_path, models):
    with TestClient(app_with_live(tmp_path, models)) as client, \
            client.websocket_connect("/api/live") as ws:
        ws.send_json({"text": "  "})
        assert ws.receive_json()["type"] == "error"
    with TestClient(app_with_live(tmp_path, models, live=False)) as client, \
            client.websocket_connect("/api/live") as ws:
        ws.send_json({"text": "Hello."})
        message = ws.receive_json()
        assert message["type"] == "error" and "not available" in message["error"]
