"""Editing a synthesis result: swap, remove or add semantic gestures.

A result folder keeps the generator's rhythmic tokens (``tokens.json``) and the timeline,
so an edit re-runs only the merge and the decode (no generation, no retrieval) and then
rewrites every output, as atomically as ``semgest synth`` writes them. Operations:

- ``replace K`` with a library gesture ``ID[:variant]``, or with a clip cut from a BVH file
  ``FILE.bvh[:start-end]`` (seconds; the whole file by default), keeping gesture K's merge
  time (three quarters of the way through the new stroke);
- ``remove K``;
- ``add ID[:variant]`` at word N, timed by the usual rule (nearest beat to the word).

Gestures are numbered as in ``timeline.json`` (0-based).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semgest.audio.transcript import Word, Words
from semgest.config_io import read_json_file
from semgest.errors import SemgestError
from semgest.io_utils import resolve_inside
from semgest.merge import LEAD_FRACTION, Dropped, PlannedGesture, plan_merges
from semgest.motion import Motion
from semgest.motion.files import load_motion
from semgest.motion.retarget import to_default
from semgest.retrieval.task import Placement
from semgest.synth.decode import merge_and_decode
from semgest.synth.models import load_models
from semgest.synth.options import SynthOptions, renamed_fields
from semgest.synth.outputs import write_outputs
from semgest.synth.run import SynthResult
from semgest.tokenizer import Tokens

EDITS_KEY = "edits"


@dataclass
class Edit:
    """One operation: ``kind`` is replace, remove or add."""

    kind: str
    index: int | None = None  # the gesture replaced or removed
    gesture: str | None = None  # ID[:variant] (replace, add)
    clip: str | None = None  # FILE.bvh[:start-end] (replace)
    word: int | None = None  # add: the trigger word

    def describe(self) -> str:
        what = self.clip or self.gesture
        if self.kind == "remove":
            return f"remove gesture {self.index}"
        if self.kind == "replace":
            return f"replace gesture {self.index} with {what}"
        return f"add {what} at word {self.word}"


@dataclass
class ResultFolder:
    folder: Path
    timeline: dict
    tokens: object  # semgest.tokenizer.Tokens
    words: Words
    beats: np.ndarray
    gestures: list[PlannedGesture]
    speech: Path

    @property
    def duration_s(self) -> float:
        return float(self.timeline["duration_s"])


MAX_RESULT_JSON_BYTES = 200_000_000
MAX_DURATION_S = 6 * 3600.0
OPTION_RANGES = {"ramp_seconds": (0.0, 10.0), "search_seconds": (0.0, 10.0),
                 "smooth_seconds": (0.0, 1.0), "top_k": (1, 100_000),
                 "temperature": (1e-3, 100.0), "density": (-100.0, 100.0)}


def load_result(folder: str | Path) -> ResultFolder:
    """A folder written by ``semgest synth``/``demo``, checked for what an edit needs.

    Its files are untrusted: the speech file must lie inside the folder, and every value
    of ``timeline.json`` and ``tokens.json`` is checked for type, finiteness and agreement
    before anything is computed from it."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SemgestError("result folder not found", folder)
    timeline_path = folder / "timeline.json"
    timeline = _read_json(timeline_path)
    saved = _read_json(folder / "tokens.json")
    try:
        _check_timeline(timeline)
        tokens = Tokens.from_dict(saved["rhythmic"])
        words = Words(Word(w["word"], w.get("start"), w.get("end")) for w in timeline["words"])
        gestures = [_planned(g) for g in timeline["gestures"]]
        beats = np.asarray(timeline["beats"], dtype=np.float64)
        speech_name = timeline["speech_file"]
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as exc:
        raise SemgestError(f"not a semgest result (missing or bad {str(exc)[:120]})",
                           timeline_path) from None
    _check_tokens(tokens, folder / "tokens.json")
    if beats.ndim != 1 or not np.isfinite(beats).all():
        raise SemgestError("'beats' must be a list of finite times", timeline_path)
    if not isinstance(speech_name, str):
        raise SemgestError("'speech_file' must be a file name", timeline_path)
    speech = resolve_inside(folder, speech_name, "speech file")
    if not speech.is_file():
        raise SemgestError("the result's speech file is missing", folder / speech_name)
    return ResultFolder(folder, timeline, tokens, words, beats, gestures, speech)


def _check_timeline(timeline: dict) -> None:
    """Types and ranges of what an edit reads; raises ValueError naming the key."""
    duration = timeline["duration_s"]
    if not _finite_number(duration) or not 0 < duration <= MAX_DURATION_S:
        raise ValueError(f"'duration_s' {str(duration)[:40]}")
    for key in ("words", "gestures", "beats"):
        if not isinstance(timeline[key], list):
            raise ValueError(f"{key!r}: not a list")
    for k, w in enumerate(timeline["words"]):
        times = [w.get("start"), w.get("end")] if isinstance(w, dict) else None
        if times is None or not isinstance(w.get("word"), str) or \
                any(t is not None and not _finite_number(t) for t in times):
            raise ValueError(f"words[{k}]")
    for k, g in enumerate(timeline["gestures"]):
        fields = ("word_mid", "merge_time", "start", "end")
        if not isinstance(g, dict) or not all(_finite_number(g.get(f)) for f in fields) or \
                not isinstance(g.get("id"), str) or not isinstance(g.get("label"), str) or \
                not isinstance(g.get("word_index"), int) or \
                not 0 <= g["word_index"] < max(1, len(timeline["words"])):
            raise ValueError(f"gestures[{k}]")
    _check_options(timeline.get("options", {}))


def _check_options(options) -> None:
    if not isinstance(options, dict):
        raise ValueError("'options': not an object")
    defaults = SynthOptions()
    for key, value in renamed_fields(options).items():
        if key not in SynthOptions.__dataclass_fields__:
            continue
        default = getattr(defaults, key)
        if isinstance(default, bool) or isinstance(value, bool):
            ok = isinstance(value, bool) and isinstance(default, bool)
        elif isinstance(default, int | float):
            ok = _finite_number(value) and (isinstance(value, int) or isinstance(default, float))
            low, high = OPTION_RANGES.get(key, (-1e9, 1e9))
            ok = ok and low <= value <= high
        else:
            ok = value is None or isinstance(value, str)
        if not ok:
            raise ValueError(f"options.{key} = {str(value)[:40]}")


def _check_tokens(tokens, path: Path) -> None:
    body, hands = tokens.body, tokens.hands
    if body.ndim != 2 or hands.ndim != 2 or body.shape[1] != hands.shape[1]:
        raise SemgestError(f"token arrays of shapes {body.shape} and {hands.shape}: body and "
                           "hands need [levels, steps] of the same length", path)
    if not (math.isfinite(tokens.fps) and tokens.fps > 0 and tokens.num_frames >= 0):
        raise SemgestError("bad 'fps' or 'num_frames'", path)
    if min(body.min(initial=0), hands.min(initial=0)) < 0:
        raise SemgestError("negative token codes", path)


def _finite_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and \
        math.isfinite(value)


def _read_json(path: Path) -> dict:
    if not path.is_file():
        raise SemgestError("not a semgest result folder (file missing)", path)
    value = read_json_file(path, MAX_RESULT_JSON_BYTES)
    if not isinstance(value, dict):
        raise SemgestError("expected a JSON object", path)
    return value


def _planned(d: dict) -> PlannedGesture:
    return PlannedGesture(d["id"], d["label"], int(d["word_index"]), d["trigger_word"],
                          float(d["word_mid"]), float(d["merge_time"]), float(d["start"]),
                          float(d["end"]), bool(d["snapped_to_beat"]), int(d.get("variant", 0)),
                          d.get("hands", "both"))


def parse_gesture(spec: str, library) -> tuple[str, int]:
    """``ID`` or ``ID:variant`` (a number or a clip name) -> (id, variant index)."""
    gesture_id, _, variant = spec.partition(":")
    gesture = library.get(gesture_id)  # raises naming the unknown id
    return gesture.id, library.variant_index(gesture.id, int(variant) if variant.isdigit()
                                             else (variant or 0))


def parse_clip(spec: str) -> tuple[Path, float | None, float | None]:
    """``FILE.bvh`` or ``FILE.bvh:START-END`` (seconds)."""
    head, sep, span = spec.rpartition(":")
    if not sep or not re.fullmatch(r"[0-9.]+-[0-9.]+", span):
        return Path(spec), None, None
    path = Path(head)
    try:
        start, end = (float(x) for x in span.split("-", 1))
    except ValueError:
        raise SemgestError(f"clip span {span!r} is not START-END in seconds", path) from None
    if not 0 <= start < end:
        raise SemgestError(f"clip span {span!r} needs 0 <= START < END", path)
    return path, start, end


def clip_latents(models, spec: str) -> tuple[str, str, dict[str, np.ndarray]]:
    """(gesture id, label, latents per part) of a clip cut from a motion file."""
    path, start, end = parse_clip(spec)
    if not path.is_file():
        raise SemgestError("clip file not found", path)
    motion = load_motion(path)
    if list(motion.skeleton.names) != list(models.tokenizer.skeleton.names):
        motion = to_default(motion)
    fps = models.tokenizer.config.fps
    motion = motion if motion.fps == fps else motion.resample(fps)
    if start is not None:
        a, b = round(start * fps), min(round(end * fps), motion.num_frames)
        if b - a < models.tokenizer.config.downsample:
            raise SemgestError(f"clip span {start}-{end} s is shorter than one token", path)
        motion = _cut(motion, a, b)
    tokens = models.tokenizer.encode(motion)
    gesture_id = f"clip:{path.name}" + (f":{start:g}-{end:g}" if start is not None else "")
    return gesture_id, path.stem.upper(), models.tokenizer.latents(tokens)


def _cut(motion, a: int, b: int):
    local = None if motion.local_translations is None else motion.local_translations[a:b]
    return Motion(motion.skeleton, motion.fps, motion.root_translation[a:b],
                  motion.rotations[a:b], local)


def apply_edits(result: ResultFolder, edits: list[Edit], models) -> tuple[list[PlannedGesture],
                                                                           dict, list[Dropped]]:
    """The new gesture list, custom stroke latents for clips, and gestures that could not
    be added."""
    n = len(result.gestures)
    for e in edits:
        if e.kind in ("replace", "remove") and not (e.index is not None and 0 <= e.index < n):
            raise SemgestError(f"{e.describe()}: the result has gestures 0..{n - 1}"
                               if n else f"{e.describe()}: the result has no gestures",
                               result.folder / "timeline.json")
    gestures = list(result.gestures)
    custom: dict[str, dict[str, np.ndarray]] = {}
    rate = models.generator.config.token_rate
    for e in edits:
        if e.kind == "replace":
            gestures[e.index] = _replacement(gestures[e.index], e, models, custom, rate)
    removed = {e.index for e in edits if e.kind == "remove"}
    gestures = [g for k, g in enumerate(gestures) if k not in removed]
    dropped: list[Dropped] = []
    for e in edits:
        if e.kind == "add":
            gestures = _added(gestures, e, result, models, dropped)
    return sorted(gestures, key=lambda g: g.merge_time), custom, dropped


def _replacement(old: PlannedGesture, e: Edit, models, custom: dict, rate: float
                 ) -> PlannedGesture:
    if e.clip is not None:
        gesture_id, label, latents = clip_latents(models, e.clip)
        custom[gesture_id] = latents
        variant, hands = 0, "both"
        seconds = len(latents["body"]) / rate
    else:
        gesture_id, variant = parse_gesture(e.gesture, models.library)
        label = models.library.get(gesture_id).label.upper()
        hands = models.library.hands(gesture_id, variant)
        seconds = models.token_library.seconds
    start = old.merge_time - LEAD_FRACTION * seconds
    return PlannedGesture(gesture_id, label, old.word_index, old.trigger_word, old.word_mid,
                          old.merge_time, start, start + seconds, old.snapped_to_beat, variant,
                          hands)


def _added(gestures: list[PlannedGesture], e: Edit, result: ResultFolder, models,
           dropped: list[Dropped]) -> list[PlannedGesture]:
    gesture_id, variant = parse_gesture(e.gesture, models.library)
    if e.word is None or not 0 <= e.word < len(result.words):
        raise SemgestError(f"{e.describe()}: the transcript has words 0..{len(result.words) - 1}")
    label = models.library.get(gesture_id).label.upper()
    placement = Placement(e.word, result.words[e.word].word, gesture_id, label)
    options = result.timeline.get("options", {})
    (new, *_), problems = _plan_one(placement, variant, result, models, options)
    if new is None:
        raise SemgestError(f"{e.describe()}: {problems[0].reason}")
    clash = next((g for g in gestures if new.start < g.end and g.start < new.end), None)
    if clash is not None:
        raise SemgestError(f"{e.describe()}: it would overlap {clash.gesture_id!r} at word "
                           f"{clash.word_index} ({clash.start:.2f}-{clash.end:.2f} s); remove "
                           "or replace that one instead")
    return [*gestures, new]


def _plan_one(placement, variant: int, result: ResultFolder, models, options: dict):
    kept, dropped = plan_merges(
        [placement], result.words, result.beats, result.duration_s,
        models.token_library.seconds, beat_snap=options.get("beat_snap", True),
        search_s=options.get("search_seconds", 0.35), hands_of=models.library.hands)
    if kept:
        kept[0].variant = variant
        kept[0].hands = models.library.hands(kept[0].gesture_id, variant)
        return kept, []
    return [None], dropped


def edit_result(folder: str | Path, edits: list[Edit], *, model_dir=None, library=None,
                video: bool = True, viewer: bool = True,
                progress: bool = True) -> tuple[SynthResult, Path, dict[str, float]]:
    """Apply ``edits`` to a result folder and rewrite its outputs: ``(the edited result, the
    folder, seconds per step)``."""
    if not edits:
        raise SemgestError("nothing to do: give --replace, --remove or --add")
    t0 = time.perf_counter()
    result = load_result(folder)
    saved_models = result.timeline.get("models", {}).get("folder")
    models = load_models(model_dir or (saved_models or None), library)
    loading = time.perf_counter() - t0
    t1 = time.perf_counter()
    options = SynthOptions.from_json(result.timeline.get("options", {}))
    gestures, custom, dropped = apply_edits(result, edits, models)
    motion, kept = merge_and_decode(models, result.tokens, gestures, dropped,
                                    result.duration_s, options, custom=custom)
    edit_s = time.perf_counter() - t1
    history = [*result.timeline.get(EDITS_KEY, []), *(e.describe() for e in edits)]
    edited = SynthResult(motion, result.tokens, result.words, result.beats, kept,
                         dropped, result.duration_s, result.speech, options,
                         {"edit": edit_s}, [], result.timeline.get("models", {}))
    outputs = write_outputs(edited, result.folder, video=video, viewer=viewer,
                            progress=progress, extra={EDITS_KEY: history})
    timings = {"model_loading": loading, "merge_and_decode": edit_s, **outputs}
    return edited, result.folder, timings
