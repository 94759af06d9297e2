"""``semgest synth`` and ``semgest demo``: synthesise, write the folder, say what is where."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from semgest.audio.io import audio_info
from semgest.errors import SemgestError
from semgest.synth.models import SAMPLE_SPEECH, load_models, warm_up
from semgest.synth.options import SynthOptions
from semgest.synth.outputs import write_outputs
from semgest.synth.run import SynthResult, synthesize
from semgest.synth.words import given_words


def synth_command(audio: str | Path, out_dir: str | Path | None = None, *,
                  transcript=None, text: str | None = None, model_dir=None, library=None,
                  options: SynthOptions | None = None, video: bool = True, viewer: bool = True,
                  as_json: bool = False, progress: bool = True) -> str:
    """``semgest synth``: the text to print (one JSON object with ``as_json``)."""
    t0 = time.perf_counter()
    # A missing or unreadable file, or a transcript that cannot be this speech's, fails
    # before any model loads.
    duration = audio_info(audio).duration
    given = transcript is not None or text is not None
    words = given_words(transcript, text, None, duration) if given else None
    say = progress_printer(progress)
    say("loading the models")
    models = load_models(model_dir, library)
    options = options or SynthOptions()
    warm_up(models, options, retrieval=options.semantic and (given or options.asr))
    loading = time.perf_counter() - t0
    say(f"loaded in {loading:.1f} s; synthesising {Path(audio).name}")
    result = synthesize(audio, words=words, models=models, options=options)
    say(f"synthesised in {result.timings_s['total']:.1f} s; writing the result")
    out_dir = Path(out_dir) if out_dir is not None else Path(f"synth-{Path(audio).stem}")
    outputs = write_outputs(result, out_dir, video=video, viewer=viewer, progress=progress)
    timings = {"model_loading": loading, **result.timings_s, **outputs}
    if as_json:
        return json.dumps({"out_dir": str(out_dir),
                           "gestures": [g.as_json() for g in result.gestures],
                           "dropped": [d.as_json() for d in result.dropped],
                           "warnings": result.warnings,
                           "timings_s": {k: round(v, 4) for k, v in timings.items()}})
    return summary(result, out_dir, timings)


def demo_command(out_dir: str | Path = "semgest-demo", *, video: bool = True,
                 viewer: bool = True, progress: bool = True, seed: int = 0) -> str:
    """``semgest demo``: the packaged models on the packaged sample speech."""
    words = SAMPLE_SPEECH.with_suffix(".words.json")
    if not SAMPLE_SPEECH.is_file() or not words.is_file():
        raise SemgestError("the sample speech is missing from this install", SAMPLE_SPEECH)
    return synth_command(SAMPLE_SPEECH, out_dir, transcript=words,
                         options=SynthOptions(seed=seed), video=video, viewer=viewer,
                         progress=progress)


def progress_printer(enabled: bool):
    """Prints a line of progress on stderr (stdout is for the result), or nothing."""
    def say(message: str) -> None:
        if enabled:
            print(f"semgest: {message}", file=sys.stderr, flush=True)
    return say


def summary(result: SynthResult, out_dir: Path, timings: dict[str, float]) -> str:
    """What was placed, dropped and written, and how long each stage took."""
    lines = [f"{result.duration_s:.1f} s of speech, {len(result.words)} words, "
             f"{len(result.beats)} beats, {len(result.gestures)} semantic gestures:"]
    for g in result.gestures:
        beat = "on a beat" if g.snapped_to_beat else "at the word's midpoint"
        lines.append(f"  {g.merge_time:6.2f} s  {g.label} ({g.gesture_id}) on word "
                     f"{g.word_index} \u201c{g.trigger_word}\u201d, {beat}")
    lines += [f"  dropped {d.gesture_id} at word {d.word_index}: {d.reason}"
              for d in result.dropped]
    lines += [f"  warning: {w}" for w in result.warnings]
    shown = ", ".join(f"{k} {v:.2f}" for k, v in timings.items())
    lines.append(f"seconds: {shown}")
    files = sorted(p.name for p in out_dir.iterdir())
    lines.append(f"wrote {out_dir}/: {', '.join(files)}")
    if (out_dir / "viewer.html").is_file():
        lines.append(f"open {out_dir / 'viewer.html'} in a browser to play it in 3D")
    return "\n".join(lines)
