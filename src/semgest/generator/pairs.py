"""Paired training data of the gesture generator: per clip, raw audio features ``[L, 48]``
at the token rate and the tokenizer's codes ``[2R, L]``, and the rows the loop samples.

``data`` is a dataset spec: readers in :data:`PAIR_READERS` produce pairs directly (plugged in
with :func:`register_pair_reader`); any other spec goes through
:func:`semgest.data.open_dataset` (clips with audio), its motion encoded by the tokenizer and
its audio turned into features. The pairs are computed once and cached, keyed by the
tokenizer's content hash, the spec and the audio feature version.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.numpy import load_file, save_file

from semgest.audio.features import FEATURE_VERSION, AudioFeatureStats, audio_features
from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.generator.config import GeneratorConfig
from semgest.generator.generator import tokens_to_codes
from semgest.generator.model import audio_context
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.motion.retarget import to_default
from semgest.tokenizer import GestureTokenizer
from semgest.training.distributed import barrier

CACHE_DIR = "cache"
TOKENIZER_FILES = ("config.json", "model.safetensors", "feature_stats.safetensors")


@dataclass
class TokenPair:
    """One clip: raw audio features ``[L, A]`` and codes ``[2R, L]`` (body, then hands).

    ``valid`` ``[L]`` (bool) selects the steps whose codes count in the loss; None: all
    (semantic fine-tuning counts only the merge intervals)."""

    name: str
    audio: np.ndarray
    codes: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    valid: np.ndarray | None = None


PairReader = Callable[[str, GestureTokenizer, "int | None"], Iterator[TokenPair]]
PAIR_READERS: dict[str, PairReader] = {}


def register_pair_reader(name: str, reader: PairReader) -> None:
    """``reader(folder, tokenizer, max_clips)`` yields pairs for specs ``name:folder``."""
    PAIR_READERS[name] = reader


def dataset_pairs(spec: str, tokenizer: GestureTokenizer, max_clips: int | None
                  ) -> Iterator[TokenPair]:
    """Pairs from a motion dataset with speech audio; clips without audio are skipped."""
    dataset = open_dataset(spec)
    sources = [s for s in dataset.sources if s.audio is not None][:max_clips]
    if not sources:
        raise SemgestError(f"no clip of {spec!r} has speech audio beside its motion")
    rate = tokenizer.config.fps / tokenizer.config.downsample
    for source in sources:
        clip = dataset.load(source)
        motion = clip.motion
        if motion.skeleton.names != tokenizer.skeleton.names:
            motion = to_default(motion)
        codes = tokens_to_codes(tokenizer.encode(motion))
        audio = audio_features(clip.audio, rate)
        steps = min(len(audio), codes.shape[1])  # the two may differ by a rounding step
        yield TokenPair(clip.name or source.motion.stem, audio[:steps], codes[:, :steps],
                        clip.meta)


def tokenizer_hash(directory: str | Path) -> str:
    """SHA-256 of the tokenizer's saved files: the key of the token cache."""
    digest = hashlib.sha256()
    for name in TOKENIZER_FILES:
        path = Path(directory) / name
        if path.is_file():
            digest.update(name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _spec_key(spec: str) -> str:
    reader, _, folder = spec.partition(":")
    return f"{reader}:{Path(folder).resolve()}" if folder else spec


def pairs_cache_file(data: str, tok_hash: str, cache_dir: Path | None,
                     max_clips: int | None) -> tuple[str, Path | None]:
    """The cache key text of ``data``'s pairs under a tokenizer hash, and its file."""
    key_text = json.dumps([tok_hash, _spec_key(data), max_clips, FEATURE_VERSION])
    key = hashlib.sha256(key_text.encode()).hexdigest()[:16]
    return key_text, cache_dir / f"pairs-{key}.safetensors" if cache_dir is not None else None


def read_cached_pairs(cache: Path) -> dict[str, TokenPair]:
    arrays = load_file(str(cache))
    names = json.loads(cache.with_suffix(".json").read_text(encoding="utf-8"))["names"]
    return {n: TokenPair(n, arrays[f"{n}/audio"], arrays[f"{n}/codes"]) for n in names}


def load_pairs(data: str, tokenizer_dir: str | Path, cache_dir: Path | None,
               max_clips: int | None = None) -> dict[str, TokenPair]:
    """All pairs of ``data`` by name, from the cache when the tokenizer is unchanged."""
    key_text, cache = pairs_cache_file(data, tokenizer_hash(tokenizer_dir), cache_dir,
                                       max_clips)
    if cache is not None and cache.is_file():
        return read_cached_pairs(cache)
    tokenizer = GestureTokenizer.from_pretrained(tokenizer_dir)
    reader, _, folder = data.partition(":")
    source = (PAIR_READERS[reader](folder, tokenizer, max_clips) if reader in PAIR_READERS
              else dataset_pairs(data, tokenizer, max_clips))
    pairs = {p.name: p for p in source}
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"{n}/{k}": np.ascontiguousarray(getattr(p, k))
                  for n, p in pairs.items() for k in ("audio", "codes")}
        with atomic_path(cache) as tmp:
            save_file(arrays, str(tmp))
        write_text_atomic(cache.with_suffix(".json"),
                          json.dumps({"key": key_text, "names": list(pairs)}))
    return pairs


# The last column of a row: the step's codes are a loss target (1), the step is real but
# only context (CONTEXT_STEP: the rhythm around a semantic pair's merge intervals, where
# fine-tuning keeps the base's predictions), or the step is padding past the clip's end (0).
CONTEXT_STEP = 0.5


def pair_rows(pair: TokenPair, stats: AudioFeatureStats | None, cfg: GeneratorConfig
              ) -> np.ndarray:
    """One float32 row per step, ``[prev codes 2R | target codes 2R | audio ctx | valid]``,
    plus a final padding row, so that a window held past a short clip's end is masked."""
    codes = torch.from_numpy(np.asarray(pair.codes, dtype=np.int64))
    feats = stats.normalize(pair.audio) if stats is not None else pair.audio
    ctx = audio_context(torch.from_numpy(np.asarray(feats, np.float32))[None],
                        cfg.audio_lookahead)[0]
    prev = torch.cat([torch.full_like(codes[:, :1], cfg.codebook_size), codes[:, :-1]], dim=1)
    valid = (torch.ones(codes.shape[1], 1) if pair.valid is None
             else torch.from_numpy(np.where(np.asarray(pair.valid, bool), 1.0, CONTEXT_STEP)
                                   .astype(np.float32).reshape(-1, 1)))
    rows = torch.cat([prev.T.float(), codes.T.float(), ctx, valid], dim=1)
    return torch.cat([rows, torch.zeros_like(rows[:1])]).numpy()


def split_rows(batch: torch.Tensor, levels: int):
    """Inverse of :func:`pair_rows` on a batch ``[B, T, F]``: prev, targets, audio, mask."""
    prev = batch[..., :levels].long().transpose(1, 2)
    targets = batch[..., levels:2 * levels].long().transpose(1, 2)
    mask = is_target(batch[..., -1])
    # Held rows past the end carry zeros: BOS-free, valid codes, masked out of the loss.
    return prev, targets, batch[..., 2 * levels:-1], mask


def is_target(flag):
    """Which rows' last column (see :data:`CONTEXT_STEP`) marks a loss target."""
    return flag > (1 + CONTEXT_STEP) / 2


def context_mask(batch: torch.Tensor) -> torch.Tensor:
    """``[B, T]``: the real steps of a batch of :func:`pair_rows` that are not loss targets."""
    flag = batch[..., -1]
    return (flag > CONTEXT_STEP / 2) & ~is_target(flag)


def load_ranked_pairs(data: str, tokenizer: str | Path, cache_dir: Path,
                      max_clips: int | None, rank: int) -> dict[str, TokenPair]:
    """Rank 0 fills the cache first; the other ranks then read it instead of recomputing."""
    if rank == 0:
        pairs = load_pairs(data, tokenizer, cache_dir, max_clips)
    barrier()
    return pairs if rank == 0 else load_pairs(data, tokenizer, cache_dir, max_clips)


def check_pairs(pairs: dict[str, TokenPair], cfg: GeneratorConfig) -> None:
    if not pairs:
        raise SemgestError("the training data has no (audio, tokens) pairs")
    for p in pairs.values():
        if p.codes.shape[0] != cfg.levels or p.audio.shape != (p.codes.shape[1], cfg.audio_dim):
            raise SemgestError(f"pair {p.name!r}: codes {p.codes.shape} and audio "
                               f"{p.audio.shape} do not fit {cfg.levels} levels x L steps")
