"""Retrieval metrics (``semgest eval retriever``).

- valid-identifier rate: tags naming a real gesture with its own label / all tags (the
  paper's Accuracy, App. B); 100% by construction for constrained decoding.
- placement precision / recall / F1: a predicted placement is right when the reference has
  the same gesture within one word of it (each reference matched once).
- sentence label F1: per sentence, F1 of the *sets* of gestures, ignoring position, averaged
  over sentences that have a gesture in the reference or the prediction.
- gestures per 100 words, predicted vs reference; latency per 100 words.
- errors: what the wrong predictions are (:func:`error_kinds`) and how many reference
  placements were missed, so a low F1 says whether the gestures, the places or the
  density disagree.
"""

from __future__ import annotations

import json
import time

TOLERANCE = 1  # words


def placement_counts(predicted: list[tuple[int, str]], reference: list[tuple[int, str]],
                     tolerance: int = TOLERANCE) -> int:
    """How many predictions match a distinct reference placement (same gesture, +-1 word)."""
    return len(predicted) - wrong_count(error_kinds(predicted, reference, tolerance))


ERROR_KINDS = ("other_gesture_here", "repeated", "same_gesture_elsewhere",
               "other_gesture_elsewhere", "in_bare_sentence")


def error_kinds(predicted: list[tuple[int, str]], reference: list[tuple[int, str]],
                tolerance: int = TOLERANCE) -> dict[str, int]:
    """The sentence's wrong predictions by kind, and ``missed`` reference placements.

    A wrong prediction names another gesture than a reference placement within
    ``tolerance`` words (``other_gesture_here``), or repeats the gesture of a nearby
    placement another prediction already matched (``repeated``), or names a gesture of the
    reference further away (``same_gesture_elsewhere``), or none of these
    (``other_gesture_elsewhere``), or is in a sentence the reference leaves without gestures
    (``in_bare_sentence``)."""
    unused = list(reference)
    kinds = dict.fromkeys(ERROR_KINDS, 0)
    for index, gid in sorted(predicted):
        match = next((r for r in sorted(unused, key=lambda r: abs(r[0] - index))
                      if r[1] == gid and abs(r[0] - index) <= tolerance), None)
        if match is not None:
            unused.remove(match)
        elif not reference:
            kinds["in_bare_sentence"] += 1
        elif any(abs(r[0] - index) <= tolerance and r[1] != gid for r in reference):
            kinds["other_gesture_here"] += 1
        elif any(abs(r[0] - index) <= tolerance for r in reference):
            kinds["repeated"] += 1
        elif any(r[1] == gid for r in reference):
            kinds["same_gesture_elsewhere"] += 1
        else:
            kinds["other_gesture_elsewhere"] += 1
    return {**kinds, "missed": len(unused)}


def wrong_count(kinds: dict[str, int]) -> int:
    """The wrong predictions in an :func:`error_kinds` result."""
    return sum(kinds[k] for k in ERROR_KINDS)


def add_counts(total: dict[str, int], more: dict[str, int]) -> dict[str, int]:
    return {k: total.get(k, 0) + v for k, v in more.items()}


def set_f1(predicted: set[str], reference: set[str]) -> float:
    if not predicted and not reference:
        return 1.0
    return 2 * len(predicted & reference) / (len(predicted) + len(reference))


def placement_metrics(pairs: list[tuple[list[tuple[int, str]], object]]) -> dict:
    """Placement precision / recall / F1, sentence label F1, density and error kinds of
    ``(predicted, example)`` pairs: predicted ``(word index, gesture id)`` placements
    against each example's reference (any annotator's, for agreement)."""
    tp = n_pred = n_ref = words = 0
    label_f1s, errors = [], {}
    for predicted, example in pairs:
        wrong = error_kinds(predicted, example.gestures)
        tp += len(predicted) - wrong_count(wrong)
        errors = add_counts(errors, wrong)
        n_pred, n_ref, words = n_pred + len(predicted), n_ref + len(example.gestures), words + len(
            example.words)
        pred_set, ref_set = {g for _, g in predicted}, {g for _, g in example.gestures}
        if pred_set or ref_set:
            label_f1s.append(set_f1(pred_set, ref_set))
    precision, recall = tp / max(1, n_pred), tp / max(1, n_ref)
    return {
        "sentences": len(pairs), "words": words,
        "placement_precision": precision, "placement_recall": recall,
        "placement_f1": 2 * precision * recall / max(1e-9, precision + recall),
        "sentence_label_f1": sum(label_f1s) / max(1, len(label_f1s)),
        "gestures_per_100_words": 100 * n_pred / max(1, words),
        "reference_gestures_per_100_words": 100 * n_ref / max(1, words),
        "errors": errors,
    }


def evaluate(retriever, examples, progress: bool = False, keep_outputs: bool = True,
             batch: int = 8) -> dict:
    """Run ``retriever`` over ``examples``; the metrics as one flat dict (plus outputs).
    A retriever with ``retrieve_many`` gets ``batch`` sentences at a time."""
    from tqdm import tqdm

    tags = exact = repairs = 0
    seconds = 0.0
    placed, outputs = [], []
    started = time.perf_counter()
    many = getattr(retriever, "retrieve_many", None)
    results = []
    for first in tqdm(range(0, len(examples), batch if many else 1), disable=not progress,
                      desc="eval"):
        chunk = examples[first:first + (batch if many else 1)]
        results += many([e.text for e in chunk]) if many else [retriever.retrieve(chunk[0].text)]
    for example, out in zip(examples, results, strict=True):
        predicted = [(p.word_index, p.gesture_id) for p in out.placements]
        placed.append((predicted, example))
        tags, exact, repairs = tags + out.tags, exact + out.exact, repairs + out.repairs
        seconds += out.seconds
        if keep_outputs:
            outputs.append({"id": example.id, "text": example.text, "answer": out.answer,
                            "reference": example.gestures, "predicted": predicted})
    metrics = placement_metrics(placed)
    errors, words = metrics.pop("errors"), metrics["words"]
    return {
        "sentences": metrics.pop("sentences"), "words": metrics.pop("words"),
        "valid_identifier_rate": exact / tags if tags else 1.0,
        "tags": tags, "repairs": repairs,
        **metrics,
        "latency_s_per_100_words": 100 * seconds / max(1, words),
        "errors": errors,
        "wall_s": time.perf_counter() - started,
        "outputs": outputs,
    }


def eval_command(library=None, split: str = "test", *, backend: str = "local",
                 mode: str | None = None, model_dir=None, bias: float = 0.0,
                 base_url: str | None = None, model_name: str | None = None,
                 limit: int | None = None, as_json: bool = True, progress: bool = False,
                 calibrate: bool = True) -> str:
    """``semgest eval retriever --library L --split test [--backend B] [--mode M]
    [--model DIR] --json``: one JSON object of the metrics (outputs left out), or a table.

    Thresholds come from dev, never from the split evaluated: the embedding baseline's and
    the zero-/few-shot local models' are fitted here (``calibrate``), a fine-tuned adapter
    brings the one fitted after its training; ``bias`` adds on top."""
    from semgest.retrieval.corpus import examples_for
    from semgest.retrieval.retriever import default_mode, make_retriever, resolve_library

    mode = mode or default_mode(backend, library, model_dir)
    lib = resolve_library(library)
    retriever = make_retriever(lib, backend, mode, model_dir, bias=bias, base_url=base_url,
                               model_name=model_name)
    if backend == "embedding":
        from semgest.retrieval.embedding_baseline import fit_threshold

        fit_threshold(retriever, examples_for(lib, "dev"))
    elif backend == "local" and calibrate and (mode != "finetuned" or not retriever.offset):
        retriever.calibrate(examples_for(lib, "dev"))
    examples = examples_for(lib, split)[:limit]
    metrics = evaluate(retriever, examples, progress=progress, keep_outputs=False)
    metrics.pop("outputs")
    metrics.update(backend=backend, mode=mode, split=split)
    if backend == "local":
        metrics["bias"] = retriever.decoder.bias
    if as_json:
        return json.dumps(metrics)
    flat = {**{k: v for k, v in metrics.items() if k != "errors"},
            **{f"errors.{k}": v for k, v in metrics["errors"].items()}}
    return "\n".join(f"{k:34s} {v:.3f}" if isinstance(v, float) else f"{k:34s} {v}"
                     for k, v in flat.items())
