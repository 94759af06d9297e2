"""Retrievers behind one interface, and the entry functions the CLI calls.

A retriever turns a transcript into placements: ``retrieve(text) -> Retrieved`` with the
placements, the annotated answer, seconds, and (for backends that can go wrong) counts of
invalid tags and repairs. Backends: ``local`` (SmolLM2, constrained; modes zero, few,
finetuned), ``openai`` (any compatible endpoint) and ``embedding`` (MiniLM baseline).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from semgest.errors import SemgestError
from semgest.retrieval.task import Catalog, Placement, catalog_from_library, format_answer

MODES = ("zero", "few", "finetuned")
BACKENDS = ("local", "openai", "embedding")
DEFAULT_SHOTS = 4


@dataclass
class Retrieved:
    placements: list[Placement]
    answer: str
    seconds: float = 0.0
    tags: int = 0
    exact: int = 0  # tags naming a real gesture with its own label
    repairs: int = 0
    notes: list[str] = field(default_factory=list)


def resolve_library(library=None):
    """A loaded library from a path, a Library, or the default."""
    from semgest.library import load_library

    if library is None or isinstance(library, str | Path):
        return load_library(library, check_clips=False)
    return library


def few_shot_examples(library, catalog: Catalog, k: int = DEFAULT_SHOTS) -> list[tuple[str, str]]:
    """``k`` fixed training sentences as (transcript, answer): one without a gesture, the
    rest with different gestures, shortest first so the prompt stays small."""
    from semgest.retrieval.corpus import examples_for

    train = sorted(examples_for(library, "train"), key=lambda e: (len(e.words), e.id))
    train = [e for e in train if len(e.words) >= 6]
    chosen = [e for e in train if not e.gestures][:1]
    seen: set[str] = set()
    for e in train:
        ids = {g for _, g in e.gestures}
        if e.gestures and not ids & seen and len(chosen) < k:
            chosen.append(e)
            seen |= ids
    return [(e.text, format_answer(e.words, e.gestures, catalog)) for e in chosen]


class LocalRetriever:
    """SmolLM2 with constrained decoding; ``model_dir`` holds a LoRA adapter (finetuned)."""

    def __init__(self, library=None, mode: str = "zero", model_dir=None, *, bias: float = 0.0,
                 shots: int = DEFAULT_SHOTS, scheme: str = "semantic", base=None,
                 rescore: bool = False):
        from semgest.retrieval.constrained import ConstrainedDecoder
        from semgest.retrieval.local import load_base
        from semgest.retrieval.task import prompt_prefix

        if mode not in MODES:
            raise SemgestError(f"unknown mode {mode!r} (choose from {', '.join(MODES)})")
        self.library = resolve_library(library)
        if mode == "finetuned":
            scheme = _adapter_scheme(model_dir)
        self.catalog = catalog_from_library(self.library, scheme)
        model, tokenizer = base or load_base()
        examples = few_shot_examples(self.library, self.catalog, shots) if mode == "few" else []
        prefix = prompt_prefix(self.catalog, examples)
        self.mode = mode
        if mode == "finetuned":
            model = _with_adapter(model, model_dir)
        self.decoder = ConstrainedDecoder(model, tokenizer, self.catalog, prefix, bias=bias,
                                          prefix_context=getattr(model, "disable_adapter", None),
                                          rescore=rescore)
        self.decoder.prefix_kv()
        if mode == "finetuned":  # prefix state is from the base; merge the rest for speed
            merged = model.merge_and_unload()
            self.decoder.model = self.decoder.lm = merged

    def calibrate(self, examples) -> float:
        """Set the density bias so that, on ``examples`` (dev), as many boundaries open a
        gesture as the reference has gestures; returns the bias."""
        import numpy as np

        margins = np.concatenate([self.decoder.boundary_margins(e.text) for e in examples])
        wanted = sum(len(e.gestures) for e in examples) / max(1, len(margins))
        self.decoder.bias = float(-np.quantile(margins, 1 - wanted)) if wanted > 0 else 0.0
        return self.decoder.bias

    def retrieve(self, text: str) -> Retrieved:
        out = self.decoder.decode(text)
        n = len(out.placements)
        return Retrieved(out.placements, out.answer, out.seconds, tags=n, exact=n)

    def retrieve_free(self, text: str, max_new_tokens: int | None = None) -> Retrieved:
        """Unconstrained ``generate`` (for the comparison), parsed and repaired."""
        from semgest.retrieval.task import parse_answer

        answer, seconds = self.decoder.generate_free(text, max_new_tokens)
        parsed = parse_answer(answer, text, self.catalog)
        return Retrieved(parsed.placements, answer, seconds, parsed.tags, parsed.exact,
                         parsed.repairs, parsed.notes)


def _adapter_scheme(model_dir) -> str:
    from semgest.retrieval.finetune import read_adapter_state

    if model_dir is None:
        raise SemgestError("--mode finetuned needs --model DIR (from semgest train retriever)")
    return read_adapter_state(model_dir).get("config", {}).get("scheme", "semantic")


def _with_adapter(model, model_dir):
    from peft import PeftModel

    return PeftModel.from_pretrained(model, str(model_dir)).eval()


def make_retriever(library=None, backend: str = "local", mode: str = "zero", model_dir=None,
                   *, bias: float = 0.0, base_url: str | None = None,
                   model_name: str | None = None, threshold: float | None = None,
                   rescore: bool = False):
    if backend == "local":
        return LocalRetriever(library, mode, model_dir, bias=bias, rescore=rescore)
    if backend == "embedding":
        from semgest.retrieval.embedding_baseline import EmbeddingRetriever

        return EmbeddingRetriever(resolve_library(library), threshold=threshold)
    if backend == "openai":
        from semgest.retrieval.openai_backend import OpenAIRetriever

        return OpenAIRetriever(resolve_library(library), base_url=base_url, model=model_name,
                               mode=mode)
    raise SemgestError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")


# -- entry functions for the CLI ---------------------------------------------------------
def retrieve_command(text: str, *, library=None, backend: str = "local", mode: str = "zero",
                     model_dir=None, as_json: bool = False, bias: float = 0.0,
                     base_url: str | None = None, model_name: str | None = None) -> str:
    """``semgest retrieve "text"``: the annotated transcript, or with ``as_json`` a JSON
    list of ``{word_index, word, gesture_id, label}``."""
    retriever = make_retriever(library, backend, mode, model_dir, bias=bias,
                               base_url=base_url, model_name=model_name)
    out = retriever.retrieve(text)
    if as_json:
        return json.dumps([p.as_json() for p in out.placements])
    return out.answer


def train_command(library=None, out_dir="runs/retriever", *, max_minutes: float = 50.0,
                  epochs: float = 4.0, scheme: str = "semantic", progress: bool = True,
                  corpus_path=None) -> dict:
    """``semgest train retriever --library L -o DIR [--max-minutes M]``: LoRA-fine-tune
    SmolLM2 on the library's training split (its corpus + example sentences); resumes
    from ``DIR`` if a run is there. Returns the final state (step, losses, finished)."""
    from semgest.retrieval.corpus import examples_for
    from semgest.retrieval.finetune import TrainConfig, train_lora
    from semgest.retrieval.local import load_base

    lib = resolve_library(library)
    catalog = catalog_from_library(lib, scheme)
    examples = examples_for(lib, "train", corpus_path)
    model, tokenizer = load_base()
    config = TrainConfig(epochs=epochs, max_minutes=max_minutes, scheme=scheme)
    extra = {"library": str(getattr(lib, "path", None) or "default"), "train_rows": len(examples),
             "catalog": [e.__dict__ for e in catalog.entries], "started": time.time()}
    return train_lora(model, tokenizer, catalog, examples, out_dir, config=config,
                      progress=progress, extra_state=extra)
