"""The residual VQ-VAE of one body part (Sec. 4.1), its loss (Eq. 5) and differentiable FK.

Shapes: features ``x`` are ``[B, T, D]`` (normalised), latents ``z`` are ``[B, L, C]`` with
``L = T / d``, codes are ``[B, L, R]``.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from vector_quantize_pytorch import ResidualVQ

from semgest.motion.rotations import sixd_to_matrix_torch
from semgest.tokenizer.config import TokenizerConfig
from semgest.tokenizer.upkeep import WindowUsageUpkeep


class ResBlock(nn.Module):
    """Dilated temporal convolution with a skip connection."""

    def __init__(self, width: int, dilation: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.GELU(),
            nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation,
                      padding_mode="replicate"),
            nn.GELU(),
            nn.Conv1d(width, width, 1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.net(x)


def res_stack(cfg: TokenizerConfig) -> list[nn.Module]:
    return [ResBlock(cfg.width, 3**i) for i in range(cfg.res_blocks)]


class LocalTransformer(nn.Module):
    """Pre-norm Transformer layers over tokens, attention limited to a band of neighbours."""

    def __init__(self, cfg: TokenizerConfig):
        super().__init__()
        self.radius = cfg.attention_radius
        self.layers = nn.ModuleList(
            nn.TransformerEncoderLayer(
                cfg.width, cfg.heads, 4 * cfg.width, cfg.dropout, activation="gelu",
                batch_first=True, norm_first=True,
            )
            for _ in range(cfg.transformer_layers)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # [B, C, L]
        length = x.shape[-1]
        pos = torch.arange(length, device=x.device)
        blocked = (pos[:, None] - pos[None, :]).abs() > self.radius  # True: may not attend
        h = x.transpose(1, 2)
        for layer in self.layers:
            h = layer(h, src_mask=blocked)
        return h.transpose(1, 2)


class Encoder(nn.Module):
    def __init__(self, in_dims: int, cfg: TokenizerConfig):
        super().__init__()
        layers: list[nn.Module] = [nn.Conv1d(in_dims, cfg.width, 3, padding=1,
                                             padding_mode="replicate")]
        for _ in range(cfg.levels):
            layers.append(nn.Conv1d(cfg.width, cfg.width, 4, stride=2, padding=1,
                                    padding_mode="replicate"))
            layers.extend(res_stack(cfg))
        if cfg.levels == 0:
            layers.extend(res_stack(cfg))
        self.convs = nn.Sequential(*layers)
        self.transformer = LocalTransformer(cfg) if cfg.transformer_layers else nn.Identity()
        self.out = nn.Conv1d(cfg.width, cfg.code_dim, 3, padding=1, padding_mode="replicate")

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # [B, T, D] -> [B, L, C]
        h = self.transformer(self.convs(x.transpose(1, 2)))
        return self.out(h).transpose(1, 2)


class Decoder(nn.Module):
    """The encoder mirrored: Transformer at the token rate, then upsampling stages."""

    def __init__(self, out_dims: int, cfg: TokenizerConfig):
        super().__init__()
        self.inp = nn.Conv1d(cfg.code_dim, cfg.width, 3, padding=1, padding_mode="replicate")
        self.transformer = LocalTransformer(cfg) if cfg.transformer_layers else nn.Identity()
        layers: list[nn.Module] = []
        for _ in range(cfg.levels):
            layers.extend(res_stack(cfg))
            layers.append(nn.Upsample(scale_factor=2, mode="nearest"))
            layers.append(nn.Conv1d(cfg.width, cfg.width, 3, padding=1, padding_mode="replicate"))
        if cfg.levels == 0:
            layers.extend(res_stack(cfg))
        layers += [nn.GELU(), nn.Conv1d(cfg.width, out_dims, 3, padding=1,
                                        padding_mode="replicate")]
        self.convs = nn.Sequential(*layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:  # [B, L, C] -> [B, T, D]
        h = self.transformer(self.inp(z.transpose(1, 2)))
        return self.convs(h).transpose(1, 2)


class PartVQVAE(nn.Module):
    """Encoder, residual quantiser (R codebooks of N codes, EMA + k-means init), decoder."""

    def __init__(self, in_dims: int, cfg: TokenizerConfig):
        super().__init__()
        self.in_dims = in_dims
        self.encoder = Encoder(in_dims, cfg)
        by_windows = cfg.dead_code_rule == "windows"
        self.quantizer = ResidualVQ(
            dim=cfg.code_dim,
            num_quantizers=cfg.codebooks,
            codebook_size=cfg.codebook_size,
            decay=cfg.ema_decay,
            kmeans_init=True,
            kmeans_iters=cfg.kmeans_iters,
            # 0 turns the library's replacement off where the upkeep below does it instead
            dead_code_threshold_ratio=0.0 if by_windows else cfg.dead_code_ratio,
            commitment_weight=0.0,  # Eq. 5's commitment is on the summed code, computed below
            rotation_trick=False,  # plain straight-through estimator, as in VQ-VAE
        )
        self.upkeep = (WindowUsageUpkeep(cfg.codebooks, cfg.codebook_size, cfg.ema_decay,
                                         cfg.dead_code_ratio) if by_windows else None)
        self.decoder = Decoder(in_dims, cfg)

    def quantize(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Summed quantised vectors (straight-through) ``[B, L, C]`` and codes ``[B, L, R]``."""
        zq, codes, _ = self.quantizer(z)
        return zq, codes

    def codes_to_latents(self, codes: torch.Tensor) -> torch.Tensor:
        return self.quantizer.get_output_from_indices(codes)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        z = self.encoder(x)
        zq, codes = self.quantize(z)
        if self.training and self.upkeep is not None:
            self.upkeep.step(self.quantizer, z, codes)
        return {"recon": self.decoder(zq), "z": z, "zq": zq, "codes": codes}


class PartKinematics(nn.Module):
    """FK of one part's joints from its normalised features, relative to the part's base.

    The body's base is the root at the origin (heading removed); each hand's base is its
    wrist, at the origin with identity rotation, so finger positions are wrist-relative.
    Joints are processed one tree depth at a time (a few batched products, not one per joint).
    """

    def __init__(self, parents: list[int], offsets: np.ndarray, rot_columns: np.ndarray,
                 mean: np.ndarray, std: np.ndarray):
        super().__init__()
        depth = [0] * len(parents)
        for j, p in enumerate(parents):
            depth[j] = 0 if p < 0 else depth[p] + 1
        order = sorted(range(len(parents)), key=lambda j: depth[j])  # stable: keeps tree order
        where = {j: i for i, j in enumerate(order)}
        self.levels = [[where[j] for j in order if depth[j] == k] for k in range(max(depth) + 1)]
        self.level_parents = [[where[parents[order[i]]] for i in lv] for lv in self.levels[1:]]
        self.num_joints = len(parents)

        def buffer(name, value, dtype=torch.float32):
            self.register_buffer(name, torch.as_tensor(value, dtype=dtype), persistent=False)

        cols = np.asarray(rot_columns).reshape(-1, 6)[order].reshape(-1)
        sel = np.searchsorted(np.asarray(rot_columns), cols)
        buffer("offsets", np.asarray(offsets)[order])
        buffer("columns", cols, torch.long)
        buffer("mean", np.asarray(mean)[sel])
        buffer("std", np.asarray(std)[sel])
        self.order = order  # output joint i is the part's joint order[i]

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # [B, T, D] -> [B, T, J, 3] cm
        sixd = x[..., self.columns] * self.std + self.mean
        local = sixd_to_matrix_torch(sixd.reshape(*x.shape[:2], self.num_joints, 6))
        first = self.levels[0]
        glob = local[:, :, first]
        pos = self.offsets[first].expand(*x.shape[:2], len(first), 3)
        for joints, parents in zip(self.levels[1:], self.level_parents, strict=True):
            parent_rot = glob[:, :, parents]
            step = (parent_rot @ self.offsets[joints][..., None])[..., 0]
            pos = torch.cat([pos, pos[:, :, parents] + step], dim=2)
            glob = torch.cat([glob, parent_rot @ local[:, :, joints]], dim=2)
        return pos


def l1_with_derivatives(x: torch.Tensor, recon: torch.Tensor) -> dict[str, torch.Tensor]:
    """L1 of pose, velocity and acceleration (first and second differences over time)."""
    vel, vel_hat = x.diff(dim=1), recon.diff(dim=1)
    return {
        "pose": F.l1_loss(recon, x),
        "velocity": F.l1_loss(vel_hat, vel),
        "acceleration": F.l1_loss(vel_hat.diff(dim=1), vel.diff(dim=1)),
    }


def part_loss(
    x: torch.Tensor, out: dict[str, torch.Tensor], cfg: TokenizerConfig,
    kinematics: PartKinematics | None = None,
) -> dict[str, torch.Tensor]:
    """Eq. 5 for one part; ``total`` is the weighted sum, the rest are for logging.

    The codebook term is reported but carries no gradient: the codebooks are updated by
    exponential moving averages (van den Oord et al.'s alternative to that term).
    """
    terms = l1_with_derivatives(x, out["recon"])
    terms["commitment"] = F.mse_loss(out["z"], out["zq"].detach())
    terms["codebook"] = F.mse_loss(out["z"].detach(), out["zq"].detach())
    total = (cfg.w_pose * terms["pose"] + cfg.w_velocity * terms["velocity"]
             + cfg.w_acceleration * terms["acceleration"]
             + cfg.w_commitment * terms["commitment"])
    if kinematics is not None and cfg.w_positions > 0:
        terms["positions_cm"] = F.l1_loss(kinematics(out["recon"]), kinematics(x))
        total = total + cfg.w_positions * terms["positions_cm"]
    terms["total"] = total
    return terms


class TokenizerModel(nn.Module):
    """The two independent networks, body and hands."""

    def __init__(self, cfg: TokenizerConfig, body_dims: int, hand_dims: int):
        super().__init__()
        self.body = PartVQVAE(body_dims, cfg)
        self.hands = PartVQVAE(hand_dims, cfg)

    def forward(self, body: torch.Tensor, hands: torch.Tensor) -> dict[str, dict]:
        return {"body": self.body(body), "hands": self.hands(hands)}

    def part(self, name: str) -> PartVQVAE:
        return self.body if name == "body" else self.hands

    def load_trained(self, state: dict[str, torch.Tensor]) -> None:
        """Weights of a trained tokenizer; the upkeep's usage may be missing (a model
        trained under the "tokens" rule), and then starts afresh."""
        missing, unexpected = self.load_state_dict(state, strict=False)
        others = [k for k in missing if ".upkeep." not in k] + list(unexpected)
        if others:
            raise RuntimeError(f"weights do not match the model: {others[:5]}")


PARTS = ("body", "hands")
