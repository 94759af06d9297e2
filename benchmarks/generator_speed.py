"""Speed of generating 60 s of tokens, with and without the KV cache, in one run.

    python benchmarks/generator_speed.py [--preset demo] [--seconds 60] [--threads 1]

The weights are random: speed does not depend on training (the same ops run either way).
Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np
import torch

from semgest.generator import GestureGenerator, get_preset
from semgest.generator.sampling import SamplingStats


def timed_generate(gen: GestureGenerator, feats: np.ndarray, use_cache: bool) -> dict:
    stats = SamplingStats()
    start = time.perf_counter()
    tokens = gen.generate(feats, seed=0, use_cache=use_cache, stats=stats)
    seconds = time.perf_counter() - start
    return {"seconds": round(seconds, 3), "steps_per_second": round(len(tokens) / seconds, 1),
            "prefills": stats.prefills, "peak_window": stats.peak_window,
            "body": tokens.body, "hands": tokens.hands}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="demo")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cfg = get_preset(args.preset).model
    gen = GestureGenerator(cfg)
    steps = round(args.seconds * cfg.token_rate)
    feats = np.random.default_rng(0).normal(size=(steps, cfg.audio_dim)).astype(np.float32)
    gen.generate(feats[:cfg.block_size])  # warm-up
    cached = timed_generate(gen, feats, use_cache=True)
    plain = timed_generate(gen, feats, use_cache=False)
    same = bool(np.array_equal(cached.pop("body"), plain.pop("body"))
                and np.array_equal(cached.pop("hands"), plain.pop("hands")))
    params = sum(p.numel() for p in gen.model.parameters())
    print(json.dumps({
        "preset": args.preset, "parameters": params, "audio_seconds": args.seconds,
        "token_steps": steps, "levels_per_step": cfg.levels, "block_size": cfg.block_size,
        "threads": args.threads, "cpu": platform.processor() or platform.machine(),
        "kv_cache": cached, "no_cache": plain, "same_tokens": same,
        "speedup": round(plain["seconds"] / cached["seconds"], 2),
    }, indent=1))


if __name__ == "__main__":
    main()
