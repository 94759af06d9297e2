"""Stage timings of ``semgest synth`` on 60 s of speech, model loading apart, peak memory.

    python benchmarks/synth_speed.py [--model DIR] [--seconds 60] [--repeats 2] [--video]
    python benchmarks/synth_speed.py --loading [--rounds 2] [--before SRC]

The speech is our TTS reading sentences of the corpus's test split (never trained on)
until it lasts ``--seconds``, with its exact word timings, so forced alignment is not
timed (``semgest align`` has its own benchmark). Each repeat runs the whole pipeline; the
median of every stage is printed, then (``--json``) one JSON object. Stages: features
(audio features + beats), retrieval, generation, merge, decode, and the outputs (BVH,
viewer; the MP4 with ``--video``). Peak memory is the process's maximum resident set.
Model loading (``load_models`` + the local retriever) is broken down into its stages.

``--loading`` times only the loading, each time in a fresh process (imports included, as
``semgest synth`` pays them), side by side: with the derived caches off
(``SEMGEST_NO_CACHE=1``), cold (right after deleting only the derived caches) and warm;
``--before SRC`` adds the same loading by another source tree (``PYTHONPATH=SRC``, e.g. a
copy of ``src`` before a change). Wall and CPU seconds are shown with the load average,
since this machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LOAD_STAGES = ("catalog", "base_model", "prefix_kv", "adapter")


def speech(seconds: float, folder: Path) -> tuple[Path, Path]:
    from semgest.audio.tts import tts_to_files
    from semgest.retrieval.corpus import load_corpus

    sentences = [e.text for e in load_corpus() if e.split == "test"]
    text, words_per_second = "", 2.95  # the voice's rate on these sentences (160 w / 54.9 s)
    for s in sentences:
        if len(text.split()) > seconds * words_per_second:
            break
        text = f"{text} {s}".strip()
    return tts_to_files(text, folder / "speech.wav")


def synth_module(part: str):
    """``semgest.synth.<part>``, or for a source tree from before that package (``--before``
    on an older commit, ``PYTHONPATH`` of an old tree) the ``semgest.pipeline`` it came from."""
    import importlib

    try:
        return importlib.import_module(f"semgest.synth.{part}")
    except ModuleNotFoundError:
        return importlib.import_module("semgest.pipeline")


def timed_loading(model_dir, options) -> dict:
    """Load the models and the retriever ``options`` asks for, timing each part: wall
    seconds of ``load_models``, the retriever and its stages (``load_seconds``, or for an
    older tree without it, the same stages timed from outside), and the CPU seconds."""
    load_models = synth_module("models").load_models
    stages = _stage_clocks()
    began, cpu = time.perf_counter(), time.process_time()
    models = load_models(model_dir)
    loaded = time.perf_counter()
    retriever = models.retriever(options)  # the LLM and its adapter: loading, not synthesis
    end = time.perf_counter()
    stages = getattr(retriever, "load_seconds", None) or stages
    parts = {k: stages.get(k, 0.0) for k in LOAD_STAGES}
    warm = _warm_up(models, options)
    return {"models": models, "load_models": loaded - began, "retriever": end - loaded,
            **parts, "retriever_other": end - loaded - sum(parts.values()),
            "warm_up": warm, "total": time.perf_counter() - began,
            "total_cpu": time.process_time() - cpu}


def _warm_up(models, options) -> float:
    """``semgest synth``'s one-time costs before synthesis."""
    began = time.perf_counter()
    synth_module("models").warm_up(models, options)
    return time.perf_counter() - began


def _stage_clocks() -> dict:
    """Time the retriever's stages by wrapping the functions that did them before it
    recorded ``load_seconds`` itself (first prefix run; the adapter; the catalog)."""
    from semgest.retrieval import boundary, local, retriever

    clocks: dict[str, float] = {}

    def wrap(owner, name, stage):
        inner = getattr(owner, name, None)
        if inner is None:
            return

        def timed(*args, **kwargs):
            began = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                clocks[stage] = clocks.get(stage, 0.0) + time.perf_counter() - began

        setattr(owner, name, timed)

    wrap(retriever, "catalog_from_library", "catalog")
    wrap(local, "load_base", "base_model")
    wrap(boundary.BoundaryDecoder, "prefix_kv", "prefix_kv")
    wrap(retriever, "_with_adapter", "adapter")
    return clocks


def child_loading(model_dir) -> dict:
    """One loading in this (fresh) process, the import of the pipeline included."""
    began, cpu = time.perf_counter(), time.process_time()
    SynthOptions = synth_module("options").SynthOptions

    imported, imported_cpu = time.perf_counter() - began, time.process_time() - cpu
    timings = timed_loading(model_dir, SynthOptions())
    timings.pop("models")
    return {"import": imported, **timings, "total_cpu": timings["total_cpu"] + imported_cpu,
            "with_import": timings["total"] + imported}


def compare_loading(args) -> None:
    from semgest.retrieval.local import derived_root

    variants = [("no cache", {"SEMGEST_NO_CACHE": "1"}, False),
                ("cold cache", {}, True), ("warm cache", {}, False)]
    if args.before:
        variants.insert(0, ("before", {"PYTHONPATH": str(args.before.resolve())}, False))
    rows = []
    for _ in range(args.rounds):
        for name, env, clear in variants:
            if clear:
                shutil.rmtree(derived_root(), ignore_errors=True)
            load = os.getloadavg()[0]
            row = _run_child(args.model, env)
            rows.append({"variant": name, **row, "load_average": round(load, 2)})
            _print_row(rows[-1], header=len(rows) == 1)
    if args.json:
        print(json.dumps(rows))


def _run_child(model_dir, env: dict) -> dict:
    command = [sys.executable, __file__, "--load-child"]
    if model_dir:
        command += ["--model", str(model_dir)]
    environ = {k: v for k, v in os.environ.items() if k not in ("SEMGEST_NO_CACHE", "PYTHONPATH")}
    done = subprocess.run(command, env={**environ, **env}, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


COLUMNS = ("import", "load_models", *LOAD_STAGES, "retriever_other", "retriever", "total",
           "total_cpu", "with_import")


def _print_row(row: dict, header: bool) -> None:
    if header:
        print(f"{'variant':12s}" + "".join(f"{c:>16s}" for c in COLUMNS) + "  load avg")
    print(f"{row['variant']:12s}" + "".join(f"{row[c]:16.2f}" for c in COLUMNS)
          + f"  {row['load_average']:.2f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--video", action="store_true")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--loading", action="store_true",
                        help="time only the model loading, fresh processes, cache off/cold/warm")
    parser.add_argument("--rounds", type=int, default=1, help="--loading: repeats of each")
    parser.add_argument("--before", type=Path, default=None,
                        help="--loading: also time the loading by this source tree")
    parser.add_argument("--load-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.load_child:
        print(json.dumps(child_loading(args.model)))
        return
    if args.loading:
        compare_loading(args)
        return

    SynthOptions = synth_module("options").SynthOptions
    write_outputs = synth_module("outputs").write_outputs
    synthesize = synth_module("run").synthesize

    folder = Path(tempfile.mkdtemp(prefix="synth-speed-"))
    wav, words = speech(args.seconds, folder)
    breakdown = timed_loading(args.model, SynthOptions())
    models, loading = breakdown.pop("models"), breakdown["total"]
    runs = []
    for k in range(args.repeats + 1):  # the first run after loading, then the repeats
        t0 = time.perf_counter()
        result = synthesize(wav, transcript=words, models=models)
        synth_s = time.perf_counter() - t0
        outputs = write_outputs(result, folder / f"out{k}", video=args.video, progress=False)
        runs.append({**result.timings_s, "synthesis_total": synth_s, **outputs})
    timed = runs[1:] or runs
    median = {key: statistics.median(r[key] for r in timed) for key in timed[0]}
    report = {
        "speech_seconds": round(result.duration_s, 2),
        "words": len(result.words),
        "gestures": len(result.gestures),
        "model_loading_s": round(loading, 3),
        "model_loading_breakdown_s": {k: round(v, 3) for k, v in breakdown.items()},
        "first_run_s": round(runs[0]["synthesis_total"], 3),
        "median_s": {k: round(v, 3) for k, v in median.items()},
        "peak_memory_gb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 3),
        "threads": os.environ.get("SEMGEST_THREADS", "1"),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    print(f"{report['speech_seconds']} s of speech, {report['words']} words, "
          f"{report['gestures']} gestures; model loading {loading:.2f} s; "
          f"peak memory {report['peak_memory_gb']} GB")
    print("  loading: " + ", ".join(f"{k} {v:.2f} s" for k, v in breakdown.items()
                                    if k != "total"))
    for key, value in median.items():
        print(f"  {key:16s} {value:7.3f} s")
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
