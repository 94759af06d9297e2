"""``semgest retrieve`` and ``semgest eval retriever``: their text."""

from __future__ import annotations

import json

from semgest.retrieval.evaluate import evaluate_backend
from semgest.retrieval.retriever import make_retriever


def retrieve_command(text: str, *, library=None, backend: str = "local", mode: str | None = None,
                     model_dir=None, as_json: bool = False, density: float = 0.0,
                     base_url: str | None = None, model_name: str | None = None) -> str:
    """The annotated transcript, or with ``as_json`` a JSON list of ``{word_index, word,
    gesture_id, label}``."""
    retriever = make_retriever(library, backend, mode, model_dir, density=density,
                               base_url=base_url, model_name=model_name)
    out = retriever.retrieve(text)
    if as_json:
        return json.dumps([p.as_json() for p in out.placements])
    return out.answer


def eval_retriever_command(library=None, split: str = "test", *, as_json: bool = True,
                           **options) -> str:
    """The metrics as one JSON object, or one line each; ``options`` go to
    :func:`semgest.retrieval.evaluate.evaluate_backend`."""
    metrics = evaluate_backend(library, split, **options)
    if as_json:
        return json.dumps(metrics)
    flat = {**{k: v for k, v in metrics.items() if k != "errors"},
            **{f"errors.{k}": v for k, v in metrics["errors"].items()}}
    return "\n".join(f"{k:34s} {v:.3f}" if isinstance(v, float) else f"{k:34s} {v}"
                     for k, v in flat.items())
