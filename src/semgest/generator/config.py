"""Generator and training settings, with the presets ``tiny``, ``demo`` and ``paper``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from semgest.audio.features import FEATURE_DIM
from semgest.config_io import DictConfig
from semgest.errors import SemgestError
from semgest.training.config import BaseTrainConfig, resolve_preset


@dataclass(frozen=True)
class GeneratorConfig(DictConfig):
    """The network shape, plus what it must agree on with its tokenizer (R, N, token rate).

    Training takes ``codebooks``, ``codebook_size``, ``fps`` and ``downsample`` from the
    tokenizer folder, whatever the preset says; the preset's values are defaults for tests.
    """

    KIND = "generator"

    codebooks: int = 4  # R residual levels per part (body, hands)
    codebook_size: int = 512  # N codes per level
    fps: float = 60.0  # the tokenizer's motion frame rate
    downsample: int = 8  # the tokenizer's frames per token
    audio_dim: int = FEATURE_DIM
    # The step that predicts tokens at step t sees audio rows t .. t + audio_lookahead; at
    # 7.5 tokens/s, 2 rows are 0.27 s: a stroke may anticipate a stress a little, as people do.
    audio_lookahead: int = 2
    block_size: int = 32  # token steps the Transformer attends over (training clip <= this)
    n_layer: int = 12
    n_head: int = 12
    n_embd: int = 768
    head_hidden: int = 2  # hidden width of each level head, as a multiple of n_embd
    dropout: float = 0.0

    def __post_init__(self) -> None:
        if self.n_embd % self.n_head:
            raise SemgestError(f"n_embd {self.n_embd} is not divisible by n_head {self.n_head}")
        if self.audio_lookahead < 0 or self.block_size < 2:
            raise SemgestError("audio_lookahead must be >= 0 and block_size >= 2")

    @property
    def levels(self) -> int:
        """2R: body levels 0..R-1, then hand levels 0..R-1, in prediction order."""
        return 2 * self.codebooks

    @property
    def token_rate(self) -> float:
        return self.fps / self.downsample


@dataclass(frozen=True)
class GeneratorTrainConfig(BaseTrainConfig):
    """The shared fields are :class:`BaseTrainConfig`'s; only this stage's own fields and
    changed defaults are declared here."""

    clip_seconds: float = 4.0  # paired training clips (Sec. 7.1: 4 s)
    weight_decay: float = 0.1
    dev_clips: int = 20  # held out by clip, seeded
    # Every this many steps the dev clips' teacher-forced loss is logged and the model with
    # the lowest so far is kept in ``best_dev/`` (0: neither). The run still exports its
    # last step: teacher-forced loss does not see stroke timing (docs/decisions.md).
    eval_every: int = 250


@dataclass(frozen=True)
class GeneratorPreset:
    model: GeneratorConfig
    train: GeneratorTrainConfig = field(default_factory=GeneratorTrainConfig)


PRESETS: dict[str, GeneratorPreset] = {
    "tiny": GeneratorPreset(
        GeneratorConfig(codebooks=2, codebook_size=16, downsample=4, audio_lookahead=1,
                        block_size=16, n_layer=2, n_head=2, n_embd=32, head_hidden=1),
        GeneratorTrainConfig(clip_seconds=1.0, batch_size=4, max_steps=20, learning_rate=3e-3,
                             warmup_steps=2, weight_decay=0.0, dev_clips=1,
                             checkpoint_every=10, log_every=2, eval_every=10),
    ),
    # Matches the tokenizer's demo preset (R=4, N=256, d=4 at 60 fps: 15 tokens/s).
    "demo": GeneratorPreset(
        GeneratorConfig(codebooks=4, codebook_size=256, downsample=4, audio_lookahead=3,
                        block_size=64, n_layer=4, n_head=4, n_embd=192, head_hidden=1),
        GeneratorTrainConfig(batch_size=16, max_steps=6000, learning_rate=1e-3,
                             warmup_steps=100, checkpoint_every=250),
    ),
    # Sec. 7.1: 12 layers, width 768, 4 s clips; R=4, N=512, d=8 at 60 fps (7.5 tokens/s).
    "paper": GeneratorPreset(GeneratorConfig(), GeneratorTrainConfig()),
}


def get_preset(name: str, **train: Any) -> GeneratorPreset:
    """A preset with training overrides (``None`` values are ignored)."""
    return resolve_preset(PRESETS, name, "generator", **train)
