"""The learning rate (linear warm-up, then cosine) and the run's clock."""

from __future__ import annotations

import math
import time

from semgest.training.distributed import mean_across_ranks


def learning_rate(step: int, cfg, time_fraction: float = 0.0) -> float:
    """Linear warm-up, then cosine decay to ``min_lr_ratio``.

    The decay follows whichever runs out first, the steps or (with a time limit) the
    clock, so that a run cut short by ``max_minutes`` still ends at a low learning rate.
    """
    if step < cfg.warmup_steps:
        return cfg.learning_rate * (step + 1) / cfg.warmup_steps
    progress = (step - cfg.warmup_steps) / max(1, cfg.max_steps - cfg.warmup_steps)
    progress = min(1.0, max(progress, time_fraction))
    floor = cfg.learning_rate * cfg.min_lr_ratio
    return floor + 0.5 * (cfg.learning_rate - floor) * (1 + math.cos(math.pi * progress))


class Deadline:
    """``max_minutes`` of this run; the fraction used is averaged across ranks, so that all
    agree on the learning rate and on when to stop (one rank stopping alone would hang)."""

    def __init__(self, max_minutes: float | None):
        self.start = time.monotonic()
        self.end = self.start + 60 * max_minutes if max_minutes else math.inf

    def fraction(self) -> float:
        if math.isinf(self.end):
            return 0.0
        return mean_across_ranks((time.monotonic() - self.start) / (self.end - self.start))

