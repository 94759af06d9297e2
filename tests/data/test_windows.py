"""Training windows: exact lengths, full coverage, padding of short clips, word timing."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from fakes.skeleton import random_motion
from semgest.audio.transcript import Word, Words
from semgest.data import Clip, windows
from semgest.data.windows import window_starts
from semgest.errors import SemgestError
from semgest.motion.skeletons import default_skeleton


def _clip(frames: int, fps: float = 60.0, name: str = "c", words=None) -> Clip:
    motion = random_motion(default_skeleton(), frames=frames, fps=fps, seed=frames)
    return Clip(motion, words=words, meta={"name": name, "speaker": "s"})


def test_window_starts_cover_every_frame():
    assert window_starts(100, 30, 30) == [0, 30, 60, 70]
    assert window_starts(90, 30, 30) == [0, 30, 60]
    assert window_starts(100, 30, 50) == [0, 50, 70]
    assert window_starts(20, 30, 10) == [0]
    for n, length, stride in [(101, 7, 3), (64, 64, 5), (1000, 120, 60), (9, 4, 4)]:
        covered = np.zeros(n, dtype=bool)
        for s in window_starts(n, length, stride):
            assert s >= 0 and s + length <= n
            covered[s : s + length] = True
        assert covered.all()
    # A stride longer than the window skips frames between windows, as asked.
    assert window_starts(9, 4, 6) == [0, 5]


def test_windows_are_resampled_and_exactly_long():
    clip = _clip(frames=318)  # 5.3 s at 60 fps
    out = list(windows([clip], seconds=2.0, stride_seconds=1.0, fps=30.0))
    assert [w.start for w in out] == [0.0, 1.0, 2.0, 3.0, pytest.approx(3.3)]
    assert all(w.motion.num_frames == 60 and w.motion.fps == 30.0 for w in out)
    assert all(w.source == "c" and w.padded_frames == 0 and w.seconds == 2.0 for w in out)
    resampled = clip.motion.resample(30.0)
    last = out[-1].motion
    assert np.allclose(last.rotations[-1], resampled.rotations[-1])  # flush with the end
    assert out[0].meta == clip.meta and out[0].meta is not clip.meta


def test_short_clip_is_padded_by_holding_the_last_frame():
    clip = _clip(frames=50, fps=30.0)
    (window,) = windows([clip], seconds=2.0, fps=30.0)
    assert window.motion.num_frames == 60 and window.padded_frames == 10
    assert np.allclose(window.motion.rotations[50:], clip.motion.rotations[-1])
    assert np.allclose(window.motion.root_translation[50:], clip.motion.root_translation[-1])
    assert np.allclose(window.motion.rotations[:50], clip.motion.rotations)


def test_short_clip_can_be_skipped_and_is_reported(caplog):
    clips = [_clip(frames=50, fps=30.0, name="short"), _clip(frames=90, fps=30.0, name="long")]
    with caplog.at_level(logging.WARNING, logger="semgest.data"):
        out = list(windows(clips, seconds=2.0, fps=30.0, short="skip"))
    assert {w.source for w in out} == {"long"}
    assert "1 clips shorter than 2.00 s were skipped: short" in caplog.text


def test_words_are_relative_to_the_window_and_clipped():
    words = Words([Word("a", 0.2, 0.6), Word("b", 1.9, 2.4), Word("c", 3.5, 3.9)])
    clip = _clip(frames=240, fps=60.0, words=words)  # 4 s
    first, second = windows([clip], seconds=2.0, fps=60.0)
    triples = [[(w.word, w.start, w.end) for w in win.words] for win in (first, second)]
    assert triples[0] == [("a", 0.2, 0.6), ("b", 1.9, 2.0)]
    assert triples[1] == [("b", 0.0, pytest.approx(0.4)), ("c", 1.5, pytest.approx(1.9))]


def test_windows_reject_bad_arguments():
    clip = _clip(frames=10)
    with pytest.raises(SemgestError, match="less than one frame"):
        list(windows([clip], seconds=0.001, fps=30.0))
    with pytest.raises(SemgestError, match="'pad' or 'skip'"):
        list(windows([clip], seconds=1.0, short="drop"))
    with pytest.raises(SemgestError, match="fps must be positive"):
        list(windows([clip], seconds=1.0, fps=0.0))
