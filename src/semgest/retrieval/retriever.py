"""Retrievers behind one interface, and the entry functions the CLI calls.

A retriever turns a transcript into placements: ``retrieve(text) -> Retrieved`` with the
placements, the annotated answer, seconds, and (for backends that can go wrong) counts of
invalid tags and repairs. Backends: ``local`` (SmolLM2, constrained; modes zero, few,
finetuned), ``openai`` (any compatible endpoint) and ``embedding`` (MiniLM baseline).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import time
import warnings
from pathlib import Path

import numpy as np

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic
from semgest.library import identifiers, load_library
from semgest.library.embedding import embed_texts
from semgest.library.identifiers import assign_semantic_ids, gesture_texts
from semgest.library.library import is_default_library
from semgest.retrieval.boundary import BoundaryDecoder, calibrate
from semgest.retrieval.constrained import ConstrainedDecoder
from semgest.retrieval.corpus import examples_for
from semgest.retrieval.embedding_baseline import EmbeddingRetriever
from semgest.retrieval.finetune import STATE_FILE, TrainConfig, read_adapter_state, train_lora
from semgest.retrieval.local import (
    cache_dir,
    cached_prefix_kv,
    check_adapter_folder,
    derived_caching,
    derived_path,
    fingerprint,
    library_versions,
    load_base,
    merged_model,
)
from semgest.retrieval.openai_backend import OpenAIRetriever
from semgest.retrieval.task import Catalog, catalog_from_library, parse_answer, prompt_prefix
from semgest.retrieval.types import DEFAULT_SHOTS, Retrieved, Retriever, few_shot_examples

# Retrieved, Retriever and few_shot_examples stay importable from here.
__all__ = ["BACKENDS", "DEFAULT_SHOTS", "MODES", "LocalRetriever", "Retrieved", "Retriever",
           "few_shot_examples", "make_retriever", "resolve_library", "train_retriever"]

MODES = ("zero", "few", "finetuned")
PACKAGED_ADAPTER = Path(__file__).parent / "data" / "retriever"  # for the default library
BACKENDS = ("local", "openai", "embedding")


def resolve_library(library=None):
    """A loaded library from a path, a Library, or the default."""
    if library is None or isinstance(library, str | Path):
        return load_library(library, check_clips=False)
    return library


class LocalRetriever:
    """SmolLM2 with constrained decoding; ``model_dir`` holds a LoRA adapter (finetuned).

    ``decoder="boundary"`` (default, :mod:`semgest.retrieval.boundary`): one pass scores
    every word boundary, then only the opened gestures are decoded; ``"sequential"``: the
    token-by-token :class:`~semgest.retrieval.constrained.ConstrainedDecoder`. ``density``
    is the density knob (> 0 places more): the decoder's logit bias is it plus the offset
    calibrated on dev (stored with a fine-tuned adapter, or set by :meth:`calibrate`).

    Construction reads the library's identifiers, the instruction prefix's KV state and
    the LoRA-merged weights from the disk cache of :mod:`semgest.retrieval.local` when it
    holds them (not for a ``base`` given by the caller, which has no fingerprint), so peft
    is needed only the first time; ``load_seconds`` breaks the construction time down."""

    def __init__(self, library=None, mode: str = "zero", model_dir=None, *, density: float = 0.0,
                 shots: int = DEFAULT_SHOTS, scheme: str = "semantic", base=None,
                 rescore: bool = False, decoder: str = "boundary"):
        if mode not in MODES:
            raise SemgestError(f"unknown mode {mode!r} (choose from {', '.join(MODES)})")
        if decoder not in ("boundary", "sequential"):
            raise SemgestError(f"unknown decoder {decoder!r} (boundary or sequential)")
        self.load_seconds: dict[str, float] = {}
        self.library = resolve_library(library)
        state, fmt, self.offset, self.weight = {}, "paper", 0.0, 0.0
        if mode == "finetuned":
            model_dir = model_dir or default_adapter_dir()
            state = _adapter_state(model_dir)
            config = state.get("config", {})
            scheme = config.get("scheme", "semantic")
            if config.get("objective", "lm") == "decisions":
                fmt = config.get("answer_format", "paper")
            self.offset = float(state.get("bias", 0.0))
            self.weight = float(state.get("weight", 0.0))
        if fmt != "paper" and decoder == "sequential":
            raise SemgestError(f"this adapter answers in the {fmt!r} format: use the boundary "
                               "decoder")
        with self._timed("catalog"):
            self.catalog = cached_catalog(self.library, scheme)
        trained = {(e["code"], e["gesture_id"]) for e in state.get("catalog", [])}
        if trained and trained != {(e.code, e.gesture_id) for e in self.catalog.entries}:
            raise SemgestError("this adapter was fine-tuned for another library (or other "
                               "identifiers): train one for it with semgest train retriever",
                               model_dir)
        with self._timed("base_model"):
            model, tokenizer = base or load_base()
            base_folder = None if base else cache_dir()  # a given base has no fingerprint
        examples = few_shot_examples(self.library, self.catalog, shots) if mode == "few" else []
        prefix = prompt_prefix(self.catalog, examples)
        self.mode, self.kind, self.density = mode, decoder, density
        self.decoder = self._decoder(model, tokenizer, prefix, fmt, density, rescore)
        # The prefix runs on the base, before the adapter: a fine-tuned model sees it with
        # its adapter off, exactly as in training.
        with self._timed("prefix_kv"):
            self.decoder.use_prefix_kv(cached_prefix_kv(self.decoder, base_folder))
        if mode == "finetuned":
            with self._timed("adapter"):
                merged = merged_model(model, model_dir, base_folder)
            self.decoder.model = self.decoder.lm = merged

    def _decoder(self, model, tokenizer, prefix: str, fmt: str, density: float, rescore: bool):
        if self.kind == "boundary":
            return BoundaryDecoder(model, tokenizer, self.catalog, prefix, fmt=fmt,
                                   bias=self.offset + density, weight=self.weight)
        return ConstrainedDecoder(model, tokenizer, self.catalog, prefix,
                                  bias=self.offset + density, rescore=rescore)

    @contextlib.contextmanager
    def _timed(self, stage: str):
        began = time.perf_counter()
        yield
        self.load_seconds[stage] = time.perf_counter() - began

    def calibrate(self, examples) -> float:
        """Fit the threshold on ``examples`` (dev, never test): the boundary decoder takes
        the bias with the best placement F1, the sequential one the bias whose density
        matches the reference. Returns it (the user's ``density`` still adds on top)."""
        if self.kind == "boundary":
            scored = self.decoder.score_many([e.text for e in examples], top_fraction=0.3)
            self.offset, self.weight, self.dev_f1 = calibrate(
                scored, [e.gestures for e in examples], self.decoder.radius)
            self.decoder.weight = self.weight
        else:
            margins = np.concatenate([self.decoder.boundary_margins(e.text) for e in examples])
            wanted = sum(len(e.gestures) for e in examples) / max(1, len(margins))
            self.offset = float(-np.quantile(margins, 1 - wanted)) if wanted > 0 else 0.0
        self.decoder.bias = self.offset + self.density
        return self.offset

    def retrieve(self, text: str) -> Retrieved:
        return self.retrieve_many([text])[0]

    def retrieve_many(self, texts: list[str]) -> list[Retrieved]:
        """Several sentences at once (batched by the boundary decoder)."""
        if self.kind == "boundary":
            decoded = self.decoder.decode_many(list(texts))
        else:
            decoded = [self.decoder.decode(t) for t in texts]
        return [Retrieved(d.placements, d.answer, d.seconds, tags=len(d.placements),
                          exact=len(d.placements)) for d in decoded]

    def retrieve_free(self, text: str, max_new_tokens: int | None = None) -> Retrieved:
        """Unconstrained ``generate`` (for the comparison), parsed and repaired."""
        free = self.decoder
        if not isinstance(free, ConstrainedDecoder):
            free = ConstrainedDecoder(self.decoder.model, self.decoder.tokenizer, self.catalog,
                                      self.decoder.prefix_text)
            free.use_prefix_kv(self.decoder.prefix_kv())
        answer, seconds = free.generate_free(text, max_new_tokens)
        parsed = parse_answer(answer, text, self.catalog)
        return Retrieved(parsed.placements, answer, seconds, parsed.tags, parsed.exact,
                         parsed.repairs, parsed.notes)


def calibrate_adapter(library, model_dir, *, corpus_path=None) -> dict:
    """Fit a fine-tuned adapter's density threshold on the dev split and store it (``bias``
    and ``dev_f1`` in its ``retriever.json``); returns the updated state."""
    lib = resolve_library(library)
    retriever = LocalRetriever(lib, "finetuned", model_dir)
    retriever.offset = 0.0
    bias = retriever.calibrate(examples_for(lib, "dev", corpus_path))
    state = _adapter_state(model_dir)
    state.update(bias=bias, weight=retriever.weight, dev_f1=getattr(retriever, "dev_f1", None))
    write_text_atomic(Path(model_dir) / STATE_FILE, json.dumps(state, indent=1))
    return state


def default_adapter_dir() -> Path | None:
    """The adapter shipped with the package (fine-tuned for the default library), if any."""
    return PACKAGED_ADAPTER if (PACKAGED_ADAPTER / "retriever.json").is_file() else None


def _adapter_state(model_dir) -> dict:
    if model_dir is None:
        raise SemgestError("--mode finetuned needs --model DIR (from semgest train retriever)")
    # A damaged, pickled or hub-named adapter fails here, before the LLM loads.
    return read_adapter_state(check_adapter_folder(model_dir))


def cached_catalog(library, scheme: str = "semantic") -> Catalog:
    """:func:`~semgest.retrieval.task.catalog_from_library`, with the semantic identifiers
    (constrained k-means over the gestures' embeddings, seconds for 106 gestures) read from
    the disk cache when the same embeddings, code and library versions made them before."""
    inventory = getattr(library, "inventory", library)
    gestures = inventory.gestures
    if scheme != "semantic" or not derived_caching() or \
            all(g.semantic_id is not None for g in gestures):  # as catalog_from_library
        return catalog_from_library(library, scheme)
    embeddings = embed_texts(gesture_texts(gestures))
    path, key = _catalog_cache(gestures, embeddings)
    codes = _read_codes(path, key, len(gestures))
    if codes is None:
        assigned = assign_semantic_ids(inventory, scheme, embeddings=embeddings)
        codes = [g.semantic_id for g in assigned.gestures]
        _write_codes(path, key, codes)
    updated = [g.model_copy(update={"semantic_id": c}) for g, c in zip(gestures, codes,
                                                                        strict=True)]
    return catalog_from_library(inventory.model_copy(update={"gestures": updated}), scheme)


def _catalog_cache(gestures, embeddings) -> tuple[Path, str]:
    """Where the identifiers are cached, and their key: the gesture ids in order, the
    embeddings' bytes, the identifier code's source, the clustering libraries' versions."""
    vectors = hashlib.sha256(np.ascontiguousarray(embeddings, dtype=np.float32)).hexdigest()
    source = hashlib.sha256(Path(identifiers.__file__).read_bytes()).hexdigest()
    key = fingerprint("catalog-v1", {"seed": 0}, [g.id for g in gestures], vectors, source,
                      library_versions("numpy", "scipy", "scikit-learn", "ortools",
                                       "k-means-constrained"))
    return derived_path("catalog", key, ".json"), key


def _read_codes(path: Path, key: str, count: int) -> list[str] | None:
    if not path.is_file():
        return None
    try:
        stored = json.loads(path.read_text())
        codes = stored["codes"]
        if stored["key"] != key or len(codes) != count or len(set(codes)) != count \
                or not all(isinstance(c, str) and c.isdigit() for c in codes):
            raise ValueError("not the identifiers of this library")
        return codes
    except (OSError, ValueError, KeyError, TypeError) as exc:
        warnings.warn(f"ignoring the cache file {path} ({exc}); recomputing it", stacklevel=3)
        return None


def _write_codes(path: Path, key: str, codes: list[str]) -> None:
    with contextlib.suppress(OSError):  # an unwritable cache only costs the time next run
        write_text_atomic(path, json.dumps({"key": key, "codes": codes}))


def default_mode(backend: str, library=None, model_dir=None) -> str:
    """The mode when none is asked for: the local backend's best, ``finetuned``, when an
    adapter is given or the packaged one fits (the default library), else ``few``; remote
    chat models start zero-shot."""
    if backend != "local":
        return "zero"
    if model_dir is not None or (is_default_library(library)
                                 and default_adapter_dir() is not None):
        return "finetuned"
    return "few"


def make_retriever(library=None, backend: str = "local", mode: str | None = None, model_dir=None,
                   *, density: float = 0.0, base_url: str | None = None,
                   model_name: str | None = None, threshold: float | None = None,
                   rescore: bool = False, decoder: str = "boundary",
                   scheme: str = "semantic") -> Retriever:
    """The retriever for ``backend``; ``scheme`` numbers the library's identifiers for the
    local zero/few-shot modes (a fine-tuned adapter brings its own). ``mode=None``: see
    :func:`default_mode`."""
    mode = mode or default_mode(backend, library, model_dir)
    if backend == "local":
        return LocalRetriever(library, mode, model_dir, density=density, rescore=rescore,
                              decoder=decoder, scheme=scheme)
    if backend == "embedding":
        return EmbeddingRetriever(resolve_library(library), threshold=threshold)
    if backend == "openai":
        return OpenAIRetriever(resolve_library(library), base_url=base_url, model=model_name,
                               mode=mode)
    raise SemgestError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")


# -- training ------------------------------------------------------------------------------
def train_retriever(library=None, out_dir="runs/retriever", *, max_minutes: float | None = None,
                  epochs: float | None = None, scheme: str = "semantic", progress: bool = True,
                  corpus_path=None, calibrate: bool = True, **config) -> dict:
    """``semgest train retriever``: LoRA-fine-tune SmolLM2 on the library's training split
    (its corpus + example sentences); resumes from ``out_dir`` if a run is there.
    Returns the final state (step, losses, finished)."""
    given = {"epochs": epochs, "max_minutes": max_minutes}  # None: TrainConfig's default
    config = {**{k: v for k, v in given.items() if v is not None}, **config}
    lib = resolve_library(library)
    catalog = catalog_from_library(lib, scheme)
    examples = examples_for(lib, "train", corpus_path)
    model, tokenizer = load_base()
    config = TrainConfig(scheme=scheme, **config)
    extra = {"library": str(getattr(lib, "path", None) or "default"), "train_rows": len(examples),
             "catalog": [e.__dict__ for e in catalog.entries], "started": time.time()}
    state = train_lora(model, tokenizer, catalog, examples, out_dir, config=config,
                       progress=progress, extra_state=extra)
    if calibrate:
        state = calibrate_adapter(lib, out_dir, corpus_path=corpus_path)
    return state
