"""Our semantics-aware identifiers on SeG's 208 gestures, against SeG's official index.

    python benchmarks/identifiers_vs_official.py [SEG_DIR] [--seed N]

Prints the adjusted Rand index (ARI) between our clusters and the official ones at the
first digit and at the first two digits; for each scheme (ours; naive in decimal, as the
paper, and in base 4, whose prefix groups are as large as ours; the official index for
reference) the mean cosine similarity of gesture embeddings over pairs sharing
a 3-digit prefix against the mean over all pairs (what a random pair averages); and the
members of two of our 3-digit prefixes (the most and the median coherent). All 208 rows
of the sheet are used, with or without clips: identifiers depend only on the text.
SEG_DIR defaults to ../shared/data/seg beside the repository.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np
from sklearn.metrics import adjusted_rand_score

from semgest.data.readers import read_seg_inventory
from semgest.library.embedding import embed_texts, gesture_text
from semgest.library.identifiers import naive_identifiers, semantic_identifiers, tree_shape
from semgest.library.seg_import import SHEET_NAME, clean_text

DEFAULT_SEG = Path(__file__).resolve().parents[2] / "shared" / "data" / "seg"


def load_rows(seg_dir: Path) -> list[dict]:
    rows = list(read_seg_inventory(seg_dir / SHEET_NAME).values())
    for row in rows:
        row["text"] = gesture_text(row["label"], clean_text(row["description"]),
                                   clean_text(row["contextual_meaning"]))
    return rows


def prefix_groups(ids: list[str], length: int) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = defaultdict(list)
    for k, ident in enumerate(ids):
        groups[ident[:length]].append(k)
    return groups


def within_prefix_similarity(sim: np.ndarray, ids: list[str], length: int = 3) -> float:
    """Mean cosine similarity over all pairs of distinct gestures sharing a prefix."""
    values = [sim[a, b] for members in prefix_groups(ids, length).values()
              for i, a in enumerate(members) for b in members[i + 1:]]
    return float(np.mean(values)) if values else float("nan")


def all_pairs_similarity(sim: np.ndarray) -> float:
    upper = np.triu_indices(len(sim), k=1)
    return float(sim[upper].mean())


def group_coherence(sim: np.ndarray, members: list[int]) -> float:
    if len(members) < 2:
        return float("nan")
    block = sim[np.ix_(members, members)]
    return float(block[np.triu_indices(len(members), k=1)].mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seg_dir", nargs="?", type=Path, default=DEFAULT_SEG)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    rows = load_rows(args.seg_dir)
    emb = embed_texts([r["text"] for r in rows])
    sim = emb @ emb.T
    official = [r["index"] for r in rows]
    ours = semantic_identifiers(emb, seed=args.seed)
    other_seed = semantic_identifiers(emb, seed=args.seed + 1)
    branching, depth = tree_shape(len(rows))
    naive = naive_identifiers(len(rows), width=depth)
    # the same sequence numbers in base 4, so that its prefix groups have our groups' size
    naive_base4 = [np.base_repr(k, branching).zfill(depth) for k in range(len(rows))]
    print(f"{len(rows)} gestures, branching {branching}, depth {depth}, seed {args.seed}, "
          f"unique ids: {len(set(ours)) == len(ours)}")

    for length in (1, 2):
        ari = adjusted_rand_score([o[:length] for o in official], [s[:length] for s in ours])
        ari_naive = adjusted_rand_score([o[:length] for o in official],
                                        [s[:length] for s in naive])
        ari_seed = adjusted_rand_score([s[:length] for s in other_seed],
                                       [s[:length] for s in ours])
        print(f"ARI vs official, first {length} digit(s): ours {ari:.3f}   naive {ari_naive:.3f}"
              f"   (ours seed {args.seed} vs seed {args.seed + 1}: {ari_seed:.3f})")

    print(f"mean cosine similarity, all pairs (random pair): {all_pairs_similarity(sim):.3f}")
    schemes = (("ours", ours), ("naive", naive), ("naive b4", naive_base4),
               ("official", official))
    for name, ids in schemes:
        groups = prefix_groups(ids, 3)
        sizes = sorted({len(m) for m in groups.values()})
        print(f"  within a shared 3-digit prefix, {name:8s}: "
              f"{within_prefix_similarity(sim, ids):.3f}  ({len(groups)} prefixes, sizes {sizes})")

    groups = prefix_groups(ours, 3)
    ranked = sorted(groups, key=lambda p: -group_coherence(sim, groups[p]))
    for title, prefix in (("most coherent", ranked[0]), ("median", ranked[len(ranked) // 2])):
        members = groups[prefix]
        print(f"prefix {prefix} ({title}, mean similarity "
              f"{group_coherence(sim, members):.3f}):")
        for k in members:
            print(f"    {ours[k]} {rows[k]['label']:32s} official {official[k]}")


if __name__ == "__main__":
    main()
