"""``GestureGenerator``: audio features in, body and hand tokens out; safetensors + JSON.

A saved generator is a folder with ``config.json`` (network settings and training meta),
``model.safetensors`` and, once trained, ``audio_stats.json`` (the feature normalisation);
nothing in it can run code when loaded. A trained folder also holds ``tokenizer/``, a copy
of the tokenizer whose codes it predicts, so that it decodes on its own.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from semgest.audio.features import AudioFeatureStats
from semgest.config_io import CONFIG_FILE, load_weights, read_model_config, save_weights
from semgest.errors import SemgestError
from semgest.generator.config import GeneratorConfig
from semgest.generator.model import GeneratorModel, audio_context
from semgest.generator.sampling import FastSampler, SamplingStats, sample_codes
from semgest.io_utils import write_text_atomic
from semgest.tokenizer.tokenizer import Tokens

FORMAT = "semgest.generator.v1"
WEIGHTS_FILE = "model.safetensors"
AUDIO_STATS_FILE = "audio_stats.json"
TOKENIZER_DIR = "tokenizer"


def tokens_to_codes(tokens: Tokens) -> np.ndarray:
    """``[2R, L]``: body levels then hand levels, the model's level order."""
    return np.concatenate([np.asarray(tokens.body), np.asarray(tokens.hands)]).astype(np.int64)


class GestureGenerator:
    def __init__(self, config: GeneratorConfig, model: GeneratorModel | None = None,
                 audio_stats: AudioFeatureStats | None = None, meta: dict[str, Any] | None = None):
        self.config = config
        self.model = model or GeneratorModel(config)
        self.model.eval()
        self.audio_stats = audio_stats  # None: features are taken as already normalised
        self.meta = meta or {}
        self.directory: Path | None = None

    @property
    def tokenizer_dir(self) -> Path | None:
        """The tokenizer copy saved with a trained generator, if any."""
        if self.directory is None or not (self.directory / TOKENIZER_DIR).is_dir():
            return None
        return self.directory / TOKENIZER_DIR

    # -- persistence -----------------------------------------------------------------------
    def save_pretrained(self, directory: str | Path, extra: dict[str, Any] | None = None) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        save_weights(self.model, directory / WEIGHTS_FILE, FORMAT)
        if self.audio_stats is not None:
            self.audio_stats.save(directory / AUDIO_STATS_FILE)
        meta = {**self.meta, **(extra or {}), "format": FORMAT, "config": self.config.to_dict()}
        write_text_atomic(directory / CONFIG_FILE, json.dumps(meta, indent=1) + "\n")
        return directory

    @classmethod
    def from_pretrained(cls, directory: str | Path) -> GestureGenerator:
        directory = Path(directory)
        meta = read_config(directory)
        try:
            config = GeneratorConfig.from_dict(meta.pop("config"))
        except (KeyError, TypeError, ValueError) as exc:
            raise SemgestError(f"bad generator config ({exc})", directory / CONFIG_FILE) from None
        meta.pop("format")
        stats_path = directory / AUDIO_STATS_FILE
        stats = AudioFeatureStats.load(stats_path) if stats_path.is_file() else None
        gen = cls(config, audio_stats=stats, meta=meta)
        load_weights(gen.model, directory / WEIGHTS_FILE)
        gen.directory = directory
        return gen

    # -- generation ------------------------------------------------------------------------
    def audio_context(self, audio_features: np.ndarray) -> torch.Tensor:
        """Normalised ``[L, (k+1)A]`` model conditioning from raw ``[L, A]`` features."""
        feats = np.asarray(audio_features, dtype=np.float32)
        if feats.ndim != 2 or feats.shape[1] != self.config.audio_dim or len(feats) == 0:
            raise SemgestError(f"audio features must be [L, {self.config.audio_dim}] with "
                               f"L > 0, got {feats.shape}")
        if self.audio_stats is not None:
            feats = self.audio_stats.normalize(feats)
        return audio_context(torch.from_numpy(feats)[None], self.config.audio_lookahead)[0]

    def generate(self, audio_features: np.ndarray, prefix_tokens: Tokens | None = None,
                 top_k: int | None = 5, temperature: float = 1.0, seed: int = 0, *,
                 use_cache: bool = True, carry: int | None = None,
                 stats: SamplingStats | None = None, fast: bool = True,
                 seed_tokens: Tokens | None = None) -> Tokens:
        """Tokens for every row of ``audio_features`` (one row per token step, e.g. from
        :func:`semgest.audio.features.audio_features` at ``config.token_rate``).

        ``prefix_tokens`` (a pose prefix, e.g. the tokens of a rest pose) become the first
        steps of the result unchanged and the sampled steps continue from them
        (``seed_tokens`` is its deprecated name; ``seed`` seeds the sampling).
        ``fast=False`` runs the reference module-by-module sampler (same codes, slower).
        """
        if seed_tokens is not None:
            warnings.warn("generate(seed_tokens=...) is deprecated: use prefix_tokens",
                          DeprecationWarning, stacklevel=2)
            prefix_tokens = seed_tokens if prefix_tokens is None else prefix_tokens
        ctx = self.audio_context(audio_features)
        prefix_codes = None
        if prefix_tokens is not None and len(prefix_tokens):
            prefix_codes = torch.from_numpy(tokens_to_codes(prefix_tokens))
            self._check_codes(prefix_codes)
        self.model.eval()
        codes = sample_codes(self.model, ctx, prefix_codes, top_k=top_k, temperature=temperature,
                             seed=seed, use_cache=use_cache, carry=carry, stats=stats,
                             fast=fast).numpy()
        r, cfg = self.config.codebooks, self.config
        return Tokens(codes[:r].copy(), codes[r:].copy(), len(ctx) * cfg.downsample, cfg.fps)

    def stream(self, top_k: int | None = 5, temperature: float = 1.0, seed: int = 0, *,
               carry: int | None = None) -> TokenStream:
        """Incremental generation for live synthesis: feed feature rows as the speech
        arrives (:meth:`TokenStream.push`), then :meth:`TokenStream.finish`. The KV cache and
        the random stream carry across pushes, so the tokens equal :meth:`generate`'s for the
        same features and seed, however the rows are cut."""
        self.model.eval()
        run = FastSampler(self.model).start(top_k=top_k, temperature=temperature, seed=seed,
                                            carry=carry)
        return TokenStream(self, run)

    def _check_codes(self, codes: torch.Tensor) -> None:
        cfg = self.config
        if codes.ndim != 2 or codes.shape[0] != cfg.levels:
            raise SemgestError(f"seed tokens need {cfg.codebooks} levels per part, got "
                               f"{codes.shape[0] // 2}")
        if codes.numel() and (codes.min() < 0 or codes.max() >= cfg.codebook_size):
            raise SemgestError(f"seed tokens must lie in [0, {cfg.codebook_size})")


class TokenStream:
    """Tokens generated as raw feature rows arrive. A step needs its own audio row and the
    next ``audio_lookahead`` rows, so the last rows wait for more audio or for
    :meth:`finish` (which pads with the normalised mean, as :meth:`GestureGenerator.generate`
    does at the end of the audio)."""

    def __init__(self, generator: GestureGenerator, run) -> None:
        self.generator, self.run = generator, run
        self.rows = np.zeros((0, generator.config.audio_dim), dtype=np.float32)  # normalised
        self.done = 0  # steps generated
        self.base = 0  # the step of rows[0]

    @property
    def steps(self) -> int:
        return self.done

    def push(self, audio_features: np.ndarray) -> Tokens:
        """The tokens of the steps that the rows received so far allow (maybe none)."""
        cfg = self.generator.config
        feats = np.asarray(audio_features, dtype=np.float32).reshape(-1, cfg.audio_dim)
        if self.generator.audio_stats is not None and len(feats):
            feats = self.generator.audio_stats.normalize(feats)
        self.rows = np.concatenate([self.rows, feats])
        return self._generate(self.base + len(self.rows) - cfg.audio_lookahead)

    def finish(self) -> Tokens:
        """The tokens of every remaining step."""
        cfg = self.generator.config
        end = self.base + len(self.rows)
        self.rows = np.concatenate([self.rows, np.zeros((cfg.audio_lookahead, cfg.audio_dim),
                                                        np.float32)])
        return self._generate(end)

    def _generate(self, stop: int) -> Tokens:
        cfg, k = self.generator.config, self.generator.config.audio_lookahead
        count = max(0, stop - self.done)
        a = self.done - self.base
        ctx = np.concatenate([self.rows[a + i:a + i + count] for i in range(k + 1)], axis=1)
        sampled = self.run.extend(torch.from_numpy(ctx)) if count else []
        codes = (np.asarray(sampled, dtype=np.int64).T if sampled
                 else np.zeros((cfg.levels, 0), np.int64))
        self.done += count
        self.rows = self.rows[self.done - self.base:]  # what later steps still read
        self.base = self.done
        r = cfg.codebooks
        return Tokens(codes[:r].copy(), codes[r:].copy(), count * cfg.downsample, cfg.fps)


def read_config(directory: Path) -> dict[str, Any]:
    return read_model_config(directory, FORMAT, "generator")
