"""Frechet Gesture Distance (Yoon et al. 2020): a motion autoencoder's feature space, and the
Frechet distance between the Gaussians of real and generated segments' features there.

The encoder reads the normalised motion features of :mod:`semgest.motion.features` (four
root values and a 6D rotation per joint) at 30 fps and is trained as an autoencoder on a
dataset's motion: 1D convolutions with ``layers`` stride-2 stages down to ``latent_dim``
channels, a mirrored decoder, L1 on features and on their frame-to-frame velocity. A
segment's feature vector is the time average of its latent sequence, so segments of any
length (sentence-level, as the paper computes FGD) get one vector each.

A saved encoder is a folder with ``config.json`` (network, skeleton, training meta),
``model.safetensors`` and ``feature_stats.safetensors``; nothing in it runs code.

``semgest train fgd-encoder --data SPEC -o DIR [--preset demo] [--max-minutes M]`` ->
:func:`train_fgd_encoder`. FGD values depend on the encoder: compare them only between
systems scored with the same encoder folder.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.numpy import load_file, save_file
from scipy import linalg
from torch import nn
from torch.nn import functional as F

from semgest.config_io import DictConfig
from semgest.errors import SemgestError
from semgest.eval.data import iter_clips, resampled
from semgest.eval.encoder import MotionEncoder, encoder_input
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.motion import Motion
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import default_skeleton
from semgest.training import (
    LOG_FILE,
    BaseTrainConfig,
    TrainState,
    TrainTask,
    WindowSampler,
    append_jsonl,
    resolve_preset,
    resumed_configs,
    run_training,
    split_clips,
)

FORMAT = "semgest.fgd_encoder.v1"
CACHE_FILE = "features_cache.safetensors"


@dataclass(frozen=True)
class FGDConfig(DictConfig):
    KIND = "FGD encoder"

    fps: float = 30.0
    width: int = 128
    latent_dim: int = 32
    layers: int = 2  # stride-2 stages: the latent runs at fps / 2**layers
    kernel: int = 5

    def __post_init__(self) -> None:
        if self.kernel % 2 == 0 or self.layers < 0 or self.latent_dim < 1:
            raise SemgestError(f"bad FGD encoder config {self}")


@dataclass(frozen=True)
class FGDTrainConfig(BaseTrainConfig):
    """The shared fields are :class:`BaseTrainConfig`'s; only this stage's own fields and
    changed defaults are declared here. ``max_clips`` counts per part
    of the data spec."""

    window_seconds: float = 2.0
    max_steps: int = 4000
    learning_rate: float = 1e-3
    warmup_steps: int = 50
    w_velocity: float = 1.0
    dev_clips: int = 20
    log_every: int = 20


@dataclass(frozen=True)
class FGDPreset:
    model: FGDConfig
    train: FGDTrainConfig = field(default_factory=FGDTrainConfig)


PRESETS: dict[str, FGDPreset] = {
    "tiny": FGDPreset(
        FGDConfig(width=32, latent_dim=8, layers=1, kernel=3),
        FGDTrainConfig(window_seconds=1.0, batch_size=8, max_steps=30, warmup_steps=2,
                       dev_clips=2, log_every=5, checkpoint_every=15),
    ),
    "demo": FGDPreset(FGDConfig(), FGDTrainConfig()),
}


def get_preset(name: str, **train: Any) -> FGDPreset:
    """A preset with training overrides (``None`` values are ignored)."""
    return resolve_preset(PRESETS, name, "FGD", **train)


# -- the network ---------------------------------------------------------------------------
class MotionAutoencoder(nn.Module):
    """``[B, T, F]`` features -> latents ``[B, T / 2**layers, C]`` -> features."""

    def __init__(self, config: FGDConfig, input_dim: int):
        super().__init__()
        w, k, p = config.width, config.kernel, config.kernel // 2
        self.config = config
        enc: list[nn.Module] = [nn.Conv1d(input_dim, w, k, padding=p), nn.LeakyReLU(0.2)]
        for _ in range(config.layers):
            enc += [nn.Conv1d(w, w, k, stride=2, padding=p), nn.LeakyReLU(0.2)]
        enc += [nn.Conv1d(w, config.latent_dim, 1)]
        self.encoder = nn.Sequential(*enc)
        dec: list[nn.Module] = [nn.Conv1d(config.latent_dim, w, k, padding=p), nn.LeakyReLU(0.2)]
        for _ in range(config.layers):
            dec += [nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv1d(w, w, k, padding=p),
                    nn.LeakyReLU(0.2)]
        dec += [nn.Conv1d(w, input_dim, k, padding=p)]
        self.decoder = nn.Sequential(*dec)

    @property
    def stride(self) -> int:
        return 2 ** self.config.layers

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        return self.encoder(x.transpose(1, 2)).transpose(1, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        t = x.shape[1]
        recon = self.decoder(self.encoder(x.transpose(1, 2))).transpose(1, 2)
        return recon[:, :t]


def pad_to_stride(x: np.ndarray, stride: int) -> np.ndarray:
    extra = (-len(x)) % stride
    return np.concatenate([x, np.repeat(x[-1:], extra, axis=0)]) if extra else x


# -- the encoder with its normalisation and skeleton ---------------------------------------
class FGDEncoder(MotionEncoder):
    CONFIG = FGDConfig
    NETWORK = MotionAutoencoder
    FORMAT = FORMAT
    KIND = "FGD encoder"

    @torch.no_grad()
    def embed_features(self, feats: np.ndarray) -> np.ndarray:
        """``[C]``: the time average of the latents of normalised features ``[T, F]``."""
        x = torch.from_numpy(pad_to_stride(feats, self.model.stride))[None]
        return self.model.encode(x)[0].mean(0).double().numpy()

    def embed(self, motions: Sequence[Motion]) -> np.ndarray:
        """``[N, C]`` feature vectors, one per motion segment."""
        if not motions:
            return np.zeros((0, self.config.latent_dim))
        return np.stack([self.embed_features(self.features(m)) for m in motions])


# -- Frechet distance ---------------------------------------------------------------------
def frechet_distance(real_feats: np.ndarray, gen_feats: np.ndarray, eps: float = 1e-6) -> float:
    """``|mu_r - mu_g|^2 + tr(S_r + S_g - 2 (S_r S_g)^(1/2))`` of two feature sets ``[N, C]``.

    Needs at least two vectors per side; when the covariance product is singular (fewer
    segments than dimensions) ``eps`` is added to both diagonals.
    """
    a, b = np.asarray(real_feats, np.float64), np.asarray(gen_feats, np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise SemgestError(f"feature sets must be [N, C] alike, got {a.shape} and {b.shape}")
    if len(a) < 2 or len(b) < 2:
        raise SemgestError(f"FGD needs at least two segments per side, got {len(a)} and "
                           f"{len(b)}")
    mu1, mu2 = a.mean(0), b.mean(0)
    s1, s2 = np.atleast_2d(np.cov(a, rowvar=False)), np.atleast_2d(np.cov(b, rowvar=False))
    with np.errstate(all="ignore"):
        covmean = linalg.sqrtm(s1 @ s2)
    if not np.isfinite(covmean).all():
        offset = np.eye(len(s1)) * eps
        covmean = linalg.sqrtm((s1 + offset) @ (s2 + offset))
    covmean = np.real(covmean)
    value = float(((mu1 - mu2) ** 2).sum() + np.trace(s1) + np.trace(s2) - 2 * np.trace(covmean))
    return max(value, 0.0)


def fgd(encoder: FGDEncoder | str | Path, real_motions: Sequence[Motion],
        generated_motions: Sequence[Motion]) -> float:
    """FGD between real and generated (sentence-level) motion segments."""
    if not isinstance(encoder, FGDEncoder):
        encoder = FGDEncoder.from_pretrained(encoder)
    return frechet_distance(encoder.embed(real_motions), encoder.embed(generated_motions))


# -- training -----------------------------------------------------------------------------
def load_training_features(spec: str, fps: float, max_clips: int | None, cache: Path | None
                           ) -> tuple[dict[str, np.ndarray], Skeleton]:
    """Raw features ``[T, F]`` per clip at ``fps`` (cached beside the run)."""
    key = {"data": spec, "fps": fps, "max_clips": max_clips}
    if cache is not None and cache.is_file():
        meta = json.loads(cache.with_suffix(".json").read_text(encoding="utf-8"))
        if meta == key:
            return dict(load_file(str(cache))), default_skeleton()
    clips = {c.name: motion_to_features(resampled(c.motion, fps))[0].astype(np.float32)
             for c in iter_clips(spec, max_clips)}
    clips = {n: f for n, f in clips.items() if len(f) >= 2}
    if len(clips) < 2:
        raise SemgestError(f"{spec!r} has fewer than two usable clips")
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(cache) as tmp:
            save_file(clips, str(tmp))
        write_text_atomic(cache.with_suffix(".json"), json.dumps(key))
    return clips, default_skeleton()


def reconstruction_loss(x: torch.Tensor, recon: torch.Tensor, w_velocity: float) -> torch.Tensor:
    pose = F.l1_loss(recon, x)
    vel = F.l1_loss(recon[:, 1:] - recon[:, :-1], x[:, 1:] - x[:, :-1])
    return pose + w_velocity * vel


@torch.no_grad()
def dev_loss(model: MotionAutoencoder, clips: list[np.ndarray], w_velocity: float) -> float:
    model.eval()
    losses = []
    for feats in clips:
        x = torch.from_numpy(pad_to_stride(feats, model.stride))[None]
        losses.append(float(reconstruction_loss(x, model(x), w_velocity)))
    model.train()
    return float(np.mean(losses)) if losses else float("nan")


class FGDTask(TrainTask):
    """The autoencoder's reconstruction loss on random windows; dev loss on held-out clips."""

    name = "fgd-encoder"

    def __init__(self, spec: str, preset: str, run: FGDPreset, max_steps: int | None = None):
        self.spec, self.preset, self.run, self.max_steps = spec, preset, run, max_steps

    def configure(self, checkpoint: Path | None) -> None:
        if checkpoint is not None:
            self.run = FGDPreset(*resumed_configs(checkpoint, FGDConfig, FGDTrainConfig,
                                                  self.max_steps))
        self.config = self.run.train

    def build(self, checkpoint: Path | None) -> None:
        cfg, tcfg = self.run.model, self.run.train
        self.out_dir.mkdir(parents=True, exist_ok=True)
        clips, skeleton = load_training_features(self.spec, cfg.fps, tcfg.max_clips,
                                                 self.out_dir / CACHE_FILE)
        split = split_clips(list(clips), tcfg.dev_clips, tcfg.seed)
        stats = FeatureStats.fit([clips[n] for n in split["train"]])
        self.encoder = FGDEncoder(cfg, skeleton, stats)
        self.model = self.encoder.model
        if checkpoint is not None:
            self.model.load_state_dict(FGDEncoder.from_pretrained(checkpoint).model.state_dict())
        norm = {n: encoder_input(stats, f) for n, f in clips.items()}
        self.sampler = WindowSampler([norm[n] for n in split["train"]],
                                     round(tcfg.window_seconds * cfg.fps), tcfg.seed, self.rank)
        self.dev = [norm[n] for n in split["dev"]]
        self.extra = {"data": self.spec, "preset": self.preset, "train": tcfg.to_dict(),
                      "split": {"train": len(split["train"]), "dev": split["dev"]}}

    def batch(self, step: int) -> torch.Tensor:
        windows = self.sampler.batch(self.config.batch_size, step)
        return torch.from_numpy(pad_to_stride_batch(windows, self.model.stride))

    def loss(self, batch: torch.Tensor) -> tuple[torch.Tensor, dict[str, Any]]:
        return reconstruction_loss(batch, self.net(batch), self.config.w_velocity), {}

    def evaluate(self, state: TrainState) -> dict[str, Any] | None:
        every = self.config.log_every * 5
        if state.step % every and state.step != self.config.max_steps:
            return None
        return {"dev_loss": round(dev_loss(self.model, self.dev, self.config.w_velocity), 6)}

    def save_model(self, folder: Path, state: TrainState) -> None:
        self.encoder.save_pretrained(folder, {**self.extra, "step": state.step})

    def export(self, out_dir: Path, state: TrainState) -> None:
        final_dev = dev_loss(self.model, self.dev, self.config.w_velocity)
        self.model.eval()
        append_jsonl(out_dir / LOG_FILE, {"step": state.step,
                                          "elapsed_seconds": round(state.elapsed_seconds, 2),
                                          "final_dev_loss": round(final_dev, 6)})
        self.encoder.save_pretrained(out_dir, {**self.extra, "step": state.step,
                                               "dev_loss": final_dev})


def train_fgd_encoder(spec: str, out_dir: str | Path, preset: str = "demo", *,
                      max_minutes: float | None = None, max_steps: int | None = None,
                      max_clips: int | None = None, seed: int | None = None,
                      resume: bool = False, progress: bool = True) -> Path:
    """Train the FGD motion autoencoder on ``spec`` (e.g. ``library,seg:../shared/data/seg``)
    into ``out_dir``; returns ``out_dir`` (a loadable :class:`FGDEncoder` folder).

    Random ``window_seconds`` windows of the training clips; held-out clips (by a seeded
    split) give the dev loss in ``train_log.jsonl``. Checkpoints and ``resume`` as in
    :func:`semgest.training.run_training`; ``max_minutes`` stops early with a final save.
    """
    run = get_preset(preset, max_steps=max_steps, max_clips=max_clips, seed=seed)
    return run_training(FGDTask(spec, preset, run, max_steps), out_dir, resume=resume,
                        max_minutes=max_minutes, progress=progress)


def pad_to_stride_batch(x: np.ndarray, stride: int) -> np.ndarray:
    extra = (-x.shape[1]) % stride
    return np.concatenate([x, np.repeat(x[:, -1:], extra, axis=1)], axis=1) if extra else x
