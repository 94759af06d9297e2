"""Forced-alignment accuracy: real BEAT2 speech, and the TTS's own speech.

1. For each BEAT2 clip, the words of its TextGrid (ground truth) are aligned to its wav
   as plain text; the error is |predicted start - true start| per word. The baseline
   spreads the words evenly from the first true word start to the last true word end.
   Old and new code side by side on the same synthetic reference (synthesised once per
   clip): ``old`` warps with ``librosa.sequence.dtw``, ``new`` with the GIL-free kernel
   (path and null model on two threads); both must give the same errors.
2. A TTS sample: its words.json (exact, from the synthesiser) against re-aligning its own
   wav, once at the voice's normal speed and once slowed by 25 %; the sample is left in
   ``--out`` for listening.

    python benchmarks/align_beat2.py [--data ../shared/data/beat2] [--out DIR] [--engine E]
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from semgest.audio import align as align_mod
from semgest.audio.align import align
from semgest.audio.transcript import Words, read_transcript
from semgest.audio.tts import pick_engine, synthesize, words_json_path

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


def beat2_report(data: Path, engine: str) -> None:
    grids = sorted(data.glob("*.TextGrid"))
    if not grids:
        print(f"BEAT2: no TextGrids in {data}, skipped")
        return
    ours: dict[str, list] = {"old": [], "new": []}
    base = []
    for grid in grids:
        wav = grid.with_suffix(".wav")
        truth = read_transcript(grid)
        true_start = np.array([w.start for w in truth])
        t0, c0 = time.perf_counter(), time.process_time()
        reference = align_mod._synthetic_reference(Words.from_text(truth.text), engine)
        synth_took = time.perf_counter() - t0, time.process_time() - c0
        real_reference = align_mod._synthetic_reference
        align_mod._synthetic_reference = lambda words, engine, ref=reference: ref
        try:
            lines = []
            for name, block_path in (("old", align_mod._block_path_librosa),
                                     ("new", align_mod._block_path)):
                saved, align_mod._block_path = align_mod._block_path, block_path
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    with warnings.catch_warnings(record=True):
                        warnings.simplefilter("always")
                        result = align(wav, Words.from_text(truth.text), engine=engine)
                finally:
                    align_mod._block_path = saved
                took = time.perf_counter() - t0, time.process_time() - c0
                err = 1000 * np.abs(np.array([w.start for w in result.words]) - true_start)
                ours[name].append(err)
                lines.append(f"    alignment {name}  {summary(err)}   confidence "
                             f"{result.confidence:.2f}   rest wall {took[0]:4.1f} s "
                             f"cpu {took[1]:4.1f} s")
        finally:
            align_mod._synthetic_reference = real_reference
        err_base = 1000 * np.abs(uniform_baseline(truth) - true_start)
        base.append(err_base)
        print(f"{grid.stem}  {len(truth):3d} words  synthesis wall {synth_took[0]:4.1f} s "
              f"cpu {synth_took[1]:4.1f} s (shared by old and new)")
        print("\n".join(lines))
        print(f"    uniform        {summary(err_base)}")
    print(f"overall ({sum(len(e) for e in base)} words)")
    for name in ("old", "new"):
        print(f"    alignment {name}  {summary(np.concatenate(ours[name]))}")
    print(f"    uniform        {summary(np.concatenate(base))}")


def tts_report(out: Path, engine: str) -> None:
    for label, scale in (("normal speed", 1.0), ("slowed 25 %", 1.25)):
        wav = out / f"tts_sample_{scale:g}.wav"
        truth = synthesize(TTS_TEXT, wav, engine=engine, length_scale=scale)
        truth.save_json(words_json_path(wav))
        result = align(wav, TTS_TEXT, engine=engine)
        err = 1000 * np.abs([p.start - t.start for p, t in zip(result.words, truth, strict=True)])
        print(f"TTS sample, {label}: words.json vs re-alignment of its wav, {len(err)} words: "
              f"{summary(err)}   confidence {result.confidence:.2f}   ({wav})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--out", type=Path, default=Path("/tmp/semgest_tts_sample"))
    parser.add_argument("--engine", default="auto", help="TTS for the reference: auto, "
                        "piper, espeak (the fallback)")
    args = parser.parse_args()
    print(f"reference voice: {pick_engine(args.engine)}")
    beat2_report(args.data, args.engine)
    args.out.mkdir(parents=True, exist_ok=True)
    tts_report(args.out, args.engine)


if __name__ == "__main__":
    main()
