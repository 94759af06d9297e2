"""The token library (paper Sec. 6.2): every gesture clip's stroke as tokenizer codes.

The stroke of each clip is cropped to a fixed window (1 s by default, centred on the
stroke; a captured clip without a stroke gets one from :mod:`semgest.library.strokes`),
encoded into body and hand tokens, and kept with its quantised latents, which the
alignment stage blends. Results are cached on disk, keyed by a fingerprint of the
tokenizer's weights and of the clip's definition and source file, so that a retrained
tokenizer or an edited gesture is never served stale codes.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from safetensors import safe_open
from safetensors.numpy import save_file
from tqdm import tqdm

from semgest.cache import cache_root
from semgest.errors import SemgestError
from semgest.io_utils import atomic_path
from semgest.library.library import Library
from semgest.library.strokes import detect_stroke
from semgest.motion.motion import Motion

STROKE_SECONDS = 1.0
CACHE_VERSION = 3  # bump when what an entry holds, how it is cropped or solved changes
PARTS = ("body", "hands")


@dataclass
class StrokeTokens:
    """One clip's stroke window: codes ``[R, L]`` and latents ``[L, C]`` per part."""

    gesture_id: str
    variant: int
    window: tuple[float, float]  # seconds in the clip
    codes: dict[str, np.ndarray]
    latents: dict[str, np.ndarray]

    @property
    def num_tokens(self) -> int:
        return int(self.codes["body"].shape[1])


def default_cache_dir() -> Path:
    return cache_root() / "tokens"


def tokenizer_fingerprint(tokenizer) -> str:
    """A hash of the tokenizer's config and weights (saved or in memory alike)."""
    digest = hashlib.sha256(json.dumps(tokenizer.config.to_dict(), sort_keys=True).encode())
    for name, tensor in sorted(tokenizer.model.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()[:20]


def stroke_window(stroke: tuple[float, float] | None, clip_seconds: float,
                  seconds: float = STROKE_SECONDS) -> tuple[float, float]:
    """A ``seconds`` window centred on the stroke, shifted to lie inside the clip."""
    if clip_seconds <= seconds:
        return 0.0, clip_seconds
    centre = clip_seconds / 2 if stroke is None else (stroke[0] + stroke[1]) / 2
    start = min(max(centre - seconds / 2, 0.0), clip_seconds - seconds)
    return start, start + seconds


class TokenLibrary:
    """``tokens(gesture_id, variant)`` for every clip of a library under one tokenizer."""

    def __init__(self, library: Library, tokenizer, cache_dir: str | Path | None = None,
                 seconds: float = STROKE_SECONDS):
        self.library = library
        self.tokenizer = tokenizer
        self.seconds = seconds
        self.cache_dir = Path(cache_dir) if cache_dir else default_cache_dir()
        self.fingerprint = tokenizer_fingerprint(tokenizer)
        self._memory: dict[tuple[str, int], StrokeTokens] = {}
        self._strokes: dict[tuple[str, int], Motion] = {}

    def tokens(self, gesture_id: str, variant: int | str = 0) -> StrokeTokens:
        gesture = self.library.get(gesture_id)
        index = self.library.variant_index(gesture.id, variant)
        key = (gesture.id, index)
        if key not in self._memory:
            path = self._cache_path(gesture.id, index)
            cached = _read_entry(path, gesture.id, index) if path.is_file() else None
            self._memory[key] = cached or self._encode(gesture.id, index, path)
        return self._memory[key]

    def stroke_motion(self, gesture_id: str, variant: int | str = 0) -> Motion:
        """The clip itself over its stroke window, at the tokenizer's frame rate: the
        frames its stroke tokens stand for. Made once per clip and shared (read-only), so
        that a long speech's hundreds of gestures do not each hold a copy of their clip."""
        entry = self.tokens(gesture_id, variant)
        key = (entry.gesture_id, entry.variant)
        if key not in self._strokes:
            motion = self.library.motion(gesture_id, entry.variant)
            fps = self.tokenizer.config.fps
            motion = motion if motion.fps == fps else motion.resample(fps)
            stroke = _crop(motion, entry.window).copy()  # not a view of the whole clip
            for array in (stroke.rotations, stroke.root_translation, stroke.local_translations):
                if array is not None:
                    array.flags.writeable = False
            self._strokes[key] = stroke
        return self._strokes[key]

    def all_tokens(self, progress: bool = False) -> list[StrokeTokens]:
        """Every clip of every gesture (encodes and caches what is missing)."""
        keys = [(g.id, k) for g in self.library.gestures for k in range(len(g.clips))]
        return [self.tokens(g, k) for g, k in tqdm(keys, disable=not progress, desc="strokes")]

    # -- internals -----------------------------------------------------------------------------
    def _encode(self, gesture_id: str, index: int, path: Path) -> StrokeTokens:
        motion = self.library.motion(gesture_id, index)
        window = stroke_window(self._stroke(gesture_id, index, motion), motion.seconds,
                               self.seconds)
        part = _crop(motion, window)
        codes = self.tokenizer.encode(part)
        entry = StrokeTokens(gesture_id, index, window,
                             {"body": codes.body, "hands": codes.hands},
                             self.tokenizer.latents(codes))
        _write_entry(path, entry)
        return entry

    def _stroke(self, gesture_id: str, index: int, motion: Motion):
        stroke = self.library.stroke(gesture_id, index)
        if stroke is None:
            stroke = detect_stroke(motion, seconds=self.seconds).stroke
        return stroke

    def _cache_path(self, gesture_id: str, index: int) -> Path:
        clip = self.library.get(gesture_id).clips[index]
        digest = hashlib.sha256(f"v{CACHE_VERSION}/{gesture_id}/{index}/{self.seconds}".encode())
        digest.update(clip.model_dump_json().encode())
        source = self.library.clip_path(clip)
        if not source.is_file():
            raise SemgestError(f"gesture {gesture_id!r}: clip file not found", source)
        digest.update(source.read_bytes())
        name = f"{gesture_id}-{index}-{digest.hexdigest()[:16]}.safetensors"
        return self.cache_dir / self.fingerprint / name


def _crop(motion: Motion, window: tuple[float, float]) -> Motion:
    # Length from the window's duration, not from rounding both ends, so that every
    # stroke of a library has the same number of frames and hence of tokens.
    start = round(window[0] * motion.fps)
    length = max(1, round((window[1] - window[0]) * motion.fps))
    return motion.slice(start, min(start + length, motion.num_frames))


def _write_entry(path: Path, entry: StrokeTokens) -> None:
    # safetensors writes the raw buffer: transposed views must be made contiguous first.
    tensors = {f"{p}_codes": np.ascontiguousarray(entry.codes[p], np.int64) for p in PARTS}
    tensors |= {f"{p}_latents": np.ascontiguousarray(entry.latents[p], np.float32) for p in PARTS}
    meta = {"window": json.dumps(list(entry.window))}
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=meta)


def _read_entry(path: Path, gesture_id: str, index: int) -> StrokeTokens | None:
    try:
        with safe_open(str(path), framework="numpy") as f:
            window = tuple(json.loads(f.metadata()["window"]))
            tensors = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118 (not a dict)
        return StrokeTokens(gesture_id, index, window,
                            {p: tensors[f"{p}_codes"] for p in PARTS},
                            {p: tensors[f"{p}_latents"] for p in PARTS})
    except Exception:  # a damaged cache entry is re-encoded, not fatal
        return None
