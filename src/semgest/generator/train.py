"""Training the gesture generator: paired (audio features, tokens) clips, cross-entropy.

Data. A training set is a list of :class:`TokenPair`: raw audio features ``[L, 48]`` at the
token rate and the tokenizer's codes ``[2R, L]`` of the same clip. ``data`` is a dataset spec:
readers in :data:`PAIR_READERS` produce pairs directly (the later ``synthetic`` reader plugs
in here with :func:`register_pair_reader`); any other spec goes through
:func:`semgest.data.open_dataset` (clips with audio: ``beat``, ``zeggs``, ``beat2``,
``folder``), its motion encoded by the tokenizer and its audio turned into features. The
pairs are computed once and cached under ``cache/``, keyed by the tokenizer's content hash,
the spec and the audio feature version.

Loop. Random windows of ``clip_seconds`` (4 s), AdamW, warm-up + cosine, progress bar with
the loss, checkpoints of safetensors + JSON (weights, optimizer moments, RNG, step) that
``resume=True`` continues, and ``max_minutes``. Every ``eval_every`` steps the dev clips'
loss is logged and the lowest-loss model kept in ``best_dev/``; the run exports its last
step. Data-parallel under ``torchrun`` (gloo on
CPU, NCCL on GPUs) like the tokenizer, whose helpers it shares.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist

from semgest.audio.features import FEATURE_VERSION, AudioFeatureStats
from semgest.errors import SemgestError
from semgest.generator.config import (
    GeneratorConfig,
    GeneratorPreset,
    GeneratorTrainConfig,
    get_preset,
)
from semgest.generator.generator import TOKENIZER_DIR, GestureGenerator, tokens_to_codes
from semgest.generator.model import GeneratorModel, audio_context, cross_entropy
from semgest.io_utils import atomic_path, write_text_atomic
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.train import (
    TrainState,
    WindowSampler,
    append_jsonl,
    find_checkpoint,
    learning_rate,
    mean_across_ranks,
    optimizer_from_safetensors,
    save_checkpoint,
    setup_distributed,
    split_clips,
    time_fraction,
)

LOG_FILE = "train_log.jsonl"
BEST_DEV_DIR = "best_dev"  # the model with the lowest dev loss so far
SPLIT_FILE = "split.json"
CACHE_DIR = "cache"
TOKENIZER_FILES = ("config.json", "model.safetensors", "feature_stats.safetensors")


# -- paired data ---------------------------------------------------------------------------
@dataclass
class TokenPair:
    """One clip: raw audio features ``[L, A]`` and codes ``[2R, L]`` (body, then hands).

    ``valid`` ``[L]`` (bool) selects the steps whose codes count in the loss; None: all
    (semantic fine-tuning counts only the merge intervals)."""

    name: str
    audio: np.ndarray
    codes: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    valid: np.ndarray | None = None


PairReader = Callable[[str, GestureTokenizer, "int | None"], Iterator[TokenPair]]
PAIR_READERS: dict[str, PairReader] = {}


def register_pair_reader(name: str, reader: PairReader) -> None:
    """``reader(folder, tokenizer, max_clips)`` yields pairs for specs ``name:folder``."""
    PAIR_READERS[name] = reader


def dataset_pairs(spec: str, tokenizer: GestureTokenizer, max_clips: int | None
                  ) -> Iterator[TokenPair]:
    """Pairs from a motion dataset with speech audio; clips without audio are skipped."""
    from semgest.audio.features import audio_features
    from semgest.data import open_dataset
    from semgest.motion.retarget import to_default

    dataset = open_dataset(spec)
    sources = [s for s in dataset.sources if s.audio is not None][:max_clips]
    if not sources:
        raise SemgestError(f"no clip of {spec!r} has speech audio beside its motion")
    rate = tokenizer.config.fps / tokenizer.config.downsample
    for source in sources:
        clip = dataset.load(source)
        motion = clip.motion
        if motion.skeleton.names != tokenizer.skeleton.names:
            motion = to_default(motion)
        codes = tokens_to_codes(tokenizer.encode(motion))
        audio = audio_features(clip.audio, rate)
        steps = min(len(audio), codes.shape[1])  # the two may differ by a rounding step
        yield TokenPair(clip.name or source.motion.stem, audio[:steps], codes[:, :steps],
                        clip.meta)


def tokenizer_hash(directory: str | Path) -> str:
    """SHA-256 of the tokenizer's saved files: the key of the token cache."""
    digest = hashlib.sha256()
    for name in TOKENIZER_FILES:
        path = Path(directory) / name
        if path.is_file():
            digest.update(name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _spec_key(spec: str) -> str:
    reader, _, folder = spec.partition(":")
    return f"{reader}:{Path(folder).resolve()}" if folder else spec


def pairs_cache_file(data: str, tok_hash: str, cache_dir: Path | None,
                     max_clips: int | None) -> tuple[str, Path | None]:
    """The cache key text of ``data``'s pairs under a tokenizer hash, and its file."""
    key_text = json.dumps([tok_hash, _spec_key(data), max_clips, FEATURE_VERSION])
    key = hashlib.sha256(key_text.encode()).hexdigest()[:16]
    return key_text, cache_dir / f"pairs-{key}.safetensors" if cache_dir is not None else None


def read_cached_pairs(cache: Path) -> dict[str, TokenPair]:
    from safetensors.numpy import load_file

    arrays = load_file(str(cache))
    names = json.loads(cache.with_suffix(".json").read_text(encoding="utf-8"))["names"]
    return {n: TokenPair(n, arrays[f"{n}/audio"], arrays[f"{n}/codes"]) for n in names}


def load_pairs(data: str, tokenizer_dir: str | Path, cache_dir: Path | None,
               max_clips: int | None = None) -> dict[str, TokenPair]:
    """All pairs of ``data`` by name, from the cache when the tokenizer is unchanged."""
    from safetensors.numpy import save_file

    key_text, cache = pairs_cache_file(data, tokenizer_hash(tokenizer_dir), cache_dir,
                                       max_clips)
    if cache is not None and cache.is_file():
        return read_cached_pairs(cache)
    tokenizer = GestureTokenizer.from_pretrained(tokenizer_dir)
    reader, _, folder = data.partition(":")
    source = (PAIR_READERS[reader](folder, tokenizer, max_clips) if reader in PAIR_READERS
              else dataset_pairs(data, tokenizer, max_clips))
    pairs = {p.name: p for p in source}
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"{n}/{k}": np.ascontiguousarray(getattr(p, k))
                  for n, p in pairs.items() for k in ("audio", "codes")}
        with atomic_path(cache) as tmp:
            save_file(arrays, str(tmp))
        write_text_atomic(cache.with_suffix(".json"),
                          json.dumps({"key": key_text, "names": list(pairs)}))
    return pairs


# The last column of a row: the step's codes are a loss target (1), the step is real but
# only context (CONTEXT_STEP: the rhythm around a semantic pair's merge intervals, where
# fine-tuning keeps the base's predictions), or the step is padding past the clip's end (0).
CONTEXT_STEP = 0.5


def pair_rows(pair: TokenPair, stats: AudioFeatureStats | None, cfg: GeneratorConfig
              ) -> np.ndarray:
    """One float32 row per step, ``[prev codes 2R | target codes 2R | audio ctx | valid]``,
    plus a final padding row, so that a window held past a short clip's end is masked."""
    codes = torch.from_numpy(np.asarray(pair.codes, dtype=np.int64))
    feats = stats.normalize(pair.audio) if stats is not None else pair.audio
    ctx = audio_context(torch.from_numpy(np.asarray(feats, np.float32))[None],
                        cfg.audio_lookahead)[0]
    prev = torch.cat([torch.full_like(codes[:, :1], cfg.codebook_size), codes[:, :-1]], dim=1)
    valid = (torch.ones(codes.shape[1], 1) if pair.valid is None
             else torch.from_numpy(np.where(np.asarray(pair.valid, bool), 1.0, CONTEXT_STEP)
                                   .astype(np.float32).reshape(-1, 1)))
    rows = torch.cat([prev.T.float(), codes.T.float(), ctx, valid], dim=1)
    return torch.cat([rows, torch.zeros_like(rows[:1])]).numpy()


def split_rows(batch: torch.Tensor, levels: int):
    """Inverse of :func:`pair_rows` on a batch ``[B, T, F]``: prev, targets, audio, mask."""
    prev = batch[..., :levels].long().transpose(1, 2)
    targets = batch[..., levels:2 * levels].long().transpose(1, 2)
    mask = is_target(batch[..., -1])
    # Held rows past the end carry zeros: BOS-free, valid codes, masked out of the loss.
    return prev, targets, batch[..., 2 * levels:-1], mask


def is_target(flag):
    """Which rows' last column (see :data:`CONTEXT_STEP`) marks a loss target."""
    return flag > (1 + CONTEXT_STEP) / 2


def context_mask(batch: torch.Tensor) -> torch.Tensor:
    """``[B, T]``: the real steps of a batch of :func:`pair_rows` that are not loss targets."""
    flag = batch[..., -1]
    return (flag > CONTEXT_STEP / 2) & ~is_target(flag)


# -- checkpoints ----------------------------------------------------------------------------
def load_checkpoint(path: Path, opt: torch.optim.Optimizer
                    ) -> tuple[GestureGenerator, TrainState]:
    """Inverse of :func:`semgest.tokenizer.train.save_checkpoint` for a generator."""
    from safetensors.torch import load_file

    gen = GestureGenerator.from_pretrained(path)
    trainer = json.loads((path / "trainer.json").read_text(encoding="utf-8"))
    tensors = load_file(str(path / "optimizer.safetensors"))
    torch.set_rng_state(tensors.pop("torch_rng_state"))
    optimizer_from_safetensors(opt, tensors, trainer["optimizer"])
    return gen, TrainState(trainer["step"], trainer["elapsed_seconds"])


def model_config_for(preset: GeneratorPreset, tokenizer_dir: str | Path) -> GeneratorConfig:
    """The preset's network with R, N, fps and d taken from the tokenizer."""
    from dataclasses import replace

    tok_cfg = json.loads((Path(tokenizer_dir) / "config.json").read_text(encoding="utf-8"))
    t = tok_cfg["config"]
    codebooks = 1 if t.get("quantizer") == "vq" else t["num_quantizers"]
    return replace(preset.model, codebooks=codebooks, codebook_size=t["codebook_size"],
                   fps=t["fps"], downsample=t["downsample"])


def make_optimizer(model: GeneratorModel, tcfg: GeneratorTrainConfig) -> torch.optim.AdamW:
    """AdamW with weight decay on matrices only (nanoGPT's rule: no decay on norms, biases)."""
    params = [p for p in model.parameters() if p.requires_grad]
    decay = [p for p in params if p.dim() >= 2]
    no_decay = [p for p in params if p.dim() < 2]
    groups = [{"params": decay, "weight_decay": tcfg.weight_decay},
              {"params": no_decay, "weight_decay": 0.0}]
    return torch.optim.AdamW(groups, lr=tcfg.learning_rate, betas=(0.9, 0.95))


# -- the loop -------------------------------------------------------------------------------
def train_generator(
    data: str | None,
    tokenizer: str | Path | None,
    out_dir: str | Path,
    preset: str = "demo",
    *,
    resume: bool = False,
    max_minutes: float | None = None,
    seed: int | None = None,
    max_steps: int | None = None,
    max_clips: int | None = None,
    progress: bool = True,
    finetune_semantic: bool = False,
    library: Any = None,
    init_from: str | Path | None = None,
    finetune_options: dict[str, Any] | None = None,
) -> Path:
    """Train (or with ``resume`` continue) a generator into ``out_dir``; returns ``out_dir``.

    CLI: ``semgest train generator --data SPEC --tokenizer DIR --preset P -o DIR [--resume]
    [--max-minutes M]`` maps to ``train_generator(SPEC, DIR, OUT, P, resume=...,
    max_minutes=M)``.

    ``finetune_semantic=True`` fine-tunes the generator in ``init_from`` for the semantic
    gestures of ``library`` (paper Sec. 6.2, :mod:`semgest.generator.finetune`): ``data``
    and ``preset`` are unused, the network, audio normalisation and training settings come
    from the base (learning rate / 10), ``tokenizer`` may be None (the base's copy), and
    ``finetune_options`` go to :func:`~semgest.generator.finetune.prepare_finetune`. The
    run folder also gets ``finetune_report.json``: losses before/after on plain dev data
    and on the merge intervals. CLI: ``semgest train generator --finetune-semantic
    --library L --init-from DIR [--tokenizer DIR] -o OUT``.
    """
    out_dir = Path(out_dir)
    rank, world = setup_distributed()
    started = time.monotonic()
    ft = None
    if finetune_semantic:
        from semgest.generator.finetune import prepare_finetune

        if init_from is None:
            raise SemgestError("semantic fine-tuning needs the base generator (init_from)")
        ft = prepare_finetune(init_from, tokenizer, library, out_dir, seed=seed,
                              max_steps=max_steps, progress=progress and rank == 0,
                              **(finetune_options or {}))
        tokenizer, cfg, tcfg = ft.tokenizer_dir, ft.base.config, ft.train
    else:
        if data is None or tokenizer is None:
            raise SemgestError("training a generator needs --data and --tokenizer")
        run = get_preset(preset, seed=seed, max_steps=max_steps, max_clips=max_clips)
        cfg = model_config_for(run, tokenizer)
        tcfg = run.train
    checkpoint = find_checkpoint(out_dir) if resume else None
    if checkpoint is not None:  # the settings of the run being continued win
        saved = json.loads((checkpoint / "config.json").read_text(encoding="utf-8"))
        expected = ft.meta["tokenizer_hash"] if ft else tokenizer_hash(tokenizer)
        if saved.get("tokenizer_hash") != expected:
            raise SemgestError("the checkpoint was trained on other tokens (its tokenizer "
                               "differs); start a new run instead of --resume", checkpoint)
        cfg = GeneratorConfig.from_dict(saved["config"])
        tcfg = GeneratorTrainConfig.from_dict(
            {**saved["train"], **({"max_steps": max_steps} if max_steps is not None else {})})
    elif resume and rank == 0:
        print(f"no checkpoint in {out_dir}; starting a new run")
    torch.set_num_threads(tcfg.threads)
    torch.manual_seed(tcfg.seed)

    if ft is not None:  # the base's weights and audio statistics, the semantic pairs
        pairs, split = ft.pairs.pairs, ft.split
        _check_pairs(pairs, cfg)
        stats = ft.base.audio_stats
        gen = GestureGenerator(cfg, audio_stats=stats, meta=ft.meta)
        gen.model.load_state_dict(ft.base.model.state_dict())
    else:
        pairs = load_ranked_pairs(data, tokenizer, out_dir / CACHE_DIR, tcfg.max_clips, rank)
        _check_pairs(pairs, cfg)
        split = split_clips(list(pairs), tcfg.dev_clips, tcfg.seed)
        stats = AudioFeatureStats.from_features([pairs[n].audio for n in split["train"]],
                                                cfg.token_rate)
        meta = {"train": tcfg.to_dict(), "data": data, "split": split,
                "tokenizer_hash": tokenizer_hash(tokenizer)}
        gen = GestureGenerator(cfg, audio_stats=stats, meta=meta)
    model = gen.model
    opt = make_optimizer(model, tcfg)
    state = TrainState()
    if checkpoint is not None:
        loaded, state = load_checkpoint(checkpoint, opt)
        model.load_state_dict(loaded.model.state_dict())
        gen.audio_stats = stats = loaded.audio_stats
    if rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out_dir / SPLIT_FILE, json.dumps(split, indent=1))
        GestureTokenizer.from_pretrained(tokenizer).save_pretrained(out_dir / TOKENIZER_DIR)

    window = min(cfg.block_size, max(2, round(tcfg.clip_seconds * cfg.token_rate)))
    rows = [pair_rows(pairs[n], stats, cfg) for n in split["train"]]
    # Semantic fine-tuning reports its own before/after losses; plain runs track the dev
    # loss and keep the best model (GeneratorTrainConfig.eval_every).
    dev_pairs = [pairs[n] for n in split["dev"]] if ft is None and tcfg.eval_every > 0 else []
    best = _kept_best(out_dir) if checkpoint is not None else {}
    sampler = (ft.sampler(rows, window, tcfg.seed, rank) if ft is not None  # merge intervals
               else WindowSampler(rows, window, tcfg.seed, rank))
    model.train()
    net: torch.nn.Module = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model)

    run_start = time.monotonic()
    deadline = run_start + 60 * max_minutes if max_minutes else math.inf
    last_ckpt, elapsed_before = run_start, state.elapsed_seconds
    bar = _progress_bar(tcfg.max_steps, state.step, enabled=progress and rank == 0)
    while state.step < tcfg.max_steps:
        time_used = time_fraction(run_start, deadline)  # one decision for all ranks
        if time_used >= 1.0:
            break
        lr = learning_rate(state.step, tcfg, time_used)
        for group in opt.param_groups:
            group["lr"] = lr
        batch = torch.from_numpy(sampler.batch(tcfg.batch_size, state.step))
        prev, targets, audio, mask = split_rows(batch, cfg.levels)
        logits = net(prev, audio, targets)
        loss = cross_entropy(logits, targets, mask)
        if ft is not None and ft.keep_weight > 0:  # the base's predictions around strokes
            loss = loss + ft.keep_weight * ft.keep_loss(batch, logits)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), tcfg.grad_clip)
        opt.step()
        state.step += 1
        state.elapsed_seconds = elapsed_before + time.monotonic() - run_start

        if state.step % tcfg.log_every == 0 or state.step == tcfg.max_steps:
            record = {"step": state.step, "elapsed_seconds": round(state.elapsed_seconds, 2),
                      "lr": lr, "loss": mean_across_ranks(float(loss.detach()))}
            if rank == 0:
                append_jsonl(out_dir / LOG_FILE, record)
                bar.set_postfix(loss=f"{record['loss']:.4f}")
        bar.update(1)
        if dev_pairs and state.step % tcfg.eval_every == 0:
            best = _track_dev_loss(gen, dev_pairs, state, best, out_dir, rank)
        due = (state.step % tcfg.checkpoint_every == 0
               or time.monotonic() - last_ckpt > 60 * tcfg.checkpoint_minutes)
        if due and rank == 0:
            save_checkpoint(out_dir, gen, opt, state, {})
            last_ckpt = time.monotonic()
    bar.close()
    if rank == 0:
        save_checkpoint(out_dir, gen, opt, state, {})
        gen.save_pretrained(out_dir, {"step": state.step,
                                      "elapsed_seconds": state.elapsed_seconds})
        if ft is not None:
            from semgest.generator.finetune import finetune_report

            model.eval()
            finetune_report(ft, gen, out_dir, round(time.monotonic() - started, 2),
                            state.step)
    if dist.is_initialized():
        dist.barrier()
    return out_dir


def _track_dev_loss(gen: GestureGenerator, dev_pairs: list[TokenPair], state: TrainState,
                    best: dict[str, Any], out_dir: Path, rank: int) -> dict[str, Any]:
    """Log the dev loss (the mean cross-entropy of :func:`token_metrics`, teacher-forced, no
    dropout); keep the model in ``best_dev/`` when it is the lowest so far."""
    from semgest.generator.evaluate import token_metrics  # evaluate imports this module

    loss = mean_across_ranks(math.log(token_metrics(gen, dev_pairs)["perplexity_mean"]))
    gen.model.train()
    if rank == 0:
        append_jsonl(out_dir / LOG_FILE, {"step": state.step, "dev_loss": loss})
    if not math.isfinite(loss) or loss >= best.get("best_dev_loss", math.inf):
        return best
    best = {"best_dev_loss": loss, "step": state.step,
            "elapsed_seconds": round(state.elapsed_seconds, 2)}
    if rank == 0:
        gen.save_pretrained(out_dir / BEST_DEV_DIR, best)
    return best


def _kept_best(out_dir: Path) -> dict[str, Any]:
    """The best dev loss a resumed run has already kept, if any."""
    config = out_dir / BEST_DEV_DIR / "config.json"
    if not config.is_file():
        return {}
    meta = json.loads(config.read_text(encoding="utf-8"))
    if "best_dev_loss" not in meta:
        return {}
    return {k: meta[k] for k in ("best_dev_loss", "step", "elapsed_seconds") if k in meta}


def load_ranked_pairs(data: str, tokenizer: str | Path, cache_dir: Path,
                      max_clips: int | None, rank: int) -> dict[str, TokenPair]:
    """Rank 0 fills the cache first; the other ranks then read it instead of recomputing."""
    if rank == 0:
        pairs = load_pairs(data, tokenizer, cache_dir, max_clips)
    if dist.is_initialized():
        dist.barrier()
    return pairs if rank == 0 else load_pairs(data, tokenizer, cache_dir, max_clips)


def _check_pairs(pairs: dict[str, TokenPair], cfg: GeneratorConfig) -> None:
    if not pairs:
        raise SemgestError("the training data has no (audio, tokens) pairs")
    for p in pairs.values():
        if p.codes.shape[0] != cfg.levels or p.audio.shape != (p.codes.shape[1], cfg.audio_dim):
            raise SemgestError(f"pair {p.name!r}: codes {p.codes.shape} and audio "
                               f"{p.audio.shape} do not fit {cfg.levels} levels x L steps")


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="generator", unit="step",
                disable=not enabled, mininterval=2.0)


def main(argv: list[str] | None = None) -> None:
    """``python -m semgest.generator.train`` (also under ``torchrun``)."""
    import argparse

    ap = argparse.ArgumentParser(description="train the gesture generator")
    ap.add_argument("--data")
    ap.add_argument("--tokenizer")
    ap.add_argument("--preset", default="demo")
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--max-minutes", type=float)
    ap.add_argument("--max-steps", type=int)
    ap.add_argument("--max-clips", type=int)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--finetune-semantic", action="store_true",
                    help="fine-tune --init-from for the semantic gestures of --library")
    ap.add_argument("--init-from", help="the base generator folder (--finetune-semantic)")
    ap.add_argument("--library", help="gesture library (default: the shipped one)")
    args = ap.parse_args(argv)
    if not args.finetune_semantic and (args.data is None or args.tokenizer is None):
        ap.error("--data and --tokenizer are required (unless --finetune-semantic)")
    train_generator(args.data, args.tokenizer, args.out, args.preset, resume=args.resume,
                    max_minutes=args.max_minutes, seed=args.seed, max_steps=args.max_steps,
                    max_clips=args.max_clips, finetune_semantic=args.finetune_semantic,
                    library=args.library, init_from=args.init_from)


if __name__ == "__main__":
    main()
