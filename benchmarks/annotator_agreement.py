"""How far annotators of the retrieval corpus agree: the ceiling of placement F1.

``data/second_annotation_heldout.jsonl`` and ``data/third_annotation_heldout.jsonl`` hold
two more blind annotations of the corpus's dev and test sentences, each made independently
from the library and the training split, without the reference labels, each other, or any
model's output. This script scores each against the reference, and the two against each
other, with the very metrics of ``semgest eval retriever``: placement precision / recall /
F1 (same gesture within one word), sentence label F1 and density. A retriever is unlikely
to agree with the reference more than another annotator does.

    python benchmarks/annotator_agreement.py [--annotation FILE ...] [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from semgest.retrieval.corpus import load_corpus
from semgest.retrieval.evaluate import placement_metrics

DATA = Path(__file__).parent / "data"
ANNOTATIONS = [DATA / "second_annotation_heldout.jsonl", DATA / "third_annotation_heldout.jsonl"]


def agreement(second: list, reference: dict) -> dict:
    """Placement and label agreement of the ``second`` examples with the ``reference`` ones
    (by id)."""
    for row in second:
        if row.text != reference[row.id].text:
            raise SystemExit(f"{row.id}: the text differs from the corpus's")
    return placement_metrics([(row.gestures, reference[row.id]) for row in second])


def by_split(second: list, reference: dict) -> dict:
    return {split: agreement([r for r in second if r.split == split], reference)
            for split in ("dev", "test")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--annotation", type=Path, action="append",
                    help="a blind annotation (JSONL corpus rows); repeatable, default both ours")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    paths = args.annotation or ANNOTATIONS
    reference = {e.id: e for e in load_corpus()}
    annotations = {p.stem: load_corpus(p) for p in paths}
    result = {f"{name} vs reference": by_split(rows, reference)
              for name, rows in annotations.items()}
    names = list(annotations)
    for i, first in enumerate(names):
        for other in names[i + 1:]:
            result[f"{other} vs {first}"] = by_split(
                annotations[other], {e.id: e for e in annotations[first]})
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for pair, splits in result.items():
        print(pair)
        for split, r in splits.items():
            print(f"  {split}: {r['sentences']} sentences, placement P "
                  f"{r['placement_precision']:.3f} R {r['placement_recall']:.3f} F1 "
                  f"{r['placement_f1']:.3f}, label F1 {r['sentence_label_f1']:.3f}, density "
                  f"{r['gestures_per_100_words']:.2f} vs "
                  f"{r['reference_gestures_per_100_words']:.2f} per 100 words")
            print("    errors: " + ", ".join(f"{k} {v}" for k, v in r["errors"].items()))


if __name__ == "__main__":
    main()
