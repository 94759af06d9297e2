"""Gesture identifiers: semantics-aware digit strings (Sec. 5.2, Fig. 10) and the naive ones.

*Semantic*: embed each gesture's label, description and contextual meaning, then split the
library recursively with *constrained* k-means into ``branching`` clusters of equal size
(as equal as the count allows). The cluster index at each level is one digit; after
``depth - 1`` levels a leaf holds at most ``branching`` gestures and the last digit
numbers them, nearest to the leaf's centre first. So every identifier is unique, all have
``depth`` digits, and gestures that share a prefix were clustered together: ``0100 FINGERS
RUB`` and ``0101 PALM UP`` share ``010``. Equal sizes keep the tree balanced, so the
identifiers stay short and no digit exceeds ``branching - 1``.

*Naive* (the paper's ablation): sequential numbers in inventory order, zero-padded.

Both are deterministic: the naive one trivially, the semantic one for a given ``seed``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
from ruamel.yaml import YAML

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic
from semgest.library.embedding import embed_texts, gesture_text
from semgest.library.inventory import (
    Gesture,
    Inventory,
    inventory_file,
    parse_inventory,
    read_document,
    read_text_document,
    save_inventory,
)

SCHEMES = ("semantic", "naive")
BRANCHING = 4  # the paper's digits run 0-3
MAX_BRANCHING = 10  # one decimal digit per level
# Restarts per split. Equal-size k-means on 384-d text embeddings has many local optima:
# on SeG, 10 restarts give first-digit clusters that agree across seeds at ARI ~0.5,
# 40 at ~0.73, for about a second per library of 200.
N_INIT = 40


def tree_shape(n: int, branching: int = BRANCHING) -> tuple[int, int]:
    """``(branching, depth)`` for ``n`` gestures: the fewest digits at about ``branching``
    ways per level, then the smallest branching that still fits (208 -> 4, 4; 80 -> 3, 4)."""
    if n < 1:
        raise SemgestError("no gestures to give identifiers to")
    depth = max(2, math.ceil(math.log(n, branching) - 1e-9)) if n > 1 else 2
    fitted = max(2, math.ceil(n ** (1 / depth) - 1e-9))
    while fitted**depth < n:  # guard the float root
        fitted += 1
    return fitted, depth


def semantic_identifiers(embeddings: np.ndarray, *, seed: int = 0, branching: int | None = None,
                         depth: int | None = None) -> list[str]:
    """One ``depth``-digit identifier per row of ``embeddings`` ``[N, D]``, unique."""
    embeddings = np.asarray(embeddings, dtype=np.float64)
    n = len(embeddings)
    auto_branching, auto_depth = tree_shape(n, branching or BRANCHING)
    branching, depth = branching or auto_branching, depth or auto_depth
    if not 2 <= branching <= MAX_BRANCHING:
        raise SemgestError(f"branching must be 2..{MAX_BRANCHING}, got {branching}")
    if branching**depth < n:
        raise SemgestError(f"{depth} digits of base {branching} cannot number {n} gestures")
    digits = [""] * n
    _split(embeddings, np.arange(n), depth, branching, seed, digits)
    return digits


def _split(x: np.ndarray, members: np.ndarray, levels: int, branching: int, seed: int,
           digits: list[str]) -> None:
    """Append one digit per level to ``digits[m]`` for every ``m`` in ``members``."""
    if levels == 1:  # the leaf: number its members, nearest to the centre first
        order = _by_distance_to_centre(x[members])
        for digit, member in enumerate(members[order]):
            digits[member] += str(digit)
        return
    labels = _equal_size_clusters(x[members], min(branching, len(members)), seed)
    for cluster in range(labels.max() + 1):
        inside = members[labels == cluster]
        for member in inside:
            digits[member] += str(cluster)
        _split(x, inside, levels - 1, branching, seed, digits)


def _equal_size_clusters(x: np.ndarray, k: int, seed: int) -> np.ndarray:
    """Constrained k-means labels, clusters of floor(n/k) or ceil(n/k) members, numbered
    in order of their centres along the first principal axis (a stable, readable order)."""
    n = len(x)
    if k <= 1:
        return np.zeros(n, dtype=int)
    if k == n:
        labels = np.arange(n)
    else:
        from k_means_constrained import KMeansConstrained

        model = KMeansConstrained(n_clusters=k, size_min=n // k, size_max=-(-n // k),
                                  random_state=seed, n_init=N_INIT)
        labels = np.asarray(model.fit_predict(x), dtype=int)
    return _renumber_along_axis(x, labels, k)


def _renumber_along_axis(x: np.ndarray, labels: np.ndarray, k: int) -> np.ndarray:
    """k-means numbers clusters arbitrarily; order them by the projection of their centres
    on the data's first principal axis, the sign fixed so the result is reproducible."""
    centred = x - x.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    axis *= np.sign(axis[np.argmax(np.abs(axis))])
    centres = np.array([centred[labels == c].mean(axis=0) @ axis for c in range(k)])
    rank = np.empty(k, dtype=int)
    rank[np.argsort(centres, kind="stable")] = np.arange(k)
    return rank[labels]


def _by_distance_to_centre(x: np.ndarray) -> np.ndarray:
    distance = np.linalg.norm(x - x.mean(axis=0), axis=1)
    return np.argsort(distance, kind="stable")


def naive_identifiers(n: int, width: int | None = None) -> list[str]:
    """``0000, 0001, ...``: sequence numbers, zero-padded to ``width`` (default: just
    enough digits)."""
    width = width or len(str(max(n - 1, 0)))
    if n > 10**width:
        raise SemgestError(f"{width} digits cannot number {n} gestures")
    return [f"{k:0{width}d}" for k in range(n)]


# -- on an inventory ------------------------------------------------------------------------
def gesture_texts(gestures: list[Gesture]) -> list[str]:
    return [gesture_text(g.label, g.description, g.meaning) for g in gestures]


def assign_semantic_ids(inventory: Inventory, scheme: str = "semantic", *, seed: int = 0,
                        embeddings: np.ndarray | None = None) -> Inventory:
    """A copy of ``inventory`` whose gestures carry ``semantic_id`` under ``scheme``.

    ``embeddings`` ``[N, D]`` (one row per gesture, in order) skips the sentence encoder.
    The naive scheme uses as many digits as the semantic one would.
    """
    gestures = inventory.gestures
    if scheme == "naive":
        ids = naive_identifiers(len(gestures), width=tree_shape(len(gestures))[1])
    elif scheme == "semantic":
        if embeddings is None:
            embeddings = embed_texts(gesture_texts(gestures))
        if len(embeddings) != len(gestures):
            raise SemgestError(f"{len(embeddings)} embeddings for {len(gestures)} gestures")
        ids = semantic_identifiers(embeddings, seed=seed)
    else:
        raise SemgestError(f"unknown identifier scheme {scheme!r} (choose from "
                           f"{', '.join(SCHEMES)})")
    updated = [g.model_copy(update={"semantic_id": i}) for g, i in zip(gestures, ids, strict=True)]
    return inventory.model_copy(update={"gestures": updated})


def assign_ids_in_folder(library: str | Path, scheme: str = "semantic", *,
                         seed: int = 0) -> Path:
    """``semgest library assign-ids DIR``: rewrite the folder's inventory with identifiers;
    returns the inventory file written. A YAML inventory keeps its comments, order and
    layout (only each gesture's ``semantic_id`` changes); the file is replaced atomically,
    and a folder that cannot be written is an error that leaves it as it was."""
    path = inventory_file(library)
    inventory = parse_inventory(read_document(path), path)
    ids = [g.semantic_id for g in assign_semantic_ids(inventory, scheme, seed=seed).gestures]
    try:
        if path.suffix.lower() in (".yaml", ".yml"):
            return _write_ids_keeping_comments(path, ids)
        updated = [g.model_copy(update={"semantic_id": i})
                   for g, i in zip(inventory.gestures, ids, strict=True)]
        return save_inventory(inventory.model_copy(update={"gestures": updated}), path)
    except OSError as exc:
        raise SemgestError(f"cannot write the inventory ({exc.strerror or exc}); it is "
                           "unchanged", path) from None


def _write_ids_keeping_comments(path: Path, ids: list[str]) -> Path:
    """Set ``semantic_id`` on each gesture of a YAML file by a round trip that keeps its
    comments (ruamel.yaml)."""
    yaml = YAML(typ="rt")
    yaml.preserve_quotes = True
    yaml.width = 100
    document = yaml.load(read_text_document(path))
    for entry, code in zip(document["gestures"], ids, strict=True):
        if "semantic_id" in entry:
            entry["semantic_id"] = code
        else:  # after the id, where a reader looks for it
            position = list(entry).index("id") + 1 if "id" in entry else len(entry)
            entry.insert(position, "semantic_id", code)
    out = io.StringIO()
    yaml.dump(document, out)
    write_text_atomic(path, out.getvalue())
    return path
