"""``semgest live --bench`` on a long text: latency, lead over playback, speed, memory.

    python benchmarks/live_bench.py [--seconds 120] [--json] [--no-compare]

The text is sentences of the retrieval corpus's test split (never trained on) until it
would last ``--seconds`` when our TTS speaks it. Prints what :func:`semgest.live.bench`
measures: first-frame latency (first sentence in -> first frames out), the least lead of
the motion over playback, the real-time factor, peak memory (the process's maximum
resident set, models included), jerk at chunk boundaries against the median, and (unless
``--no-compare``) motion statistics of the stream against batch synthesis of the same
speech.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

WORDS_PER_SECOND = 2.95  # the voice's rate on these sentences


def long_text(seconds: float) -> str:
    from semgest.retrieval.corpus import load_corpus

    text = ""
    for s in (e.text for e in load_corpus() if e.split == "test"):
        if len(text.split()) > seconds * WORDS_PER_SECOND:
            break
        text = f"{text} {s}".strip()
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-compare", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    from semgest.live.bench import bench, warm_tts
    from semgest.synth.models import load_models, warm_up
    from semgest.synth.options import SynthOptions

    began = time.perf_counter()
    options = SynthOptions(seed=args.seed)
    models = load_models()
    warm_up(models, options)
    warm_tts("auto")
    loading = time.perf_counter() - began
    result = {"loading_s": round(loading, 3),
              **bench(long_text(args.seconds), models, options, compare=not args.no_compare)}
    result["loading_s"] = round(loading, 3)
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
