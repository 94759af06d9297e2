"""Tokenizer and training settings, with the presets ``tiny``, ``demo`` and ``paper``."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from semgest.config_io import DictConfig
from semgest.errors import SemgestError
from semgest.training.config import BaseTrainConfig, resolve_preset

QUANTIZERS = ("rvq", "vq")
DEAD_CODE_RULES = ("tokens", "windows")


@dataclass(frozen=True)
class TokenizerConfig(DictConfig):
    """One network shape, used for both parts (body and hands) of the tokenizer."""

    KIND = "tokenizer"

    fps: float = 60.0
    downsample: int = 8  # d: frames per token, a power of two
    width: int = 512  # channels of the convolutions and Transformer layers
    code_dim: int = 512  # C: size of a latent / codebook vector
    res_blocks: int = 2  # residual conv blocks per resolution level
    transformer_layers: int = 1  # 0: convolutions only (the ``--no-transformer`` ablation)
    heads: int = 8
    # Attention sees tokens at most this far away, so that a long motion at inference time
    # meets the same context size as a 2 s training window.
    attention_radius: int = 16
    dropout: float = 0.0
    quantizer: str = "rvq"  # "vq": a single codebook (the ablation of Sec. 7.5)
    num_quantizers: int = 4  # R (forced to 1 for "vq")
    codebook_size: int = 512  # N
    ema_decay: float = 0.99
    kmeans_iters: int = 10
    dead_code_ratio: float = 0.1  # a code used less than this x the mean usage is replaced
    # How usage is judged for that (training only; see tokenizer/upkeep.py): "tokens", the
    # library's count of tokens, re-seeded at random encoder outputs; "windows", the number
    # of training windows that use a code, re-seeded inside the most widely used codes.
    dead_code_rule: str = "tokens"
    # Eq. 5: w1 pose, w2 velocity and acceleration, w3 commitment, w4 codebook (EMA here).
    w_pose: float = 1.0
    w_velocity: float = 1.0
    w_acceleration: float = 1.0
    w_commitment: float = 0.02
    w_codebook: float = 1.0
    w_positions: float = 0.0  # optional FK term, L1 on joint positions in cm

    def __post_init__(self) -> None:
        d = self.downsample
        if d < 1 or d & (d - 1):
            raise SemgestError(f"downsample must be a power of two, got {d}")
        if self.quantizer not in QUANTIZERS:
            raise SemgestError(f"quantizer must be one of {QUANTIZERS}, got {self.quantizer!r}")
        if self.dead_code_rule not in DEAD_CODE_RULES:
            raise SemgestError(f"dead_code_rule must be one of {DEAD_CODE_RULES}, "
                               f"got {self.dead_code_rule!r}")
        if self.width % self.heads:
            raise SemgestError(f"width {self.width} is not divisible by heads {self.heads}")

    @property
    def levels(self) -> int:
        """Number of stride-2 stages that make up the downsampling."""
        return self.downsample.bit_length() - 1

    @property
    def codebooks(self) -> int:
        return 1 if self.quantizer == "vq" else self.num_quantizers


@dataclass(frozen=True)
class TrainConfig(BaseTrainConfig):
    """The shared fields are :class:`BaseTrainConfig`'s; only this stage's own fields and
    changed defaults are declared here."""

    window_seconds: float = 2.0  # training clip length (Sec. 7.1: 2 s)
    batch_size: int = 64
    learning_rate: float = 2e-4
    dev_clips: int = 44  # held out by clip, seeded


# Fields that say how codebooks are kept up during training, not what the network is: a
# run started from a trained tokenizer (--init-from) takes them from its preset.
UPKEEP_FIELDS = ("dead_code_ratio", "dead_code_rule")


def with_preset_upkeep(trained: TokenizerConfig, preset: TokenizerConfig) -> TokenizerConfig:
    return replace(trained, **{f: getattr(preset, f) for f in UPKEEP_FIELDS})


@dataclass(frozen=True)
class Preset:
    model: TokenizerConfig
    train: TrainConfig = field(default_factory=TrainConfig)


PRESETS: dict[str, Preset] = {
    "tiny": Preset(
        TokenizerConfig(
            downsample=4, width=32, code_dim=16, res_blocks=1, heads=2, attention_radius=8,
            num_quantizers=2, codebook_size=16, kmeans_iters=2,
        ),
        TrainConfig(
            window_seconds=1.0, batch_size=4, max_steps=20, learning_rate=1e-3, warmup_steps=2,
            dev_clips=2, checkpoint_every=10, log_every=2,
        ),
    ),
    "demo": Preset(
        TokenizerConfig(
            downsample=4, width=128, code_dim=64, res_blocks=2, heads=4, attention_radius=16,
            num_quantizers=4, codebook_size=256, w_positions=0.02,
            # The "tokens" rule left many level-0 codes unused on the SeG dev clips: codes
            # each reached by only a few training clips (docs/decisions.md).
            dead_code_ratio=0.7, dead_code_rule="windows",
        ),
        TrainConfig(batch_size=16, max_steps=5000, learning_rate=1e-3, warmup_steps=100,
                    checkpoint_every=250),
    ),
    "paper": Preset(TokenizerConfig(), TrainConfig()),
}


def get_preset(
    name: str, quantizer: str | None = None, transformer: bool | None = None, **train: Any
) -> Preset:
    """A preset with the ablation switches and training overrides applied."""
    return resolve_preset(PRESETS, name, "tokenizer", model={
        "quantizer": quantizer, "transformer_layers": 0 if transformer is False else None},
        **train)
