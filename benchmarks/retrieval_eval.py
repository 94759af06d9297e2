"""The retrieval table on a split: ``python benchmarks/retrieval_eval.py OUT.json MODE...``
where MODE is zero, few, finetuned=DIR, embedding; ``--library seg`` for imported SeG.
Writes every metric plus each sentence's output to OUT.json and prints a table."""

import argparse
import json
import time

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.evaluate import evaluate
from semgest.retrieval.retriever import make_retriever, resolve_library

COLUMNS = ["valid_identifier_rate", "placement_precision", "placement_recall", "placement_f1",
           "sentence_label_f1", "gestures_per_100_words", "reference_gestures_per_100_words",
           "latency_s_per_100_words"]


def run_mode(lib, spec: str, split: str, bias: float, calibrate: bool, rescore: bool):
    mode, _, model_dir = spec.partition("=")
    if mode == "embedding":
        from semgest.retrieval.embedding_baseline import fit_threshold

        retriever = make_retriever(lib, "embedding")
        fit_threshold(retriever, examples_for(lib, "dev"))
    else:
        retriever = make_retriever(lib, "local", mode, model_dir or None, bias=bias,
                                   rescore=rescore)
        if calibrate:
            retriever.calibrate(examples_for(lib, "dev"))
            print(mode, "bias from dev", round(retriever.decoder.bias, 3), flush=True)
    metrics = evaluate(retriever, examples_for(lib, split), progress=True)
    metrics["threshold"] = getattr(retriever, "threshold", None)
    metrics["bias"] = getattr(getattr(retriever, "decoder", None), "bias", None)
    return mode, metrics


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("modes", nargs="+")
    parser.add_argument("--library", default=None)
    parser.add_argument("--split", default="test")
    parser.add_argument("--bias", type=float, default=0.0)
    parser.add_argument("--calibrate", action="store_true", help="density bias fitted on dev")
    parser.add_argument("--rescore", action="store_true", help="whole-gesture scoring")
    args = parser.parse_args()
    if args.library == "seg":
        from semgest.retrieval.corpus import seg_library

        lib = seg_library()
    else:
        lib = resolve_library(args.library)
    results = {}
    for spec in args.modes:
        started = time.time()
        mode, metrics = run_mode(lib, spec, args.split, args.bias, args.calibrate, args.rescore)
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
