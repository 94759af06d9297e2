"""Placement scoring shared by the evaluation and the calibrations: a predicted placement is
right when the reference has the same gesture within one word of it (each reference matched
once); wrong ones are sorted by kind (:func:`error_kinds`).
"""

from __future__ import annotations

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
