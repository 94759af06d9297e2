"""The local web app: an upload page at ``/`` and a JSON API under ``/api``.

``POST /api/jobs`` queues a synthesis (a recording with an optional transcript, or text
that our TTS speaks first) and answers ``202`` with the job's id; ``GET /api/jobs/{id}``
reports its progress; ``GET /api/jobs/{id}/files/{name}`` serves its results. Every error
is a JSON object ``{"error": "..."}`` with a 4xx (or 5xx) status, never a traceback.

``WS /api/live``: the client sends ``{"text": "..."}``; the server streams JSON messages as
our TTS speaks it (:mod:`semgest.live.output`): a ``header`` (skeleton, fps), then per
sentence a ``speech`` message (words, WAV in base64) followed by ``frames`` messages, and an
``end`` (or ``error``) message. ``GET /api/live/character.glb`` is the character in its rest
pose (the page drives its bones from the streamed rotations) and ``GET /api/live/three.js``
the vendored three.js build that draws it.
"""

from __future__ import annotations

import contextlib
import importlib.resources
import ipaddress
import logging
import os
import sys
import threading
from collections.abc import AsyncIterator, Callable, Iterable
from pathlib import Path
from typing import Any

import uvicorn
from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.concurrency import iterate_in_threadpool, run_in_threadpool
from starlette.datastructures import FormData, UploadFile
from starlette.exceptions import HTTPException

import semgest
from semgest.api import Synthesizer
from semgest.audio.io import audio_info
from semgest.audio.transcript import read_transcript
from semgest.audio.tts import synthesize as speak
from semgest.errors import SemgestError
from semgest.live.output import live_messages, rest_glb
from semgest.render.viewer import three_bundle
from semgest.serve.jobs import (
    RESULT_FILES,
    Job,
    JobInput,
    JobQueue,
    QueueFull,
    Speaker,
    SynthesizerFactory,
)

log = logging.getLogger("semgest.serve")
LiveSource = Callable[[str], Iterable[dict]]
LiveCharacter = Callable[[], bytes]

MB = 1024 * 1024
# Accepted uploads: the saved file's suffix comes from these tables, never its name.
AUDIO_SUFFIXES = {".wav": ".wav", ".wave": ".wav", ".flac": ".flac", ".ogg": ".ogg",
                  ".oga": ".ogg", ".mp3": ".mp3"}
AUDIO_MIME_SUFFIXES = {"audio/wav": ".wav", "audio/x-wav": ".wav", "audio/wave": ".wav",
                       "audio/vnd.wave": ".wav", "audio/flac": ".flac", "audio/x-flac": ".flac",
                       "audio/ogg": ".ogg", "audio/mpeg": ".mp3", "audio/mp3": ".mp3"}
TRANSCRIPT_SUFFIXES = {".txt": ".txt", ".json": ".json", ".textgrid": ".TextGrid",
                       ".srt": ".srt", ".vtt": ".vtt"}
FORM_FIELDS = {"audio", "transcript", "text"}
CHUNK = 1 << 16
# Ctrl-C waits this long for the running job (a synthesis or the model loading can take
# minutes): then the process ends, the job with it, its result never half-written.
STOP_WAIT_S = 1.0


class BodyLimit:
    """ASGI middleware: a request body over ``max_mb`` megabytes is refused with 413 as soon
    as it is declared or, streamed without a length, as soon as it grows past the limit."""

    def __init__(self, app, max_mb: float):
        self.app = app
        self.max_bytes = int(max_mb * MB)
        self.message = f"the upload is larger than the {max_mb:g} MB limit"

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers", [])).get(b"content-length", b"")
        if declared.isdigit() and int(declared) > self.max_bytes:
            response = JSONResponse({"error": self.message}, status_code=413,
                                    headers={"Connection": "close"})
            return await response(scope, receive, send)
        received = 0

        async def limited_receive():
            nonlocal received
            message = await receive()
            received += len(message.get("body", b""))
            if received > self.max_bytes:
                raise HTTPException(413, self.message)
            return message

        return await self.app(scope, limited_receive, send)


def create_app(synthesizer_factory: SynthesizerFactory, results_dir: str | Path, *,
               max_queue: int = 4, max_upload_mb: float = 50, max_text_chars: int = 5000,
               max_audio_s: float = 600, speak: Speaker | None = None, video: bool = True,
               viewer: bool = True, live: LiveSource | None = None,
               live_character: LiveCharacter | None = None) -> FastAPI:
    """The app. ``synthesizer_factory()`` is called once, in the worker thread, and returns
    an object with ``synthesize(audio, transcript, text=, words=)`` whose result has
    ``save(folder, video=, viewer=)`` (a :class:`semgest.Synthesizer`, or a fake in tests).
    ``speak(text, wav_path)`` turns text into speech (default: our TTS); ``live(text)``
    yields the messages of ``/api/live`` (None: live mode is off); ``live_character()`` the
    GLB the live card draws."""
    _make_results_folder(Path(results_dir))
    jobs = JobQueue(synthesizer_factory, results_dir, max_queue=max_queue,
                    speak=speak or _default_speaker, video=video, viewer=viewer)
    limits = {"max_upload_mb": max_upload_mb, "max_text_chars": max_text_chars,
              "max_audio_s": max_audio_s, "max_queue": max_queue,
              "audio_types": sorted(set(AUDIO_SUFFIXES.values())),
              "transcript_types": sorted(set(TRANSCRIPT_SUFFIXES.values()))}
    page = (importlib.resources.files("semgest.serve") / "page.html").read_text("utf-8")

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        jobs.start()
        yield
        jobs.stop(timeout=STOP_WAIT_S)

    app = FastAPI(title="semgest", version=semgest.__version__, lifespan=lifespan,
                  docs_url="/api/docs", redoc_url=None, openapi_url="/api/openapi.json",
                  redirect_slashes=False)
    app.state.jobs = jobs
    app.add_middleware(BodyLimit, max_mb=max_upload_mb)
    _add_error_handlers(app)

    @app.middleware("http")
    async def no_sniffing(request: Request, call_next):
        response = await call_next(request)
        response.headers["X-Content-Type-Options"] = "nosniff"
        return response

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def upload_page() -> HTMLResponse:
        return HTMLResponse(page, headers={"Cache-Control": "no-cache"})

    _add_live_routes(app, live, live_character, max_text_chars)
    _add_job_routes(app, jobs, limits)
    return app


def _add_live_routes(app: FastAPI, live: LiveSource | None, live_character: LiveCharacter | None,
                     max_text_chars: int) -> None:
    """``/api/live`` (a WebSocket of live messages) and the live card's character and
    three.js."""
    @app.websocket("/api/live")
    async def live_stream(socket: WebSocket) -> None:
        await socket.accept()
        try:
            request = await socket.receive_json()
            text = request.get("text") if isinstance(request, dict) else None
            if live is None:
                raise SemgestError("live mode is not available on this server")
            if not isinstance(text, str) or not text.strip():
                raise SemgestError("send {\"text\": \"...\"} with the words to speak")
            if len(text) > max_text_chars:
                raise SemgestError(f"the text is longer than {max_text_chars} characters")
            async for message in iterate_in_threadpool(iter(live(text))):
                await socket.send_json(message)
        except WebSocketDisconnect:
            return
        except (SemgestError, ValueError) as exc:
            await socket.send_json({"type": "error", "error": str(exc)})
        except Exception as exc:  # the client gets a message, the log the traceback
            log.exception("live stream failed")
            await socket.send_json({"type": "error", "error": f"internal error: "
                                                              f"{type(exc).__name__}"})
        await socket.close()

    @app.get("/api/live/character.glb", include_in_schema=False)
    async def live_glb() -> Response:
        if live_character is None:
            raise HTTPException(404, "live mode is not available on this server")
        body = await run_in_threadpool(live_character)
        return Response(body, media_type="model/gltf-binary",
                        headers={"Cache-Control": "max-age=3600"})

    @app.get("/api/live/three.js", include_in_schema=False)
    async def live_three() -> Response:
        return Response(three_bundle(), media_type="text/javascript",
                        headers={"Cache-Control": "max-age=86400"})


def _add_job_routes(app: FastAPI, jobs: JobQueue, limits: dict[str, Any]) -> None:
    """``/api/health`` and the jobs: create, status, result files."""
    @app.get("/api/health")
    async def health() -> dict[str, Any]:
        return {"status": jobs.model_status, "error": jobs.model_error,
                "load_s": None if jobs.load_seconds is None else round(jobs.load_seconds, 2),
                "jobs": jobs.counts(), "limits": limits, "version": semgest.__version__}

    @app.post("/api/jobs", status_code=202)
    async def create_job(request: Request) -> JSONResponse:
        try:
            job = jobs.reserve()
        except QueueFull as exc:
            return _error(429, str(exc), headers={"Retry-After": "10"})
        except SemgestError as exc:
            return _error(503, str(exc))
        try:
            given = await _receive_inputs(request, job, limits)
        except BaseException:
            jobs.release(job)
            raise
        jobs.submit(job, given)
        return JSONResponse({"id": job.id, "status_url": f"/api/jobs/{job.id}"},
                            status_code=202, headers={"Location": f"/api/jobs/{job.id}"})

    @app.get("/api/jobs/{job_id}")
    async def job_status(job_id: str) -> dict[str, Any]:
        job = _find(jobs, job_id)
        status = jobs.describe(job)
        status["status_url"] = f"/api/jobs/{job.id}"
        status["files"] = [{"name": n, "url": f"/api/jobs/{job.id}/files/{n}",
                            "bytes": (job.result_dir / n).stat().st_size}
                           for n in status["files"]]
        return status

    @app.get("/api/jobs/{job_id}/files/{name}")
    async def job_file(job_id: str, name: str) -> FileResponse:
        job = _find(jobs, job_id)
        path = job.result_dir / name
        if name not in RESULT_FILES or job.status != "done" or not path.is_file():
            raise HTTPException(404, f"job {job.id} has no file {name!r}; it offers "
                                     f"{', '.join(job.files) or 'none yet'}")
        return FileResponse(path, media_type=RESULT_FILES[name])


def _make_results_folder(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SemgestError(f"cannot use it as the results folder: {exc.strerror}",
                           path=folder) from None


# -- receiving a job ------------------------------------------------------------------------
async def _receive_inputs(request: Request, job: Job, limits: dict[str, Any]) -> JobInput:
    """Read the form, save the uploads under fixed names in the job's folder, check them."""
    content_type = request.headers.get("content-type", "")
    if not content_type.startswith(("multipart/form-data", "application/x-www-form-urlencoded")):
        raise HTTPException(415, "send the job as multipart/form-data (fields: audio, "
                                 "transcript, text)")
    text_bytes = 4 * limits["max_text_chars"] + 1024
    async with request.form(max_files=2, max_fields=8, max_part_size=text_bytes) as form:
        unknown = set(form.keys()) - FORM_FIELDS
        if unknown:
            raise HTTPException(422, f"unknown form fields {sorted(unknown)}; expected "
                                     "audio, transcript, text")
        audio = _upload(form, "audio")
        transcript = _upload(form, "transcript")
        text = _text(form, limits["max_text_chars"])
        if audio is None and transcript is not None:
            raise HTTPException(422, "a transcript needs its audio file (field 'audio')")
        if audio is None and text is None:
            raise HTTPException(422, "send an audio file (field 'audio'), or text to speak "
                                     "(field 'text')")
        given = JobInput(text=text)
        if audio is not None:
            suffix = _audio_suffix(audio)
            given.audio = await _save(audio, job.upload_dir / f"speech{suffix}")
        if transcript is not None:
            suffix = _transcript_suffix(transcript)
            given.transcript = await _save(transcript, job.upload_dir / f"transcript{suffix}")
    await run_in_threadpool(_check_inputs, given, audio, transcript, limits["max_audio_s"])
    return given


def _upload(form: FormData, name: str) -> UploadFile | None:
    values = form.getlist(name)
    if len(values) > 1:
        raise HTTPException(422, f"send one {name} file, got {len(values)}")
    value = values[0] if values else None
    if value is None or (isinstance(value, str) and not value):
        return None
    if not isinstance(value, UploadFile):
        raise HTTPException(422, f"field {name!r} must be a file upload")
    if not value.filename and not value.size:  # an empty file input of a browser form
        return None
    return value


def _text(form: FormData, max_chars: int) -> str | None:
    value = form.get("text")
    if value is None:
        return None
    if not isinstance(value, str):
        raise HTTPException(422, "field 'text' must be text, not a file")
    value = value.strip()
    if len(value) > max_chars:
        raise HTTPException(413, f"the text is {len(value)} characters, over the "
                                 f"{max_chars}-character limit")
    return value or None


def _audio_suffix(upload: UploadFile) -> str:
    suffix = Path(upload.filename or "").suffix.lower()
    mime = (upload.content_type or "").split(";")[0].strip().lower()
    found = AUDIO_SUFFIXES.get(suffix) or AUDIO_MIME_SUFFIXES.get(mime)
    if found is None:
        raise HTTPException(415, f"the audio must be WAV, FLAC, OGG or MP3; got "
                                 f"{upload.filename or 'a file'!r} ({mime or 'no type'})")
    return found


def _transcript_suffix(upload: UploadFile) -> str:
    suffix = Path(upload.filename or "").suffix.lower()
    if suffix not in TRANSCRIPT_SUFFIXES:
        raise HTTPException(415, "the transcript must be .txt, .json, .TextGrid, .srt or "
                                 f".vtt; got {upload.filename or 'a file'!r}")
    return TRANSCRIPT_SUFFIXES[suffix]


async def _save(upload: UploadFile, path: Path) -> Path:
    with path.open("wb") as out:
        while chunk := await upload.read(CHUNK):
            out.write(chunk)
    return path


def _check_inputs(given: JobInput, audio: UploadFile | None, transcript: UploadFile | None,
                  max_audio_s: float) -> None:
    """Decode the audio's header and read the transcript now, so a bad upload is a 422 at
    once rather than a failed job later."""
    if given.audio is not None:
        name = (audio.filename if audio else None) or "the audio"
        try:
            info = audio_info(given.audio)
        except SemgestError as exc:
            raise HTTPException(422, _client_message(exc, given.audio, name)) from None
        if info.duration > max_audio_s:
            raise HTTPException(413, f"{name}: the audio is {info.duration:.0f} s long, over "
                                     f"the {max_audio_s:g} s limit")
    if given.transcript is not None:
        name = (transcript.filename if transcript else None) or "the transcript"
        try:
            read_transcript(given.transcript)
        except SemgestError as exc:
            raise HTTPException(422, _client_message(exc, given.transcript, name)) from None
        except (UnicodeDecodeError, ValueError) as exc:
            raise HTTPException(422, f"{name}: not a readable transcript ({exc})") from None


def _client_message(exc: SemgestError, saved: Path, name: str) -> str:
    """The error in the client's terms: its file name, not our folder."""
    return f"{name}: {exc.reason}".replace(str(saved), name)


def _find(jobs: JobQueue, job_id: str) -> Job:
    job = jobs.get(job_id)
    if job is None:
        raise HTTPException(404, f"no job {job_id!r} (ids are 24 hex digits)")
    return job


# -- errors as JSON ---------------------------------------------------------------------------
def _error(status: int, message: str, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status, headers=headers)


def _add_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(HTTPException)
    async def http_error(request: Request, exc: HTTPException) -> JSONResponse:
        message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
        if exc.status_code == 404 and message == "Not Found":
            message = f"nothing at {request.url.path}"
        return _error(exc.status_code, message, headers=getattr(exc, "headers", None))

    @app.exception_handler(RequestValidationError)
    async def bad_request(request: Request, exc: RequestValidationError) -> JSONResponse:
        parts = ["/".join(str(p) for p in e.get("loc", ())) + ": " + e.get("msg", "")
                 for e in exc.errors()]
        return _error(422, "bad request: " + "; ".join(parts))

    @app.exception_handler(Exception)
    async def internal_error(request: Request, exc: Exception) -> JSONResponse:
        log.exception("internal error on %s", request.url.path)
        return _error(500, f"internal error: {type(exc).__name__}")


# -- serving ----------------------------------------------------------------------------------
def _default_speaker(text: str, wav_path: Path):
    return speak(text, wav_path)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def load_once(load: Callable[[], Any]) -> Callable[[], Any]:
    """``load`` run at most once however many threads ask at the same time: the jobs' worker
    and a live stream opened while the models load wait for the one load (two loads at once
    would double the memory and race inside transformers' lazy imports). A load that
    fails is tried again by the next caller."""
    lock = threading.Lock()
    loaded: list[Any] = []

    def get() -> Any:
        with lock:
            if not loaded:
                loaded.append(load())
            return loaded[0]

    return get


def run(host: str = "127.0.0.1", port: int = 8000, results_dir: str | Path = "semgest-results",
        *, model: str | Path | None = None, library: str | Path | None = None,
        max_queue: int = 4, max_upload_mb: float = 50, video: bool = True,
        log_level: str = "info") -> None:
    """``semgest serve``: load the models in the background and serve the app with uvicorn
    until interrupted. Listens on localhost unless ``host`` says otherwise."""
    @load_once  # one set of models for the jobs and the live stream
    def load_synthesizer():
        return Synthesizer.load(model, library)

    def live(text: str):
        synthesizer = load_synthesizer()
        return live_messages(synthesizer.models, text, synthesizer.options)

    def live_character() -> bytes:
        return rest_glb(load_synthesizer().models.tokenizer.skeleton)

    if not is_loopback(host):
        log.warning("serving on %s: anyone who can reach this address can use the app "
                    "(there is no login)", host)
    app = create_app(load_synthesizer, results_dir, max_queue=max_queue,
                     max_upload_mb=max_upload_mb, video=video, live=live,
                     live_character=live_character)
    print(f"semgest: serving http://{host}:{port}/ (results in {Path(results_dir).resolve()})",
          flush=True)
    uvicorn.run(app, host=host, port=port, log_level=log_level)
    # Stopped (Ctrl-C). The worker thread may still be loading the models or synthesising,
    # in native code that the interpreter's exit would wait for: end the process now (its
    # outputs are written atomically, so nothing is left half-written).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
