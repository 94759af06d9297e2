"""A gesture re-planned between two sends (its stroke moved after part of its ramp was
streamed) must not pop at the boundary: the new window is eased into the frames sent."""

from __future__ import annotations

from fakes.live import speech_chunk
from semgest.live import FramesEvent, LiveSession
from semgest.live import engine as live_engine
from semgest.live.bench import seam_excess, streamed_motion
from semgest.live.runner import _retrieve
from semgest.merge.how import Segment
from semgest.synth.options import SynthOptions

SHIFT_STEPS = 4  # how far the re-planned strokes move


class ReplanningSession(LiveSession):
    """Each send finds every stroke ``SHIFT_STEPS`` away from where the one before put it
    (as a merge time moved by a newly heard beat would)."""

    plans = 0

    def _plan(self, final: bool):
        segments, kept, dropped = super()._plan(final)
        shift = SHIFT_STEPS * (self.plans % 2)
        self.plans += 1
        return ([Segment(s.gesture, s.start_step + shift, s.latents) for s in segments],
                kept, dropped)


def replanned_run(models) -> tuple[list[float], int]:
    options = SynthOptions(seed=0)
    session = ReplanningSession(models, options, record_seams=True)
    events = []
    for i, seconds in enumerate((2.5, 3.0, 2.0)):
        audio, words = speech_chunk(seconds, i)
        placements = _retrieve(models, options, " ".join(w.word for w in words))
        events += session.add(audio, 16000, words, placements)
    events += session.finish()
    frames = [e for e in events if isinstance(e, FramesEvent)]
    return seam_excess(streamed_motion(models, frames), session.seams), len(session.seams)


def test_replanned_gesture_seams_do_not_pop(models):
    excess, seams = replanned_run(models)
    assert seams >= 2 and len(excess) == seams
    assert max(excess) <= 1.5, excess


def test_replanned_seams_pop_without_the_crossfade(models, monkeypatch):
    """The measure can fail: with no cross-fade the same re-plan jerks at the boundary."""
    monkeypatch.setattr(live_engine, "CROSSFADE_FRAMES", 0)
    excess, _ = replanned_run(models)
    assert max(excess) > 1.5, excess
