"""Tokenizer ablation (Sec. 7.5): RVQ+Transformer, RVQ conv-only, single VQ+Transformer.

Each variant of the ``demo`` preset trains for the same wall-clock budget, one after the
other, then is evaluated on its held-out dev split; a JSON line per variant goes to
``OUT/results.jsonl`` and a Markdown table to stdout.

    python benchmarks/tokenizer_ablation.py --data seg:../shared/data/seg --minutes 8 \
        [--out runs/tokenizer-ablation] [--cache runs/tokenizer-demo/features_cache.safetensors]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from semgest.tokenizer.evaluate import evaluate_tokenizer
from semgest.tokenizer.train import CACHE_FILE, train_tokenizer

VARIANTS = {
    "rvq+transformer": {},
    "rvq conv-only": {"transformer": False},
    "vq+transformer": {"quantizer": "vq"},
}


def row(name: str, m: dict) -> str:
    dead = max(max(v) for v in m["dead_codes"].values())
    return (f"| {name} | {m['mpjpe_body_cm']:.2f} | {m['mpjpe_hands_cm']:.2f} | "
            f"{m['angle_error_deg']:.2f} | {m['jitter_ratio']:.2f} | {dead:.0%} | "
            f"{m.get('steps', '?')} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="seg:../shared/data/seg")
    ap.add_argument("--minutes", type=float, default=8.0)
    ap.add_argument("--out", default="runs/tokenizer-ablation")
    ap.add_argument("--cache", help="a features cache of the same data to start from")
    ap.add_argument("--only", nargs="*", help="variant names to run")
    args = ap.parse_args()
    out = Path(args.out)
    results = []
    for name, switches in VARIANTS.items():
        if args.only and name not in args.only:
            continue
        run = out / name.replace(" ", "-").replace("+", "-")
        if args.cache:
            run.mkdir(parents=True, exist_ok=True)
            for suffix in (".safetensors", ".json"):
                shutil.copy(Path(args.cache).with_suffix(suffix),
                            run / Path(CACHE_FILE).with_suffix(suffix))
        train_tokenizer(args.data, run, "demo", max_minutes=args.minutes, progress=False,
                        **switches)
        metrics = evaluate_tokenizer(run, args.data, "dev")
        metrics["steps"] = json.loads((run / "config.json").read_text())["step"]
        metrics["variant"] = name
        with (out / "results.jsonl").open("a", encoding="utf-8") as f:
            f.write(json.dumps(metrics) + "\n")
        results.append((name, metrics))
    print("| variant | body MPJPE cm | hands MPJPE cm | angle deg | jitter | max dead | steps |")
    print("|---|---|---|---|---|---|---|")
    for name, m in results:
        print(row(name, m))


if __name__ == "__main__":
    main()
