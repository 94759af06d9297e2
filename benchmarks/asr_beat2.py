"""Speech recognition on real speech: BEAT2 clips, recognised words against the TextGrid.

Per clip: word error rate (lowercase, punctuation stripped), |word-start error| over the
words matched by the edit-distance alignment of hypothesis to reference (median, p90),
seconds to transcribe, and the audio's length. Each clip is scored twice: with Whisper's
own word times, and re-timed by our forced aligner (``transcribe``'s default).
Targets: WER <= 0.15, median start error <= 60 ms, 60 s of speech in <= 15 s on 2 cores.

    HF_HUB_OFFLINE=1 python benchmarks/asr_beat2.py [--data ../shared/data/beat2]
        [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from semgest.audio import asr
from semgest.audio.io import audio_info
from semgest.audio.transcript import Words, normalize_word, read_transcript

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "beat2"


def edit_alignment(ref: list[str], hyp: list[str]) -> tuple[int, list[tuple[int, int]]]:
    """Levenshtein distance of two token lists and the (ref, hyp) index pairs it matches
    (equal tokens on the optimal path)."""
    n, m = len(ref), len(hyp)
    cost = np.zeros((n + 1, m + 1), np.int64)
    cost[:, 0], cost[0, :] = np.arange(n + 1), np.arange(m + 1)
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            sub = cost[i - 1, j - 1] + (ref[i - 1] != hyp[j - 1])
            cost[i, j] = min(sub, cost[i - 1, j] + 1, cost[i, j - 1] + 1)
    pairs, i, j = [], n, m
    while i > 0 and j > 0:
        if cost[i, j] == cost[i - 1, j - 1] + (ref[i - 1] != hyp[j - 1]):
            if ref[i - 1] == hyp[j - 1]:
                pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif cost[i, j] == cost[i - 1, j] + 1:
            i -= 1
        else:
            j -= 1
    return int(cost[n, m]), pairs[::-1]


def _tokens(words: Words) -> list[str]:
    return [normalize_word(w.word) for w in words]


def score(truth: Words, hyp: Words) -> tuple[float, np.ndarray]:
    """WER, and |start error| in ms of each matched word. Recognised words that normalise
    to nothing are dropped; one that holds two ("well-known") counts as written."""
    hyp = Words([w for w in hyp if normalize_word(w.word)])
    distance, pairs = edit_alignment(_tokens(truth), _tokens(hyp))
    errors = np.array([1000 * abs(hyp[j].start - truth[i].start) for i, j in pairs])
    return distance / len(truth), errors


def stats(errors_ms: np.ndarray) -> str:
    if not len(errors_ms):
        return "     -        -  "
    return f"{np.median(errors_ms):6.1f} {np.percentile(errors_ms, 90):7.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--threads", type=int, default=asr.DEFAULT_THREADS)
    args = parser.parse_args()
    if not asr.available():
        raise SystemExit(f"ASR packages absent: {asr.INSTALL_HINT}")
    grids = sorted(args.data.glob("*.TextGrid"))
    print(f"model {asr.model_dir()}  threads {args.threads}  HF_HUB_OFFLINE="
          f"{os.environ.get('HF_HUB_OFFLINE', '')}  load average {os.getloadavg()[0]:.2f}")
    t0 = time.perf_counter()
    asr._model(args.threads)
    print(f"model load {time.perf_counter() - t0:.2f} s")
    print(f"{'clip':16s} {'audio s':>7s} {'words':>5s} {'WER':>6s} | whisper times: "
          f"{'med ms':>6s} {'p90 ms':>7s} {'asr s':>6s} | re-timed: {'med ms':>6s} "
          f"{'p90 ms':>7s} {'align s':>7s}")
    totals = {"audio": 0.0, "asr": 0.0, "align": 0.0, "edits": 0.0, "words": 0}
    all_err: dict[str, list] = {"whisper": [], "retimed": []}
    for grid in grids:
        wav = grid.with_suffix(".wav")
        truth = read_transcript(grid)
        duration = audio_info(wav).duration
        t0 = time.perf_counter()
        hyp = asr.transcribe(wav, threads=args.threads, retime=False)
        asr_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        retimed = asr.retime_words(wav, hyp)
        align_s = time.perf_counter() - t0
        wer, err = score(truth, hyp)
        _, err_retimed = score(truth, retimed)
        all_err["whisper"].append(err)
        all_err["retimed"].append(err_retimed)
        totals["audio"] += duration
        totals["asr"] += asr_s
        totals["align"] += align_s
        totals["edits"] += wer * len(truth)
        totals["words"] += len(truth)
        print(f"{grid.stem:16s} {duration:7.1f} {len(truth):5d} {wer:6.3f} |                "
              f"{stats(err)} {asr_s:6.2f} |           {stats(err_retimed)} {align_s:7.2f}")
    print(f"{'all':16s} {totals['audio']:7.1f} {totals['words']:5d} "
          f"{totals['edits'] / totals['words']:6.3f} |                "
          f"{stats(np.concatenate(all_err['whisper']))} {totals['asr']:6.2f} |           "
          f"{stats(np.concatenate(all_err['retimed']))} {totals['align']:7.2f}")
    print(f"speed: {60 * totals['asr'] / totals['audio']:.1f} s to transcribe 60 s of speech "
          f"({args.threads} threads); re-timing adds "
          f"{60 * totals['align'] / totals['audio']:.1f} s")


if __name__ == "__main__":
    main()
