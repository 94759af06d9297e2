"""viewer.html: self-contained, its data decodes back to the motion, and in headless
Chromium it draws the skinned character with three.js, animated on the page's clock."""

from __future__ import annotations

import base64
import io
import json
import re
import wave
from pathlib import Path

import numpy as np
import pytest

from fakes.browser import (
    browser_page,
    changed,
    click_gesture_bar,
    evaluate,
    open_and_play,
    open_page,
    rect,
    requested_urls,
    shot_at,
)
from fakes.sound import tone_wav
from semgest.errors import SemgestError
from semgest.motion import Motion
from semgest.motion.gltf import load_glb
from semgest.motion.skeletons import default_skeleton, neutral_pose
from semgest.render import write_viewer
from semgest.render.viewer import decode_glb, three_bundle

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
