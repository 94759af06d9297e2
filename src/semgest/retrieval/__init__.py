"""Generative semantic gesture retrieval (Sec. 5, 5.2): a causal LM repeats the transcript
and inserts ``(ID LABEL)`` after trigger words; constrained decoding keeps it valid.

Programmatic use: :func:`make_retriever`; training :func:`train_retriever`, evaluation
:func:`evaluate_backend`.
"""

from semgest.retrieval.evaluate import evaluate, evaluate_backend
from semgest.retrieval.retriever import (
    LocalRetriever,
    Retrieved,
    make_retriever,
    train_retriever,
)
from semgest.retrieval.task import Catalog, Placement, catalog_from_library, parse_answer

__all__ = ["Catalog", "LocalRetriever", "Placement", "Retrieved", "catalog_from_library",
           "evaluate", "evaluate_backend", "make_retriever", "parse_answer", "train_retriever"]
