"""Held-out token accuracy and perplexity per level (teacher-forced next-step prediction).

Each held-out clip is cut into consecutive windows of ``block_size`` steps; each window's
first step sees the true codes of the step before it, as in training. Accuracy counts the
arg-max code of a level given the true lower levels; perplexity is ``exp`` of the mean
negative log-likelihood. Levels are named ``body_0 .. body_{R-1}, hands_0 .. hands_{R-1}``.
BeatAlign of generated motion (issue item 6, second half) is not computed here yet.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from semgest.errors import SemgestError
from semgest.generator.generator import GestureGenerator
from semgest.generator.train import CACHE_DIR, TokenPair, load_pairs, pair_rows, split_rows


def level_names(codebooks: int) -> list[str]:
    return [f"{part}_{r}" for part in ("body", "hands") for r in range(codebooks)]


@torch.no_grad()
def token_metrics(gen: GestureGenerator, pairs: list[TokenPair]) -> dict[str, Any]:
    """``{"steps", "accuracy": {level: ..}, "perplexity": {level: ..}, "accuracy_mean",
    "perplexity_mean"}`` over the pairs."""
    cfg, model = gen.config, gen.model
    model.eval()
    nll = torch.zeros(cfg.levels, dtype=torch.float64)
    hits = torch.zeros(cfg.levels, dtype=torch.float64)
    steps = 0
    for pair in pairs:
        rows = torch.from_numpy(pair_rows(pair, gen.audio_stats, cfg)[:-1])
        for start in range(0, len(rows), cfg.block_size):
            prev, targets, audio, _ = split_rows(rows[None, start:start + cfg.block_size],
                                                 cfg.levels)
            logits = model(prev, audio, targets)[0]  # [T, 2R, N]
            truth = targets[0].T  # [T, 2R]
            logp = F.log_softmax(logits.double(), dim=-1)
            nll -= logp.gather(-1, truth[..., None])[..., 0].sum(0)
            hits += (logits.argmax(-1) == truth).double().sum(0)
            steps += len(truth)
    if steps == 0:
        raise SemgestError("no held-out steps to evaluate")
    names = level_names(cfg.codebooks)
    acc = (hits / steps).tolist()
    ppl = torch.exp(nll / steps).tolist()
    return {
        "steps": steps,
        "accuracy": dict(zip(names, acc, strict=True)),
        "perplexity": dict(zip(names, ppl, strict=True)),
        "accuracy_mean": float(np.mean(acc)),
        "perplexity_mean": math.exp(float(nll.sum() / (steps * cfg.levels))),
    }


def held_out_names(gen: GestureGenerator, data: str, names: list[str]) -> list[str]:
    """The training run's dev clips when ``data`` is its training data, else every clip."""
    split = gen.meta.get("split")
    if split and gen.meta.get("data") == data:
        dev = [n for n in split.get("dev", []) if n in names]
        if dev:
            return dev
    return names


def evaluate_generator(model: str | Path, data: str, *, tokenizer: str | Path | None = None,
                       max_clips: int | None = None) -> dict[str, Any]:
    """CLI: ``semgest eval generator --model DIR --data SPEC --json`` prints this as JSON."""
    gen = GestureGenerator.from_pretrained(model)
    tok_dir = tokenizer or gen.tokenizer_dir
    if tok_dir is None:
        raise SemgestError("the generator folder has no tokenizer/; pass the tokenizer", model)
    pairs = load_pairs(data, tok_dir, Path(model) / CACHE_DIR, max_clips)
    names = held_out_names(gen, data, sorted(pairs))
    result = token_metrics(gen, [pairs[n] for n in names])
    return {"model": str(model), "data": data, "clips": len(names), **result}
