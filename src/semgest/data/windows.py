"""Fixed-length training windows cut from clips, without silently dropping any frame.

Windows start every ``stride_seconds``; where the last one would leave frames at the end
uncovered, one more window is aligned to the clip's end (it overlaps its neighbour more
than the stride). Only a stride longer than the window leaves frames out, between
windows, as asked. A clip shorter than one window is, by default, padded to full length by
holding its last frame, and the window says how many frames are padding; with
``short="skip"`` such clips are skipped and reported in the log.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semgest.audio.transcript import Word, Words
from semgest.data.clip import Clip
from semgest.errors import SemgestError
from semgest.motion.motion import Motion

log = logging.getLogger("semgest.data")


@dataclass
class Window:
    """``motion`` has exactly ``round(seconds * fps)`` frames; ``start`` is in seconds from
    the start of clip ``source``; ``words`` are those overlapping the window, with times
    relative to ``start`` and clipped to it; the last ``padded_frames`` frames repeat the
    clip's final frame."""

    motion: Motion
    source: str
    start: float
    seconds: float
    audio: Path | None = None
    words: Words | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    padded_frames: int = 0


def windows(
    clips: Iterable[Clip],
    seconds: float,
    stride_seconds: float | None = None,
    fps: float = 30.0,
    short: str = "pad",
) -> Iterator[Window]:
    """Windows of ``seconds`` every ``stride_seconds`` (default: no overlap), at ``fps``."""
    stride_seconds = seconds if stride_seconds is None else stride_seconds
    length, stride = _frames(seconds, fps, "seconds"), _frames(stride_seconds, fps, "stride")
    if short not in ("pad", "skip"):
        raise SemgestError(f"short must be 'pad' or 'skip', got {short!r}")
    skipped = []
    for clip in clips:
        motion = clip.motion.resample(fps)
        if motion.num_frames < length and short == "skip":
            skipped.append(clip.name)
            continue
        for start in window_starts(motion.num_frames, length, stride):
            yield _window(clip, motion, start, length, fps)
    if skipped:
        log.warning("%d clips shorter than %.2f s were skipped: %s", len(skipped), seconds,
                    ", ".join(skipped[:5]))  # fmt: skip


def window_starts(num_frames: int, length: int, stride: int) -> list[int]:
    """First frames of the windows: every ``stride``, plus one flush with the end if needed."""
    if num_frames <= length:
        return [0]
    starts = list(range(0, num_frames - length + 1, stride))
    if starts[-1] + length < num_frames:
        starts.append(num_frames - length)
    return starts


def _frames(seconds: float, fps: float, what: str) -> int:
    if not fps > 0:
        raise SemgestError(f"fps must be positive, got {fps}")
    frames = round(seconds * fps)
    if frames < 1:
        raise SemgestError(f"{what} = {seconds} s is less than one frame at {fps:g} fps")
    return frames


def _window(clip: Clip, motion: Motion, start: int, length: int, fps: float) -> Window:
    part = motion.slice(start, start + length)
    padding = length - part.num_frames
    if padding:
        part = _hold_last_frame(part, padding)
    t0, seconds = start / fps, length / fps
    return Window(
        motion=part,
        source=clip.name,
        start=t0,
        seconds=seconds,
        audio=clip.audio,
        words=None if clip.words is None else _words_in(clip.words, t0, seconds),
        meta=dict(clip.meta),
        padded_frames=padding,
    )


def _hold_last_frame(motion: Motion, extra: int) -> Motion:
    def hold(a: np.ndarray) -> np.ndarray:
        return np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])

    lt = None if motion.local_translations is None else hold(motion.local_translations)
    return Motion(
        motion.skeleton, motion.fps, hold(motion.root_translation), hold(motion.rotations), lt
    )


def _words_in(words: Words, t0: float, seconds: float) -> Words:
    t1 = t0 + seconds
    inside = [w for w in words if w.has_time and w.end > t0 and w.start < t1]
    return Words([Word(w.word, max(w.start, t0) - t0, min(w.end, t1) - t0) for w in inside])
