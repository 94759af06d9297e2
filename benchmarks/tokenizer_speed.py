"""Encode + decode speed of a trained tokenizer for 60 s of real SeG motion on this CPU.

SeG clips are joined end to end into one 60 s motion at 60 fps; encode and decode are
timed separately (best of ``--repeats``) with the given number of torch threads.

    python benchmarks/tokenizer_speed.py --model runs/tokenizer-demo \
        [--data seg:../shared/data/seg] [--seconds 60] [--threads 1] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from semgest.data import open_dataset
from semgest.motion.motion import Motion
from semgest.tokenizer import GestureTokenizer


def joined_motion(data: str, seconds: float, fps: float) -> Motion:
    dataset = open_dataset(data)
    parts, frames = [], 0
    for source in dataset.sources:
        motion = dataset.load(source).motion.resample(fps)
        parts.append(motion)
        frames += motion.num_frames
        if frames >= seconds * fps:
            break
    n = round(seconds * fps)
    root = np.concatenate([m.root_translation for m in parts])[:n]
    rots = np.concatenate([m.rotations for m in parts])[:n]
    return Motion(parts[0].skeleton, fps, root, rots)


def best_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--data", default="seg:../shared/data/seg")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    tok = GestureTokenizer.from_pretrained(args.model)
    motion = joined_motion(args.data, args.seconds, tok.config.fps)
    tokens = tok.encode(motion)
    encode = best_time(lambda: tok.encode(motion), args.repeats)
    decode = best_time(lambda: tok.decode(tokens), args.repeats)
    print(json.dumps({
        "motion_seconds": motion.seconds, "tokens": len(tokens), "threads": args.threads,
        "encode_seconds": round(encode, 3), "decode_seconds": round(decode, 3),
        "encode_decode_seconds": round(encode + decode, 3),
        "realtime_factor": round(motion.seconds / (encode + decode), 1),
    }))


if __name__ == "__main__":
    main()
