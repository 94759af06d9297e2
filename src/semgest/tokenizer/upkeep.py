"""Dead-code replacement judged by how widely a code is used (``dead_code_rule="windows"``).

The library's rule (``"tokens"``) counts tokens: a code that quantises one long held pose
of a single clip looks as healthy as one that every clip passes through. On SeG (one
gesture per clip) level 0 then keeps many codes that only two or three training clips
reach, and much of the codebook goes unused on held-out clips (docs/decisions.md). Here
instead:

* usage is a moving average of the number of training windows a code appears in (once per
  window, however long it is held there);
* a code below ``dead_code_ratio`` x the mean usage is re-seeded halfway between one of
  the most widely used codes and a random residual vector of its cell, splitting that busy
  cell in two (as in LBG splitting), so codes move to where many clips go; seeding at
  the vector itself would often give a sliver around one clip's pose, soon dead again;
* a re-seeded code starts at ``dead_code_ratio`` x the mean, as the library's do;
* at most 1/64 of a codebook is re-seeded per step (the least used first), so the decoder
  meets a few moved codes at a time and each split settles before the next.

Only training changes: lookup stays the library's nearest-code search, so a model trained
either way encodes and decodes the same way.
"""

from __future__ import annotations

import torch
from torch import nn

RESEED_SHARE_PER_STEP = 1 / 64


class WindowUsageUpkeep(nn.Module):
    """Per level, the moving average of how many windows of a batch use each code."""

    def __init__(self, levels: int, codebook_size: int, decay: float, ratio: float):
        super().__init__()
        self.decay, self.ratio = decay, ratio
        self.register_buffer("usage", torch.zeros(levels, codebook_size))
        # False until the first batch: then every code starts at the mean, a grace period
        # for a model that was trained under the other rule.
        self.register_buffer("started", torch.tensor(False))

    @torch.no_grad()
    def step(self, quantizer, z: torch.Tensor, codes: torch.Tensor) -> int:
        """Update usage from one batch (``z`` ``[B, L, C]``, codes ``[B, L, R]``), re-seed
        the dead codes of every level; returns how many were re-seeded."""
        residual = z.detach().reshape(-1, z.shape[-1])
        flat_codes = codes.reshape(-1, codes.shape[-1])
        reseeded = 0
        for level, layer in enumerate(quantizer.layers):
            book = layer._codebook
            picked = flat_codes[:, level]
            quantised = book.embed[0, picked]  # before re-seeding: what the batch was given
            self._track(level, codes[..., level])
            reseeded += self._reseed(level, book, residual, picked)
            residual = residual - quantised
        self.started.fill_(True)
        return reseeded

    def _track(self, level: int, window_codes: torch.Tensor) -> None:
        size = self.usage.shape[1]
        present = torch.zeros(window_codes.shape[0], size, device=window_codes.device)
        present.scatter_(1, window_codes, 1.0)
        windows = present.sum(0)
        if not self.started:
            self.usage[level] = windows.mean()
        self.usage[level].mul_(self.decay).add_(windows, alpha=1 - self.decay)

    def _reseed(self, level: int, book, residual: torch.Tensor, picked: torch.Tensor) -> int:
        usage = self.usage[level]
        dead = (usage < self.ratio * usage.mean()).nonzero()[:, 0]
        dead = dead[usage[dead].argsort()][:max(1, round(len(usage) * RESEED_SHARE_PER_STEP))]
        busy, members = members_of_busiest_codes(usage, picked, residual, len(dead))
        seeds = 0.5 * (book.embed[0, busy] + members)
        dead = dead[:len(seeds)]
        if not len(dead):
            return 0
        size = self.ratio * book.cluster_size[0].mean()
        book.embed.data[0, dead] = seeds
        book.embed_avg.data[0, dead] = seeds * size
        book.cluster_size.data[0, dead] = size
        usage[dead] = self.ratio * usage.mean()
        return len(dead)


def members_of_busiest_codes(usage: torch.Tensor, picked: torch.Tensor, vectors: torch.Tensor,
                             count: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``count`` most used codes that have members in the batch (fewer if fewer have),
    and one random row of ``vectors`` from each one's cell."""
    in_batch = picked.unique()
    busiest = in_batch[usage[in_batch].argsort(descending=True)][:count]
    rows = [members[torch.randint(len(members), ())]
            for members in ((picked == code).nonzero()[:, 0] for code in busiest)]
    if not rows:
        return busiest, vectors[:0]
    return busiest, vectors[torch.stack(rows)]


def windows_dead_fraction(upkeep: WindowUsageUpkeep) -> list[float]:
    """Per level, the fraction of codes the rule would now re-seed."""
    usage = upkeep.usage
    return (usage < upkeep.ratio * usage.mean(1, keepdim=True)).float().mean(1).tolist()
