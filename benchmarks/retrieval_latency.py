"""Latency of one 150-word transcript: constrained decoding vs plain ``generate``, same
model, same prompt and prefix cache, same run. ``python benchmarks/retrieval_latency.py
[MODE [MODEL_DIR]]`` (default: finetuned runs/retriever-default)."""

import json
import sys
import time

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.retriever import LocalRetriever, resolve_library


def transcript_of(words: int, lib) -> str:
    """The first test sentences, joined until ``words`` words."""
    out = []
    for example in examples_for(lib, "test"):
        out += example.words
        if len(out) >= words:
            break
    return " ".join(out[:words])


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    mode = args[0] if args else "finetuned"
    model_dir = args[1] if len(args) > 1 else "runs/retriever-default"
    lib = resolve_library(None)
    started = time.perf_counter()
    retriever = LocalRetriever(lib, mode, model_dir if mode == "finetuned" else None)
    setup = time.perf_counter() - started
    if "--calibrate" in sys.argv:
        retriever.calibrate(examples_for(lib, "dev"))
    text = transcript_of(150, lib)
    retriever.retrieve(text)  # warm up
    runs = [retriever.retrieve(text) for _ in range(3)]
    free = retriever.retrieve_free(text)
    report = {"mode": mode, "words": len(text.split()), "setup_s": setup,
              "bias": retriever.decoder.bias,
              "constrained_s": [round(r.seconds, 3) for r in runs],
              "constrained_gestures": len(runs[0].placements),
              "free_generate_s": round(free.seconds, 3), "free_tags": free.tags,
              "free_exact": free.exact, "free_repairs": free.repairs,
              "constrained_answer": runs[0].answer, "free_answer": free.answer}
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
