"""The retrieval table on a split: ``python benchmarks/retrieval_eval.py OUT.json MODE...``
where MODE is zero, few, finetuned=DIR, embedding; ``--library seg`` for imported SeG.
Writes every metric plus each sentence's output to OUT.json and prints a table. Zero- and
few-shot thresholds are fitted on dev here; a fine-tuned adapter brings its own (fitted on
dev after training) unless ``--calibrate``. One thread."""

import argparse
import json
import sys
import time

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.evaluate import evaluate
from semgest.retrieval.retriever import make_retriever, resolve_library

COLUMNS = ["valid_identifier_rate", "placement_precision", "placement_recall", "placement_f1",
           "sentence_label_f1", "gestures_per_100_words", "reference_gestures_per_100_words",
           "latency_s_per_100_words"]


def run_mode(lib, spec: str, split: str, bias: float, calibrate: bool, rescore: bool,
             decoder: str = "boundary"):
    mode, _, model_dir = spec.partition("=")
    if mode == "embedding":
        from semgest.retrieval.embedding_baseline import fit_threshold

        retriever = make_retriever(lib, "embedding")
        fit_threshold(retriever, examples_for(lib, "dev"))
    else:
        retriever = make_retriever(lib, "local", mode, model_dir or None, density=bias,
                                   rescore=rescore, decoder=decoder)
        if calibrate or (mode != "finetuned" or not retriever.offset):
            retriever.calibrate(examples_for(lib, "dev"))  # dev, never the split evaluated
            print(mode, "bias from dev", round(retriever.decoder.bias, 3), flush=True)
    metrics = evaluate(retriever, examples_for(lib, split), progress=True)
    if "--sweep" in sys.argv and getattr(retriever, "kind", None) == "boundary":
        metrics["density_sweep"] = density_sweep(retriever, examples_for(lib, split))
        print(mode, "density knob", metrics["density_sweep"], flush=True)
    metrics["threshold"] = getattr(retriever, "threshold", None)
    metrics["bias"] = getattr(getattr(retriever, "decoder", None), "bias", None)
    return mode, metrics


def density_sweep(retriever, examples, offsets=(-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0)):
    """Gestures per 100 words and placement F1 at density biases around the calibrated one
    (one scoring pass; the gesture at a boundary does not depend on the bias)."""
    from semgest.retrieval.boundary import select
    from semgest.retrieval.evaluate import placement_counts

    scored = retriever.decoder.score_many([e.text for e in examples], top_fraction=0.5)
    words = sum(len(e.words) for e in examples)
    n_ref = sum(len(e.gestures) for e in examples)
    rows = []
    for offset in offsets:
        bias = retriever.decoder.bias + offset
        placed = [[(j, g.gesture_id) for j, g in select(s, bias)] for s in scored]
        tp = sum(placement_counts(p, e.gestures) for p, e in zip(placed, examples, strict=True))
        n_pred = sum(map(len, placed))
        rows.append({"bias_offset": offset,
                     "gestures_per_100_words": round(100 * n_pred / words, 2),
                     "placement_f1": round(2 * tp / max(1, n_pred + n_ref), 3)})
    return rows


def main():
    import torch

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("modes", nargs="+")
    parser.add_argument("--library", default=None)
    parser.add_argument("--split", default="test")
    parser.add_argument("--bias", type=float, default=0.0)
    parser.add_argument("--calibrate", action="store_true", help="density bias fitted on dev")
    parser.add_argument("--rescore", action="store_true", help="whole-gesture scoring")
    parser.add_argument("--decoder", default="boundary", choices=["boundary", "sequential"])
    parser.add_argument("--sweep", action="store_true", help="density knob around the bias")
    args = parser.parse_args()
    if args.library == "seg":
        from semgest.retrieval.corpus import seg_library

        lib = seg_library()
    else:
        lib = resolve_library(args.library)
    results = {}
    for spec in args.modes:
        started = time.time()
        mode, metrics = run_mode(lib, spec, args.split, args.bias, args.calibrate, args.rescore,
                                 args.decoder)
        results[mode] = metrics
        print(mode, f"{time.time() - started:.0f}s",
              " ".join(f"{c}={metrics[c]:.3f}" for c in COLUMNS), flush=True)
        with open(args.out, "w") as f:
            json.dump(results, f, indent=1)
    print("| mode | " + " | ".join(COLUMNS) + " |")
    for mode, m in results.items():
        print(f"| {mode} | " + " | ".join(f"{m[c]:.3f}" for c in COLUMNS) + " |")


if __name__ == "__main__":
    main()
