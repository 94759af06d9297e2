"""Training checkpoints: a folder of the task's model files (its ``save_pretrained``),
``optimizer.safetensors`` (the optimizer's moments and the RNG states) and ``trainer.json``
(step, time, the optimizer's scalar settings, the task's own scalars). Never a pickle.

A checkpoint is written beside the last one and swapped in by renames, so a kill at any
instant leaves a complete one: ``checkpoint/``, or ``checkpoint.old/`` when the kill came
between the two renames.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic
from semgest.training.config import with_overrides

CHECKPOINT = "checkpoint"
TRAINER_FILE = "trainer.json"
OPTIMIZER_FILE = "optimizer.safetensors"
FORMAT = "semgest.train_state.v1"
RNG_KEY = "torch_rng_state"
CUDA_RNG_KEY = "torch_cuda_rng_state"


@dataclass
class TrainState:
    step: int = 0
    elapsed_seconds: float = 0.0  # training time over all runs of this folder
    extra: dict[str, Any] = field(default_factory=dict)  # the task's scalars, JSON


def replace_folder(final: Path, write: Callable[[Path], None]) -> Path:
    """Write a folder with ``write(tmp)`` beside ``final``, then swap it in; the previous
    one stays until the new one is complete."""
    new, old = final.with_name(final.name + ".new"), final.with_name(final.name + ".old")
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir(parents=True)
    write(new)
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    new.rename(final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def save_checkpoint(out_dir: Path, write_model: Callable[[Path], None],
                    opt: torch.optim.Optimizer, state: TrainState) -> Path:
    """The checkpoint of ``state`` in ``out_dir/checkpoint``; ``write_model(folder)`` saves
    the task's model files into it."""
    def write(folder: Path) -> None:
        write_model(folder)
        tensors, scalars = optimizer_to_safetensors(opt)
        tensors.update(rng_tensors())
        save_file(tensors, str(folder / OPTIMIZER_FILE))
        trainer = {"format": FORMAT, "step": state.step,
                   "elapsed_seconds": state.elapsed_seconds, "optimizer": scalars,
                   "extra": state.extra}
        # trainer.json comes last: find_checkpoint takes a folder only once it is there
        write_text_atomic(folder / TRAINER_FILE, json.dumps(trainer, indent=1))

    return replace_folder(out_dir / CHECKPOINT, write)


def find_checkpoint(out_dir: Path) -> Path | None:
    """The last complete checkpoint in ``out_dir``, if any."""
    for name in (CHECKPOINT, f"{CHECKPOINT}.old"):  # .old: killed between the two renames
        if (out_dir / name / TRAINER_FILE).is_file():
            return out_dir / name
    return None


def rng_tensors() -> dict[str, torch.Tensor]:
    tensors = {RNG_KEY: torch.get_rng_state()}
    if torch.cuda.is_available():
        tensors[CUDA_RNG_KEY] = torch.cuda.get_rng_state()
    return tensors


def optimizer_to_safetensors(opt: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    sd = opt.state_dict()
    tensors = {f"state.{i}.{k}": v.detach().cpu().clone().contiguous()
               for i, s in sd["state"].items() for k, v in s.items() if torch.is_tensor(v)}
    return tensors, {"param_groups": sd["param_groups"]}


def load_training_state(path: Path, opt: torch.optim.Optimizer) -> TrainState:
    """Restore ``opt`` and the RNG from a checkpoint; its step, time and task scalars.

    Checkpoints of the earlier layout (no ``format`` in ``trainer.json``, no ``extra``)
    read the same way. Anything damaged or not matching the model is a SemgestError."""
    trainer = _read_trainer(path / TRAINER_FILE)
    tensors = _read_tensors(path / OPTIMIZER_FILE)
    _restore_optimizer(opt, tensors, trainer["optimizer"], path / OPTIMIZER_FILE)
    _restore_rng(tensors, path / OPTIMIZER_FILE)
    return TrainState(trainer["step"], float(trainer["elapsed_seconds"]),
                      dict(trainer.get("extra") or {}))


def _read_trainer(path: Path) -> dict[str, Any]:
    try:
        trainer = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SemgestError(f"unreadable trainer state ({exc}); start a new run instead of "
                           "--resume", path) from None
    ok = (isinstance(trainer, dict) and trainer.get("format", FORMAT) == FORMAT
          and isinstance(trainer.get("step"), int) and trainer["step"] >= 0
          and isinstance(trainer.get("elapsed_seconds"), int | float)
          and math.isfinite(trainer["elapsed_seconds"])
          and isinstance(trainer.get("optimizer"), dict)
          and isinstance(trainer["optimizer"].get("param_groups"), list)
          and isinstance(trainer.get("extra", {}), dict))
    if not ok:
        raise SemgestError("not a trainer state (step, elapsed_seconds, optimizer); start a "
                           "new run instead of --resume", path)
    return trainer


def _read_tensors(path: Path) -> dict[str, torch.Tensor]:
    try:
        return load_file(str(path))
    except Exception as exc:  # safetensors raises its own types on damaged files
        raise SemgestError(f"unreadable optimizer state ({exc}); start a new run instead of "
                           "--resume", path) from None


def _restore_optimizer(opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor],
                       scalars: dict, path: Path) -> None:
    state: dict[int, dict[str, torch.Tensor]] = {}
    try:
        for key, value in tensors.items():
            if key.startswith("state."):
                _, idx, name = key.split(".", 2)
                state.setdefault(int(idx), {})[name] = value
        groups = [{**g, "betas": tuple(g["betas"])} if "betas" in g else g
                  for g in scalars["param_groups"]]
        _check_moments(opt, state, groups)
        opt.load_state_dict({"state": state, "param_groups": groups})
    except (ValueError, KeyError, TypeError, IndexError, RuntimeError) as exc:
        raise SemgestError(f"the optimizer state does not fit the model ({exc}); start a "
                           "new run instead of --resume", path) from None


def _check_moments(opt: torch.optim.Optimizer, state: dict[int, dict[str, torch.Tensor]],
                   groups: list[dict]) -> None:
    """Adam's moments must have their parameters' shapes and be finite (``load_state_dict``
    checks neither, and the next step would fail or train on NaN)."""
    params = [p for g in opt.param_groups for p in g["params"]]
    if sum(len(g.get("params", [])) for g in groups) != len(params):
        raise ValueError(f"{len(params)} parameters, the state has another count")
    for idx, moments in state.items():
        if not 0 <= idx < len(params):
            raise ValueError(f"state for parameter {idx} of {len(params)}")
        for name, value in moments.items():
            if name != "step" and value.shape != params[idx].shape:
                raise ValueError(f"parameter {idx} {name}: shape {tuple(value.shape)}, "
                                 f"expected {tuple(params[idx].shape)}")
            if value.is_floating_point() and not torch.isfinite(value).all():
                raise ValueError(f"parameter {idx} {name} holds NaN or infinity")


def _restore_rng(tensors: dict[str, torch.Tensor], path: Path) -> None:
    try:
        torch.set_rng_state(tensors[RNG_KEY])
        if CUDA_RNG_KEY in tensors and torch.cuda.is_available():
            torch.cuda.set_rng_state(tensors[CUDA_RNG_KEY])
    except (KeyError, RuntimeError, TypeError, ValueError) as exc:
        raise SemgestError(f"bad RNG state in the checkpoint ({exc}); start a new run "
                           "instead of --resume", path) from None


def resumed_configs(checkpoint: Path, model_cls, train_cls, max_steps: int | None = None,
                    saved: dict[str, Any] | None = None) -> tuple[Any, Any]:
    """The model and training settings the run being continued was saved with (they win
    over the preset's), ``max_steps`` overriding; ``saved`` if already read."""
    saved = saved if saved is not None else read_checkpoint_config(checkpoint)
    try:
        model = model_cls.from_dict(saved["config"])
        train = with_overrides(train_cls.from_dict(saved["train"]), max_steps=max_steps)
    except (KeyError, TypeError, ValueError) as exc:
        raise SemgestError(f"bad checkpoint config ({exc})", checkpoint) from None
    return model, train


def read_checkpoint_config(path: Path) -> dict[str, Any]:
    """A checkpoint's ``config.json`` (the model's saved settings), as a dict."""
    config = path / "config.json"
    try:
        meta = json.loads(config.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SemgestError(f"unreadable checkpoint config ({exc}); start a new run instead "
                           "of --resume", config) from None
    if not isinstance(meta, dict) or not isinstance(meta.get("config"), dict):
        raise SemgestError("not a checkpoint config; start a new run instead of --resume",
                           config)
    return meta
