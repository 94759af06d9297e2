"""Training the gesture generator: paired (audio features, tokens) clips, cross-entropy.

Data. A training set is a list of :class:`~semgest.generator.pairs.TokenPair` (see
:mod:`semgest.generator.pairs`), cached under ``cache/`` of the run.

Loop. :class:`GeneratorTask` in the loop of :mod:`semgest.training`: random windows of
``clip_seconds`` (4 s), AdamW (decay on matrices only), warm-up + cosine, checkpoints,
resume, ``max_minutes``, data-parallel under ``torchrun``. Every ``eval_every`` steps the
dev clips' loss is logged and the lowest-loss model kept in ``best_dev/``; the run exports
its last step. The semantic fine-tune (:mod:`semgest.generator.finetune`) is a subclass.
"""
from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import torch

from semgest.audio.features import AudioFeatureStats
from semgest.errors import SemgestError
from semgest.generator.config import (
    PRESETS,
    GeneratorConfig,
    GeneratorPreset,
    GeneratorTrainConfig,
)
from semgest.generator.evaluate import token_metrics
from semgest.generator.generator import TOKENIZER_DIR, GestureGenerator
from semgest.generator.model import cross_entropy
from semgest.generator.pairs import (
    CACHE_DIR,
    CONTEXT_STEP,
    PAIR_READERS,
    TokenPair,
    check_pairs,
    context_mask,
    is_target,
    load_pairs,
    load_ranked_pairs,
    pair_rows,
    pairs_cache_file,
    read_cached_pairs,
    register_pair_reader,
    split_rows,
    tokenizer_hash,
)
from semgest.io_utils import write_text_atomic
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
    resumed_configs,
    run_training,
    split_clips,
)

BEST_DEV_DIR = "best_dev"  # the model with the lowest dev loss so far
SPLIT_FILE = "split.json"
# The paired-data names stay importable from here.
__all__ = ["BEST_DEV_DIR", "CACHE_DIR", "CONTEXT_STEP", "LOG_FILE", "PAIR_READERS",
           "GeneratorTask", "TokenPair", "check_pairs", "context_mask", "is_target",
           "load_pairs", "pair_rows", "pairs_cache_file", "read_cached_pairs",
           "register_pair_reader", "split_rows", "tokenizer_hash", "train_generator"]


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
        self.model_config, self.config = resumed_configs(
            checkpoint, GeneratorConfig, GeneratorTrainConfig, self.max_steps, saved)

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
