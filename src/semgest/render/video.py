"""MP4 previews: frames rendered here, piped raw into ffmpeg (H.264, yuv420p), audio muxed.

The ffmpeg binary is the one shipped by ``imageio-ffmpeg``, so nothing else is needed.
The file is written to a temporary name and renamed at the end: an error or Ctrl-C leaves
no half-written video behind. On Linux ffmpeg is told to die with its parent
(``PR_SET_PDEATHSIG``), so a killed semgest leaves no encoder running.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import math
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import imageio_ffmpeg
import soundfile
from tqdm import tqdm

from semgest.errors import SemgestError
from semgest.motion.motion import Motion
from semgest.render.frames import FrameRenderer, check_size
from semgest.render.output import output_file
from semgest.render.overlay import Caption

MAX_DEFAULT_FPS = 30.0
CRF = 20  # visually clean for flat-shaded graphics at a small size
PRESET = "superfast"  # x264 then costs about half as much CPU per frame as the renderer


def render_video(
    motion: Motion,
    path: str | Path,
    *,
    audio: str | Path | None = None,
    compare: Motion | None = None,
    captions: Sequence[Caption] | None = None,
    fps: float | None = None,
    size: tuple[int, int] = (640, 640),
    progress: bool = True,
    view: str = "upper",
    title: str | None = None,
    labels: Sequence[str] | None = None,
) -> Path:
    """Write an MP4 of ``motion`` (beside ``compare`` if given) with ``audio`` (wav) muxed.

    ``fps`` defaults to the motion's rate capped at 30 (resampled). With audio, the video
    is trimmed to the shorter of the two. ``size`` is per panel and rounded down to even
    numbers (H.264 in yuv420p needs them). Returns the path written.
    """
    audio_seconds = _audio_seconds(audio) if audio is not None else None
    width, height = check_size(size)
    size = (width - width % 2, height - height % 2)
    motion = _at_rate(motion, fps)
    renderer = FrameRenderer(motion, compare=compare, captions=captions, size=size, view=view,
                             title=title, labels=labels)
    n_frames = _frame_count(motion, audio_seconds)
    with output_file(path) as tmp:
        _encode(renderer, n_frames, tmp, audio, progress, Path(path))
    return Path(path)


def _at_rate(motion: Motion, fps: float | None) -> Motion:
    target = min(motion.fps, MAX_DEFAULT_FPS) if fps is None else float(fps)
    if not (math.isfinite(target) and target > 0):
        raise SemgestError(f"video frame rate must be positive, got {fps}")
    return motion if abs(target - motion.fps) < 1e-9 else motion.resample(target)


def _audio_seconds(audio: str | Path) -> float:
    path = Path(audio)
    if not path.is_file():
        raise SemgestError("audio file not found", path)
    try:
        info = soundfile.info(str(path))
    except (RuntimeError, soundfile.LibsndfileError) as exc:
        raise SemgestError(f"not a readable audio file ({exc})", path) from None
    if info.frames <= 0 or info.samplerate <= 0:
        raise SemgestError("the audio file holds no samples", path)
    return info.frames / info.samplerate


def _frame_count(motion: Motion, audio_seconds: float | None) -> int:
    """All frames, or as many as the audio lasts when it is the shorter of the two."""
    if audio_seconds is None:
        return motion.num_frames
    return max(1, min(motion.num_frames, math.floor(audio_seconds * motion.fps + 1e-6)))


def ffmpeg_command(size: tuple[int, int], fps: float, seconds: float, out: Path,
                   audio: str | Path | None) -> list[str]:
    """Raw RGB frames on stdin -> H.264 yuv420p MP4, audio cut to the video's length."""
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-nostdin",
           "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{size[0]}x{size[1]}",
           "-framerate", f"{fps:.6g}", "-i", "pipe:0"]
    if audio is not None:
        cmd += ["-i", str(audio), "-map", "0:v:0", "-map", "1:a:0", "-c:a", "aac", "-b:a", "160k"]
    cmd += ["-c:v", "libx264", "-preset", PRESET, "-crf", str(CRF), "-pix_fmt", "yuv420p",
            "-t", f"{seconds:.6f}", "-movflags", "+faststart", "-f", "mp4", str(out)]
    return cmd


def _encode(renderer: FrameRenderer, n_frames: int, out: Path, audio, progress: bool,
            final: Path) -> None:
    """Pipe ``n_frames`` into ffmpeg writing ``out``; on any failure (or Ctrl-C) stop it.

    Errors name ``final``, the path the user asked for, not the temporary ``out``.
    """
    seconds = n_frames / renderer.fps
    cmd = ffmpeg_command(renderer.image_size, renderer.fps, seconds, out, audio)
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=log, preexec_fn=die_with_parent())
        try:
            with contextlib.suppress(BrokenPipeError):  # ffmpeg quit early: its log says why
                _feed(proc, renderer, n_frames, progress)
                proc.stdin.close()
            code = proc.wait()
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        if code != 0:
            log.seek(0)
            tail = log.read().decode("utf-8", "replace").strip().splitlines()[-3:]
            raise SemgestError(f"ffmpeg failed (exit {code}): {' | '.join(tail)}", final)


def _feed(proc: subprocess.Popen, renderer: FrameRenderer, n_frames: int,
          progress: bool) -> None:
    for frame in tqdm(range(n_frames), desc="rendering", unit="frame", disable=not progress,
                      leave=False):
        proc.stdin.write(renderer.render(frame).tobytes())


_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def die_with_parent():
    """A ``preexec_fn`` for :class:`subprocess.Popen` that has the child killed when this
    process dies (Linux's ``PR_SET_PDEATHSIG``), or None where that is not available.

    libc is loaded here, before the fork: the child only makes the one system call."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        prctl = libc.prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()

    def in_child() -> None:
        prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:  # the parent died before the call: nobody would reap us
            os._exit(1)

    return in_child
