"""Speed of generating 60 s of tokens: reference vs fast sampler, with and without KV cache.

    python benchmarks/generator_speed.py [--preset demo] [--seconds 60] [--threads 1 2]
                                         [--repeats 3]

Four variants side by side, interleaved in every repeat so that load on the shared CPU hits
them alike: the reference module path without the cache (``ref_no_cache``, the old path)
and with it (``ref_cache``), and the fast path (``sampling.FastSampler``: static KV cache,
pre-fetched weights; what ``generate`` runs) with the cache (``fast_cache``) and without
(``fast_no_cache``). Each
reports the median over repeats of wall seconds and of this process's CPU seconds (less
sensitive to other jobs on the machine), plus the load average around the run. The weights
are random (an untrained model runs the same ops as a trained one) and so is the audio.
Prints a side-by-side table, then (``--json``) one JSON object; ``same_tokens`` says
whether all variants gave identical codes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
import torch

from semgest.generator import GestureGenerator, get_preset
from semgest.generator.sampling import SamplingStats

VARIANTS = {  # name: (fast, use_cache)
    "ref_no_cache": (False, False),
    "ref_cache": (False, True),
    "fast_cache": (True, True),
    "fast_no_cache": (True, False),
}


def timed_generate(gen: GestureGenerator, feats: np.ndarray, fast: bool, use_cache: bool):
    stats = SamplingStats()
    wall, cpu = time.perf_counter(), time.process_time()
    tokens = gen.generate(feats, seed=0, use_cache=use_cache, fast=fast, stats=stats)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return wall, cpu, stats, np.concatenate([tokens.body, tokens.hands])


def run(gen: GestureGenerator, feats: np.ndarray, repeats: int) -> dict:
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in VARIANTS}
    codes, stats = {}, {}
    for _ in range(repeats):
        for name, variant in VARIANTS.items():
            wall, cpu, stats[name], codes[name] = timed_generate(gen, feats, *variant)
            times[name].append((wall, cpu))
    out = {}
    for name, runs in times.items():
        wall = statistics.median(w for w, _ in runs)
        out[name] = {"seconds": round(wall, 3),
                     "cpu_seconds": round(statistics.median(c for _, c in runs), 3),
                     "all_seconds": [round(w, 2) for w, _ in runs],
                     "steps_per_second": round(len(feats) / wall, 1),
                     "prefills": stats[name].prefills, "peak_window": stats[name].peak_window}
    ref = codes["ref_no_cache"]
    out["same_tokens"] = all(np.array_equal(ref, c) for c in codes.values())
    out["speedup_vs_ref_no_cache"] = {name: round(out["ref_no_cache"]["seconds"]
                                                  / out[name]["seconds"], 2)
                                      for name in VARIANTS}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="demo")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--threads", type=int, nargs="+", default=[1])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="also print the full JSON object")
    args = ap.parse_args()
    torch.manual_seed(0)
    cfg = get_preset(args.preset).model
    gen = GestureGenerator(cfg)
    steps = round(args.seconds * cfg.token_rate)
    feats = np.random.default_rng(0).normal(size=(steps, cfg.audio_dim)).astype(np.float32)
    result = {
        "preset": args.preset, "parameters": sum(p.numel() for p in gen.model.parameters()),
        "audio_seconds": args.seconds, "token_steps": steps, "levels_per_step": cfg.levels,
        "block_size": cfg.block_size, "repeats": args.repeats,
        "cpu": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
        "load_average_before": [round(x, 2) for x in os.getloadavg()],
    }
    for threads in args.threads:
        torch.set_num_threads(threads)
        for fast in (False, True):  # warm-up
            gen.generate(feats[:cfg.block_size + 2], fast=fast)
        result[f"threads_{threads}"] = run(gen, feats, args.repeats)
    result["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    print(f"{args.preset} preset, {result['parameters']} parameters: {steps} steps "
          f"({args.seconds:g} s) x {cfg.levels} levels, median of {args.repeats}; "
          f"load average {result['load_average_before'][0]} -> "
          f"{result['load_average_after'][0]} on {result['cpu_count']} cores")
    print(f"{'threads':>7}  {'variant':<14}{'wall s':>8}{'cpu s':>8}{'steps/s':>9}"
          f"{'vs old':>8}  {'prefills':>8}  runs (wall s)")
    for threads in args.threads:
        res = result[f"threads_{threads}"]
        for name in VARIANTS:
            r = res[name]
            print(f"{threads:>7}  {name:<14}{r['seconds']:>8.2f}{r['cpu_seconds']:>8.2f}"
                  f"{r['steps_per_second']:>9.1f}{res['speedup_vs_ref_no_cache'][name]:>7.2f}x"
                  f"  {r['prefills']:>8}  {r['all_seconds']}")
        print(f"{threads:>7}  same tokens in all variants: {res['same_tokens']}")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
