"""Forced alignment's speed and accuracy by where the espeak-ng library comes from.

Each variant runs in its own process (two copies of libespeak-ng must not share one), on
the BEAT2 clips (TextGrid words as plain text against the wav), side by side:

* ``none``: neither the pip package nor the system library is visible, so alignment
  falls back to piper's voice (what a machine without the Debian package got before);
* ``system``: the Debian package's libespeak-ng only (the pip package hidden);
* ``pip``: the copy bundled in ``espeakng-loader`` only (the system library hidden).

Hiding is done inside the benchmark's own process by filtering
:func:`semgest.audio.tts.espeak_library_locations`; nothing is uninstalled.

    python benchmarks/align_speed.py [--data ../shared/data/beat2] [--variants none,system,pip]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from semgest.audio import tts
from semgest.audio.align import align
from semgest.audio.io import audio_info
from semgest.audio.transcript import Words, read_transcript

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "beat2"
VARIANTS = ("none", "system", "pip")


def _restrict_library(variant: str) -> None:
    """Make only the variant's libespeak-ng visible to :mod:`semgest.audio.tts`."""
    pip_dir = (str(Path(tts.espeakng_loader.__file__).parent)
               if tts.espeakng_loader is not None else None)
    every = tts.espeak_library_locations()

    def is_pip(path: str) -> bool:
        return pip_dir is not None and path.startswith(pip_dir)

    keep = {"none": [], "system": [loc for loc in every if not is_pip(loc[0])],
            "pip": [loc for loc in every if is_pip(loc[0])]}[variant]
    tts.espeak_library_locations = lambda: list(keep)
    tts._espeak_library.cache_clear()


def run_variant(variant: str, data: Path) -> dict:
    _restrict_library(variant)
    library = tts._espeak_library()
    errors, wall, cpu, audio_s, references = [], 0.0, 0.0, 0.0, set()
    for grid in sorted(data.glob("*.TextGrid")):
        wav = grid.with_suffix(".wav")
        truth = read_transcript(grid)
        t0, c0 = time.perf_counter(), time.process_time()
        with warnings.catch_warnings(record=True):
            warnings.simplefilter("always")
            result = align(wav, Words.from_text(truth.text))
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        audio_s += audio_info(wav).duration
        references.add(result.reference)
        errors.append(1000 * np.abs([p.start - t.start for p, t in
                                     zip(result.words, truth, strict=True)]))
    err = np.concatenate(errors)
    return {"variant": variant, "library": None if library is None else library.path,
            "reference": ",".join(sorted(references)), "audio_s": audio_s,
            "wall_per_60s": 60 * wall / audio_s, "cpu_per_60s": 60 * cpu / audio_s,
            "median_ms": float(np.median(err)), "p90_ms": float(np.percentile(err, 90)),
            "words": len(err)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--variant", choices=VARIANTS, help=argparse.SUPPRESS)  # child run
    args = parser.parse_args()
    if args.variant:
        print(json.dumps(run_variant(args.variant, args.data)))
        return
    print(f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'variant':8s} {'reference':10s} {'wall s/60 s':>11s} {'cpu s/60 s':>10s} "
          f"{'median ms':>9s} {'p90 ms':>7s}  library")
    for variant in args.variants.split(","):
        done = subprocess.run([sys.executable, __file__, "--data", str(args.data),
                               "--variant", variant], capture_output=True, text=True,
                              check=True)
        r = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"{r['variant']:8s} {r['reference']:10s} {r['wall_per_60s']:11.2f} "
              f"{r['cpu_per_60s']:10.2f} {r['median_ms']:9.1f} {r['p90_ms']:7.1f}  "
              f"{r['library']}  ({r['words']} words, {r['audio_s']:.0f} s of audio)")


if __name__ == "__main__":
    main()
