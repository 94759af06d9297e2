"""Training the gesture generator: paired (audio features, tokens) clips, cross-entropy.

Data. A training set is a list of :class:`TokenPair`: raw audio features ``[L, 48]`` at the
token rate and the tokenizer's codes ``[2R, L]`` of the same clip. ``data`` is a dataset spec:
readers in :data:`PAIR_READERS` produce pairs directly (the later ``synthetic`` reader plugs
in here with :func:`register_pair_reader`); any other spec goes through
:func:`semgest.data.open_dataset` (clips with audio: ``beat``, ``zeggs``, ``beat2``,
``folder``), its motion encoded by the tokenizer and its audio turned into features. The
pairs are computed once and cached under ``cache/``, keyed by the tokenizer's content hash,
the spec and the audio feature version.

Loop. :class:`GeneratorTask` in the loop of :mod:`semgest.training`: random windows of
``clip_seconds`` (4 s), AdamW (decay on matrices only), warm-up + cosine, checkpoints,
resume, ``max_minutes``, data-parallel under ``torchrun``. Every ``eval_every`` steps the
dev clips' loss is logged and the lowest-loss model kept in ``best_dev/``; the run exports
its last step. The semantic fine-tune (:mod:`semgest.generator.finetune`) is a subclass.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from semgest.audio.features import FEATURE_VERSION, AudioFeatureStats
from semgest.errors import SemgestError
from semgest.generator.config import (
    PRESETS,
    GeneratorConfig,
    GeneratorPreset,
    GeneratorTrainConfig,
)
from semgest.generator.generator import TOKENIZER_DIR, GestureGenerator, tokens_to_codes
from semgest.generator.model import audio_context, cross_entropy
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.tokenizer import GestureTokenizer
from semgest.training import (
    LOG_FILE,
    TrainState,
    TrainTask,
    WindowSampler,
    mean_across_ranks,
    read_checkpoint_config,
    replace_folder,
    resolve_preset,
    run_training,
    split_clips,
    with_overrides,
)
from semgest.training.distributed import barrier

BEST_DEV_DIR = "best_dev"  # the model with the lowest dev loss so far
SPLIT_FILE = "split.json"
CACHE_DIR = "cache"
TOKENIZER_FILES = ("config.json", "model.safetensors", "feature_stats.safetensors")
__all__ = ["BEST_DEV_DIR", "CACHE_DIR", "LOG_FILE", "GeneratorTask", "TokenPair",
           "load_pairs", "pair_rows", "register_pair_reader", "split_rows", "train_generator"]


# -- paired data ---------------------------------------------------------------------------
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
    from semgest.audio.features import audio_features
    from semgest.data import open_dataset
    from semgest.motion.retarget import to_default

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
    from safetensors.numpy import load_file

    arrays = load_file(str(cache))
    names = json.loads(cache.with_suffix(".json").read_text(encoding="utf-8"))["names"]
    return {n: TokenPair(n, arrays[f"{n}/audio"], arrays[f"{n}/codes"]) for n in names}


def load_pairs(data: str, tokenizer_dir: str | Path, cache_dir: Path | None,
               max_clips: int | None = None) -> dict[str, TokenPair]:
    """All pairs of ``data`` by name, from the cache when the tokenizer is unchanged."""
    from safetensors.numpy import save_file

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


# -- the task ------------------------------------------------------------------------------
class GeneratorTask(TrainTask):
    """Teacher-forced cross-entropy of the tokens on random windows of paired clips."""

    name = "generator"
    betas = (0.9, 0.95)

    def __init__(self, data: str, tokenizer: str | Path, run: GeneratorPreset,
                 max_steps: int | None = None):
        self.data, self.tokenizer, self.run, self.max_steps = data, tokenizer, run, max_steps

    def configure(self, checkpoint: Path | None) -> None:
        self.model_config = model_config_for(self.run, self.tokenizer)
        self.config = self.run.train
        if checkpoint is not None:
            self.resume_settings(checkpoint, tokenizer_hash(self.tokenizer))

    def resume_settings(self, checkpoint: Path, expected_hash: str | None) -> None:
        """The settings of the run being continued, which must be on the same tokens."""
        saved = read_checkpoint_config(checkpoint)
        if saved.get("tokenizer_hash") != expected_hash:
            raise SemgestError("the checkpoint was trained on other tokens (its tokenizer "
                               "differs); start a new run instead of --resume", checkpoint)
        try:
            self.model_config = GeneratorConfig.from_dict(saved["config"])
            self.config = with_overrides(GeneratorTrainConfig.from_dict(saved["train"]),
                                         max_steps=self.max_steps)
        except (KeyError, TypeError, ValueError) as exc:
            raise SemgestError(f"bad checkpoint config ({exc})", checkpoint) from None

    def build(self, checkpoint: Path | None) -> None:
        cfg, tcfg = self.model_config, self.config
        pairs = load_ranked_pairs(self.data, self.tokenizer, self.out_dir / CACHE_DIR,
                                  tcfg.max_clips, self.rank)
        check_pairs(pairs, cfg)
        split = split_clips(list(pairs), tcfg.dev_clips, tcfg.seed)
        stats = AudioFeatureStats.from_features([pairs[n].audio for n in split["train"]],
                                                cfg.token_rate)
        meta = {"train": tcfg.to_dict(), "data": self.data, "split": split,
                "tokenizer_hash": tokenizer_hash(self.tokenizer)}
        self.gen = GestureGenerator(cfg, audio_stats=stats, meta=meta)
        self.finish_build(checkpoint, pairs, split)
        self.dev_pairs = ([pairs[n] for n in split["dev"]] if tcfg.eval_every > 0 else [])
        self.best = _kept_best(self.out_dir) if checkpoint is not None else {}
        self.sampler = WindowSampler(self.rows, self.window, tcfg.seed, self.rank)

    def finish_build(self, checkpoint: Path | None, pairs: dict[str, TokenPair],
                     split: dict[str, list[str]]) -> None:
        """The checkpoint's weights and audio statistics; the split and the tokenizer copy
        written; the training rows."""
        cfg, tcfg = self.model_config, self.config
        self.model = self.gen.model
        if checkpoint is not None:
            loaded = GestureGenerator.from_pretrained(checkpoint)
            self.model.load_state_dict(loaded.model.state_dict())
            self.gen.audio_stats = loaded.audio_stats
        if self.rank == 0:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self.out_dir / SPLIT_FILE, json.dumps(split, indent=1))
            tokenizer = GestureTokenizer.from_pretrained(self.tokenizer)
            tokenizer.save_pretrained(self.out_dir / TOKENIZER_DIR)
        self.window = min(cfg.block_size, max(2, round(tcfg.clip_seconds * cfg.token_rate)))
        self.rows = [pair_rows(pairs[n], self.gen.audio_stats, cfg) for n in split["train"]]

    def param_groups(self) -> list[dict[str, Any]]:
        """Weight decay on matrices only (nanoGPT's rule: no decay on norms, biases)."""
        params = [p for p in self.model.parameters() if p.requires_grad]
        return [{"params": [p for p in params if p.dim() >= 2],
                 "weight_decay": self.config.weight_decay},
                {"params": [p for p in params if p.dim() < 2], "weight_decay": 0.0}]

    def batch(self, step: int) -> torch.Tensor:
        return torch.from_numpy(self.sampler.batch(self.config.batch_size, step))

    def loss(self, batch: torch.Tensor) -> tuple[torch.Tensor, dict[str, Any]]:
        prev, targets, audio, mask = split_rows(batch, self.model_config.levels)
        self.logits = self.net(prev, audio, targets)  # kept for a subclass's extra terms
        return cross_entropy(self.logits, targets, mask), {}

    def evaluate(self, state: TrainState) -> dict[str, Any] | None:
        if not self.dev_pairs or state.step % self.config.eval_every:
            return None
        loss, self.best = _track_dev_loss(self.gen, self.dev_pairs, state, self.best,
                                          self.out_dir, self.rank)
        return {"dev_loss": loss}

    def save_model(self, folder: Path, state: TrainState) -> None:
        self.gen.save_pretrained(folder, {})

    def export(self, out_dir: Path, state: TrainState) -> None:
        self.gen.save_pretrained(out_dir, {"step": state.step,
                                           "elapsed_seconds": state.elapsed_seconds})


def model_config_for(preset: GeneratorPreset, tokenizer_dir: str | Path) -> GeneratorConfig:
    """The preset's network with R, N, fps and d taken from the tokenizer."""
    from dataclasses import replace

    tok_cfg = json.loads((Path(tokenizer_dir) / "config.json").read_text(encoding="utf-8"))
    t = tok_cfg["config"]
    codebooks = 1 if t.get("quantizer") == "vq" else t["num_quantizers"]
    return replace(preset.model, codebooks=codebooks, codebook_size=t["codebook_size"],
                   fps=t["fps"], downsample=t["downsample"])


def train_generator(
    data: str | None,
    tokenizer: str | Path | None,
    out_dir: str | Path,
    preset: str = "demo",
    *,
    resume: bool = False,
    max_minutes: float | None = None,
    seed: int | None = None,
    max_steps: int | None = None,
    max_clips: int | None = None,
    progress: bool = True,
) -> Path:
    """Train (or with ``resume`` continue) a generator into ``out_dir``; returns ``out_dir``.

    CLI: ``semgest train generator --data SPEC --tokenizer DIR --preset P -o DIR [--resume]
    [--max-minutes M]`` maps to ``train_generator(SPEC, DIR, OUT, P, resume=...,
    max_minutes=M)``. The semantic fine-tune is
    :func:`semgest.generator.finetune.finetune_generator`.
    """
    if data is None or tokenizer is None:
        raise SemgestError("training a generator needs --data and --tokenizer")
    run = resolve_preset(PRESETS, preset, "generator", seed=seed, max_steps=max_steps,
                         max_clips=max_clips)
    task = GeneratorTask(data, tokenizer, run, max_steps=max_steps)
    return run_training(task, out_dir, resume=resume, max_minutes=max_minutes,
                        progress=progress)


def _track_dev_loss(gen: GestureGenerator, dev_pairs: list[TokenPair], state: TrainState,
                    best: dict[str, Any], out_dir: Path, rank: int
                    ) -> tuple[float, dict[str, Any]]:
    """The dev loss (the mean cross-entropy of :func:`token_metrics`, teacher-forced, no
    dropout); the model is kept in ``best_dev/`` when it is the lowest so far."""
    from semgest.generator.evaluate import token_metrics  # evaluate imports this module

    loss = mean_across_ranks(math.log(token_metrics(gen, dev_pairs)["perplexity_mean"]))
    gen.model.train()
    if not math.isfinite(loss) or loss >= best.get("best_dev_loss", math.inf):
        return loss, best
    best = {"best_dev_loss": loss, "step": state.step,
            "elapsed_seconds": round(state.elapsed_seconds, 2)}
    if rank == 0:
        replace_folder(out_dir / BEST_DEV_DIR, lambda folder: gen.save_pretrained(folder, best))
    return loss, best


def _kept_best(out_dir: Path) -> dict[str, Any]:
    """The best dev loss a resumed run has already kept, if any."""
    config = out_dir / BEST_DEV_DIR / "config.json"
    if not config.is_file():
        return {}
    try:
        meta = json.loads(config.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return {}
    if not isinstance(meta, dict) or "best_dev_loss" not in meta:
        return {}
    return {k: meta[k] for k in ("best_dev_loss", "step", "elapsed_seconds") if k in meta}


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
