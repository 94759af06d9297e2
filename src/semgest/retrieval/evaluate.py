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

import time

from tqdm import tqdm

from semgest.retrieval.corpus import examples_for
from semgest.retrieval.embedding_baseline import fit_threshold
from semgest.retrieval.retriever import default_mode, make_retriever, resolve_library
from semgest.retrieval.scoring import (
    ERROR_KINDS,
    TOLERANCE,
    add_counts,
    error_kinds,
    placement_counts,
    placement_metrics,
    set_f1,
    wrong_count,
)

# The scoring functions stay importable from here.
__all__ = ["ERROR_KINDS", "TOLERANCE", "add_counts", "error_kinds", "evaluate",
           "evaluate_backend",
           "placement_counts", "placement_metrics", "set_f1", "wrong_count"]


def evaluate(retriever, examples, progress: bool = False, keep_outputs: bool = True,
             batch: int = 8) -> dict:
    """Run ``retriever`` over ``examples``; the metrics as one flat dict (plus outputs).
    A retriever with ``retrieve_many`` gets ``batch`` sentences at a time."""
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


def evaluate_backend(library=None, split: str = "test", *, backend: str = "local",
                     mode: str | None = None, model_dir=None, density: float = 0.0,
                     base_url: str | None = None, model_name: str | None = None,
                     limit: int | None = None, progress: bool = False,
                     calibrate: bool = True) -> dict:
    """``semgest eval retriever``: the metrics of a backend on a split (outputs left out).

    Thresholds come from dev, never from the split evaluated: the embedding baseline's and
    the zero-/few-shot local models' are fitted here (``calibrate``), a fine-tuned adapter
    brings the one fitted after its training; ``density`` adds on top."""
    mode = mode or default_mode(backend, library, model_dir)
    lib = resolve_library(library)
    retriever = make_retriever(lib, backend, mode, model_dir, density=density, base_url=base_url,
                               model_name=model_name)
    if backend == "embedding":
        fit_threshold(retriever, examples_for(lib, "dev"))
    elif backend == "local" and calibrate and (mode != "finetuned" or not retriever.offset):
        retriever.calibrate(examples_for(lib, "dev"))
    examples = examples_for(lib, split)[:limit]
    metrics = evaluate(retriever, examples, progress=progress, keep_outputs=False)
    metrics.pop("outputs")
    metrics.update(backend=backend, mode=mode, split=split)
    if backend == "local":
        metrics["bias"] = retriever.decoder.bias
    return metrics
