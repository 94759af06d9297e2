"""Procedural co-speech motion beside a real speaker's, on that speaker's own speech.

    python benchmarks/procedural_calibration.py [CLIP] [--styles N] [--json]

CLIP defaults to BEAT2 scott 0_1_1 in ../shared/data/beat2 (SEMGEST_SHARED_DATA), the
clip whose summary statistics calibrate :mod:`semgest.data.procedural`. For each of N
random speaker styles the procedural motion of the clip's speech and word timings is
measured with :mod:`semgest.eval.motion_stats`; the table gives the mean over styles
beside the capture (when the clip has one). Only statistics of the real data are used.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from semgest.audio.beats import audio_beats
from semgest.audio.io import ANALYSIS_SR, load_audio
from semgest.audio.transcript import read_transcript
from semgest.data.procedural import loudness_envelope, procedural_motion, random_style
from semgest.eval.motion_stats import compare_statistics, motion_statistics, statistics_table
from semgest.motion.files import load_motion

DATA = Path(os.environ.get("SEMGEST_SHARED_DATA", Path(__file__).parents[2] / "shared/data"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("clip", nargs="?", default=str(DATA / "beat2/2_scott_0_1_1"))
    parser.add_argument("--styles", type=int, default=4)
    parser.add_argument("--reference", help="capture to compare with (default: CLIP.npz)")
    parser.add_argument("--save", type=Path, help="write the first style's motion here (BVH)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    clip = Path(args.clip)
    wav = clip.with_suffix(".wav")
    words = read_transcript(clip.with_suffix(".TextGrid"))
    audio, sr = load_audio(wav), ANALYSIS_SR
    beats = audio_beats(wav)
    loud = loudness_envelope(audio, sr)
    seconds = len(audio) / sr
    rng = np.random.default_rng(0)
    runs = []
    for k in range(args.styles):
        motion, _ = procedural_motion(words, beats, loud, random_style(rng, f"s{k}"), seconds,
                                      seed=k)
        if k == 0 and args.save:
            from semgest.motion.bvh import save_bvh
            save_bvh(motion, args.save)
        runs.append(motion_statistics(motion, beats))
    mean = {name: float(np.mean([r[name] for r in runs])) for name in runs[0]}
    ref_path = Path(args.reference) if args.reference else clip.with_suffix(".npz")
    ref = motion_statistics(load_motion(ref_path), beats) if ref_path.is_file() else None
    rows = compare_statistics(mean, ref)
    if args.json:
        print(json.dumps(rows))
    else:
        print(statistics_table(rows, (f"procedural ({args.styles} styles)", ref_path.name)))


if __name__ == "__main__":
    main()
