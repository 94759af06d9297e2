"""Ground truth beside its tokenizer reconstruction: a contact sheet PNG and an MP4.

    python benchmarks/tokenizer_render.py --model runs/tokenizer-demo \
        --clip FINGERS_FIVE-2 [--data seg:../shared/data/seg] [--out runs/renders] [--no-video]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.tokenizer.evaluate import render_comparison


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--clip", required=True, help="clip name, e.g. FINGERS_FIVE-2")
    ap.add_argument("--data", default="seg:../shared/data/seg")
    ap.add_argument("--out", default="runs/renders")
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args()
    dataset = open_dataset(args.data)
    found = [s for s in dataset.sources if s.meta.get("name") == args.clip]
    if not found:
        raise SemgestError(f"no clip named {args.clip!r} in {args.data}")
    motion = dataset.load(found[0]).motion
    out = Path(args.out)
    video = None if args.no_video else out / f"{args.clip}.mp4"
    png = render_comparison(args.model, motion, out / f"{args.clip}.png", video, args.frames)
    print(png, video or "")


if __name__ == "__main__":
    main()
