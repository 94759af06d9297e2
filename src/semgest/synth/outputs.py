"""The result folder of a synthesis (``motion.bvh``, ``motion.glb``, ``timeline.json``,
``tokens.json``, the speech, ``preview.mp4``, ``viewer.html``), written atomically: it is
built beside the target and renamed into place, so a failure never leaves a half-written
folder."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

from semgest.io_utils import staged_folder, write_text_atomic
from semgest.motion.bvh import save_bvh
from semgest.motion.gltf import save_glb
from semgest.render import render_video
from semgest.render.viewer import write_viewer
from semgest.synth.run import SynthResult


def captions(result: SynthResult) -> list[tuple[float, float, str]]:
    """Each placed gesture's label while it plays, with its trigger word."""
    return [(g.start, g.end, f"{g.label}  \u00b7 \u201c{g.trigger_word}\u201d")
            for g in result.gestures]


def write_outputs(result: SynthResult, out_dir: str | Path, *, video: bool = True,
                  viewer: bool = True, progress: bool = True,
                  extra: dict[str, Any] | None = None) -> dict[str, float]:
    """Write the result folder (``extra`` keys go into the timeline); returns the seconds
    each output took."""
    out_dir = Path(out_dir)
    timings: dict[str, float] = {}

    def timed(name: str, write, *args) -> None:
        t0 = time.perf_counter()
        write(*args)
        timings[name] = time.perf_counter() - t0

    with staged_folder(out_dir) as tmp:
        speech = tmp / f"speech{result.audio.suffix.lower() or '.wav'}"
        shutil.copyfile(result.audio, speech)
        timed("bvh", save_bvh, result.motion, tmp / "motion.bvh")
        timed("glb", save_glb, result.motion, tmp / "motion.glb")
        write_text_atomic(tmp / "tokens.json", json.dumps(
            {"rhythmic": result.tokens.to_dict(), "options": result.options.as_json()}) + "\n")
        timeline = {**result.timeline(), **(extra or {}), "speech_file": speech.name}
        if video:
            timed("video", _write_preview, result, speech, tmp / "preview.mp4", progress)
        if viewer:
            timed("viewer", _write_viewer, result, speech, timeline, tmp / "viewer.html")
        timeline["timings_s"].update({k: round(v, 4) for k, v in timings.items()})
        write_text_atomic(tmp / "timeline.json", json.dumps(timeline, indent=1) + "\n")
    return timings


def _write_preview(result: SynthResult, speech: Path, path: Path, progress: bool) -> None:
    render_video(result.motion, path, audio=speech, captions=captions(result),
                 progress=progress, view="full", title="semgest")


def _write_viewer(result: SynthResult, speech: Path, timeline: dict, path: Path) -> None:
    write_viewer(path, result.motion, audio=speech, timeline=timeline,
                 title=f"semgest \u00b7 {result.audio.name}")
