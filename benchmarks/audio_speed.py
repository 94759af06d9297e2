"""Speed of the audio front end on 60 s of speech (targets: features < 1 s, alignment < 5 s).

Old and new side by side, in one run, so that machine load hits both alike:

* features: ``old`` is the plain librosa computation (mel and constant-Q filter bases
  rebuilt on every call, ``features._frame_features_reference``), ``new`` the cached
  bases (``features._frame_features``); the two must give the same values.
* alignment: ``old`` speaks the reference with piper (``engine="piper"``, the default
  until issue 3), ``new`` with espeak-ng's library (``engine="auto"``). Both warp with
  the GIL-free DTW kernel; their word times differ a little (accuracy:
  ``benchmarks/align_beat2.py``).
* beats: unchanged, one row.

*First call* is a fresh interpreter doing one call (importing and loading what it needs
lazily: librosa, scipy.signal, numba's cached code, the voice); *steady state* is
the same call repeated in one process after a warm-up. Each figure is the median of
``--repeats`` runs (old and new alternating), wall clock and process CPU time (all
threads). On a machine shared with other work the wall clock is what the scheduler
grants, so compare old with new in the same run, and CPU with CPU.

The speech is the first 60 s of a real BEAT2 clip with the words of its TextGrid, or,
without ../shared/data, 60 s synthesised by the TTS. Last, a 20-minute recording checks
that feature memory stays bounded (tracemalloc peak of numpy buffers).

    python benchmarks/audio_speed.py [--data ../shared/data/beat2] [--repeats 3]
        [--first-call-repeats 3] [--skip-long]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import soundfile as sf

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "beat2"
SECONDS = 60.0
TASKS = ("features", "beats", "align")


@contextlib.contextmanager
def variant(name: str) -> Iterator[None]:
    """Run the ``old`` or ``new`` features inside the block (alignment: see
    :data:`ALIGN_ENGINE`)."""
    from semgest.audio import features as feat_mod

    saved = feat_mod._frame_features
    if name == "old":
        feat_mod._frame_features = feat_mod._frame_features_reference
    try:
        yield
    finally:
        feat_mod._frame_features = saved


ALIGN_ENGINE = {"old": "piper", "new": "auto"}  # the reference voice of each variant


def task_fn(task: str, wav: Path, text: str, name: str = "new") -> Callable[[], object]:
    if task == "features":
        from semgest.audio.features import audio_features
        return lambda: audio_features(wav)
    if task == "beats":
        from semgest.audio.beats import audio_beats
        return lambda: audio_beats(wav)
    from semgest.audio.align import align
    return lambda: align(wav, text, engine=ALIGN_ENGINE[name])


def measure(fn: Callable[[], object]) -> tuple[float, float]:
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def child(task: str, name: str, wav: Path, text_file: Path) -> None:
    """One first call in this fresh interpreter; prints its (wall, cpu) as JSON."""
    warnings.simplefilter("ignore")
    w0, c0 = time.perf_counter(), time.process_time()
    fn = task_fn(task, wav, text_file.read_text(encoding="utf-8"), name)
    with variant(name):
        imports = (time.perf_counter() - w0, time.process_time() - c0)
        call = measure(fn)
    print(json.dumps({"imports": imports, "call": call}))


def first_calls(task: str, names: list[str], wav: Path, text_file: Path, repeats: int
                ) -> dict[str, tuple[float, float]]:
    runs: dict[str, list] = {n: [] for n in names}
    for _ in range(repeats):
        for name in names:
            out = subprocess.run([sys.executable, __file__, "--child", task, name, str(wav),
                                  str(text_file)], capture_output=True, text=True, check=True)
            runs[name].append(json.loads(out.stdout.strip().splitlines()[-1])["call"])
    return {n: tuple(np.median(np.array(r), axis=0)) for n, r in runs.items()}


def steady(task: str, names: list[str], wav: Path, text: str, repeats: int
           ) -> dict[str, tuple[float, float]]:
    fns = {name: task_fn(task, wav, text, name) for name in names}
    for name in names:
        with variant(name):
            fns[name]()  # warm-up
    runs: dict[str, list] = {n: [] for n in names}
    for _ in range(repeats):
        for name in names:
            with variant(name):
                runs[name].append(measure(fns[name]))
    return {n: tuple(np.median(np.array(r), axis=0)) for n, r in runs.items()}


def report(task: str, label: str, first: dict, warm: dict, target: float | None) -> None:
    for name in first:
        (fw, fc), (sw, sc) = first[name], warm[name]
        verdict = ""
        if target is not None:
            verdict = f"  target < {target:g} s wall: {'ok' if sw < target else 'MISSED'}"
        print(f"{label:24s} {name:3s}  first call wall {fw:6.2f} cpu {fc:6.2f}   "
              f"steady wall {sw:6.2f} cpu {sc:6.2f}{verdict}")
    if {"old", "new"} <= first.keys():
        print(f"{'':24s} new/old steady cpu {warm['new'][1] / warm['old'][1]:.2f}, "
              f"wall {warm['new'][0] / warm['old'][0]:.2f}")


def sixty_seconds_of_speech(data: Path, tmp: Path) -> tuple[Path, str]:
    from semgest.audio.transcript import Words, read_transcript
    from semgest.audio.tts import synthesize

    grid = data / "2_scott_0_2_2.TextGrid"
    wav = tmp / "speech60.wav"
    if grid.exists():
        y, sr = sf.read(grid.with_suffix(".wav"))
        sf.write(wav, y[: int(SECONDS * sr)], sr)
        return wav, Words([w for w in read_transcript(grid) if w.end <= SECONDS]).text
    text = " ".join(["Every morning I walk to the station, buy a coffee, and read the news."] * 14)
    words = synthesize(text, wav, length_scale=1.2)
    return wav, Words([w for w in words if w.end <= SECONDS]).text


def synthesis_share(wav: Path, text: str, engine: str) -> tuple[float, float]:
    """(wall, cpu) seconds of one alignment spent synthesising the reference speech."""
    from semgest.audio import align as align_mod

    spent = []
    real = align_mod._synthetic_reference

    def timed_reference(*args, **kwargs):
        w0, c0 = time.perf_counter(), time.process_time()
        out = real(*args, **kwargs)
        spent.append((time.perf_counter() - w0, time.process_time() - c0))
        return out

    align_mod._synthetic_reference = timed_reference
    try:
        align_mod.align(wav, text, engine=engine)
    finally:
        align_mod._synthetic_reference = real
    return spent[0]


def same_results(wav: Path, text: str) -> str:
    from semgest.audio.align import align
    from semgest.audio.features import audio_features

    with variant("old"):
        f_old, a_old = audio_features(wav), align(wav, text, engine=ALIGN_ENGINE["old"])
    with variant("new"):
        f_new, a_new = audio_features(wav), align(wav, text, engine=ALIGN_ENGINE["new"])
    moved = 1000 * np.abs([a.start - b.start for a, b in zip(a_new.words, a_old.words,
                                                             strict=True)])
    return (f"features max |new - old| = {np.abs(f_new - f_old).max():.3g}; alignment word "
            f"starts new vs old: median {np.median(moved):.0f} ms, p90 "
            f"{np.percentile(moved, 90):.0f} ms apart; confidence {a_old.confidence:.2f} -> "
            f"{a_new.confidence:.2f}")


def long_file_memory(tmp: Path, minutes: float = 20.0) -> tuple[float, float, int]:
    from semgest.audio.features import audio_features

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
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        child(sys.argv[2], sys.argv[3], Path(sys.argv[4]), Path(sys.argv[5]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--first-call-repeats", type=int, default=3)
    parser.add_argument("--tasks", default=",".join(TASKS), help="features,beats,align")
    parser.add_argument("--skip-long", action="store_true", help="skip the 20-minute file")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores")
    tasks = args.tasks.split(",")
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        wav, text = sixty_seconds_of_speech(args.data, tmp)
        text_file = tmp / "transcript.txt"
        text_file.write_text(text, encoding="utf-8")
        print(f"speech: {sf.info(wav).duration:.1f} s, {len(text.split())} words ({wav.name}); "
              f"medians of {args.first_call_repeats} fresh processes / {args.repeats} warm runs")
        labels = {"features": ("audio_features 7.5 Hz", 1.0), "beats": ("audio_beats", None),
                  "align": ("align (synthesis + DTW)", 5.0)}
        for task in tasks:
            names = ["new"] if task == "beats" else ["old", "new"]
            first = first_calls(task, names, wav, text_file, args.first_call_repeats)
            warm = steady(task, names, wav, text, args.repeats)
            report(task, labels[task][0] + (" (unchanged)" if task == "beats" else ""),
                   first, warm, labels[task][1])
        if "align" in tasks:
            for name, engine in ALIGN_ENGINE.items():
                wall, cpu = synthesis_share(wav, text, engine)
                print(f"{'  of which synthesis':24s} {name:3s}  wall {wall:6.2f} cpu {cpu:6.2f}")
        if {"features", "align"} <= set(tasks):
            print(same_results(wav, text))
        if not args.skip_long:
            took, peak_mb, rows = long_file_memory(tmp)
            print(f"audio_features, 20-minute file: {took:.1f} s, {rows} rows, "
                  f"peak traced memory {peak_mb:.0f} MB (one 60 s chunk + margins + output)")
    print(f"load average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
