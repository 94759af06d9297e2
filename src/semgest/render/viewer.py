"""``viewer.html``: one self-contained page that plays a motion in 3D with its speech audio.

The page (``viewer_template.html``) draws the skinned character of
:func:`semgest.motion.gltf.glb_bytes` with three.js, whose minified build
(``vendor/three-viewer.min.js``, MIT, rebuilt by ``tools/build_viewer_bundle.sh``) is
inlined, so the page needs no network and no other file. Everything it shows is embedded
as one JSON block:

- the motion as a GLB (base64; metres, Y up, facing +Z), at no more than ``fps`` frames per
  second; the page plays its animation with three.js's ``AnimationMixer`` on the audio clock;
- the timeline (words, audio beats, placed gestures), normalised: missing keys are
  tolerated, a gesture without ``start``/``end`` gets a one-second bar whose merge time
  sits three quarters of the way through it (as the stroke is placed, paper Sec. 6);
- the audio as base64, transcoded to mono MP3 with ffmpeg (``imageio-ffmpeg``'s binary, or
  one on PATH) when that works, else the file's own bytes.
"""

from __future__ import annotations

import base64
import json
import math
import re
import secrets
import shutil
import subprocess
import tempfile
import wave
from importlib import resources
from pathlib import Path
from typing import Any

import imageio_ffmpeg
import numpy as np

from semgest.errors import SemgestError
from semgest.motion.gltf import glb_pieces
from semgest.motion.motion import Motion
from semgest.render.output import output_file
from semgest.render.style import DEFAULT_STYLE, Style
from semgest.render.video import die_with_parent

DATA_FORMAT = "semgest-viewer/2"
DEFAULT_FPS = 30.0
MP3_BITRATE = "48k"  # mono speech: about 360 kB a minute
MP3_RATE = 24000
DEFAULT_BAR_S = 1.0  # a gesture without start/end: a bar this long, merge time at 3/4
FFMPEG_TIMEOUT_S = 120
THREE_BUNDLE = "vendor/three-viewer.min.js"

AUDIO_MIME = {
    ".wav": "audio/wav", ".mp3": "audio/mpeg", ".ogg": "audio/ogg", ".opus": "audio/ogg",
    ".oga": "audio/ogg", ".flac": "audio/flac", ".m4a": "audio/mp4", ".aac": "audio/aac",
    ".webm": "audio/webm",
}
_PLACEHOLDER = re.compile(r"@@(TITLE|DATA|THREE)@@")

AudioInput = str | Path | tuple[np.ndarray, int] | None


def write_viewer(
    path: str | Path,
    motion: Motion,
    *,
    audio: AudioInput = None,
    timeline: dict[str, Any] | str | Path | None = None,
    title: str = "semgest",
    fps: float = DEFAULT_FPS,
    compress_audio: bool = True,
    style: Style = DEFAULT_STYLE,
) -> Path:
    """Write the viewer page for ``motion`` to ``path`` (atomically) and return the path.

    ``audio``: an audio file, or ``(samples, sample_rate)``; ``None`` plays on the page's
    own clock. ``timeline``: the dict that ``timeline.json`` holds (or its path).
    """
    path = Path(path)
    if path.is_dir():  # checked before the work; output_file checks the rest
        raise SemgestError("is a folder, expected a file name", path)
    data, glb = _data_and_glb(motion, audio=audio, timeline=timeline, title=title, fps=fps,
                              compress_audio=compress_audio, style=style)
    # The GLB's base64 is streamed into the page where a marker stands, so that a long
    # motion is never held as bytes, base64 and HTML at once.
    marker = f"glb-{secrets.token_hex(16)}"
    data["motion"]["glb"] = marker
    head, tail = render_html(data, title).split(marker, 1)
    with output_file(path) as tmp, tmp.open("w", encoding="utf-8", newline="") as out:
        out.write(head)
        out.writelines(_base64_pieces(glb))
        out.write(tail)
    return path


def viewer_data(motion: Motion, *, audio: AudioInput = None,
                timeline: dict[str, Any] | str | Path | None = None, title: str = "semgest",
                fps: float = DEFAULT_FPS, compress_audio: bool = True,
                style: Style = DEFAULT_STYLE) -> dict[str, Any]:
    """The JSON-able dict the page reads (see the module docstring)."""
    data, glb = _data_and_glb(motion, audio=audio, timeline=timeline, title=title, fps=fps,
                              compress_audio=compress_audio, style=style)
    data["motion"]["glb"] = base64.b64encode(b"".join(glb)).decode("ascii")
    return data


def _data_and_glb(motion: Motion, *, audio: AudioInput, timeline, title: str, fps: float,
                  compress_audio: bool, style: Style) -> tuple[dict[str, Any], list[bytes]]:
    """:func:`viewer_data` without the GLB (an empty string), and the GLB's pieces."""
    if motion.num_frames == 0:
        raise SemgestError("the motion has no frames to show")
    if not (fps > 0 and math.isfinite(fps)):
        raise SemgestError(f"viewer frame rate must be positive, got {fps}")
    timeline_data = normalise_timeline(_read_timeline(timeline))
    with _AudioJob(audio, compress_audio) as job:  # ffmpeg runs while the GLB is built
        motion_data, glb = _motion_data(motion, fps)
        audio_data = job.result()
    return {
        "format": DATA_FORMAT,
        "title": str(title),
        "motion": motion_data,
        "timeline": timeline_data,
        "audio": audio_data,
        "style": _style_data(style),
    }, glb


def render_html(data: dict[str, Any], title: str) -> str:
    folder = resources.files("semgest.render")
    text = folder.joinpath("viewer_template.html").read_text(encoding="utf-8")
    values = {"TITLE": _html_escape(str(title)), "DATA": _script_json(data),
              "THREE": three_bundle()}
    # One pass: a title or a word that happens to contain a placeholder is not re-expanded.
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], text)


def three_bundle() -> str:
    """The vendored three.js build, checked to be safe inside an inline ``<script>``."""
    path = resources.files("semgest.render").joinpath(THREE_BUNDLE)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SemgestError("the viewer's three.js build is missing from this install "
                           "(rebuild it with tools/build_viewer_bundle.sh)", str(path)) from exc
    lowered = text.lower()
    if "</script" in lowered or "<!--" in lowered:
        raise SemgestError("the three.js build cannot be inlined: it contains '</script' "
                           "or '<!--'", str(path))
    return text


# -- motion -------------------------------------------------------------------------------
def _motion_data(motion: Motion, fps: float) -> tuple[dict[str, Any], list[bytes]]:
    """The page's motion entry (its ``glb`` left empty) and the GLB's pieces."""
    shown = _at_most(motion, fps)
    if not (np.all(np.isfinite(shown.rotations)) and np.all(np.isfinite(shown.root_translation))):
        raise SemgestError("the motion has non-finite rotations or positions; cannot show it")
    return {
        "fps": float(shown.fps),
        "source_fps": float(motion.fps),
        "num_frames": int(shown.num_frames),
        "duration_s": float(max(shown.num_frames - 1, 0) / shown.fps),
        "num_joints": len(motion.skeleton),
        "names": list(motion.skeleton.names),
        "glb": "",
    }, glb_pieces(shown)


def _base64_pieces(pieces: list[bytes]):
    """The base64 text of ``b"".join(pieces)``, piece by piece (cut at multiples of 3
    bytes, where base64 needs no padding)."""
    rest = b""
    for piece in pieces:
        data = rest + piece
        cut = len(data) - len(data) % 3
        yield base64.b64encode(data[:cut]).decode("ascii")
        rest = data[cut:]
    yield base64.b64encode(rest).decode("ascii")


def _at_most(motion: Motion, fps: float) -> Motion:
    """``motion`` at no more than ``fps`` frames per second: every k-th frame when the rates
    divide exactly (60 -> 30), else resampled (slerp)."""
    if motion.fps <= fps:
        return motion
    k = motion.fps / fps
    if round(k) >= 2 and abs(k - round(k)) < 1e-6:
        k = round(k)
        lt = None if motion.local_translations is None else motion.local_translations[::k]
        return Motion(motion.skeleton, motion.fps / k, motion.root_translation[::k],
                      motion.rotations[::k], lt)
    return motion.resample(fps)


def decode_glb(data: dict[str, Any]) -> bytes:
    """The embedded character (GLB bytes) of a page's data block."""
    return base64.b64decode(data["motion"]["glb"])


def _style_data(style: Style) -> dict[str, Any]:
    """The colours the page takes from the style: its background (and fog)."""
    return {"background_bottom": list(style.background_bottom)}


# -- timeline -----------------------------------------------------------------------------
def _read_timeline(timeline: dict[str, Any] | str | Path | None) -> dict[str, Any]:
    if timeline is None:
        return {}
    if isinstance(timeline, (str, Path)):
        try:
            timeline = json.loads(Path(timeline).read_text(encoding="utf-8"))
        except OSError as exc:
            raise SemgestError(f"cannot read the timeline: {exc.strerror or exc}",
                               timeline) from None
        except json.JSONDecodeError as exc:
            raise SemgestError(f"not JSON: {exc.msg}", timeline, f"{exc.lineno}") from None
    if not isinstance(timeline, dict):
        raise SemgestError(f"a timeline must be a JSON object, got {type(timeline).__name__}")
    return timeline


def normalise_timeline(timeline: dict[str, Any]) -> dict[str, Any]:
    """Words, beats and gestures with finite times, sorted; unknown or broken entries dropped."""
    words = []
    for w in _items(timeline.get("words")):
        start = _number(w.get("start"))
        if start is None:
            continue
        end = _number(w.get("end"))
        word = w.get("word", w.get("text", ""))
        words.append({"word": str(word), "start": start,
                      "end": end if end is not None and end >= start else start})
    words.sort(key=lambda w: w["start"])
    beats = []
    for b in timeline.get("beats") or []:
        t = _number(b.get("time") if isinstance(b, dict) else b)
        if t is not None:
            beats.append(t)
    gestures = []
    for g in _items(timeline.get("gestures")):
        merge, start, end = (_number(g.get(k)) for k in ("merge_time", "start", "end"))
        if start is None and end is None and merge is None:
            continue
        if start is None or end is None:
            anchor = merge if merge is not None else (start if start is not None else end)
            start = anchor - 0.75 * DEFAULT_BAR_S if start is None else start
            end = start + DEFAULT_BAR_S if end is None else end
        if end < start:
            start, end = end, start
        entry = {
            "id": str(g.get("id", "")),
            "label": str(g.get("label") or g.get("id") or "gesture"),
            "trigger_word": str(g.get("trigger_word", "")),
            "word_index": _int(g.get("word_index")),
            "merge_time": merge,
            "start": start,
            "end": end,
        }
        for key in ("snapped_to_beat", "hands"):  # shown in the bar's tooltip when present
            if isinstance(g.get(key), (bool, str)):
                entry[key] = g[key]
        gestures.append(entry)
    gestures.sort(key=lambda g: g["start"])
    out: dict[str, Any] = {
        "duration_s": _number(timeline.get("duration_s")),
        "words": words,
        "beats": sorted(beats),
        "gestures": gestures,
    }
    dropped = [{"id": str(d.get("id", "")), "word_index": _int(d.get("word_index")),
                "reason": str(d.get("reason", ""))} for d in _items(timeline.get("dropped"))]
    if dropped:
        out["dropped"] = dropped
    warnings = timeline.get("warnings")
    if isinstance(warnings, list):
        out["warnings"] = [str(w) for w in warnings]
    return out


def _items(value) -> list[dict]:
    return [v for v in value or [] if isinstance(v, dict)] if isinstance(value, list) else []


def _number(value) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return round(v, 4) if math.isfinite(v) else None


def _int(value) -> int | None:
    v = _number(value)
    return None if v is None else int(v)


# -- audio --------------------------------------------------------------------------------
class _AudioJob:
    """The embedded audio, prepared in the background: ``with _AudioJob(...) as job:
    ...; job.result()``. MP3 by ffmpeg when that works, else the source file's bytes."""

    def __init__(self, audio: AudioInput, compress: bool):
        self.audio, self.compress = audio, compress
        self.tmp: tempfile.TemporaryDirectory | None = None
        self.source: Path | None = None
        self.target: Path | None = None
        self.proc: subprocess.Popen | None = None

    def __enter__(self) -> _AudioJob:
        if self.audio is None:
            return self
        self.tmp = tempfile.TemporaryDirectory(prefix="semgest-viewer-")
        folder = Path(self.tmp.name)
        try:
            if isinstance(self.audio, tuple):
                self.source = _write_wav(folder / "speech.wav", *self.audio)
            else:
                self.source = Path(self.audio)
                if not self.source.is_file():
                    raise SemgestError("audio file not found", self.source)
        except BaseException:
            self.__exit__()
            raise
        exe = ffmpeg_binary() if self.compress else None
        if exe is not None:
            self.target = folder / "speech.mp3"
            cmd = [exe, "-nostdin", "-v", "error", "-y", "-i", str(self.source), "-vn",
                   "-ac", "1", "-ar", str(MP3_RATE), "-b:a", MP3_BITRATE,
                   "-compression_level", "7", "-f", "mp3",  # LAME -q 7: fast, fine for speech
                   str(self.target)]
            try:
                self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL,
                                             stdout=subprocess.DEVNULL,
                                             stderr=subprocess.DEVNULL,
                                             preexec_fn=die_with_parent())
            except OSError:
                self.proc = None
        return self

    def result(self) -> dict[str, Any] | None:
        if self.source is None:
            return None
        payload, mime = None, None
        if self.proc is not None:
            try:
                code = self.proc.wait(timeout=FFMPEG_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                code = -1
            self.proc = None
            if code == 0 and self.target.is_file() and self.target.stat().st_size > 0:
                payload, mime = self.target.read_bytes(), "audio/mpeg"
        if payload is None:
            try:
                payload = self.source.read_bytes()
            except OSError as exc:
                raise SemgestError(f"cannot read the audio: {exc.strerror or exc}",
                                   self.source) from None
            mime = AUDIO_MIME.get(self.source.suffix.lower(), "audio/wav")
        return {"mime": mime, "data": base64.b64encode(payload).decode("ascii")}

    def __exit__(self, *exc) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if self.tmp is not None:
            self.tmp.cleanup()
            self.tmp = None


def _write_wav(path: Path, samples: np.ndarray, rate: int) -> Path:
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 2:  # [n, channels] or [channels, n]: mix down
        x = x.mean(axis=1 if x.shape[0] >= x.shape[1] else 0)
    if x.ndim != 1 or not int(rate) > 0:
        raise SemgestError("audio must be mono or stereo samples with a positive sample rate")
    pcm = (np.clip(np.nan_to_num(x), -1.0, 1.0) * 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(int(rate))
        w.writeframes(pcm.tobytes())
    return path


def ffmpeg_binary() -> str | None:
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # not installed, or no binary for this platform
        return shutil.which("ffmpeg")


# -- embedding ----------------------------------------------------------------------------
def _script_json(data: dict[str, Any]) -> str:
    """JSON safe inside a ``<script>`` element: no ``<``, ``>`` or ``&`` left to close it."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _html_escape(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))
