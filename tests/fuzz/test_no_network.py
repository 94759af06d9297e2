"""Nothing reaches a network: a socket audit hook around model loading and a synthesis."""

from __future__ import annotations

import contextlib
import json
import sys

import numpy as np
import soundfile as sf

CONNECTIONS: list[tuple] = []
_ARMED = [False]


def _audit(event: str, args) -> None:
    if _ARMED[0] and event in ("socket.connect", "socket.getaddrinfo"):
        CONNECTIONS.append((event, args))


sys.addaudithook(_audit)  # hooks cannot be removed: armed only inside the test


def test_loading_and_a_tiny_synthesis_make_no_connection(tiny_models, tmp_path, monkeypatch):
    from fakes.synth import WORDS, FakeRetriever
    from semgest.retrieval.local import check_adapter_folder
    from semgest.retrieval.retriever import default_adapter_dir
    from semgest.synth.models import load_models
    from semgest.synth.outputs import write_outputs
    from semgest.synth.run import synthesize

    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("HF_HUB_OFFLINE", "0")  # the guard must not rely on this
    wav = tmp_path / "speech.wav"
    sf.write(wav, (0.1 * np.sin(np.arange(5 * 16000) / 9)).astype(np.float32), 16000)
    words = [{"word": w, "start": 0.3 + 0.35 * i, "end": 0.6 + 0.35 * i}
             for i, w in enumerate(WORDS)]
    transcript = tmp_path / "speech.json"
    transcript.write_text(json.dumps(words))
    _ARMED[0] = True
    try:
        check_adapter_folder(default_adapter_dir())
        models = load_models(tiny_models)
        models.retriever = lambda options: FakeRetriever()
        result = synthesize(wav, transcript=transcript, models=models)
        write_outputs(result, tmp_path / "out", video=False, viewer=False, progress=False)
    finally:
        _ARMED[0] = False
    assert (tmp_path / "out" / "motion.bvh").is_file()
    assert CONNECTIONS == []


def test_the_audit_hook_sees_a_connection():
    import socket

    _ARMED[0] = True
    try:
        with socket.socket() as s:
            s.settimeout(0.01)
            with contextlib.suppress(OSError):
                s.connect(("127.0.0.1", 9))
    finally:
        _ARMED[0] = False
    assert CONNECTIONS and CONNECTIONS.pop()[0] == "socket.connect"
