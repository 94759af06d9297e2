"""Peak memory and wall time of ``semgest synth`` on long speech (1, 5, 20, 60 minutes).

    python benchmarks/long_speech.py [--minutes 1 5 20] [--video-minutes 5] [--json]
                                     [--keep DIR] [--src SRC]

The speech is the packaged sample (``semgest.synth.models.SAMPLE_SPEECH``, 20 s) repeated
until it lasts the asked length, with its word timings shifted to each copy, so forced
alignment is not timed. Each length runs ``semgest synth --no-video`` in a fresh process
(imports and model loading included, as a user pays them); ``--video-minutes`` adds runs
with the MP4. Peak memory is the child's maximum resident set (``wait4``'s rusage); the
per-stage seconds come from the result's ``timeline.json`` (``timings_s``). ``--src`` runs
another source tree (``PYTHONPATH=SRC``, e.g. a copy of ``src`` before a change).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import soundfile as sf

SRC = Path(__file__).resolve().parents[1] / "src"


def long_speech(minutes: float, folder: Path) -> tuple[Path, Path]:
    """``speech.wav`` and ``speech.words.json`` of the sample repeated to ``minutes``."""
    sys.path.insert(0, str(SRC))
    from semgest.synth.models import SAMPLE_SPEECH

    samples, rate = sf.read(str(SAMPLE_SPEECH), dtype="int16")
    words = json.loads(SAMPLE_SPEECH.with_suffix(".words.json").read_text(encoding="utf-8"))
    copies = math.ceil(minutes * 60 * rate / len(samples))
    wanted = round(minutes * 60 * rate)
    audio = np.tile(samples, copies)[:wanted]
    step = len(samples) / rate
    shifted = [{"word": w["word"], "start": round(w["start"] + k * step, 4),
                "end": round(w["end"] + k * step, 4)}
               for k in range(copies) for w in words if w["end"] + k * step <= wanted / rate]
    wav, words_path = folder / "speech.wav", folder / "speech.words.json"
    sf.write(str(wav), audio, rate, subtype="PCM_16")
    words_path.write_text(json.dumps(shifted), encoding="utf-8")
    return wav, words_path


def run_synth(wav: Path, words: Path, out: Path, *, video: bool, src: Path) -> dict:
    """One ``semgest synth`` in a child process: its peak RSS, wall time and stages."""
    cmd = [sys.executable, "-m", "semgest", "synth", str(wav), "--transcript", str(words),
           "-o", str(out), "--seed", "0"]
    if not video:
        cmd.append("--no-video")
    env = {**os.environ, "PYTHONPATH": str(src)}
    began = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - began
    stderr = proc.stderr.read().decode("utf-8", "replace")
    proc.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"synth failed on {wav}:\n{stderr[-2000:]}")
    timeline = json.loads((out / "timeline.json").read_text(encoding="utf-8"))
    return {"peak_rss_mb": round(usage.ru_maxrss / 1024, 1), "wall_s": round(wall, 2),
            "timings_s": timeline["timings_s"],
            "bvh_mb": round((out / "motion.bvh").stat().st_size / 1e6, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[1, 5, 20])
    parser.add_argument("--video-minutes", type=float, nargs="*", default=[])
    parser.add_argument("--src", type=Path, default=SRC, help="source tree to run")
    parser.add_argument("--keep", type=Path, help="keep the inputs and results here")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        root = args.keep or Path(scratch)
        runs = [(m, False) for m in args.minutes] + [(m, True) for m in args.video_minutes]
        for minutes, video in runs:
            folder = root / f"{minutes:g}min"
            folder.mkdir(parents=True, exist_ok=True)
            wav, words = long_speech(minutes, folder)
            out = folder / ("out-video" if video else "out")
            row = {"minutes": minutes, "video": video,
                   **run_synth(wav, words, out, video=video, src=args.src.resolve())}
            rows.append(row)
            stages = ", ".join(f"{k} {v:.1f}" for k, v in row["timings_s"].items())
            print(f"{minutes:5g} min{' +video' if video else '':7s} peak {row['peak_rss_mb']:7.1f}"
                  f" MB  wall {row['wall_s']:7.1f} s  bvh {row['bvh_mb']} MB  [{stages}]",
                  file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps({"runs": rows}))


if __name__ == "__main__":
    main()
