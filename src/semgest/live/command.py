"""``semgest live``: text (``--text`` or lines on stdin) in, JSON lines or BVH lines out."""

from __future__ import annotations

import json
import sys
import warnings
from collections.abc import Iterable
from typing import TextIO

from semgest.errors import SemgestError
from semgest.live.engine import FramesEvent, LiveSession
from semgest.live.output import bvh_header, bvh_lines, header, jsonl_lines
from semgest.live.runner import live_events
from semgest.synth.models import load_models, warm_up
from semgest.synth.options import SynthOptions

FORMATS = ("jsonl", "bvh")


def live_command(text: str | None = None, lines: Iterable[str] | None = None, *,
                 fmt: str = "jsonl", bench: bool = False, as_json: bool = False,
                 model_dir=None, seed: int = 0, audio: bool = False, semantic: bool = True,
                 out: TextIO | None = None, progress: bool = True) -> str | None:
    """Stream motion for ``text`` (or ``lines``, e.g. ``sys.stdin``) to ``out``; with
    ``bench``, return the measurements (one JSON object with ``as_json``) instead."""

    if fmt not in FORMATS:
        raise SemgestError(f"unknown live format {fmt!r} ({', '.join(FORMATS)})")
    if text is not None and not text.strip():
        raise SemgestError("the --text is empty")
    source = text if text is not None else (lines if lines is not None else sys.stdin)
    out = out or sys.stdout
    options = SynthOptions(seed=seed, semantic=semantic)
    if progress:
        print("semgest: loading the models", file=sys.stderr, flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        models = load_models(model_dir)
        warm_up(models, options, retrieval=semantic)
    if bench:
        from semgest.live.bench import _warm_tts
        from semgest.live.bench import bench as run_bench

        _warm_tts("auto")
        if text is None:
            text = " ".join(source)
        result = run_bench(text, models, options)
        return json.dumps(result) if as_json else "\n".join(f"{k}: {v}"
                                                             for k, v in result.items())
    stream(models, source, options, fmt=fmt, audio=audio, out=out)
    return None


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
