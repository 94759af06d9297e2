"""BVH parsing speed: semgest's ``load_bvh`` against ``bvhio`` on the same clips, plus FK.

    python benchmarks/bvh_parse.py [PATH] [--limit N] [--json]

PATH defaults to ``../shared/data/seg/bvh`` beside the repository. Targets: semgest at
least 5x faster than bvhio, forward kinematics over every frame in under 2 s.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from semgest.motion import load_bvh

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DIR = REPO.parent / "shared" / "data" / "seg" / "bvh"
TARGET_RATIO = 5.0
TARGET_FK_SECONDS = 2.0
T = TypeVar("T")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path", nargs="?", type=Path, default=DEFAULT_DIR, help="folder of .bvh")
    ap.add_argument("--limit", type=int, default=None, help="only the first N clips")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    return ap.parse_args(argv)


def clip_paths(folder: Path, limit: int | None) -> list[Path]:
    paths = sorted(folder.glob("*.bvh"))
    if not paths:
        sys.exit(f"no .bvh files in {folder}")
    return paths[:limit] if limit else paths


def warm_disk_cache(paths: list[Path]) -> None:
    """Read every file once so that neither parser pays for a cold disk cache."""
    for p in paths:
        p.read_bytes()


def timed(fn: Callable[[], T]) -> tuple[float, float, T]:
    """Wall and CPU seconds of ``fn()``, and its result. CPU time is the steadier figure
    on a shared machine; the targets are judged on wall time."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn()
    return time.perf_counter() - wall, time.process_time() - cpu, result


def parse_semgest(paths: list[Path]) -> list:
    return [load_bvh(p) for p in paths]


def parse_bvhio(paths: list[Path]) -> int:
    """bvhio's ``readAsBvh``: its plain parse into joints and keyframe poses, no conversion
    to its transform hierarchy (``readAsHierarchy`` does that on top, and is slower)."""
    import bvhio

    return sum(bvhio.readAsBvh(str(p)).FrameCount for p in paths)


def all_positions(motions: list) -> None:
    for m in motions:
        m.positions()


def run(paths: list[Path]) -> dict:
    warm_disk_cache(paths)
    ours_s, ours_cpu, motions = timed(lambda: parse_semgest(paths))
    theirs_s, theirs_cpu, theirs_frames = timed(lambda: parse_bvhio(paths))
    fk_s, fk_cpu, _ = timed(lambda: all_positions(motions))
    frames = sum(m.num_frames for m in motions)
    if theirs_frames != frames:
        sys.exit(f"frame totals disagree: semgest {frames}, bvhio {theirs_frames}")
    return {
        "clips": len(paths),
        "frames": frames,
        "semgest_s": ours_s,
        "semgest_cpu_s": ours_cpu,
        "semgest_clips_per_s": len(paths) / ours_s,
        "bvhio_s": theirs_s,
        "bvhio_cpu_s": theirs_cpu,
        "bvhio_clips_per_s": len(paths) / theirs_s,
        "speedup": theirs_s / ours_s,
        "fk_s": fk_s,
        "fk_cpu_s": fk_cpu,
    }


def report(r: dict) -> str:
    ok_ratio = "ok" if r["speedup"] >= TARGET_RATIO else "BELOW TARGET"
    ok_fk = "ok" if r["fk_s"] < TARGET_FK_SECONDS else "OVER TARGET"
    return "\n".join(
        [
            f"clips: {r['clips']}, frames: {r['frames']}",
            f"semgest load_bvh: {r['semgest_s']:8.3f} s (cpu {r['semgest_cpu_s']:.3f} s)"
            f"  {r['semgest_clips_per_s']:8.1f} clips/s",
            f"bvhio readAsBvh:  {r['bvhio_s']:8.3f} s (cpu {r['bvhio_cpu_s']:.3f} s)"
            f"  {r['bvhio_clips_per_s']:8.1f} clips/s",
            f"speedup: {r['speedup']:.1f}x (target >= {TARGET_RATIO:.0f}x: {ok_ratio})",
            f"FK Motion.positions() over all {r['frames']} frames: {r['fk_s']:.3f} s"
            f" (cpu {r['fk_cpu_s']:.3f} s; target < {TARGET_FK_SECONDS:.0f} s: {ok_fk})",
        ]
    )


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    result = run(clip_paths(args.path, args.limit))
    print(json.dumps(result, indent=2) if args.json else report(result))


if __name__ == "__main__":
    main()
