"""The training settings every stage shares, and the one preset resolver."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from semgest.config_io import DictConfig
from semgest.errors import SemgestError

# The first checkpoint of a run comes at least this soon, so that a run killed early
# (even a demo preset's, whose steps are slow) loses at most a minute.
FIRST_CHECKPOINT_MINUTES = 1.0


@dataclass(frozen=True)
class BaseTrainConfig(DictConfig):
    """What the loop of :mod:`semgest.training.loop` reads; stages add their own fields
    (a subclass may redeclare a field to change its default)."""

    STRICT = False  # old checkpoints resume with newer code

    batch_size: int = 32
    max_steps: int = 20000
    learning_rate: float = 3e-4
    min_lr_ratio: float = 0.1  # the cosine decays to this share of the learning rate
    warmup_steps: int = 200
    weight_decay: float = 0.0
    grad_clip: float = 1.0
    max_clips: int | None = None  # use only this many clips (tests)
    log_every: int = 10
    checkpoint_every: int = 500  # steps
    checkpoint_minutes: float = 5.0  # also checkpoint at least this often
    seed: int = 0
    # One thread per process: on a shared, busy CPU, OpenMP's second thread mostly waits at
    # barriers (docs/decisions.md).
    threads: int = 1


def resolve_preset(presets: dict[str, Any], name: str, kind: str, *,
                   model: dict[str, Any] | None = None, **train: Any):
    """``presets[name]`` (a ``model`` + ``train`` pair) with the non-``None`` model and
    training overrides applied."""
    if name not in presets:
        raise SemgestError(f"unknown {kind} preset {name!r}; presets: {', '.join(presets)}")
    preset = presets[name]
    model_overrides = {k: v for k, v in (model or {}).items() if v is not None}
    train_overrides = {k: v for k, v in train.items() if v is not None}
    return type(preset)(replace(preset.model, **model_overrides),
                        replace(preset.train, **train_overrides))


def with_overrides(config, **values: Any):
    """``config`` with the non-``None`` ``values`` replaced (a resumed run's ``max_steps``)."""
    return replace(config, **{k: v for k, v in values.items() if v is not None})
