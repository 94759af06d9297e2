"""``semgest live``: text (``--text`` or lines on stdin) in, JSON lines or BVH lines out; or,
with ``--bench``, the measurements as text."""

from __future__ import annotations

import json
import sys
import warnings
from collections.abc import Iterable
from typing import TextIO

from semgest.commands.synth import progress_printer
from semgest.errors import SemgestError
from semgest.live.bench import bench as run_bench
from semgest.live.bench import warm_tts
from semgest.live.output import stream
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
    options = SynthOptions(seed=seed, semantic=semantic)
    progress_printer(progress)("loading the models")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        models = load_models(model_dir)
        warm_up(models, options, retrieval=semantic)
    if not bench:
        stream(models, source, options, fmt=fmt, audio=audio, out=out or sys.stdout)
        return None
    warm_tts("auto")
    result = run_bench(text if text is not None else " ".join(source), models, options)
    return json.dumps(result) if as_json else "\n".join(f"{k}: {v}" for k, v in result.items())
