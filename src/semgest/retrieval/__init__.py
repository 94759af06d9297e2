"""Generative semantic gesture retrieval (Sec. 5, 5.2): a causal LM repeats the transcript
and inserts ``(ID LABEL)`` after trigger words; constrained decoding keeps it valid.

Entry points for the CLI: :func:`retrieve_command`, :func:`train_command`,
:func:`eval_command`; programmatic use: :func:`make_retriever`.
"""

from semgest.retrieval.evaluate import eval_command, evaluate
from semgest.retrieval.retriever import (
    LocalRetriever,
    Retrieved,
    make_retriever,
    retrieve_command,
    train_command,
)
from semgest.retrieval.task import Catalog, Placement, catalog_from_library, parse_answer

__all__ = ["Catalog", "LocalRetriever", "Placement", "Retrieved", "catalog_from_library",
           "eval_command", "evaluate", "make_retriever", "parse_answer", "retrieve_command",
           "train_command"]
