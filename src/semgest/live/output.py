"""Live events as text: JSON lines, BVH MOTION lines, and WebSocket messages.

JSON lines (``semgest.live.v1``), one object per line:

* first ``{"type": "header", "format": "semgest.live.v1", "fps": 60, "joints": [...],
  "parents": [...], "offsets": [[x, y, z], ...]}`` (cm, Y up, facing +Z);
* per sentence, before its frames, ``{"type": "speech", "t": start_s, "duration": s,
  "text": "...", "words": [{"word", "start", "end"}, ...]}`` (with ``audio=True`` also
  ``"wav_base64"``: the sentence's 16-bit mono WAV);
* per frame ``{"t": seconds, "root": [x, y, z], "rotations": [[x, y, z, w], ...]}``: the
  root position (cm) and every joint's local rotation (quaternion, the header's order).

BVH: the HIERARCHY of the skeleton, ``MOTION`` and ``Frame Time``, then one line of channel
values per frame as it is generated. The ``Frames:`` line is left out, since the count is
not known while streaming (live BVH readers take frame lines as they come; to make a file,
add ``Frames: N`` after ``MOTION``).
"""

from __future__ import annotations

import base64
import io
import json
from typing import TextIO

import numpy as np
import soundfile as sf

from semgest.live.engine import FramesEvent, LiveSession, SpeechEvent
from semgest.live.runner import live_events
from semgest.motion.bvh import format_bvh
from semgest.motion.gltf import glb_bytes
from semgest.motion.motion import Motion
from semgest.synth.options import SynthOptions

FORMAT = "semgest.live.v1"
DIGITS = 5


def header(skeleton, fps: float) -> dict:
    return {"type": "header", "format": FORMAT, "fps": fps, "joints": list(skeleton.names),
            "parents": [int(p) for p in skeleton.parents],
            "offsets": np.round(skeleton.offsets, DIGITS).tolist()}


def wav_base64(event: SpeechEvent) -> str:
    buffer = io.BytesIO()
    sf.write(buffer, event.audio, event.sample_rate, subtype="PCM_16", format="WAV")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def speech_json(event: SpeechEvent, audio: bool = False) -> dict:
    out = {"type": "speech", "t": round(event.start_s, 4),
           "duration": round(len(event.audio) / event.sample_rate, 4), "text": event.text,
           "words": [{"word": w.word, "start": round(w.start, 4), "end": round(w.end, 4)}
                     for w in event.words]}
    if audio:
        out["wav_base64"] = wav_base64(event)
    return out


def frame_lines(event: FramesEvent) -> list[str]:
    root = np.round(event.root, DIGITS).tolist()
    rotations = np.round(event.rotations, DIGITS).tolist()
    return [json.dumps({"t": round((event.start_frame + i) / event.fps, 5), "root": r,
                        "rotations": q}, separators=(",", ":"))
            for i, (r, q) in enumerate(zip(root, rotations, strict=True))]


def jsonl_lines(event, audio: bool = False) -> list[str]:
    if isinstance(event, SpeechEvent):
        return [json.dumps(speech_json(event, audio))]
    if isinstance(event, FramesEvent):
        return frame_lines(event)
    return []


def bvh_header(skeleton, fps: float) -> str:
    """The HIERARCHY, ``MOTION`` and ``Frame Time`` lines."""
    still = Motion(skeleton, fps, np.zeros((1, 3)), np.tile([0.0, 0.0, 0.0, 1.0],
                                                            (1, len(skeleton), 1)))
    lines = format_bvh(still).splitlines()
    at = lines.index("MOTION")
    return "\n".join(lines[:at + 1] + lines[at + 2:at + 3])


def bvh_lines(event: FramesEvent, skeleton) -> list[str]:
    if not len(event.root):
        return []
    motion = Motion(skeleton, event.fps, event.root, event.rotations)
    lines = format_bvh(motion).splitlines()
    return lines[lines.index("MOTION") + 3:]


def rest_glb(skeleton) -> bytes:
    """The skinned character in its rest pose (one frame) as GLB: the live page drives its
    bones from the streamed rotations. Cached per skeleton (it takes a fraction of a
    second, the first call seconds)."""
    key = (tuple(skeleton.names), np.asarray(skeleton.offsets).tobytes())
    if key not in _REST_GLB:
        rest = Motion(skeleton, 60.0, np.asarray(skeleton.offsets[:1], dtype=np.float64),
                      np.tile([0.0, 0.0, 0.0, 1.0], (1, len(skeleton), 1)))
        _REST_GLB[key] = glb_bytes(rest)
    return _REST_GLB[key]


_REST_GLB: dict[tuple, bytes] = {}


def ws_message(event) -> dict | None:
    """The compact WebSocket form: speech with its WAV, frames as flat arrays."""
    if isinstance(event, SpeechEvent):
        return speech_json(event, audio=True)
    if isinstance(event, FramesEvent):
        return {"type": "frames", "start_frame": event.start_frame, "fps": event.fps,
                "count": len(event.root),
                "root": np.round(event.root, 3).ravel().tolist(),
                "rotations": np.round(event.rotations, 4).ravel().tolist()}
    return None


def ws_messages(events, skeleton, fps: float):
    """The WebSocket stream: the header, each event, and an ``end`` message with the
    gestures placed and dropped."""
    yield header(skeleton, fps)
    for event in events:
        if isinstance(event, LiveSession):
            yield {"type": "end", "gestures": [g.as_json() for g in event.state.gestures],
                   "dropped": [d.as_json() for d in event.state.dropped]}
        elif (message := ws_message(event)) is not None:
            yield message


def live_messages(models, text: str, options=None):
    """WebSocket messages for ``text`` spoken live (what ``/api/live`` sends)."""
    events = live_events(models, text, options or SynthOptions())
    return ws_messages(events, models.tokenizer.skeleton, models.tokenizer.config.fps)


def stream(models, source, options, *, fmt: str = "jsonl", audio: bool = False,
           out: TextIO) -> LiveSession | None:
    """Write the events of ``source`` to ``out`` as they come, flushed per chunk."""
    skeleton, fps = models.tokenizer.skeleton, models.tokenizer.config.fps
    print(json.dumps(header(skeleton, fps)) if fmt == "jsonl" else bvh_header(skeleton, fps),
          file=out, flush=True)
    session = None
    for event in live_events(models, source, options):
        if isinstance(event, LiveSession):
            session = event
            continue
        if fmt == "jsonl":
            rows = jsonl_lines(event, audio)
        else:
            rows = bvh_lines(event, skeleton) if isinstance(event, FramesEvent) else []
        if rows:
            out.write("\n".join(rows) + "\n")
            out.flush()
    return session
