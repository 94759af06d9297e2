"""``viewer.html``: one self-contained page that plays a motion in 3D with its speech audio.

The page (``viewer_template.html``, plain JavaScript on a 2D canvas with its own
perspective projection) needs no network and no other file. Everything it shows is
embedded as one JSON block:

- the figure of :func:`semgest.render.figure.build_figure` (the same capsules, plates and
  colours as the MP4 preview), its points resampled to at most ``fps`` frames per second
  and quantised to ``uint16`` on a uniform grid (``origin + q * step``, cm), little-endian,
  base64. The first ``num_joints`` points are the skeleton's joints in its order (world
  positions by forward kinematics, cm, y up, the character facing +Z), then the End Sites
  (``parents`` says whose), then the figure's virtual points (head axis, chest corners,
  palm heels; parent -1);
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
import shutil
import subprocess
import tempfile
import wave
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.render.figure import build_figure
from semgest.render.output import output_file
from semgest.render.style import DEFAULT_STYLE, Style

DATA_FORMAT = "semgest-viewer/1"
DEFAULT_FPS = 30.0
MIN_STEP_CM = 0.05  # quantisation step: at most 0.25 mm off, unless the clip spans > 32 m
MP3_BITRATE = "48k"  # mono speech: about 360 kB a minute
MP3_RATE = 24000
DEFAULT_BAR_S = 1.0  # a gesture without start/end: a bar this long, merge time at 3/4
FFMPEG_TIMEOUT_S = 120

AUDIO_MIME = {
    ".wav": "audio/wav", ".mp3": "audio/mpeg", ".ogg": "audio/ogg", ".opus": "audio/ogg",
    ".oga": "audio/ogg", ".flac": "audio/flac", ".m4a": "audio/mp4", ".aac": "audio/aac",
    ".webm": "audio/webm",
}
_PLACEHOLDER = re.compile(r"@@(TITLE|DATA)@@")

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
    data = viewer_data(motion, audio=audio, timeline=timeline, title=title, fps=fps,
                       compress_audio=compress_audio, style=style)
    html = render_html(data, title)
    with output_file(path) as tmp:
        tmp.write_text(html, encoding="utf-8", newline="")
    return path


def viewer_data(motion: Motion, *, audio: AudioInput = None,
                timeline: dict[str, Any] | str | Path | None = None, title: str = "semgest",
                fps: float = DEFAULT_FPS, compress_audio: bool = True,
                style: Style = DEFAULT_STYLE) -> dict[str, Any]:
    """The JSON-able dict the page reads (see the module docstring)."""
    if motion.num_frames == 0:
        raise SemgestError("the motion has no frames to show")
    if not (fps > 0 and math.isfinite(fps)):
        raise SemgestError(f"viewer frame rate must be positive, got {fps}")
    timeline_data = normalise_timeline(_read_timeline(timeline))
    with _AudioJob(audio, compress_audio) as job:  # ffmpeg runs while the figure is built
        motion_data = _motion_data(motion, fps, style)
        audio_data = job.result()
    return {
        "format": DATA_FORMAT,
        "title": str(title),
        "motion": motion_data,
        "timeline": timeline_data,
        "audio": audio_data,
        "style": _style_data(style),
    }


def render_html(data: dict[str, Any], title: str) -> str:
    template = resources.files("semgest.render").joinpath("viewer_template.html")
    text = template.read_text(encoding="utf-8")
    values = {"TITLE": _html_escape(str(title)), "DATA": _script_json(data)}
    # One pass: a title or a word that happens to contain a placeholder is not re-expanded.
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], text)


# -- motion -------------------------------------------------------------------------------
def _motion_data(motion: Motion, fps: float, style: Style) -> dict[str, Any]:
    out_fps = min(float(fps), float(motion.fps))
    k = motion.fps / out_fps
    if round(k) >= 2 and abs(k - round(k)) < 1e-6:  # e.g. 60 -> 30: every other frame, exact
        k = round(k)
        lt = None if motion.local_translations is None else motion.local_translations[::k]
        shown = Motion(motion.skeleton, out_fps, motion.root_translation[::k],
                       motion.rotations[::k], lt)
        fig = build_figure(shown, style)
        points = fig.points
    else:
        fig = build_figure(motion, style)
        points = _resample(fig.points, motion.fps, out_fps)
    if not np.all(np.isfinite(points)):
        raise SemgestError("the motion has non-finite joint positions; cannot show it")
    origin = points.min(axis=(0, 1))
    span = float((points.max(axis=(0, 1)) - origin).max())
    step = max(MIN_STEP_CM, span / 65535.0)
    q = np.rint((points - origin) / step).clip(0, 65535).astype("<u2")
    skel = motion.skeleton
    n_joints = len(skel)
    ends = sorted(skel.end_sites)
    parents = list(skel.parents.tolist()) + ends
    parents += [-1] * (points.shape[1] - len(parents))
    names = list(skel.names) + [f"{skel.names[j]}_end" for j in ends]
    body = fig.points[:, fig.body]
    return {
        "fps": out_fps,
        "source_fps": float(motion.fps),
        "num_frames": int(points.shape[0]),
        "duration_s": float(motion.seconds),
        "num_points": int(points.shape[1]),
        "num_joints": n_joints,
        "names": names,
        "parents": [int(p) for p in parents],
        "origin": [round(float(v), 4) for v in origin],
        "step": step,
        "positions": base64.b64encode(q.tobytes()).decode("ascii"),
        "segments": fig.segments.tolist(),
        "radii": np.round(fig.radii, 3).tolist(),
        "colors": np.round(fig.colors).astype(int).tolist(),
        "detail": fig.detail.astype(int).tolist(),
        "sort_bias": np.round(fig.sort_bias, 3).tolist(),
        "plates": [
            {"points": [int(p) for p in plate.points], "color": [int(c) for c in plate.color],
             "margin": round(float(plate.margin), 3), "detail": int(plate.detail),
             "sort_bias": round(float(plate.sort_bias), 3)}
            for plate in fig.plates
        ],
        "height": round(float(fig.height), 3),
        "pelvis": int(fig.pelvis),
        "body": fig.body.astype(int).tolist(),
        "legs": fig.legs.astype(int).tolist(),
        "floor_y": round(float(np.nanmin(body[..., 1])), 3),
    }


def _resample(points: np.ndarray, fps: float, out_fps: float) -> np.ndarray:
    """Positions at ``out_fps`` by linear interpolation between the source frames."""
    n = points.shape[0]
    if abs(out_fps - fps) < 1e-9 or n < 2:
        return points
    last = (n - 1) / fps
    times = np.minimum(np.arange(math.floor(last * out_fps + 1e-6) + 1) / out_fps, last)
    pos = times * fps
    lo = np.minimum(np.floor(pos).astype(np.int64), n - 2)
    frac = (pos - lo)[:, None, None]
    return points[lo] * (1.0 - frac) + points[lo + 1] * frac


def decode_positions(motion_data: dict[str, Any]) -> np.ndarray:
    """The embedded points back as ``[T, P, 3]`` cm (what the page computes)."""
    raw = base64.b64decode(motion_data["positions"])
    q = np.frombuffer(raw, dtype="<u2").astype(np.float64)
    q = q.reshape(motion_data["num_frames"], motion_data["num_points"], 3)
    return np.asarray(motion_data["origin"]) + q * motion_data["step"]


def _style_data(style: Style) -> dict[str, Any]:
    keys = ("background_top", "background_bottom", "grid", "shadow_alpha", "rim_factor",
            "highlight_mix", "depth_brightening", "rim_px", "finger_rim_px", "text")
    return {k: getattr(style, k) for k in keys}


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
                                             stderr=subprocess.DEVNULL)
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
        import imageio_ffmpeg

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
