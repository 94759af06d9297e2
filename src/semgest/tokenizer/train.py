"""Training the gesture tokenizer: random 2 s windows of the clips' features, the loss of
Eq. 5 per part, in the loop of :mod:`semgest.training` (AdamW, warm-up + cosine,
checkpoints, resume, data-parallel under ``torchrun``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.numpy import load_file, save_file

from semgest.data import open_dataset
from semgest.errors import SemgestError
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.skeleton import Skeleton
from semgest.tokenizer.config import (
    PRESETS,
    Preset,
    TokenizerConfig,
    TrainConfig,
    with_preset_upkeep,
)
from semgest.tokenizer.model import PARTS, part_loss
from semgest.tokenizer.tokenizer import GestureTokenizer, skeleton_from_json, skeleton_to_json
from semgest.training import (
    LOG_FILE,
    TrainState,
    TrainTask,
    WindowSampler,
    learning_rate,
    resolve_preset,
    resumed_configs,
    run_training,
    split_clips,
)

SPLIT_FILE = "split.json"
CACHE_FILE = "features_cache.safetensors"
USAGE_WINDOW = 50  # steps over which the progress bar's code usage is counted
__all__ = ["CACHE_FILE", "LOG_FILE", "SPLIT_FILE", "CodeUsage", "TokenizerTask", "WindowSampler",
           "learning_rate", "load_clip_features", "split_clips", "train_tokenizer"]


# -- data ----------------------------------------------------------------------------------
def load_clip_features(data: str, fps: float, max_clips: int | None, cache: Path | None
                       ) -> tuple[dict[str, np.ndarray], Skeleton]:
    """Raw features ``[T, F]`` of every clip by name (cached: parsing BVH takes a while)."""
    if cache is not None and cache.is_file():
        meta = json.loads((cache.with_suffix(".json")).read_text(encoding="utf-8"))
        if meta["data"] == data and meta["fps"] == fps and meta["max_clips"] == max_clips:
            return dict(load_file(str(cache))), skeleton_from_json(meta["skeleton"])

    dataset = open_dataset(data)
    sources = dataset.sources[:max_clips] if max_clips else dataset.sources
    clips: dict[str, np.ndarray] = {}
    skeleton = None
    for source in sources:
        clip = dataset.load(source)
        motion = clip.motion if clip.motion.fps == fps else clip.motion.resample(fps)
        if skeleton is None:
            skeleton = motion.skeleton
        elif motion.skeleton.names != skeleton.names:
            raise SemgestError("clips have different skeletons; retarget them first",
                               source.motion)
        clips[clip.name or source.motion.stem] = motion_to_features(motion)[0].astype(np.float32)
    if cache is not None:
        with atomic_path(cache) as tmp:
            save_file(clips, str(tmp))
        meta = {"data": data, "fps": fps, "max_clips": max_clips,
                "skeleton": skeleton_to_json(skeleton)}
        write_text_atomic(cache.with_suffix(".json"), json.dumps(meta))
    return clips, skeleton


def _check_same_skeleton(theirs: Skeleton, ours: Skeleton, folder) -> None:
    if list(theirs.names) != list(ours.names):
        raise SemgestError("--init-from: that tokenizer is for another skeleton than the data",
                           folder)


class CodeUsage:
    """Which codes of each level were picked over the last few steps."""

    def __init__(self, levels: int, size: int):
        self.size = size
        self.counts = {p: np.zeros((levels, size), dtype=np.int64) for p in PARTS}

    def add(self, part: str, codes: torch.Tensor) -> None:  # [B, L, R]
        flat = codes.detach().reshape(-1, codes.shape[-1]).numpy()
        for level in range(flat.shape[1]):
            self.counts[part][level] += np.bincount(flat[:, level], minlength=self.size)

    def fractions(self) -> dict[str, list[float]]:
        return {p: ((c > 0).sum(1) / self.size).round(3).tolist() for p, c in self.counts.items()}

    def reset(self) -> None:
        for c in self.counts.values():
            c[:] = 0


# -- the task ------------------------------------------------------------------------------
class TokenizerTask(TrainTask):
    """Body and hand RVQ-VAEs on random windows of normalised features."""

    name = "tokenizer"

    def __init__(self, data: str, run: Preset, init_from: str | Path | None = None,
                 max_steps: int | None = None):
        self.data, self.run, self.init_from, self.max_steps = data, run, init_from, max_steps
        self.start: GestureTokenizer | None = None

    def configure(self, checkpoint: Path | None) -> None:
        if checkpoint is not None:
            self.run = Preset(*resumed_configs(checkpoint, TokenizerConfig, TrainConfig,
                                               self.max_steps))
        elif self.init_from:
            self.start = GestureTokenizer.from_pretrained(self.init_from)
            self.run = Preset(with_preset_upkeep(self.start.config, self.run.model),
                              self.run.train)
        self.config = self.run.train

    def build(self, checkpoint: Path | None) -> None:
        cfg, tcfg = self.run.model, self.run.train
        cache = self.out_dir / CACHE_FILE if self.rank == 0 else None
        clips, skeleton = load_clip_features(self.data, cfg.fps, tcfg.max_clips, cache)
        split = split_clips(list(clips), tcfg.dev_clips, tcfg.seed)
        # The tokenizer must encode real motion its training data never moved (the eval
        # encoders zero such frozen dimensions instead).
        stats = FeatureStats.fit([clips[n] for n in split["train"]], person_floor=True)
        self.tok = tok = GestureTokenizer(cfg, skeleton, stats)
        self.model = tok.model
        if self.start is not None:
            _check_same_skeleton(self.start.skeleton, skeleton, self.init_from)
            tok.model.load_trained(self.start.model.state_dict())
        if checkpoint is not None:
            loaded = GestureTokenizer.from_pretrained(checkpoint)
            tok.model.load_state_dict(loaded.model.state_dict())
            tok.stats = stats = loaded.stats
        self.extra = {"train": tcfg.to_dict(), "data": self.data, "split": split}
        if self.rank == 0:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self.out_dir / SPLIT_FILE, json.dumps(split, indent=1))
        normed = [stats.normalize(clips[n]).astype(np.float32) for n in split["train"]]
        self.sampler = WindowSampler(normed, round(tcfg.window_seconds * cfg.fps), tcfg.seed,
                                     self.rank)
        self.kinematics = {p: tok.kinematics(p) for p in PARTS}
        self.usage = CodeUsage(cfg.codebooks, cfg.codebook_size)
        self.columns = {p: torch.as_tensor(tok.layouts[p].columns) for p in PARTS}

    def batch(self, step: int) -> dict[str, torch.Tensor]:
        if step % USAGE_WINDOW == 0:
            self.usage.reset()
        x = torch.from_numpy(self.sampler.batch(self.config.batch_size, step))
        return {p: x[..., self.columns[p]] for p in PARTS}

    def loss(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, Any]]:
        out = self.net(batch["body"], batch["hands"])
        terms = {p: part_loss(batch[p], out[p], self.run.model, self.kinematics[p])
                 for p in PARTS}
        for p in PARTS:
            self.usage.add(p, out[p]["codes"])
        logs: dict[str, Any] = {f"{p}_{k}": v for p in PARTS for k, v in terms[p].items()}
        logs["code_usage"] = self.usage.fractions()
        return terms["body"]["total"] + terms["hands"]["total"], logs

    def progress(self, record: dict[str, Any]) -> dict[str, str]:
        use = record["code_usage"]
        return {"loss": f"{record['loss']:.4f}",
                "use": f"b{min(use['body']):.2f}/h{min(use['hands']):.2f}"}

    def save_model(self, folder: Path, state: TrainState) -> None:
        self.tok.save_pretrained(folder, self.extra)

    def export(self, out_dir: Path, state: TrainState) -> None:
        self.tok.save_pretrained(out_dir, {**self.extra, "step": state.step,
                                           "elapsed_seconds": state.elapsed_seconds})


def train_tokenizer(
    data: str,
    out_dir: str | Path,
    preset: str = "demo",
    *,
    resume: bool = False,
    max_minutes: float | None = None,
    quantizer: str | None = None,
    transformer: bool | None = None,
    seed: int | None = None,
    max_steps: int | None = None,
    max_clips: int | None = None,
    init_from: str | Path | None = None,
    progress: bool = True,
) -> Path:
    """Train (or with ``resume`` continue) a tokenizer into ``out_dir``; returns ``out_dir``.

    CLI: ``semgest train tokenizer --data SPEC --preset P -o DIR [--resume] [--max-minutes M]
    [--quantizer vq] [--no-transformer]`` maps to ``train_tokenizer(SPEC, DIR, P,
    resume=..., max_minutes=M, quantizer="vq", transformer=False)``. ``max_minutes`` limits
    this run (it stops with a checkpoint); ``max_steps`` overrides the preset's step count.
    ``init_from`` (``--init-from DIR``) starts a new run from a trained tokenizer's weights
    (its config wins over the preset, except for how codebooks are kept up, ``UPKEEP_FIELDS``,
    which come from the preset): fine-tuning on other data. The normalisation is
    refitted on the new data, since it may move joints the old data held still (authored
    clips keep the legs fixed; a weight shift does not), which the old statistics would
    blow up.
    """
    run = resolve_preset(PRESETS, preset, "tokenizer",
                         model={"quantizer": quantizer,
                                "transformer_layers": 0 if transformer is False else None},
                         seed=seed, max_steps=max_steps, max_clips=max_clips)
    task = TokenizerTask(data, run, init_from=init_from, max_steps=max_steps)
    return run_training(task, out_dir, resume=resume, max_minutes=max_minutes,
                        progress=progress)
