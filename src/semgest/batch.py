"""Many speeches in one run: the models loaded once (per worker process), one result
folder per input, a failed input reported and skipped without stopping the rest.

Each recording's transcript is found beside it by name: ``talk.wav`` takes the first of
``talk.TextGrid``, ``talk.words.json``, ``talk.json``, ``talk.srt``, ``talk.vtt``,
``talk.txt`` that exists; without one it gets rhythmic gestures only.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from semgest.api import Synthesizer
from semgest.errors import SemgestError
from semgest.threads import set_threads

AUDIO_SUFFIXES = (".wav", ".flac", ".ogg", ".mp3")
TRANSCRIPT_SUFFIXES = (".TextGrid", ".words.json", ".json", ".srt", ".vtt", ".txt")


@dataclass(frozen=True)
class Item:
    audio: Path
    transcript: Path | None
    output: Path


@dataclass(frozen=True)
class Outcome:
    item: Item
    error: str | None  # None: written


def transcript_beside(audio: Path) -> Path | None:
    stem = audio.with_suffix("")
    for suffix in TRANSCRIPT_SUFFIXES:
        for candidate in (Path(f"{stem}{suffix}"), Path(f"{stem}{suffix.lower()}")):
            if candidate.is_file():
                return candidate
    return None


def find_items(inputs: Iterable[Path], out_dir: Path) -> list[Item]:
    """Recordings named directly or found in folders (not recursively), each with its
    transcript and its result folder ``out_dir/STEM``. Two inputs with one stem clash."""
    recordings: list[Path] = []
    for path in map(Path, inputs):
        if path.is_dir():
            found = sorted(p for p in path.iterdir()
                           if p.suffix.lower() in AUDIO_SUFFIXES and p.is_file())
            if not found:
                raise SemgestError(f"no recordings ({', '.join(AUDIO_SUFFIXES)}) in the folder",
                                   path)
            recordings += found
        elif path.is_file():
            recordings.append(path)
        else:
            raise SemgestError("audio file does not exist", path)
    items, taken = [], {}
    for audio in recordings:
        if audio.stem in taken:
            raise SemgestError(f"two inputs would write {out_dir / audio.stem}: "
                               f"{taken[audio.stem]} and {audio}")
        taken[audio.stem] = audio
        items.append(Item(audio, transcript_beside(audio), out_dir / audio.stem))
    return items


# -- workers -------------------------------------------------------------------------------------
_worker = {}


def _load_worker(model_dir, library, options, video: bool, viewer: bool,
                 threads: int | None = None) -> None:
    if threads:
        set_threads(threads)  # the worker processes share the cores
    _worker.update(synth=Synthesizer.load(model_dir, library, options=options),
                   video=video, viewer=viewer)


def _run_item(item: Item) -> Outcome:
    try:
        result = _worker["synth"].synthesize(item.audio, item.transcript)
        result.save(item.output, video=_worker["video"], viewer=_worker["viewer"])
    except SemgestError as exc:
        return Outcome(item, str(exc))
    except Exception as exc:  # a bug on one input must not stop the others
        return Outcome(item, f"internal error ({type(exc).__name__}: {exc})")
    return Outcome(item, None)


def synth_many(items: list[Item], *, model_dir=None, library=None, options=None,
               video: bool = True, viewer: bool = True, jobs: int = 1,
               progress: bool = True) -> list[Outcome]:
    """Synthesise every item; ``jobs`` worker processes, each with its own models."""
    jobs = max(1, min(jobs, len(items), os.cpu_count() or 1))
    bar = tqdm(total=len(items), desc="synth", unit="file", disable=not progress)
    outcomes: list[Outcome] = []
    init = (model_dir, library, options, video, viewer)
    if jobs == 1:
        _load_worker(*init)
        for item in items:
            outcomes.append(_run_item(item))
            bar.update()
    else:
        threads = max(1, (os.cpu_count() or 1) // jobs)
        # spawn, not fork: a forked copy of a process with torch's threads can hang
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_load_worker, initargs=(*init, threads)) as pool:
            for done in as_completed([pool.submit(_run_item, item) for item in items]):
                outcomes.append(done.result())
                bar.update()
    bar.close()
    return sorted(outcomes, key=lambda o: items.index(o.item))


def report(outcomes: list[Outcome]) -> str:
    lines = []
    for o in outcomes:
        what = f"wrote {o.item.output}/" if o.error is None else f"failed: {o.error}"
        transcript = o.item.transcript.name if o.item.transcript else "no transcript"
        lines.append(f"{o.item.audio} ({transcript}): {what}")
    failed = sum(o.error is not None for o in outcomes)
    lines.append(f"{len(outcomes) - failed} of {len(outcomes)} written"
                 + (f", {failed} failed" if failed else ""))
    return "\n".join(lines)
