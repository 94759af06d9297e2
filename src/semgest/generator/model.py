"""The gesture generator network (Sec. 4.2): a causal GPT over token steps.

Sequence layout. Position ``t`` of a window predicts the 2R codes of token step ``t``
(body levels 0..R-1, then hand levels 0..R-1). Its input is

    sum of the 2R code embeddings of step t-1  (a BOS code per level at a clip's start)
  + Linear(audio rows t, t+1, .., t+k concatenated)   k = ``audio_lookahead``
  + a learned position embedding,

so step t sees all earlier codes, its own audio and k rows of future audio, never its own
or later codes. Rows past the end of the audio are zeros (the mean of normalised features).

Per-step levels. The Transformer's output ``h_t`` feeds 2R small heads, one per level, in
prediction order. Head ``j`` reads ``h_t`` plus the embeddings of the codes chosen for levels
``0..j-1`` of the same step (ground truth in training, samples in generation), so a residual
level knows the coarser codes it refines, and the hands know the body they go with. Each
head is LayerNorm -> MLP -> logits over N codes. In training all heads run in parallel.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from semgest.generator.config import GeneratorConfig

KVCache = list[tuple[torch.Tensor, torch.Tensor]]  # per layer: keys, values [B, H, T, D]


def audio_context(audio: torch.Tensor, lookahead: int) -> torch.Tensor:
    """``[B, L, A]`` audio rows -> ``[B, L, (k+1) A]``: row t with the next k rows appended."""
    padded = F.pad(audio, (0, 0, 0, lookahead))
    return torch.cat([padded[:, i:i + audio.shape[1]] for i in range(lookahead + 1)], dim=-1)


class SelfAttention(nn.Module):
    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.n_head = cfg.n_head
        self.qkv = nn.Linear(cfg.n_embd, 3 * cfg.n_embd)
        self.proj = nn.Linear(cfg.n_embd, cfg.n_embd)
        self.dropout = cfg.dropout

    def forward(self, x: torch.Tensor, past: tuple[torch.Tensor, torch.Tensor] | None = None):
        b, t, c = x.shape
        q, k, v = (z.view(b, t, self.n_head, c // self.n_head).transpose(1, 2)
                   for z in self.qkv(x).split(c, dim=2))
        if past is not None:
            k, v = torch.cat([past[0], k], dim=2), torch.cat([past[1], v], dim=2)
        # With a cache, new queries come one at a time and may see every cached key; a
        # prefill (no cache) is an ordinary causal pass.
        causal = past is None and t > 1
        y = F.scaled_dot_product_attention(q, k, v, is_causal=causal,
                                           dropout_p=self.dropout if self.training else 0.0)
        return self.proj(y.transpose(1, 2).reshape(b, t, c)), (k, v)


class Block(nn.Module):
    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.ln1, self.ln2 = nn.LayerNorm(cfg.n_embd), nn.LayerNorm(cfg.n_embd)
        self.attn = SelfAttention(cfg)
        self.mlp = nn.Sequential(nn.Linear(cfg.n_embd, 4 * cfg.n_embd), nn.GELU(),
                                 nn.Linear(4 * cfg.n_embd, cfg.n_embd), nn.Dropout(cfg.dropout))

    def forward(self, x, past=None):
        a, kv = self.attn(self.ln1(x), past)
        x = x + a
        return x + self.mlp(self.ln2(x)), kv


class LevelHead(nn.Module):
    """Logits of one level from the step's state plus the lower levels' code embeddings."""

    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        hidden = cfg.head_hidden * cfg.n_embd
        self.net = nn.Sequential(nn.LayerNorm(cfg.n_embd), nn.Linear(cfg.n_embd, hidden),
                                 nn.GELU(), nn.Linear(hidden, cfg.codebook_size))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class GeneratorModel(nn.Module):
    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.cfg = cfg
        n = cfg.codebook_size
        # Level j's codes live at rows j*(N+1) .. j*(N+1)+N-1; row j*(N+1)+N is its BOS.
        self.code_in = nn.Embedding(cfg.levels * (n + 1), cfg.n_embd)
        self.audio_in = nn.Linear((cfg.audio_lookahead + 1) * cfg.audio_dim, cfg.n_embd)
        self.pos = nn.Embedding(cfg.block_size, cfg.n_embd)
        self.drop = nn.Dropout(cfg.dropout)
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.n_layer))
        self.ln_f = nn.LayerNorm(cfg.n_embd)
        # Codes already chosen in the current step, as the next level head sees them.
        self.code_out = nn.Embedding(cfg.levels * n, cfg.n_embd)
        self.heads = nn.ModuleList(LevelHead(cfg) for _ in range(cfg.levels))
        self.register_buffer("in_offsets", torch.arange(cfg.levels) * (n + 1), persistent=False)
        self.register_buffer("out_offsets", torch.arange(cfg.levels) * n, persistent=False)
        self.apply(self._init_weights)
        for name, p in self.named_parameters():  # GPT-2's scaled init of residual outputs
            if name.endswith(("attn.proj.weight", "mlp.3.weight")):
                nn.init.normal_(p, std=0.02 / math.sqrt(2 * cfg.n_layer))

    @staticmethod
    def _init_weights(m: nn.Module) -> None:
        if isinstance(m, (nn.Linear, nn.Embedding)):
            nn.init.normal_(m.weight, std=0.02)
        if isinstance(m, nn.Linear) and m.bias is not None:
            nn.init.zeros_(m.bias)

    @property
    def bos(self) -> int:
        return self.cfg.codebook_size

    # -- the trunk ---------------------------------------------------------------------------
    def trunk(self, prev_codes: torch.Tensor, audio_ctx: torch.Tensor, start: int = 0,
              cache: KVCache | None = None) -> tuple[torch.Tensor, KVCache]:
        """Step states ``[B, T, C]`` from the previous steps' codes ``[B, 2R, T]`` (BOS = N)
        and the audio context ``[B, T, (k+1)A]``; ``start`` is the window position of the
        first step (non-zero only with a cache)."""
        t = prev_codes.shape[-1]
        if start + t > self.cfg.block_size:
            raise ValueError(f"window of {start + t} steps exceeds block_size "
                             f"{self.cfg.block_size}")
        codes = self.code_in(prev_codes + self.in_offsets[:, None]).sum(dim=1)
        pos = self.pos(torch.arange(start, start + t, device=prev_codes.device))
        x = self.drop(codes + self.audio_in(audio_ctx) + pos)
        new_cache: KVCache = []
        for i, block in enumerate(self.blocks):
            x, kv = block(x, cache[i] if cache else None)
            new_cache.append(kv)
        return self.ln_f(x), new_cache

    def level_logits(self, state: torch.Tensor, level: int, lower: torch.Tensor | None
                     ) -> torch.Tensor:
        """Logits of ``level`` from states ``[..., C]`` and the summed lower-level embeddings."""
        return self.heads[level](state if lower is None else state + lower)

    def code_embedding(self, codes: torch.Tensor, level: int) -> torch.Tensor:
        return self.code_out(codes + self.out_offsets[level])

    # -- training ----------------------------------------------------------------------------
    def forward(self, prev_codes: torch.Tensor, audio_ctx: torch.Tensor,
                targets: torch.Tensor) -> torch.Tensor:
        """Teacher-forced logits ``[B, T, 2R, N]``; ``targets`` ``[B, 2R, T]`` are the codes
        of the predicted steps (they feed the lower-level embeddings of the heads)."""
        state, _ = self.trunk(prev_codes, audio_ctx)
        emb = self.code_out(targets + self.out_offsets[:, None]).permute(0, 2, 1, 3)
        # lower[:, :, j] = sum of levels < j: an exclusive cumulative sum over levels.
        lower = torch.cumsum(emb, dim=2) - emb
        return torch.stack([self.level_logits(state, j, lower[:, :, j])
                            for j in range(self.cfg.levels)], dim=2)


def cross_entropy(logits: torch.Tensor, targets: torch.Tensor,
                  mask: torch.Tensor | None = None) -> torch.Tensor:
    """Mean cross-entropy over all levels and steps; ``logits`` ``[B, T, 2R, N]``,
    ``targets`` ``[B, 2R, T]``; ``mask`` ``[B, T]`` selects the steps that count."""
    losses = F.cross_entropy(logits.permute(0, 3, 1, 2), targets.transpose(1, 2),
                             reduction="none")  # [B, T, 2R]
    if mask is None:
        return losses.mean()
    m = mask[..., None].to(losses.dtype).expand_as(losses)
    return (losses * m).sum() / m.sum().clamp_min(1)


def kl_to_teacher(logits: torch.Tensor, teacher_logits: torch.Tensor, mask: torch.Tensor
                  ) -> torch.Tensor:
    """KL(teacher || model) per code, mean over all levels and the ``mask`` ``[B, T]`` steps;
    logits ``[B, T, 2R, N]``."""
    kl = F.kl_div(F.log_softmax(logits, -1), F.log_softmax(teacher_logits, -1),
                  log_target=True, reduction="none").sum(-1)  # [B, T, 2R]
    m = mask[..., None].to(kl.dtype).expand_as(kl)
    return (kl * m).sum() / m.sum().clamp_min(1)
