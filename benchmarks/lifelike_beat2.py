"""Lifelike motion on real speech: our synthesis beside a real speaker's capture.

    python benchmarks/lifelike_beat2.py [--model DIR] [--clips 0_2_2,0_3_3] [--save DIR] [--json]

For each BEAT2 scott clip (speech never used for calibration or training) the packaged
(or ``--model``) models synthesise motion three ways: with the clip's TextGrid, with its
words as plain ``--text`` (force-aligned), and from the audio alone (rhythm only). Each is
measured with :mod:`semgest.eval.motion_stats` against the speaker's own capture of
``0_1_1`` (the only clip with motion). ``shuffled`` is the rhythm-only motion of the audio
cut into 0.5 s pieces put in random order, scored against the real audio's beats: what
BeatAlign gives motion that does not follow this speech. Data: ../shared/data/beat2
(``SEMGEST_SHARED_DATA``).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import soundfile as sf

from semgest.audio.beats import audio_beats
from semgest.audio.transcript import read_transcript
from semgest.eval.metrics import beat_align
from semgest.eval.motion_stats import compare_statistics, motion_statistics
from semgest.motion.bvh import save_bvh
from semgest.motion.files import load_motion
from semgest.synth.models import load_models
from semgest.synth.options import SynthOptions
from semgest.synth.run import synthesize

DATA = Path(os.environ.get("SEMGEST_SHARED_DATA", Path(__file__).parents[2] / "shared/data"))
REFERENCE = "2_scott_0_1_1"
SHOWN = ("wrist_speed", "pose_variety", "hand_above_chest", "head_speed", "spine_angular_speed",
         "still_frames", "wrist_twist_max", "beat_align")


def shuffled_audio(wav: Path, out: Path, piece_s: float = 0.5, seed: int = 0) -> Path:
    audio, sr = sf.read(wav, dtype="float32")
    n = round(piece_s * sr)
    pieces = [audio[k:k + n] for k in range(0, len(audio), n)]
    order = np.random.default_rng(seed).permutation(len(pieces))
    sf.write(out, np.concatenate([pieces[k] for k in order]), sr)
    return out


def run_clip(models, clip: str, save: Path | None) -> dict:
    base = DATA / "beat2" / f"2_scott_{clip}"
    wav, grid = base.with_suffix(".wav"), base.with_suffix(".TextGrid")
    beats = audio_beats(wav)
    text = " ".join(w.word for w in read_transcript(grid))
    runs = {"textgrid": dict(transcript=grid), "text": dict(text=text), "rhythm": {}}
    out = {}
    for mode, given in runs.items():
        options = SynthOptions(semantic=bool(given), retriever="embedding")
        result = synthesize(wav, models=models, options=options, **given)
        out[mode] = motion_statistics(result.motion, beats)
        out[mode]["gestures"] = len(result.gestures)
        if save:
            save_bvh(result.motion.resample(30.0), save / f"{clip}_{mode}.bvh")
    with tempfile.TemporaryDirectory() as tmp:
        noise = synthesize(shuffled_audio(wav, Path(tmp) / "shuffled.wav"), models=models,
                           options=SynthOptions(semantic=False))
    out["shuffled_beat_align"] = float(beat_align(noise.motion, beats))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, help="model folder (default: the packaged demo)")
    parser.add_argument("--clips", default="0_2_2,0_3_3")
    parser.add_argument("--save", type=Path, help="write each motion here (BVH, 30 fps)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    ref_base = DATA / "beat2" / REFERENCE
    reference = motion_statistics(load_motion(ref_base.with_suffix(".npz")),
                                  audio_beats(ref_base.with_suffix(".wav")))
    if args.save:
        args.save.mkdir(parents=True, exist_ok=True)
    models = load_models(args.model)
    results = {clip: run_clip(models, clip, args.save) for clip in args.clips.split(",")}
    if args.json:
        print(json.dumps({"reference": reference, "clips": results}))
        return
    print("| clip | mode | gestures | " + " | ".join(SHOWN) + " |")
    print("|---|---|---|" + "---|" * len(SHOWN))
    print("| 0_1_1 capture | - | - | " + " | ".join(f"{reference[k]:.3g}" for k in SHOWN) + " |")
    for clip, res in results.items():
        for mode in ("textgrid", "text", "rhythm"):
            rows = compare_statistics(res[mode], reference)
            cells = [f"{rows[k]['value']:.3g} ({rows[k]['ratio']:.2f}x)" for k in SHOWN]
            print(f"| {clip} | {mode} | {res[mode]['gestures']} | " + " | ".join(cells) + " |")
        print(f"| {clip} | shuffled audio | - | BeatAlign {res['shuffled_beat_align']:.3f} |")


if __name__ == "__main__":
    main()
