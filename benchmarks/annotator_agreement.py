"""How far two annotators of the retrieval corpus agree: the ceiling of placement F1.

``data/second_annotation_heldout.jsonl`` holds a second, blind annotation of the corpus's
dev and test sentences. It was made from the library, the training split and the bare
sentences, without the reference labels or any model's output. This script scores it
against the reference with the very metrics of ``semgest eval retriever``: placement
precision / recall / F1 (same gesture within one word), sentence label F1 and density.
A retriever is unlikely to agree with the reference more than a second annotator does.

    python benchmarks/annotator_agreement.py [--second FILE] [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from semgest.retrieval.corpus import load_corpus
from semgest.retrieval.evaluate import add_counts, error_kinds, set_f1, wrong_count

SECOND = Path(__file__).parent / "data" / "second_annotation_heldout.jsonl"


def agreement(second: list, reference: dict) -> dict:
    """Placement and label agreement of ``second`` rows with the ``reference`` examples."""
    tp = n_second = n_ref = words = 0
    label_f1s, errors = [], {}
    for row in second:
        ref = reference[row["id"]]
        if row["text"] != ref.text:
            raise SystemExit(f"{row['id']}: the text differs from the corpus's")
        placed = [(g["word_index"], g["id"]) for g in row["gestures"]]
        wrong = error_kinds(placed, ref.gestures)
        tp += len(placed) - wrong_count(wrong)
        errors = add_counts(errors, wrong)
        n_second, n_ref, words = n_second + len(placed), n_ref + len(ref.gestures), words + len(
            ref.words)
        if placed or ref.gestures:
            label_f1s.append(set_f1({g for _, g in placed}, {g for _, g in ref.gestures}))
    precision, recall = tp / max(1, n_second), tp / max(1, n_ref)
    return {"sentences": len(second), "placement_precision": precision,
            "placement_recall": recall,
            "placement_f1": 2 * tp / max(1, n_second + n_ref),
            "sentence_label_f1": sum(label_f1s) / max(1, len(label_f1s)),
            "gestures_per_100_words": 100 * n_second / max(1, words),
            "reference_gestures_per_100_words": 100 * n_ref / max(1, words),
            "errors": errors}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--second", type=Path, default=SECOND)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    reference = {e.id: e for e in load_corpus()}
    rows = [json.loads(line) for line in args.second.read_text().splitlines() if line.strip()]
    result = {split: agreement([r for r in rows if r["split"] == split], reference)
              for split in ("dev", "test")}
    if args.json:
        print(json.dumps(result, indent=1))
        return
    for split, r in result.items():
        print(f"{split}: {r['sentences']} sentences, placement P {r['placement_precision']:.3f} "
              f"R {r['placement_recall']:.3f} F1 {r['placement_f1']:.3f}, label F1 "
              f"{r['sentence_label_f1']:.3f}, density {r['gestures_per_100_words']:.2f} vs "
              f"{r['reference_gestures_per_100_words']:.2f} per 100 words")
        print("  errors: " + ", ".join(f"{k} {v}" for k, v in r["errors"].items()))


if __name__ == "__main__":
    main()
