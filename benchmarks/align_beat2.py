"""Forced-alignment accuracy: real BEAT2 speech, and the TTS's own speech.

Old and new reference voice side by side, in one run: ``old`` speaks the reference with
piper (``engine="piper"``, the default until issue 3), ``new`` with espeak-ng's library
(``engine="auto"``); ``--engines`` picks others (``espeak`` is the library too when it
loads).

1. For each BEAT2 clip, the words of its TextGrid (ground truth) are aligned to its wav
   as plain text; the error is |predicted start - true start| per word. The baseline
   spreads the words evenly from the first true word start to the last true word end.
2. A TTS sample (piper, as ``semgest tts`` writes it): its words.json (exact, from the
   synthesiser) against re-aligning its own wav with each reference, once at the voice's
   normal speed and once slowed by 25 %; the samples are left in ``--out`` for listening.

    python benchmarks/align_beat2.py [--data ../shared/data/beat2] [--out DIR]
        [--engines old=piper,new=auto]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

import numpy as np

from semgest.audio import align as align_mod
from semgest.audio.align import align
from semgest.audio.transcript import Words, read_transcript
from semgest.audio.tts import synthesize, words_json_path

TTS_TEXT = (
    "When I was a kid, my grandfather took me fishing every summer. We would wake up "
    "before dawn, pack some sandwiches, and drive out to the lake. Honestly, I never "
    "caught much, but I loved the quiet, the mist on the water, and his terrible jokes."
)

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "beat2"


def uniform_baseline(truth: Words) -> np.ndarray:
    """Word starts spread evenly from the first true start to the last true end (it is
    even told where the speech begins and ends)."""
    start, end = truth[0].start, truth[-1].end
    return start + (end - start) * np.arange(len(truth)) / len(truth)


def summary(errors_ms: np.ndarray) -> str:
    return f"median {np.median(errors_ms):6.1f} ms   p90 {np.percentile(errors_ms, 90):6.1f} ms"


def aligned_starts(wav: Path, words: Words, engine: str):
    """Word starts, the result, and (wall, cpu) seconds of aligning ``words`` to ``wav``."""
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        result = align(wav, Words.from_text(words.text), engine=engine)
    took = time.perf_counter() - t0, time.process_time() - c0
    return np.array([w.start for w in result.words]), result, took


def beat2_report(data: Path, engines: dict[str, str]) -> None:
    grids = sorted(data.glob("*.TextGrid"))
    if not grids:
        print(f"BEAT2: no TextGrids in {data}, skipped")
        return
    ours: dict[str, list] = {name: [] for name in engines}
    base = []
    for grid in grids:
        truth = read_transcript(grid)
        true_start = np.array([w.start for w in truth])
        print(f"{grid.stem}  {len(truth):3d} words")
        for name, engine in engines.items():
            starts, result, took = aligned_starts(grid.with_suffix(".wav"), truth, engine)
            err = 1000 * np.abs(starts - true_start)
            ours[name].append(err)
            print(f"    alignment {name} ({engine:5s}) {summary(err)}   confidence "
                  f"{result.confidence:.2f}   wall {took[0]:4.1f} s cpu {took[1]:4.1f} s   "
                  f"(against {result.reference})")
        err_base = 1000 * np.abs(uniform_baseline(truth) - true_start)
        base.append(err_base)
        print(f"    uniform                {summary(err_base)}")
    print(f"overall ({sum(len(e) for e in base)} words)")
    for name, engine in engines.items():
        print(f"    alignment {name} ({engine:5s}) {summary(np.concatenate(ours[name]))}")
    print(f"    uniform                {summary(np.concatenate(base))}")


def tts_report(out: Path, engines: dict[str, str]) -> None:
    for label, scale in (("normal speed", 1.0), ("slowed 25 %", 1.25)):
        wav = out / f"tts_sample_{scale:g}.wav"
        truth = synthesize(TTS_TEXT, wav, length_scale=scale)
        truth.save_json(words_json_path(wav))
        for name, engine in engines.items():
            result = align(wav, TTS_TEXT, engine=engine)
            err = 1000 * np.abs([p.start - t.start
                                 for p, t in zip(result.words, truth, strict=True)])
            print(f"TTS sample, {label}, reference {name} ({engine}): words.json vs "
                  f"re-alignment, {len(err)} words: {summary(err)}   confidence "
                  f"{result.confidence:.2f}   (against {result.reference}; {wav})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--out", type=Path, default=Path("/tmp/semgest_tts_sample"))
    parser.add_argument("--engines", default="old=piper,new=auto",
                        help="NAME=ENGINE,...: the reference voices to compare (auto, piper, "
                        "espeak)")
    args = parser.parse_args()
    engines = dict(item.split("=") for item in args.engines.split(","))
    for name, engine in engines.items():
        print(f"reference {name}: {engine} -> {align_mod._reference(engine).engine}")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    beat2_report(args.data, engines)
    args.out.mkdir(parents=True, exist_ok=True)
    tts_report(args.out, engines)
    print(f"load average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
