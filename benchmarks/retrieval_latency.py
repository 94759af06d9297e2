"""Retrieval latency of ~150 words (60 s of speech), old vs new side by side in one run:
``python benchmarks/retrieval_latency.py NEW_DIR [OLD_DIR] [--free] [--rounds N]``.

- ``sequential``: the token-by-token constrained decoder (OLD_DIR, paper format), one
  ``retrieve`` per sentence, at the density bias calibrated for it on dev;
- ``boundary/old adapter``: the boundary decoder on the same model (the decoder alone);
- ``boundary``: the boundary decoder on NEW_DIR, one ``retrieve`` per sentence (what the
  pipeline does), then ``retrieve_many`` over all sentences (batched), then the 150 words as
  one text; ``--free``: plain greedy ``generate`` of the 150 words (OLD_DIR's model).
Rounds alternate between the configurations, so CPU contention hits them alike. One thread
(``SEMGEST_THREADS=N`` gives the retrievers N)."""

import json
import statistics
import sys
import time

import torch

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.retriever import LocalRetriever, resolve_library
from semgest.threads import set_threads


def sentences_of(words: int, lib) -> list[str]:
    """The first test sentences, until ``words`` words."""
    out, count = [], 0
    for example in examples_for(lib, "test"):
        out.append(example.text)
        count += len(example.words)
        if count >= words:
            break
    return out


def timed(fn):
    began = time.perf_counter()
    result = fn()
    return time.perf_counter() - began, result


def main():
    set_threads()
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    new_dir = args[0] if args else "runs/retriever-v2"
    old_dir = args[1] if len(args) > 1 else "runs/retriever-default"
    rounds = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else 1
    lib = resolve_library(None)
    texts = sentences_of(150, lib)
    words = sum(len(t.split()) for t in texts)
    setup = {}
    setup["new"], new = timed(lambda: LocalRetriever(lib, "finetuned", new_dir))
    # the old adapter at the bias fitted for it on dev before (runs/eval-ft-cal.log); the
    # boundary margins are the same quantity as the sequential decoder's
    old_bias = float(sys.argv[sys.argv.index("--old-bias") + 1]) if "--old-bias" in sys.argv \
        else 1.083
    old = LocalRetriever(lib, "finetuned", old_dir, decoder="sequential", density=old_bias)
    old_fast = LocalRetriever(lib, "finetuned", old_dir, density=old_bias)
    configs = {
        "sequential (old adapter), per sentence": lambda: [old.retrieve(t) for t in texts],
        "boundary (old adapter), per sentence": lambda: [old_fast.retrieve(t) for t in texts],
        "boundary (new adapter), per sentence": lambda: [new.retrieve(t) for t in texts],
        "boundary (new adapter), retrieve_many": lambda: new.retrieve_many(texts),
        "boundary (new adapter), one 150-word text": lambda: [new.retrieve(" ".join(texts))],
    }
    for r in (old, old_fast, new):
        r.retrieve(texts[0])  # warm up
    seconds = {name: [] for name in configs}
    gestures = {}
    for _ in range(rounds):
        for name, fn in configs.items():
            took, out = timed(fn)
            seconds[name].append(round(took, 3))
            gestures[name] = sum(len(r.placements) for r in out)
    report = {"words": words, "sentences": len(texts), "setup_new_s": round(setup["new"], 2),
              "threads": torch.get_num_threads(),
              "results": {name: {"seconds": s, "median_s": statistics.median(s),
                                 "s_per_100_words": round(100 * statistics.median(s) / words, 3),
                                 "gestures": gestures[name]} for name, s in seconds.items()},
              "new_answer": " ".join(r.answer for r in new.retrieve_many(texts))}
    if "--free" in sys.argv:
        free = old.retrieve_free(" ".join(texts))
        report["free_generate_s"] = round(free.seconds, 3)
        report["free_tags"], report["free_repairs"] = free.tags, free.repairs
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
