"""Speed of the audio front end on 60 s of speech (targets: features < 1 s, alignment < 5 s).

The speech is the first 60 s of a real BEAT2 clip with the words of its TextGrid, or,
without ../shared/data, 60 s synthesised by the TTS. Each step runs once to warm up
(numba compilation, loading the voice), then is timed: best and median of ``--repeats``
runs, wall clock and process CPU time. Alignment time is split into the speech synthesis
of the transcript and the rest. Last, a 20-minute recording checks that feature memory
stays bounded (tracemalloc peak of numpy buffers).

    python benchmarks/audio_speed.py [--data ../shared/data/beat2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import soundfile as sf

from semgest.audio import align as align_mod
from semgest.audio.align import align
from semgest.audio.beats import audio_beats
from semgest.audio.features import audio_features
from semgest.audio.transcript import Words, read_transcript
from semgest.audio.tts import synthesize

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "beat2"
SECONDS = 60.0


def sixty_seconds_of_speech(data: Path, tmp: Path) -> tuple[Path, Words]:
    grid = data / "2_scott_0_2_2.TextGrid"
    wav = tmp / "speech60.wav"
    if grid.exists():
        y, sr = sf.read(grid.with_suffix(".wav"))
        sf.write(wav, y[: int(SECONDS * sr)], sr)
        words = Words([w for w in read_transcript(grid) if w.end <= SECONDS])
        return wav, Words.from_text(words.text)
    text = " ".join(["Every morning I walk to the station, buy a coffee, and read the news."] * 14)
    words = synthesize(text, wav, length_scale=1.2)
    kept = Words([w for w in words if w.end <= SECONDS])
    return wav, Words.from_text(kept.text)


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float, float]:
    """(best wall, median wall, median cpu) seconds over ``repeats`` runs after a warm-up."""
    fn()
    walls, cpus = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return min(walls), statistics.median(walls), statistics.median(cpus)


def line(name: str, result: tuple[float, float, float], target: float | None = None) -> str:
    best, med, cpu = result
    verdict = ""
    if target is not None:
        verdict = f"  (target < {target:g} s: {'ok' if best < target else 'MISSED'})"
    return f"{name:34s} best {best:5.2f} s  median {med:5.2f} s  cpu {cpu:5.2f} s{verdict}"


def synthesis_share(wav: Path, words: Words) -> tuple[float, float]:
    """(wall, cpu) seconds of one alignment spent synthesising the reference speech."""
    spent = []
    real = align_mod._synthetic_reference

    def timed_reference(*args, **kwargs):
        w0, c0 = time.perf_counter(), time.process_time()
        out = real(*args, **kwargs)
        spent.append((time.perf_counter() - w0, time.process_time() - c0))
        return out

    align_mod._synthetic_reference = timed_reference
    try:
        align(wav, words)
    finally:
        align_mod._synthetic_reference = real
    return spent[0]


def long_file_memory(tmp: Path, minutes: float = 20.0) -> tuple[float, float, int]:
    sr = 16000
    wav = tmp / "long.wav"
    rng = np.random.default_rng(0)
    with sf.SoundFile(wav, "w", sr, 1, "PCM_16") as f:
        for _ in range(int(minutes)):  # one minute at a time: the writer stays small too
            t = np.arange(60 * sr) / sr
            f.write((0.1 * rng.normal(size=len(t)) * (np.sin(3 * t) > 0)).astype(np.float32))
    tracemalloc.start()
    t0 = time.perf_counter()
    feats = audio_features(wav)
    took = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return took, peak / 2**20, len(feats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-long", action="store_true", help="skip the 20-minute file")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        wav, words = sixty_seconds_of_speech(args.data, tmp)
        print(f"speech: {sf.info(wav).duration:.1f} s, {len(words)} words ({wav.name})")
        print(line("audio_features (7.5 Hz, 48 cols)", timed(lambda: audio_features(wav),
                                                             args.repeats), 1.0))
        print(line("audio_beats", timed(lambda: audio_beats(wav), args.repeats)))
        print(line("align (synthesis + DTW)", timed(lambda: align(wav, words),
                                                    args.repeats), 5.0))
        wall, cpu = synthesis_share(wav, words)
        print(f"{'  of which synthesising the text':34s} wall {wall:5.2f} s  cpu {cpu:5.2f} s")
        if not args.skip_long:
            took, peak_mb, rows = long_file_memory(tmp)
            print(f"audio_features, 20-minute file: {took:.1f} s, {rows} rows, "
                  f"peak traced memory {peak_mb:.0f} MB (one 60 s chunk + margins + output)")


if __name__ == "__main__":
    main()
