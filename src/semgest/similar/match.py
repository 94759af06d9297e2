"""Low-level matching (paper Sec. 7.4): windows of a motion base that move like a gesture.

A library gesture's stroke (the 1 s window of the token library) and every window of the
same length in a motion base are encoded with the tokenizer's encoder (pre-quantisation
latents ``[L, C]`` per part), averaged over time, and compared by Euclidean distance.

Each base motion is encoded once (in chunks with enough context on either side that the
result equals encoding the whole motion at once); every window's average is then a
difference of cumulative sums over the latent sequence, so all windows of an hour of
motion are scored with a few array operations. Greedy non-maximum suppression keeps the
best matches that do not overlap. Encoded bases can be cached on disk, keyed by the
tokenizer's fingerprint and each file's size and modification time.
"""

from __future__ import annotations

import hashlib
import shutil
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import safe_open
from safetensors.numpy import save_file
from tqdm import tqdm

from semgest.cache import cache_root
from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.io_utils import atomic_path
from semgest.library.inventory import INVENTORY_NAMES, Clip, save_inventory
from semgest.library.library import Library, default_library_path, is_default_library, load_library
from semgest.library.strokes import detect_stroke
from semgest.library.tokens import STROKE_SECONDS, stroke_window, tokenizer_fingerprint
from semgest.motion.bvh import save_bvh
from semgest.motion.files import load_motion
from semgest.motion.motion import Motion
from semgest.motion.retarget import to_default
from semgest.motion.skeletons import default_skeleton

PARTS = ("body", "hands")
CACHE_VERSION = 1  # bump when what a cached base entry holds changes
DEFAULT_STRIDE = 2  # token steps between window starts
CHUNK_TOKENS = 512  # encoder input per call, in tokens (attention memory grows as its square)


# -- results ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Match:
    """One window of the base: where it is and how far its averaged latent lies."""

    file: str  # the motion file (or the name of an in-memory motion)
    start_s: float
    end_s: float
    distance: float
    name: str = ""  # the clip's name in its dataset (file stem)
    label: str | None = None  # what the dataset calls the clip (SeG label, Bandai content)
    part_distances: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Match:
        return cls(str(d["file"]), float(d["start_s"]), float(d["end_s"]), float(d["distance"]),
                   str(d.get("name", "")), d.get("label"),
                   {k: float(v) for k, v in (d.get("part_distances") or {}).items()})


@dataclass
class EncodedMotion:
    """One base motion's encoder latents ``[L, C]`` per part, at ``token_rate`` per second."""

    file: str
    name: str
    latents: dict[str, np.ndarray]
    token_rate: float
    seconds: float
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def num_tokens(self) -> int:
        return int(self.latents["body"].shape[0])


@dataclass
class MotionBase:
    """Every motion of a base encoded under one tokenizer."""

    motions: list[EncodedMotion]
    fingerprint: str
    spec: str = ""
    encode_seconds: float = 0.0  # time spent loading and encoding (0 for cached entries)
    cached: int = 0  # how many motions came from the cache

    @property
    def seconds(self) -> float:
        return float(sum(m.seconds for m in self.motions))

    @classmethod
    def from_motions(cls, tokenizer, motions: dict[str, Motion] | Sequence[tuple[str, Motion]],
                     meta: dict[str, dict[str, Any]] | None = None) -> MotionBase:
        """A base of in-memory motions, by name (e.g. results not saved yet)."""
        items = motions.items() if isinstance(motions, dict) else motions
        started = time.perf_counter()
        encoded = [_encoded(tokenizer, motion, name, name, (meta or {}).get(name, {}))
                   for name, motion in items]
        if not encoded:
            raise SemgestError("the motion base is empty")
        return cls(encoded, tokenizer_fingerprint(tokenizer), "<memory>",
                   time.perf_counter() - started)


def _encoded(tokenizer, motion: Motion, file: str, name: str, meta: dict) -> EncodedMotion:
    motion = on_tokenizer_skeleton(tokenizer, motion)
    latents = encode_long(tokenizer, motion)
    rate = tokenizer.config.fps / tokenizer.config.downsample
    return EncodedMotion(file, name, latents, rate, motion.seconds, meta)


# -- encoding ---------------------------------------------------------------------------------
def on_tokenizer_skeleton(tokenizer, motion: Motion) -> Motion:
    """The motion retargeted to the default skeleton unless it already has the tokenizer's
    joint names (SeG and our own motion do)."""
    if motion.skeleton.names == tokenizer.skeleton.names:
        return motion

    return to_default(motion)


def context_tokens(config) -> int:
    """Tokens either side of a chunk that the encoder's output can depend on (an upper bound:
    the attention band of every layer plus the convolutions' reach)."""
    dilations = sum(3**i for i in range(config.res_blocks))
    frames = 1  # the input convolution
    for level in range(1, config.levels + 1):  # stride-2 convolution, then residual blocks
        frames += 2 ** level + dilations * 2**level
    if config.levels == 0:
        frames += dilations
    conv = -(-frames // config.downsample) + 1  # + the output convolution
    return config.attention_radius * config.transformer_layers + conv + 1


def encode_long(tokenizer, motion: Motion, chunk_tokens: int = CHUNK_TOKENS
                ) -> dict[str, np.ndarray]:
    """``tokenizer.encode_latents(motion)`` for motion of any length, in chunks.

    Each chunk is encoded with :func:`context_tokens` of real motion on either side, which
    is then cut off, so the latents equal encoding the whole motion in one pass (whose
    attention mask would need memory quadratic in the length).
    """
    d = tokenizer.config.downsample
    feats, _ = tokenizer.normalized_features(motion)
    feats = tokenizer.pad(feats)
    length = len(feats) // d
    margin = context_tokens(tokenizer.config)
    chunk = max(1, int(chunk_tokens))
    if length <= chunk + 2 * margin:
        return tokenizer.encode_latents(motion)
    parts = tokenizer.split_parts(feats)
    out: dict[str, list[np.ndarray]] = {p: [] for p in PARTS}
    with torch.no_grad():
        for start in range(0, length, chunk):
            stop = min(start + chunk, length)
            lo, hi = max(0, start - margin), min(length, stop + margin)
            for p in PARTS:
                z = tokenizer.model.part(p).encoder(parts[p][:, lo * d:hi * d])[0].numpy()
                out[p].append(z[start - lo:stop - lo])
    return {p: np.concatenate(out[p]) for p in PARTS}


def encode_base(tokenizer, spec: str, *, cache_dir: str | Path | None = None,
                progress: bool = False, limit: int | None = None) -> MotionBase:
    """Encode every motion of a dataset spec (``"folder:DIR"``, ``"seg:..."``, ...).

    ``cache_dir`` (None: no cache) keeps each file's latents, keyed by the tokenizer's
    fingerprint and the file's path, size and modification time.
    """
    dataset = open_dataset(spec)  # raises SemgestError naming a bad spec or folder
    fingerprint = tokenizer_fingerprint(tokenizer)
    sources = dataset.sources[:limit] if limit else dataset.sources
    cache = Path(cache_dir) / fingerprint if cache_dir is not None else None
    motions, cached, started = [], 0, time.perf_counter()
    for source in tqdm(sources, desc="encoding base", unit="clip", disable=not progress):
        meta = dict(source.meta)
        path = cache / _cache_name(source.motion) if cache is not None else None
        entry = _read_entry(path, meta) if path is not None and path.is_file() else None
        if entry is not None:
            cached += 1
        else:
            try:
                motion = dataset.load(source).motion
                entry = _encoded(tokenizer, motion, str(source.motion), source.motion.stem, meta)
            except SemgestError as err:
                if err.path is not None:
                    raise
                raise SemgestError(err.reason, source.motion) from None
            if path is not None:
                _write_entry(path, entry)
        motions.append(entry)
    return MotionBase(motions, fingerprint, spec, time.perf_counter() - started, cached)


def default_cache_dir() -> Path:
    return cache_root() / "motion-base"


def _cache_name(path: Path) -> str:
    stat = path.stat()
    key = f"v{CACHE_VERSION}/{path.resolve()}/{stat.st_size}/{stat.st_mtime_ns}"
    return f"{path.stem[:40]}-{hashlib.sha256(key.encode()).hexdigest()[:16]}.safetensors"


def _write_entry(path: Path, entry: EncodedMotion) -> None:
    tensors = {p: np.ascontiguousarray(entry.latents[p], np.float32) for p in PARTS}
    meta = {"file": entry.file, "name": entry.name, "token_rate": repr(entry.token_rate),
            "seconds": repr(entry.seconds)}
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=meta)


def _read_entry(path: Path, meta: dict) -> EncodedMotion | None:
    try:
        with safe_open(str(path), framework="numpy") as f:
            info = f.metadata()
            latents = {p: f.get_tensor(p) for p in PARTS}
        return EncodedMotion(info["file"], info["name"], latents, float(info["token_rate"]),
                             float(info["seconds"]), meta)
    except Exception:  # a damaged entry is encoded again, not fatal
        return None


# -- the query --------------------------------------------------------------------------------
@dataclass
class GestureQuery:
    """A gesture's averaged stroke latent and the window length it was taken over."""

    gesture_id: str
    variant: int
    window: tuple[float, float]  # seconds in the clip
    mean: dict[str, np.ndarray]  # [C] per part
    num_tokens: int


def gesture_query(tokenizer, library: Library, gesture_id: str, variant: int | str = 0, *,
                  context: bool = True, seconds: float = STROKE_SECONDS) -> GestureQuery:
    """The averaged encoder latent of a gesture clip's stroke window.

    ``context`` encodes the whole clip and averages the stroke window's tokens (as every
    base window is encoded in its context); otherwise the window is cropped and encoded
    alone, as the token library does.
    """
    gesture = library.get(gesture_id)  # raises SemgestError naming an unknown id
    index = library.variant_index(gesture.id, variant)
    motion = on_tokenizer_skeleton(tokenizer, library.motion(gesture.id, index))
    stroke = library.stroke(gesture.id, index)
    if stroke is None:
        stroke = detect_stroke(motion, seconds=seconds).stroke
    window = stroke_window(stroke, motion.seconds, seconds)
    d, fps = tokenizer.config.downsample, tokenizer.config.fps
    first = round(window[0] * fps) // d
    count = max(1, round((window[1] - window[0]) * fps / d))
    if context:
        latents = encode_long(tokenizer, motion)
        total = len(latents["body"])
        first = min(first, max(0, total - count))
        latents = {p: z[first:first + count] for p, z in latents.items()}
    else:
        start = round(window[0] * motion.fps)
        length = max(1, round((window[1] - window[0]) * motion.fps))
        latents = tokenizer.encode_latents(motion.slice(start, start + length))
    count = len(latents["body"])
    mean = {p: z.mean(axis=0) for p, z in latents.items()}
    return GestureQuery(gesture.id, index, window, mean, count)


# -- scoring and suppression ------------------------------------------------------------------
def window_distances(latents: dict[str, np.ndarray], query: dict[str, np.ndarray], width: int,
                     stride: int = DEFAULT_STRIDE, parts: Sequence[str] = PARTS
                     ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Window starts (token index) and, per part, the distance of each window's mean latent.

    Windows of ``width`` tokens start every ``stride`` tokens; the last one ends at the end
    of the sequence. A sequence shorter than ``width`` is one window, averaged whole.
    """
    length = len(latents[parts[0]])
    width = min(width, length)
    starts = np.arange(0, length - width + 1, max(1, stride))
    if starts[-1] != length - width:
        starts = np.append(starts, length - width)
    dists = {}
    for p in parts:
        z = latents[p].astype(np.float64)
        csum = np.concatenate([np.zeros((1, z.shape[1])), np.cumsum(z, axis=0)])
        means = (csum[starts + width] - csum[starts]) / width
        dists[p] = np.linalg.norm(means - query[p][None].astype(np.float64), axis=1)
    return starts, dists


def suppress(order: np.ndarray, files: np.ndarray, starts: np.ndarray, width: np.ndarray,
             lengths: dict[int, int], top: int | None, max_per_file: int | None = None
             ) -> list[int]:
    """Greedy non-maximum suppression: candidates in ``order`` (best first) are kept unless
    they overlap a kept window of the same file; stops at ``top`` kept."""
    taken = {f: np.zeros(n, dtype=bool) for f, n in lengths.items()}
    per_file: dict[int, int] = {}
    kept: list[int] = []
    for i in order:
        f, s, w = int(files[i]), int(starts[i]), int(width[i])
        if max_per_file is not None and per_file.get(f, 0) >= max_per_file:
            continue
        if taken[f][s:s + w].any():
            continue
        taken[f][s:s + w] = True
        per_file[f] = per_file.get(f, 0) + 1
        kept.append(int(i))
        if top is not None and len(kept) >= top:
            break
    return kept


def search(base: MotionBase, query: GestureQuery, *, top: int | None = 10,
           threshold: float | None = None, stride: int = DEFAULT_STRIDE,
           parts: Sequence[str] = PARTS, max_per_file: int | None = None) -> list[Match]:
    """The best non-overlapping windows of ``base`` for ``query``, nearest first."""
    parts = check_parts(parts)
    if top is not None and top < 1:
        raise SemgestError(f"top must be at least 1, got {top}")
    files, starts, widths, totals, per_part = [], [], [], [], {p: [] for p in parts}
    lengths = {}
    for k, m in enumerate(base.motions):
        if m.num_tokens == 0:
            continue
        s, dists = window_distances(m.latents, query.mean, query.num_tokens, stride, parts)
        w = min(query.num_tokens, m.num_tokens)
        lengths[k] = m.num_tokens
        files.append(np.full(len(s), k))
        starts.append(s)
        widths.append(np.full(len(s), w))
        for p in parts:
            per_part[p].append(dists[p])
        totals.append(np.sqrt(sum(dists[p] ** 2 for p in parts)))
    if not files:
        return []
    files_a, starts_a, widths_a = (np.concatenate(a) for a in (files, starts, widths))
    total = np.concatenate(totals)
    part_a = {p: np.concatenate(v) for p, v in per_part.items()}
    candidates = np.arange(len(total)) if threshold is None else np.flatnonzero(total <= threshold)
    order = candidates[np.argsort(total[candidates], kind="stable")]
    kept = suppress(order, files_a, starts_a, widths_a, lengths, top, max_per_file)
    matches = []
    for i in kept:
        m = base.motions[int(files_a[i])]
        start = starts_a[i] / m.token_rate
        end = min((starts_a[i] + widths_a[i]) / m.token_rate, m.seconds)
        matches.append(Match(m.file, round(float(start), 4), round(float(end), 4),
                             float(total[i]), m.name, clip_label(m.meta),
                             {p: float(part_a[p][i]) for p in parts}))
    return matches


def clip_label(meta: dict[str, Any]) -> str | None:
    """What the dataset says a clip shows: SeG's label, Bandai's content, else nothing."""
    for key in ("label", "content"):
        if meta.get(key):
            return str(meta[key])
    return None


def check_parts(parts: Iterable[str]) -> tuple[str, ...]:
    parts = tuple(parts)
    bad = [p for p in parts if p not in PARTS]
    if bad or not parts:
        raise SemgestError(f"parts must be some of {', '.join(PARTS)}, got {list(parts)}")
    return parts


def find_similar(tokenizer, library: Library, gesture_id: str, base: str | MotionBase, *,
                 top: int | None = 10, threshold: float | None = None, variant: int | str = 0,
                 parts: Sequence[str] = PARTS, stride: int = DEFAULT_STRIDE,
                 context: bool = True, centre: bool = False, max_per_file: int | None = None,
                 cache_dir: str | Path | None = None, progress: bool = False) -> list[Match]:
    """Windows of a motion base (a dataset spec or an encoded :class:`MotionBase`) nearest
    to a library gesture's stroke, best first, not overlapping one another.

    ``centre`` moves the query by the difference of the base's and the library's mean
    latents (see :func:`centred_query`).
    """
    parts = check_parts(parts)
    query = gesture_query(tokenizer, library, gesture_id, variant, context=context)
    if isinstance(base, str):
        base = encode_base(tokenizer, base, cache_dir=cache_dir, progress=progress)
    elif base.fingerprint != tokenizer_fingerprint(tokenizer):
        raise SemgestError("the motion base was encoded with a different tokenizer")
    if centre:
        query = centred_query(query, library_mean(tokenizer, library, context=context), base)
    return search(base, query, top=top, threshold=threshold, stride=stride, parts=parts,
                  max_per_file=max_per_file)


def library_mean(tokenizer, library: Library, context: bool = True) -> dict[str, np.ndarray]:
    """The mean over the library's gestures of their first clip's averaged stroke latent."""
    queries = [gesture_query(tokenizer, library, g.id, 0, context=context)
               for g in library.gestures]
    return {p: np.mean([q.mean[p] for q in queries], axis=0) for p in PARTS}


def base_mean(base: MotionBase) -> dict[str, np.ndarray]:
    """The mean latent over every token of the base."""
    return {p: np.concatenate([m.latents[p] for m in base.motions]).mean(axis=0)
            for p in PARTS}


def centred_query(query: GestureQuery, library_centre: dict[str, np.ndarray],
                  base: MotionBase) -> GestureQuery:
    """The query moved from the library's domain to the base's: ``z + mean(base) -
    mean(library)``. Authored motion and motion capture differ in ways every gesture shares
    (proportions, rest hand, stance); this takes the shared part out of the distance."""
    centre = base_mean(base)
    mean = {p: query.mean[p] - library_centre[p] + centre[p] for p in PARTS}
    return GestureQuery(query.gesture_id, query.variant, query.window, mean, query.num_tokens)


# -- adding matches to a library ----------------------------------------------------------------
def add_matches_as_variants(library_dir: str | Path, gesture_id: str, matches: Sequence[Match],
                            *, source: str | Path | Library | None = None,
                            margin_s: float = 0.5, prefix: str = "match") -> list[str]:
    """Write each match as a new BVH clip of ``gesture_id`` in the user library at
    ``library_dir``; returns the new clip names.

    A folder without an inventory is first made a copy of ``source`` (default: the shipped
    library): its inventory and the files its clips name by relative path, so the original
    is never changed. The shipped library itself is refused as a target. Each clip holds the
    window plus up to ``margin_s`` of motion either side, and records the window as its
    stroke; a window already added (same file and times) is skipped.
    """
    folder = Path(library_dir)
    if is_default_library(folder) or default_library_path().resolve() in folder.resolve().parents:
        raise SemgestError("the shipped default library is not changed in place; give a "
                           "user library folder (it is created as a copy)", folder)
    if not any((folder / n).is_file() for n in INVENTORY_NAMES):
        copy_library(source, folder)
    library = load_library(folder, check_clips=False)
    gesture = library.get(gesture_id)
    inventory = library.inventory.model_copy(deep=True)
    target = next(g for g in inventory.gestures if g.id == gesture.id)
    hands = library.hands(gesture.id, 0)
    seen = {(c.bvh, c.stroke) for c in target.clips}
    names, used = [], set(target.clip_names())
    for match in matches:
        motion = _load_match_motion(match, load_motion)
        if motion.skeleton.names != default_skeleton().names:
            motion = to_default(motion)
        lo = max(0.0, match.start_s - margin_s)
        hi = min(motion.seconds, match.end_s + margin_s)
        first, last = round(lo * motion.fps), round(hi * motion.fps)
        stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in Path(match.file).stem)
        rel = f"clips/{gesture.id}-{stem}-{round(match.start_s * 1000):07d}.bvh"
        stroke = (round(match.start_s - first / motion.fps, 4),
                  round(match.end_s - first / motion.fps, 4))
        if (rel, stroke) in seen:
            continue
        save_bvh(motion.slice(first, max(last, first + 1)), folder / rel)
        name = _fresh_name(prefix, used)
        target.clips.append(Clip(name=name, bvh=rel, stroke=stroke, hands=hands))
        seen.add((rel, stroke))
        names.append(name)
    if names:
        save_inventory(inventory, library.path)
    return names


def _load_match_motion(match: Match, load_motion) -> Motion:
    path = Path(match.file)
    if not path.is_file():
        raise SemgestError("the matched motion file is not there (was the base in memory?)",
                           path)
    return load_motion(path)


def _fresh_name(prefix: str, used: set[str]) -> str:
    k = 1
    while f"{prefix}-{k}" in used:
        k += 1
    used.add(f"{prefix}-{k}")
    return f"{prefix}-{k}"


def copy_library(source: str | Path | Library | None, folder: Path) -> Path:
    """Copy a library's inventory and the files its clips name relatively into ``folder``
    (absolute clip paths are kept as they are). Returns the new inventory file."""
    library = source if isinstance(source, Library) else load_library(source, check_clips=False)
    folder.mkdir(parents=True, exist_ok=True)
    for gesture in library.gestures:
        for clip in gesture.clips:
            name = clip.bvh if clip.bvh is not None else clip.authored.split("#")[0]
            if Path(name).is_absolute():
                continue
            dest = folder / name
            if not dest.exists():
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(library.clip_path(clip), dest)
    out = folder / library.path.name
    out.write_bytes(library.path.read_bytes())
    return out
