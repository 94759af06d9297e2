"""Low-level matching on real motion: our library gestures searched in the SeG clips.

    python benchmarks/edit_similar.py [--tokenizer runs/tokenizer-demo-ft]
        [--base seg:../shared/data/seg] [--gestures thumbs_up,count_three,shrug]
        [--out /tmp/edit] [--hour]

Prints the top matches of a few gestures with distances, how often the best match of a
gesture with a SeG counterpart has that meaning (by SeG label; with and without centring),
the encode and search times, with ``--hour`` the time to search about an hour of motion,
and writes a contact sheet (library stroke, then the best matches) and a JSON summary.
SeG is licensed for research only: nothing of it is written into the repository.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from semgest.commands.library import matches_table
from semgest.data.readers import seg_label_key
from semgest.library import load_library
from semgest.similar.match import (
    EncodedMotion,
    MotionBase,
    centred_query,
    encode_base,
    encode_long,
    gesture_query,
    library_mean,
    search,
)
from semgest.similar.sheet import match_rows, render_rows
from semgest.tokenizer import GestureTokenizer

# Our gestures and the SeG labels that mean the same (from SeG_list.xlsx descriptions).
SAME_MEANING = {
    "thumbs_up": ["THUMB UP"], "thumbs_down": ["THUMB DOWN"],
    "count_one": ["FOREFINGER RAISE ONE", "FOREFINGER RAISE"], "count_two": ["HAND V-SIGN"],
    "count_three": ["FINGERS 'THREE'"], "count_five": ["FINGERS 'FIVE'"],
    "v_sign": ["HAND V-SIGN"], "shrug": ["SHOULDERS SHRUG", "HANDS SHRUG"],
    "stop_palm": ["PALM HALT"], "shush": ["MOUTH SILENCE"], "applause": ["HANDS APPLAUSE"],
    "wave_hello": ["HAND WAVE", "FINGERS WAVE"], "salute": ["FOREHEAD SALUTE"],
    "finger_wag": ["FOREFINGER WAG"], "beckon_finger": ["FINGERS BECKON"],
    "rub_hands": ["PALMS RUB"], "head_scratch": ["HEAD SCRATCH"],
    "facepalm": ["FOREHEAD SLAP", "FACE COVER"],
    "point_you": ["FOREFINGER POINT", "FOREFINGERS POINT FORWARD"],
    "point_back": ["THUMB POINT"], "point_head": ["TEMPLE TOUCH", "FOREHEAD FINGER TAP"],
    "hand_on_heart": ["HEART CLASP", "CHEST HOLD"], "call_me": ["HAND CALL"],
    "cover_mouth": ["MOUTH CLASP"], "ok_ring": ["HAND RING"], "money": ["FINGERTIPS RUB"],
    "thinking_chin": ["CHIN RUB"],
}


def same(label: str | None, gesture_id: str) -> bool:
    return seg_label_key(label or "") in {seg_label_key(s) for s in SAME_MEANING[gesture_id]}


def meaning_rates(tokenizer, library, base: MotionBase, centre: dict | None) -> dict:
    """Top-1 and top-5 same-meaning rates (one window per clip), and what chance gives."""
    top1, top5, chance1, chance5, hits = 0, 0, 0.0, 0.0, []
    for gid in SAME_MEANING:
        query = gesture_query(tokenizer, library, gid)
        if centre is not None:
            query = centred_query(query, centre, base)
        found = [same(m.label, gid) for m in search(base, query, top=5, max_per_file=1)]
        top1 += found[0]
        top5 += any(found)
        hits += [gid] if found[0] else []
        p = np.mean([same(m.meta.get("label"), gid) for m in base.motions])
        chance1 += p
        chance5 += 1 - (1 - p) ** 5
    n = len(SAME_MEANING)
    return {"gestures": n, "top1": top1 / n, "top5": top5 / n, "chance_top1": chance1 / n,
            "chance_top5": chance5 / n, "top1_hits": hits}


def hour_timing(tokenizer, library, base: MotionBase, spec: str, gesture: str) -> dict:
    """Search an hour: the base repeated, and one long motion made of its clips."""
    from semgest.data import open_dataset
    from semgest.motion import Motion

    query = gesture_query(tokenizer, library, gesture)
    reps = int(np.ceil(3600 / base.seconds))
    big = MotionBase(base.motions * reps, base.fingerprint, spec)
    started, cpu = time.perf_counter(), time.process_time()
    search(big, query, top=10)
    repeated_s, repeated_cpu = time.perf_counter() - started, time.process_time() - cpu
    dataset = open_dataset(spec)
    clips = [dataset.load(s).motion for s in dataset.sources]
    skeleton, fps = clips[0].skeleton, clips[0].fps
    clips = [c for c in clips if c.skeleton.names == skeleton.names and c.fps == fps] * reps
    long = Motion(skeleton, fps, np.concatenate([c.root_translation for c in clips]),
                  np.concatenate([c.rotations for c in clips]))
    started, cpu = time.perf_counter(), time.process_time()
    latents = encode_long(tokenizer, long)
    encode_s, encode_cpu = time.perf_counter() - started, time.process_time() - cpu
    rate = tokenizer.config.fps / tokenizer.config.downsample
    single = MotionBase([EncodedMotion("long", "long", latents, rate, long.seconds)],
                        base.fingerprint, "long")
    started, cpu = time.perf_counter(), time.process_time()
    search(single, query, top=10)
    single_s, single_cpu = time.perf_counter() - started, time.process_time() - cpu
    return {"repeated_base_seconds": big.seconds, "repeated_base_clips": len(big.motions),
            "repeated_search_s": repeated_s, "repeated_search_cpu_s": repeated_cpu,
            "long_motion_seconds": long.seconds, "long_encode_s": encode_s,
            "long_encode_cpu_s": encode_cpu, "long_search_s": single_s,
            "long_search_cpu_s": single_cpu}


def main() -> None:
    import torch

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tokenizer", default="runs/tokenizer-demo-ft")
    ap.add_argument("--base", default="seg:../shared/data/seg")
    ap.add_argument("--gestures", default="thumbs_up,count_three,shrug")
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--sheet-rows", type=int, default=3, help="matches per gesture on the sheet")
    ap.add_argument("--out", default="/tmp/edit")
    ap.add_argument("--hour", action="store_true", help="also time an hour of motion")
    args = ap.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    tokenizer = GestureTokenizer.from_pretrained(args.tokenizer)
    library = load_library()
    cpu = time.process_time()
    base = encode_base(tokenizer, args.base)
    cpu = time.process_time() - cpu
    print(f"base {args.base}: {len(base.motions)} clips, {base.seconds / 60:.1f} min, "
          f"loaded + encoded in {base.encode_seconds:.1f} s ({cpu:.1f} s CPU)")
    summary: dict = {"base": args.base, "tokenizer": args.tokenizer,
                     "base_seconds": base.seconds, "base_clips": len(base.motions),
                     "encode_s": base.encode_seconds, "encode_cpu_s": cpu, "gestures": {}}
    centre = library_mean(tokenizer, library)
    rows = []
    for gid in args.gestures.split(","):
        query = gesture_query(tokenizer, library, gid)
        for mode, q in (("raw", query), ("centred", centred_query(query, centre, base))):
            started = time.perf_counter()
            matches = search(base, q, top=args.top, max_per_file=1)
            took = time.perf_counter() - started
            print(f"\n{gid} ({library.get(gid).label}), {mode}: searched in {took * 1000:.0f} ms")
            print(matches_table(matches))
            summary["gestures"].setdefault(gid, {})[mode] = {
                "search_s": took, "matches": [m.to_dict() for m in matches],
                "best_same_meaning": same(matches[0].label, gid) if gid in SAME_MEANING else None}
            if mode == "raw":
                rows += match_rows(library, gid, matches[:args.sheet_rows], query.window)
    sheet = render_rows(rows, out / "similar_sheet.png", tile=150)
    print(f"\ncontact sheet: {sheet}")
    for name, c in (("raw", None), ("centred", centre)):
        rates = meaning_rates(tokenizer, library, base, c)
        summary[f"same_meaning_{name}"] = rates
        print(f"same meaning ({name}, {rates['gestures']} gestures with a SeG counterpart): "
              f"best {rates['top1']:.1%} (chance {rates['chance_top1']:.1%}), "
              f"in top 5 {rates['top5']:.1%} (chance {rates['chance_top5']:.1%}); "
              f"best right for {', '.join(rates['top1_hits'])}")
    if args.hour:
        timing = hour_timing(tokenizer, library, base, args.base, args.gestures.split(",")[0])
        summary["hour"] = timing
        print(f"hour: base repeated to {timing['repeated_base_seconds'] / 60:.0f} min "
              f"({timing['repeated_base_clips']} clips) searched in "
              f"{timing['repeated_search_s']:.2f} s ({timing['repeated_search_cpu_s']:.2f} s CPU);"
              f" one {timing['long_motion_seconds'] / 60:.0f}-min motion encoded in "
              f"{timing['long_encode_s']:.1f} s ({timing['long_encode_cpu_s']:.1f} s CPU), "
              f"searched in {timing['long_search_s']:.3f} s")
    (out / "similar.json").write_text(json.dumps(summary, indent=1, default=float))
    print(f"wrote {out / 'similar.json'}")


if __name__ == "__main__":
    main()
