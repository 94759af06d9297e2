"""The web app's job queue: one worker thread loads the models, then runs jobs in order.

The models are not thread-safe, so a single worker owns them; the queue is bounded, so a
burst of requests is turned away (:class:`QueueFull`) instead of piling up on disk.
Each job lives in its own folder under the results folder: ``upload/`` holds the inputs
under fixed names, ``result/`` appears (atomically, by :meth:`Result.save`) once done.
"""

from __future__ import annotations

import logging
import queue
import secrets
import shutil
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from semgest.errors import SemgestError
from semgest.io_utils import recover_folder

log = logging.getLogger("semgest.serve")

# The result files a client may fetch, and nothing else: names never come from a request.
RESULT_FILES = {
    "motion.bvh": "text/plain; charset=utf-8",
    "motion.glb": "model/gltf-binary",
    "timeline.json": "application/json",
    "viewer.html": "text/html; charset=utf-8",
    "preview.mp4": "video/mp4",
}
# How far along a job is when each stage starts (the pipeline reports no finer progress).
STAGE_PROGRESS = {"queued": 0.0, "speaking": 0.05, "synthesizing": 0.15, "writing": 0.45,
                  "done": 1.0}
STAGE_TEXT = {
    "loading": "waiting for the models to load",
    "queued": "waiting in the queue",
    "speaking": "speaking the text",
    "synthesizing": "synthesising the motion",
    "writing": "writing the motion, viewer and video",
    "done": "done",
}


class QueueFull(SemgestError):
    """Every place in the queue is taken."""


class Synthesizer(Protocol):
    def synthesize(self, audio: Path, transcript: Path | None = None, *, text: str | None = None,
                   words: Any = None) -> Any: ...


SynthesizerFactory = Callable[[], Synthesizer]
Speaker = Callable[[str, Path], Any]  # (text, wav path) -> word timings


@dataclass
class JobInput:
    """What to synthesise: an uploaded recording (with an optional transcript), or text."""

    audio: Path | None = None
    transcript: Path | None = None
    text: str | None = None


@dataclass
class Job:
    id: str
    folder: Path
    input: JobInput = field(default_factory=JobInput)
    status: str = "queued"  # queued | running | done | failed
    stage: str = "queued"
    error: str | None = None
    created: float = field(default_factory=time.time)
    started: float | None = None
    finished: float | None = None
    files: list[str] = field(default_factory=list)

    @property
    def upload_dir(self) -> Path:
        return self.folder / "upload"

    @property
    def result_dir(self) -> Path:
        return self.folder / "result"


def new_job_id() -> str:
    """A random, unguessable token that is also a safe folder name."""
    return secrets.token_hex(12)


def is_job_id(text: str) -> bool:
    return len(text) == 24 and all(c in "0123456789abcdef" for c in text)


class JobQueue:
    """Bounded FIFO of jobs, run one at a time by a worker thread that owns the models."""

    def __init__(self, synthesizer_factory: SynthesizerFactory, results_dir: str | Path, *,
                 max_queue: int = 4, speak: Speaker | None = None, video: bool = True,
                 viewer: bool = True):
        if max_queue < 1:
            raise SemgestError(f"the queue must hold at least one job, got {max_queue}")
        self.results_dir = Path(results_dir)
        self.max_queue = max_queue
        self.video = video
        self.viewer = viewer
        self._factory = synthesizer_factory
        self._speak = speak
        self._lock = threading.Lock()
        self._jobs: dict[str, Job] = {}
        self._pending: list[str] = []  # reserved, queued or running, oldest first
        self._inbox: queue.Queue[Job | None] = queue.Queue()
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self.model_status = "loading"  # loading | ready | failed
        self.model_error: str | None = None
        self.load_seconds: float | None = None

    # -- the worker ------------------------------------------------------------------------
    def start(self) -> None:
        self.results_dir.mkdir(parents=True, exist_ok=True)
        for folder in self.results_dir.iterdir():  # what a job cut off at the last stop left
            if folder.is_dir():
                recover_folder(folder / "result")
        self._thread = threading.Thread(target=self._work, name="semgest-worker", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """End the worker once it has finished the running job (if any), waiting at most
        ``timeout`` seconds; queued jobs are left. A job still running then ends with the
        process (the worker is a daemon thread), and the staging folder it leaves is
        removed at the next :meth:`start`."""
        self._stopping.set()
        self._inbox.put(None)
        if self._thread is not None:
            self._thread.join(timeout)

    def _work(self) -> None:
        synthesizer = self._load()
        while not self._stopping.is_set():
            job = self._inbox.get()
            if job is None:
                break
            self._run(job, synthesizer)

    def _load(self) -> Synthesizer | None:
        t0 = time.perf_counter()
        try:
            synthesizer = self._factory()
        except Exception as exc:  # the server keeps answering, and says why
            log.exception("loading the models failed")
            self.model_error = f"loading the models failed: {exc}"
            self.model_status = "failed"
            return None
        self.load_seconds = time.perf_counter() - t0
        self.model_status = "ready"
        return synthesizer

    def _run(self, job: Job, synthesizer: Synthesizer | None) -> None:
        job.started = time.time()
        job.status = "running"
        try:
            if synthesizer is None:
                raise SemgestError(self.model_error or "the models are not loaded")
            self._synthesize(job, synthesizer)
            job.files = sorted(n for n in RESULT_FILES if (job.result_dir / n).is_file())
            self._finish(job, "done")
        except SemgestError as exc:
            self._finish(job, "failed", str(exc))
        except Exception as exc:
            log.exception("job %s failed", job.id)
            self._finish(job, "failed", f"internal error: {type(exc).__name__}: {exc}")

    def _synthesize(self, job: Job, synthesizer: Synthesizer) -> None:
        given = job.input
        audio, words, text = given.audio, None, given.text
        if audio is None:
            if self._speak is None:
                raise SemgestError("no text-to-speech is configured for text-only jobs")
            job.stage = "speaking"
            audio = job.upload_dir / "speech.wav"
            words = self._speak(given.text or "", audio)
            text = None
        job.stage = "synthesizing"
        result = synthesizer.synthesize(audio, given.transcript, text=text, words=words)
        job.stage = "writing"
        result.save(job.result_dir, video=self.video, viewer=self.viewer)

    def _finish(self, job: Job, status: str, error: str | None = None) -> None:
        with self._lock:
            job.status = status
            if status == "done":  # a failed job keeps the stage it failed in
                job.stage = status
            job.error = error
            job.finished = time.time()
            self._pending.remove(job.id)

    # -- submitting ------------------------------------------------------------------------
    def reserve(self) -> Job:
        """A place in the queue and a fresh job folder; :class:`QueueFull` when none is left.
        Follow with :meth:`submit` or :meth:`release`."""
        if self.model_status == "failed":
            raise SemgestError(self.model_error or "the models failed to load")
        with self._lock:
            if len(self._pending) >= self.max_queue:
                raise QueueFull(f"the queue is full ({self.max_queue} jobs waiting or running); "
                                "try again when one has finished")
            job_id = new_job_id()
            job = Job(job_id, self.results_dir / job_id)
            self._pending.append(job_id)
        job.upload_dir.mkdir(parents=True)
        return job

    def release(self, job: Job) -> None:
        """Give back a reserved place (the request was bad) and remove its folder."""
        with self._lock:
            self._pending.remove(job.id)
        shutil.rmtree(job.folder, ignore_errors=True)

    def submit(self, job: Job, given: JobInput) -> None:
        job.input = given
        with self._lock:
            self._jobs[job.id] = job
        self._inbox.put(job)

    # -- asking ----------------------------------------------------------------------------
    def get(self, job_id: str) -> Job | None:
        return self._jobs.get(job_id) if is_job_id(job_id) else None

    def counts(self) -> dict[str, int]:
        with self._lock:
            jobs = list(self._jobs.values())
        return {s: sum(j.status == s for j in jobs) for s in ("queued", "running", "done",
                                                              "failed")}

    def describe(self, job: Job) -> dict[str, Any]:
        """The job's status as the API reports it."""
        with self._lock:
            waiting = [i for i in self._pending if self._jobs.get(i) and
                       self._jobs[i].status == "queued"]
        stage = "loading" if job.status == "queued" and self.model_status == "loading" \
            else job.stage
        now = job.finished or time.time()
        out: dict[str, Any] = {
            "id": job.id, "status": job.status, "stage": stage,
            "stage_text": STAGE_TEXT.get(stage, stage),
            "progress": STAGE_PROGRESS.get(job.stage, 0.0),
            "error": job.error,
            "queue_position": waiting.index(job.id) + 1 if job.id in waiting else None,
            "elapsed_s": round(now - (job.started or now), 2),
            "waited_s": round((job.started or now) - job.created, 2),
            "files": list(job.files),
        }
        return out
