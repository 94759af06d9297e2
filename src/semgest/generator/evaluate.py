"""Held-out token accuracy and perplexity per level (teacher-forced next-step prediction).

Each held-out clip is cut into consecutive windows of ``block_size`` steps; each window's
first step sees the true codes of the step before it, as in training. Accuracy counts the
arg-max code of a level given the true lower levels; perplexity is ``exp`` of the mean
negative log-likelihood. Levels are named ``body_0 .. body_{R-1}, hands_0 .. hands_{R-1}``.

BeatAlign (BEAT's definition, :mod:`semgest.eval.metrics`, sigma 0.3 s) of three motions per
held-out clip, all decoded by the generator's tokenizer so that the decoder's smoothing is
the same for each: the clip's own tokens (``beat_align_ground_truth``), tokens sampled from
its audio (``beat_align_generated``), and tokens sampled from the same audio features with
their token steps randomly permuted (``beat_align_shuffled_audio``: what the motion
statistics alone give). Each is scored against the clip's *original* audio beats
(:func:`semgest.audio.beats.audio_beats` of its wav when the data spec names a dataset;
for pair readers without wavs, the peaks of the ``onset_peak`` feature column, which are
only token-accurate: ``audio_beats_from`` says which).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from semgest.audio.beats import audio_beats
from semgest.audio.features import FEATURE_LAYOUT
from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.eval.metrics import beat_align
from semgest.generator.generator import GestureGenerator, tokens_to_codes
from semgest.generator.pairs import (
    CACHE_DIR,
    PAIR_READERS,
    TokenPair,
    load_pairs,
    pair_rows,
    split_rows,
)
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.tokenizer import Tokens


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


def clip_audio_paths(data: str) -> dict[str, Path]:
    """Clip name -> wav of a dataset spec; empty for pair readers (no wavs behind them)."""
    reader = data.partition(":")[0]
    if reader in PAIR_READERS:
        return {}
    try:
        dataset = open_dataset(data)
    except SemgestError:
        return {}
    return {str(s.meta.get("name") or s.motion.stem): Path(s.audio)
            for s in dataset.sources if s.audio is not None}


def onset_feature_beats(audio: np.ndarray, rate: float) -> np.ndarray:
    """Beat times (s) from raw audio features: token steps whose ``onset_peak`` is a local
    maximum above its mean + half a std (token-accurate; used when no wav is known)."""
    onset = np.asarray(audio, np.float64)[:, FEATURE_LAYOUT["onset_peak"]][:, 0]
    if len(onset) < 3:
        return np.zeros(0)
    inner = onset[1:-1]
    peak = (inner > onset[:-2]) & (inner >= onset[2:]) & (inner > onset.mean() + 0.5 * onset.std())
    return (np.flatnonzero(peak) + 1 + 0.5) / rate


def _decode(tok, codes: np.ndarray, cfg):
    r = cfg.codebooks
    return tok.decode(Tokens(codes[:r], codes[r:], codes.shape[1] * cfg.downsample, cfg.fps))


def beat_align_metrics(gen: GestureGenerator, tokenizer_dir: str | Path, pairs: list[TokenPair],
                       wavs: dict[str, Path] | None = None, *, seed: int = 0,
                       sigma: float = 0.3) -> dict[str, Any]:
    """BeatAlign of generated motion, ground truth and shuffled-audio generation (module doc),
    each the mean over clips with both motion and audio beats."""
    tok = GestureTokenizer.from_pretrained(tokenizer_dir)
    cfg = gen.config
    wavs = wavs or {}
    scores: dict[str, list[float]] = {"generated": [], "ground_truth": [], "shuffled_audio": []}
    sources = set()
    for k, pair in enumerate(pairs):
        if pair.name in wavs:
            beats = audio_beats(wavs[pair.name])
            sources.add("wav")
        else:
            beats = onset_feature_beats(pair.audio, cfg.token_rate)
            sources.add("onset feature")
        shuffled = pair.audio[np.random.default_rng([seed, k]).permutation(len(pair.audio))]
        motions = {
            "ground_truth": _decode(tok, np.asarray(pair.codes), cfg),
            "generated": _decode(tok, tokens_to_codes(gen.generate(pair.audio, seed=seed)), cfg),
            "shuffled_audio": _decode(tok, tokens_to_codes(gen.generate(shuffled, seed=seed)),
                                      cfg),
        }
        for name, motion in motions.items():
            value = beat_align(motion, beats, sigma)
            if np.isfinite(value):
                scores[name].append(value)
    out: dict[str, Any] = {f"beat_align_{n}": (float(np.mean(v)) if v else None)
                           for n, v in scores.items()}
    out["beat_align_clips"] = {n: len(v) for n, v in scores.items()}
    out["beat_align_sigma_s"] = sigma
    out["audio_beats_from"] = sorted(sources)
    return out


def evaluate_generator(model: str | Path, data: str, *, tokenizer: str | Path | None = None,
                       max_clips: int | None = None, beat_align: bool = True,
                       seed: int = 0) -> dict[str, Any]:
    """CLI: ``semgest eval generator --model DIR --data SPEC --json`` prints this as JSON.

    With ``beat_align`` (default) also ``beat_align_generated``, ``beat_align_ground_truth``
    and ``beat_align_shuffled_audio`` (sampling ``seed``), see the module doc."""
    gen = GestureGenerator.from_pretrained(model)
    tok_dir = tokenizer or gen.tokenizer_dir
    if tok_dir is None:
        raise SemgestError("the generator folder has no tokenizer/; pass the tokenizer", model)
    pairs = load_pairs(data, tok_dir, Path(model) / CACHE_DIR, max_clips)
    names = held_out_names(gen, data, sorted(pairs))
    result = token_metrics(gen, [pairs[n] for n in names])
    if beat_align:
        result.update(beat_align_metrics(gen, tok_dir, [pairs[n] for n in names],
                                         clip_audio_paths(data), seed=seed))
    return {"model": str(model), "data": data, "clips": len(names), **result}
