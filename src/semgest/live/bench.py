"""How live mode keeps up: latency, lead over playback, speed, memory, boundary smoothness.

Playback is taken to start when the first frames are out and to run in real time; the
motion's *lead* is how many seconds of motion were out beyond the playback position, read
just before each new piece arrives (the lowest points). ``min_lead_s > 0``: the character
never waits for motion.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import soundfile as sf

from semgest.audio.transcript import Words
from semgest.audio.tts import iter_speech
from semgest.eval.motion_stats import motion_statistics
from semgest.live.engine import SEAM_FRAMES, FramesEvent, LiveSession, SpeechEvent, warm_up_live
from semgest.live.runner import live_events
from semgest.motion.motion import Motion
from semgest.synth.models import load_models, warm_up
from semgest.synth.options import SynthOptions
from semgest.synth.run import synthesize


def collect(models, text, options, *, tts_engine: str = "auto") -> dict[str, Any]:
    """Run live synthesis of ``text``, recording when every event came out."""
    began = time.perf_counter()
    speech, frames, times, session = [], [], [], None
    for event in live_events(models, text, options, tts_engine=tts_engine, record_seams=True):
        now = time.perf_counter() - began
        if isinstance(event, SpeechEvent):
            speech.append(event)
        elif isinstance(event, FramesEvent):
            frames.append(event)
            times.append(now)
        elif isinstance(event, LiveSession):
            session = event
    return {"speech": speech, "frames": frames, "times": times, "session": session,
            "wall_s": time.perf_counter() - began}


def lead_seconds(frames: list[FramesEvent], times: list[float]) -> float:
    """The least motion ahead of playback (which starts with the first frames)."""
    if not frames:
        return 0.0
    start, out, lowest = times[0], frames[0].end_s, float("inf")
    for event, t in zip(frames[1:], times[1:], strict=True):
        lowest = min(lowest, out - (t - start))
        out = event.end_s
    return lowest if lowest != float("inf") else out


def streamed_motion(models, frames: list[FramesEvent]) -> Motion:
    skeleton = models.tokenizer.skeleton
    root = np.concatenate([f.root for f in frames])
    rotations = np.concatenate([f.rotations for f in frames])
    return Motion(skeleton, frames[0].fps, root, rotations)


def jerk(motion: Motion) -> np.ndarray:
    """Mean joint jerk per frame (cm/s^3): third difference of world positions."""
    pos = motion.positions()
    third = np.diff(pos, n=3, axis=0) * motion.fps ** 3
    return np.linalg.norm(third, axis=-1).mean(axis=-1)


def boundary_jerk(motion: Motion, frames: list[FramesEvent], around: int = 2) -> dict:
    """Jerk within ``around`` frames of each chunk boundary against the median jerk."""
    j = jerk(motion)
    at = []
    for f in frames[1:]:
        # jerk[i] spans frames i..i+3: those touching the seam start 3 before it
        at += list(range(max(0, f.start_frame - 3 - around),
                         min(len(j), f.start_frame + around)))
    median = float(np.median(j))
    near = j[sorted(set(at))] if at else np.zeros(1)
    return {"median_jerk": median, "boundary_jerk_mean": float(near.mean()),
            "boundary_jerk_max_ratio": float(near.max() / median),
            "boundary_jerk_ratio": float(near.mean() / median), "boundaries": len(frames) - 1}


def seam_excess(motion: Motion, seams, around: int = 2) -> list[float]:
    """Per boundary: the streamed motion's jerk over the frames touching the seam against
    the jerk of the same frames as the window before it decoded them (no seam there). The
    median jerk is a poor yardstick for one boundary: half of all 7-frame spans of batch
    output, which has no boundaries, peak above 1.5x the median."""
    ratios = []
    for seam in seams:
        a = seam.frame - SEAM_FRAMES
        if a < 0 or seam.frame + SEAM_FRAMES > motion.num_frames \
                or len(seam.root) != 2 * SEAM_FRAMES:
            continue
        span = slice(a, a + len(seam.root))
        streamed = Motion(motion.skeleton, motion.fps, motion.root_translation[span],
                          motion.rotations[span])
        seamless = Motion(motion.skeleton, motion.fps, seam.root, seam.rotations)
        touching = slice(SEAM_FRAMES - 3 - around, SEAM_FRAMES + around)
        ratios.append(float(jerk(streamed)[touching].mean() / jerk(seamless)[touching].mean()))
    return ratios


def peak_memory_gb() -> float:
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / (1 << 30) if sys.platform == "darwin" else rss / (1 << 20)


def bench(text: str, models=None, options=None, *, compare: bool = True,
          tts_engine: str = "auto") -> dict[str, Any]:
    """``semgest live --bench``: first-frame latency, least lead over playback, real-time
    factor, peak memory, boundary jerk; with ``compare``, motion statistics of the stream
    against batch synthesis of the same speech."""

    loading = time.perf_counter()
    options = options or SynthOptions()
    if models is None:
        models = load_models()
        warm_up(models, options, retrieval=options.semantic)
        warm_tts(tts_engine)
    loading = time.perf_counter() - loading
    run = collect(models, text, options, tts_engine=tts_engine)
    frames = run["frames"]
    if not frames:
        return {"error": "no frames"}
    duration = frames[-1].end_s
    motion = streamed_motion(models, frames)
    session = run["session"]
    out = {"speech_s": round(duration, 3), "sentences": len(run["speech"]),
           "first_frame_latency_s": round(run["times"][0], 3),
           "min_lead_s": round(lead_seconds(frames, run["times"]), 3),
           "real_time_factor": round(run["wall_s"] / duration, 4),
           "wall_s": round(run["wall_s"], 3), "loading_s": round(loading, 3),
           "chunks": len(frames),
           "gestures": len(session.state.gestures) if session else 0,
           "dropped": [d.as_json() for d in session.state.dropped] if session else [],
           **{k: round(v, 4) if isinstance(v, float) else v
              for k, v in boundary_jerk(motion, frames).items()}}
    excess = seam_excess(motion, session.seams or []) if session else []
    if excess:
        out["seam_excess_max"] = round(max(excess), 4)
        out["seam_excess_mean"] = round(float(np.mean(excess)), 4)
    if compare:
        out["statistics"] = compare_with_batch(models, run["speech"], motion, options)
    out["peak_memory_gb"] = round(peak_memory_gb(), 3)
    return out


def warm_tts(engine: str) -> None:
    """Load the voice and run the first analysis now: they count as loading."""
    for _ in iter_speech("Hello there.", engine):
        pass
    warm_up_live()


def compare_with_batch(models, speech: list[SpeechEvent], motion: Motion, options) -> dict:
    """Wrist speed and pose variety of the streamed motion and of batch synthesis."""
    with tempfile.TemporaryDirectory() as folder:
        wav = Path(folder) / "speech.wav"
        sf.write(wav, np.concatenate([s.audio for s in speech]), speech[0].sample_rate)
        words = Words([w for s in speech for w in s.words])
        began = time.perf_counter()
        batch = synthesize(wav, words=words, models=models, options=options)
        batch_s = time.perf_counter() - began
    live, ref = motion_statistics(motion), motion_statistics(batch.motion)
    keys = ("wrist_speed", "pose_variety", "still_frames", "head_speed")
    return {"batch_s": round(batch_s, 3), "batch_gestures": len(batch.gestures),
            **{k: {"live": round(live[k], 3), "batch": round(ref[k], 3),
                   "relative_difference": round(abs(live[k] - ref[k]) / max(abs(ref[k]), 1e-9),
                                                4)} for k in keys}}
