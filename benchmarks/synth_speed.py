"""Stage timings of ``semgest synth`` on 60 s of speech, model loading apart, peak memory.

    python benchmarks/synth_speed.py [--model DIR] [--seconds 60] [--repeats 2] [--video]

The speech is our TTS reading sentences of the corpus's test split (never trained on)
until it lasts ``--seconds``, with its exact word timings, so forced alignment is not
timed (``semgest align`` has its own benchmark). Each repeat runs the whole pipeline; the
median of every stage is printed, then (``--json``) one JSON object. Stages: features
(audio features + beats), retrieval, generation, merge, decode, and the outputs (BVH,
viewer; the MP4 with ``--video``). Peak memory is the process's maximum resident set.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path


def speech(seconds: float, folder: Path) -> tuple[Path, Path]:
    from semgest.audio.tts import tts_to_files
    from semgest.retrieval.corpus import load_corpus

    sentences = [e.text for e in load_corpus() if e.split == "test"]
    text, words_per_second = "", 2.6
    for s in sentences:
        if len(text.split()) > seconds * words_per_second:
            break
        text = f"{text} {s}".strip()
    return tts_to_files(text, folder / "speech.wav")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--video", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    from semgest.pipeline import SynthOptions, load_models, synthesize, write_outputs

    folder = Path(tempfile.mkdtemp(prefix="synth-speed-"))
    wav, words = speech(args.seconds, folder)
    t0 = time.perf_counter()
    models = load_models(args.model)
    models.retriever(SynthOptions())  # the LLM and its adapter: loading, not synthesis
    loading = time.perf_counter() - t0
    runs = []
    for k in range(args.repeats + 1):  # the first run warms caches (token library, LLM)
        t0 = time.perf_counter()
        result = synthesize(wav, transcript=words, models=models)
        synth_s = time.perf_counter() - t0
        outputs = write_outputs(result, folder / f"out{k}", video=args.video, progress=False)
        runs.append({**result.timings_s, "synthesis_total": synth_s, **outputs})
    timed = runs[1:] or runs
    median = {key: statistics.median(r[key] for r in timed) for key in timed[0]}
    report = {
        "speech_seconds": round(result.duration_s, 2),
        "words": len(result.words),
        "gestures": len(result.gestures),
        "model_loading_s": round(loading, 3),
        "first_run_s": round(runs[0]["synthesis_total"], 3),
        "median_s": {k: round(v, 3) for k, v in median.items()},
        "peak_memory_gb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 3),
        "threads": os.environ.get("SEMGEST_THREADS", "1"),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    print(f"{report['speech_seconds']} s of speech, {report['words']} words, "
          f"{report['gestures']} gestures; model loading {loading:.2f} s; "
          f"peak memory {report['peak_memory_gb']} GB")
    for key, value in median.items():
        print(f"  {key:16s} {value:7.3f} s")
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
