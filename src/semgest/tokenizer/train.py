"""Training the gesture tokenizer: random 2 s windows, AdamW, cosine schedule, checkpoints.

Run directly, or data-parallel on CPU with ``torchrun --nproc-per-node 2 -m
semgest.tokenizer.train --data seg:PATH -o DIR`` (gloo; NCCL on GPUs). A checkpoint is a
folder of safetensors + JSON (weights, codebooks, optimizer moments, step, RNG state); a
run stopped at any point resumes from the last one with ``resume=True``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist

from semgest.errors import SemgestError
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.skeleton import Skeleton
from semgest.tokenizer.config import (
    Preset,
    TokenizerConfig,
    TrainConfig,
    get_preset,
    with_preset_upkeep,
)
from semgest.tokenizer.model import PARTS, part_loss
from semgest.tokenizer.tokenizer import GestureTokenizer, skeleton_from_json, skeleton_to_json

CHECKPOINT = "checkpoint"
LOG_FILE = "train_log.jsonl"
SPLIT_FILE = "split.json"
CACHE_FILE = "features_cache.safetensors"
USAGE_WINDOW = 50  # steps over which the progress bar's code usage is counted


# -- data ----------------------------------------------------------------------------------
def load_clip_features(data: str, fps: float, max_clips: int | None, cache: Path | None
                       ) -> tuple[dict[str, np.ndarray], Skeleton]:
    """Raw features ``[T, F]`` of every clip by name (cached: parsing BVH takes a while)."""
    from safetensors.numpy import load_file, save_file

    if cache is not None and cache.is_file():
        meta = json.loads((cache.with_suffix(".json")).read_text(encoding="utf-8"))
        if meta["data"] == data and meta["fps"] == fps and meta["max_clips"] == max_clips:
            return dict(load_file(str(cache))), skeleton_from_json(meta["skeleton"])
    from semgest.data import open_dataset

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


def split_clips(names: list[str], dev_clips: int, seed: int) -> dict[str, list[str]]:
    """Held-out dev clips, chosen by a seeded shuffle of the sorted names."""
    names = sorted(names)
    if len(names) < 2:
        raise SemgestError(f"need at least two clips to hold one out, got {len(names)}")
    n_dev = min(dev_clips, max(1, len(names) // 5)) if len(names) <= dev_clips else dev_clips
    order = np.random.default_rng(seed).permutation(len(names))
    dev = sorted(names[i] for i in order[:n_dev])
    return {"train": sorted(set(names) - set(dev)), "dev": dev}


class WindowSampler:
    """Random fixed-length windows; a clip is picked in proportion to its start positions.

    Sampling is a function of (seed, rank, step), so a resumed run sees the same batches.
    """

    def __init__(self, clips: list[np.ndarray], length: int, seed: int, rank: int = 0):
        self.clips, self.length, self.seed, self.rank = clips, length, seed, rank
        starts = np.array([max(len(c) - length + 1, 1) for c in clips], dtype=np.float64)
        self.weights = starts / starts.sum()

    def batch(self, size: int, step: int) -> np.ndarray:
        rng = np.random.default_rng([self.seed, self.rank, step])
        picks = rng.choice(len(self.clips), size=size, p=self.weights)
        return np.stack([self.window(self.clips[i], rng) for i in picks])

    def window(self, clip: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        start = int(rng.integers(0, max(len(clip) - self.length, 0) + 1))
        part = clip[start:start + self.length]
        if len(part) < self.length:  # short clip: hold its last frame
            part = np.concatenate([part, np.repeat(part[-1:], self.length - len(part), 0)])
        return part


# -- schedule, usage ----------------------------------------------------------------------
def learning_rate(step: int, cfg: TrainConfig, time_fraction: float = 0.0) -> float:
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


# -- distributed --------------------------------------------------------------------------
def setup_distributed() -> tuple[int, int]:
    """(rank, world size); joins the process group when started by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    if dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def mean_across_ranks(value: float) -> float:
    if not dist.is_initialized():
        return value
    t = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(t)
    return float(t.item()) / dist.get_world_size()


# -- checkpoints --------------------------------------------------------------------------
@dataclass
class TrainState:
    step: int = 0
    elapsed_seconds: float = 0.0  # training time over all runs of this folder


def save_checkpoint(out_dir: Path, tok: GestureTokenizer, opt: torch.optim.Optimizer,
                    state: TrainState, extra: dict[str, Any]) -> Path:
    """Write the checkpoint beside the old one, then swap, so a kill never leaves half."""
    from safetensors.torch import save_file

    new, final, old = (out_dir / f"{CHECKPOINT}{s}" for s in (".new", "", ".old"))
    shutil.rmtree(new, ignore_errors=True)
    tok.save_pretrained(new, extra)
    tensors, scalars = optimizer_to_safetensors(opt)
    tensors["torch_rng_state"] = torch.get_rng_state()
    save_file(tensors, str(new / "optimizer.safetensors"))
    trainer = {"step": state.step, "elapsed_seconds": state.elapsed_seconds,
               "optimizer": scalars}
    write_text_atomic(new / "trainer.json", json.dumps(trainer, indent=1))
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    new.rename(final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def find_checkpoint(out_dir: Path) -> Path | None:
    for name in (CHECKPOINT, f"{CHECKPOINT}.old"):  # .old: killed between the two renames
        if (out_dir / name / "trainer.json").is_file():
            return out_dir / name
    return None


def optimizer_to_safetensors(opt: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    sd = opt.state_dict()
    tensors = {f"state.{i}.{k}": v.detach().clone().contiguous()
               for i, s in sd["state"].items() for k, v in s.items() if torch.is_tensor(v)}
    return tensors, {"param_groups": sd["param_groups"]}


def optimizer_from_safetensors(opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor],
                               scalars: dict) -> None:
    state: dict[int, dict[str, torch.Tensor]] = {}
    for key, value in tensors.items():
        if key.startswith("state."):
            _, idx, name = key.split(".", 2)
            state.setdefault(int(idx), {})[name] = value
    groups = [{**g, "betas": tuple(g["betas"])} if "betas" in g else g
              for g in scalars["param_groups"]]
    opt.load_state_dict({"state": state, "param_groups": groups})


def load_checkpoint(path: Path, opt: torch.optim.Optimizer) -> tuple[GestureTokenizer, TrainState]:
    from safetensors.torch import load_file

    tok = GestureTokenizer.from_pretrained(path)
    trainer = json.loads((path / "trainer.json").read_text(encoding="utf-8"))
    tensors = load_file(str(path / "optimizer.safetensors"))
    torch.set_rng_state(tensors.pop("torch_rng_state"))
    optimizer_from_safetensors(opt, tensors, trainer["optimizer"])
    return tok, TrainState(trainer["step"], trainer["elapsed_seconds"])


# -- the loop -----------------------------------------------------------------------------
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
    out_dir = Path(out_dir)
    rank, world = setup_distributed()
    run_cfg = get_preset(preset, quantizer, transformer, seed=seed, max_steps=max_steps,
                         max_clips=max_clips)
    checkpoint = find_checkpoint(out_dir) if resume else None
    if checkpoint is not None:  # the settings of the run being continued win
        saved = json.loads((checkpoint / "config.json").read_text(encoding="utf-8"))
        run_cfg = Preset(TokenizerConfig.from_dict(saved["config"]),
                         TrainConfig.from_dict(saved["train"]))
        if max_steps is not None:
            run_cfg = Preset(run_cfg.model, TrainConfig.from_dict(
                {**run_cfg.train.to_dict(), "max_steps": max_steps}))
    elif resume and rank == 0:
        print(f"no checkpoint in {out_dir}; starting a new run")
    start = GestureTokenizer.from_pretrained(init_from) if init_from and not checkpoint else None
    if start is not None:
        run_cfg = Preset(with_preset_upkeep(start.config, run_cfg.model), run_cfg.train)
    cfg, tcfg = run_cfg.model, run_cfg.train
    torch.set_num_threads(tcfg.threads)
    torch.manual_seed(tcfg.seed)

    cache = out_dir / CACHE_FILE if rank == 0 else None
    clips, skeleton = load_clip_features(data, cfg.fps, tcfg.max_clips, cache)
    split = split_clips(list(clips), tcfg.dev_clips, tcfg.seed)
    # The tokenizer must encode real motion its training data never moved (the eval
    # encoders zero such frozen dimensions instead).
    stats = FeatureStats.fit([clips[n] for n in split["train"]], person_floor=True)
    tok = GestureTokenizer(cfg, skeleton, stats)
    opt = torch.optim.AdamW(tok.model.parameters(), lr=tcfg.learning_rate,
                            weight_decay=tcfg.weight_decay)
    state = TrainState()
    if start is not None:
        _check_same_skeleton(start.skeleton, skeleton, init_from)
        tok.model.load_trained(start.model.state_dict())
    if checkpoint is not None:
        loaded, state = load_checkpoint(checkpoint, opt)
        tok.model.load_state_dict(loaded.model.state_dict())
        tok.stats = loaded.stats
        stats = loaded.stats
    extra = {"train": tcfg.to_dict(), "data": data, "split": split}
    if rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out_dir / SPLIT_FILE, json.dumps(split, indent=1))

    normed = [stats.normalize(clips[n]).astype(np.float32) for n in split["train"]]
    length = round(tcfg.window_seconds * cfg.fps)
    sampler = WindowSampler(normed, length, tcfg.seed, rank)
    model = tok.model
    model.train()
    net: torch.nn.Module = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model)
    kinematics = {p: tok.kinematics(p) for p in PARTS}
    usage = CodeUsage(cfg.codebooks, cfg.codebook_size)
    columns = {p: torch.as_tensor(tok.layouts[p].columns) for p in PARTS}

    run_start = time.monotonic()
    deadline = run_start + 60 * max_minutes if max_minutes else math.inf
    last_ckpt = run_start
    elapsed_before = state.elapsed_seconds
    bar = _progress_bar(tcfg.max_steps, state.step, enabled=progress and rank == 0)
    log_path = out_dir / LOG_FILE
    while state.step < tcfg.max_steps:
        # One decision for all ranks: a rank that stopped alone would hang the others.
        time_used = time_fraction(run_start, deadline)
        if time_used >= 1.0:
            break
        lr = learning_rate(state.step, tcfg, time_used)
        for group in opt.param_groups:
            group["lr"] = lr
        x = torch.from_numpy(sampler.batch(tcfg.batch_size, state.step))
        parts = {p: x[..., columns[p]] for p in PARTS}
        out = net(parts["body"], parts["hands"])
        terms = {p: part_loss(parts[p], out[p], cfg, kinematics[p]) for p in PARTS}
        loss = terms["body"]["total"] + terms["hands"]["total"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), tcfg.grad_clip)
        opt.step()
        state.step += 1
        state.elapsed_seconds = elapsed_before + time.monotonic() - run_start
        for p in PARTS:
            usage.add(p, out[p]["codes"])

        if state.step % tcfg.log_every == 0 or state.step == tcfg.max_steps:
            record = _log_record(state, lr, terms, usage)
            record["loss"] = mean_across_ranks(record["loss"])
            if rank == 0:
                append_jsonl(log_path, record)
                use = record["code_usage"]
                bar.set_postfix(loss=f"{record['loss']:.4f}",
                                use=f"b{min(use['body']):.2f}/h{min(use['hands']):.2f}")
        if state.step % USAGE_WINDOW == 0:
            usage.reset()
        bar.update(1)
        due = (state.step % tcfg.checkpoint_every == 0
               or time.monotonic() - last_ckpt > 60 * tcfg.checkpoint_minutes)
        if due and rank == 0:
            save_checkpoint(out_dir, tok, opt, state, extra)
            last_ckpt = time.monotonic()
    bar.close()
    if rank == 0:
        save_checkpoint(out_dir, tok, opt, state, extra)
        tok.save_pretrained(out_dir, {**extra, "step": state.step,
                                      "elapsed_seconds": state.elapsed_seconds})
    if dist.is_initialized():
        dist.barrier()
    return out_dir


def time_fraction(start: float, deadline: float) -> float:
    if math.isinf(deadline):
        return 0.0
    fraction = (time.monotonic() - start) / (deadline - start)
    # The ranks must agree on the learning rate, so the clock is averaged across them.
    return mean_across_ranks(fraction) if dist.is_initialized() else fraction


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="tokenizer", unit="step",
                disable=not enabled, mininterval=2.0)


def _log_record(state: TrainState, lr: float, terms: dict, usage: CodeUsage) -> dict[str, Any]:
    return {
        "step": state.step,
        "elapsed_seconds": round(state.elapsed_seconds, 2),
        "lr": lr,
        "loss": float((terms["body"]["total"] + terms["hands"]["total"]).detach()),
        **{f"{p}_{k}": round(float(v.detach()), 6) for p in PARTS for k, v in terms[p].items()},
        "code_usage": usage.fractions(),
    }


def append_jsonl(path: Path, record: dict[str, Any]) -> None:
    with path.open("a", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")


def main(argv: list[str] | None = None) -> None:
    """``python -m semgest.tokenizer.train`` (also under ``torchrun``)."""
    import argparse

    ap = argparse.ArgumentParser(description="train the gesture tokenizer")
    ap.add_argument("--data", required=True)
    ap.add_argument("--preset", default="demo")
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--max-minutes", type=float)
    ap.add_argument("--max-steps", type=int)
    ap.add_argument("--max-clips", type=int)
    ap.add_argument("--quantizer", choices=["rvq", "vq"])
    ap.add_argument("--no-transformer", action="store_true")
    ap.add_argument("--seed", type=int)
    args = ap.parse_args(argv)
    train_tokenizer(args.data, args.out, args.preset, resume=args.resume,
                    max_minutes=args.max_minutes, quantizer=args.quantizer,
                    transformer=False if args.no_transformer else None, seed=args.seed,
                    max_steps=args.max_steps, max_clips=args.max_clips)


if __name__ == "__main__":
    main()
