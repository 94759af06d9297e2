"""The one training loop: a :class:`TrainTask` says what is trained (its model, batches and
loss); :func:`run_training` does the rest for every stage. It seeds and sets threads, runs
data-parallel under ``torchrun``, builds AdamW over the task's parameter groups, follows the
warm-up + cosine schedule, ``max_steps`` and ``max_minutes``, clips gradients, logs to
``train_log.jsonl`` with a progress bar, checkpoints periodically and at the end, and resumes.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from semgest.training.checkpoint import (
    TrainState,
    find_checkpoint,
    load_training_state,
    save_checkpoint,
)
from semgest.training.config import FIRST_CHECKPOINT_MINUTES
from semgest.training.distributed import (
    barrier,
    in_process_group,
    leave_distributed,
    mean_across_ranks,
    setup_distributed,
    wrap_data_parallel,
)
from semgest.training.log import LOG_FILE, append_jsonl, truncate_log
from semgest.training.schedule import Deadline, learning_rate


class TrainTask:
    """What a stage trains. The loop calls, in order: :meth:`configure` (settings; a
    resumed run's saved ones win), :meth:`build` (data and model), then per step
    :meth:`batch` and :meth:`loss`, then :meth:`evaluate`; at checkpoints
    :meth:`save_model`; at the end :meth:`export` and :meth:`on_end` (rank 0).

    ``config`` is the training config (the fields of :class:`BaseTrainConfig`), ``model``
    the trained module; the loop sets ``net`` (the module to call: DDP's wrapper under
    torchrun), ``rank``, ``world`` and ``out_dir``."""

    name = "train"
    betas = (0.9, 0.999)
    config: Any
    model: torch.nn.Module
    net: torch.nn.Module
    rank: int = 0
    world: int = 1
    out_dir: Path

    def configure(self, checkpoint: Path | None) -> None:
        """Resolve ``config`` (and the model's); a checkpoint's saved settings win."""

    def build(self, checkpoint: Path | None) -> None:
        """Load the data and build ``model``, with the checkpoint's weights when given."""
        raise NotImplementedError

    def param_groups(self) -> list[dict[str, Any]]:
        """AdamW's groups; a group's ``lr_scale`` scales the scheduled learning rate."""
        params = [p for p in self.model.parameters() if p.requires_grad]
        return [{"params": params, "weight_decay": self.config.weight_decay}]

    def batch(self, step: int) -> Any:
        raise NotImplementedError

    def loss(self, batch: Any) -> tuple[torch.Tensor, dict[str, Any]]:
        """The loss to minimise and what else to log (tensors become floats)."""
        raise NotImplementedError

    def evaluate(self, state: TrainState) -> dict[str, Any] | None:
        """After each step, on every rank: a record to log (rank 0), or None."""
        return None

    def progress(self, record: dict[str, Any]) -> dict[str, str]:
        return {"loss": f"{record['loss']:.4f}"}

    def save_model(self, folder: Path, state: TrainState) -> None:
        """The model files (``save_pretrained``) of a checkpoint."""
        raise NotImplementedError

    def export(self, out_dir: Path, state: TrainState) -> None:
        """The trained model in ``out_dir`` (rank 0)."""
        self.save_model(out_dir, state)

    def on_end(self, out_dir: Path, state: TrainState) -> None:
        """Reports after the export (rank 0)."""


def run_training(task: TrainTask, out_dir: str | Path, *, resume: bool = False,
                 max_minutes: float | None = None, progress: bool = True) -> Path:
    """Train ``task`` into ``out_dir`` (with ``resume``: from its last checkpoint)."""
    out_dir = Path(out_dir)
    joins_group = not in_process_group()  # a group we join under torchrun we also leave
    rank, world = setup_distributed()
    task.rank, task.world, task.out_dir = rank, world, out_dir
    checkpoint = find_checkpoint(out_dir) if resume else None
    if resume and checkpoint is None and rank == 0:
        print(f"no checkpoint in {out_dir}; starting a new run")
    task.configure(checkpoint)
    cfg = task.config
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    task.build(checkpoint)
    opt = torch.optim.AdamW(task.param_groups(), lr=cfg.learning_rate, betas=task.betas)
    state = load_training_state(checkpoint, opt) if checkpoint is not None else TrainState()
    if rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
        truncate_log(out_dir / LOG_FILE, state.step)
    task.model.train()
    task.net = wrap_data_parallel(task.model, world)
    _loop(task, opt, state, Deadline(max_minutes), progress and rank == 0)
    if rank == 0:
        save_checkpoint(out_dir, lambda folder: task.save_model(folder, state), opt, state)
        task.model.eval()
        task.export(out_dir, state)
        task.on_end(out_dir, state)
    barrier()
    if joins_group:
        leave_distributed()
    return out_dir


def _loop(task: TrainTask, opt: torch.optim.Optimizer, state: TrainState, deadline: Deadline,
          show: bool) -> None:
    cfg, out_dir = task.config, task.out_dir
    elapsed_before, last_checkpoint = state.elapsed_seconds, deadline.start
    interval = 60 * min(cfg.checkpoint_minutes, FIRST_CHECKPOINT_MINUTES)
    bar = tqdm(total=cfg.max_steps, initial=state.step, desc=task.name, unit="step",
               disable=not show, mininterval=2.0)
    while state.step < cfg.max_steps:
        used = deadline.fraction()  # one decision for all ranks
        if used >= 1.0:
            break
        lr = learning_rate(state.step, cfg, used)
        loss, logs = _step(task, opt, lr, task.batch(state.step))
        state.step += 1
        state.elapsed_seconds = elapsed_before + time.monotonic() - deadline.start
        if state.step % cfg.log_every == 0 or state.step == cfg.max_steps:
            record = _record(state, lr, loss, logs)
            if task.rank == 0:
                append_jsonl(out_dir / LOG_FILE, record)
                bar.set_postfix(task.progress(record))
        bar.update(1)
        evaluated = task.evaluate(state)
        if evaluated is not None and task.rank == 0:
            append_jsonl(out_dir / LOG_FILE, {"step": state.step, **evaluated})
        due = (state.step % cfg.checkpoint_every == 0
               or time.monotonic() - last_checkpoint > interval)
        if due and state.step < cfg.max_steps and task.rank == 0:
            save_checkpoint(out_dir, lambda folder: task.save_model(folder, state), opt, state)
            last_checkpoint = time.monotonic()
            interval = 60 * cfg.checkpoint_minutes
    bar.close()


def _step(task: TrainTask, opt: torch.optim.Optimizer, lr: float, batch: Any
          ) -> tuple[torch.Tensor, dict[str, Any]]:
    for group in opt.param_groups:
        group["lr"] = lr * group.get("lr_scale", 1.0)
    loss, logs = task.loss(batch)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(task.model.parameters(), task.config.grad_clip)
    opt.step()
    return loss, logs


def _record(state: TrainState, lr: float, loss: torch.Tensor, logs: dict[str, Any]
            ) -> dict[str, Any]:
    record: dict[str, Any] = {"step": state.step,
                              "elapsed_seconds": round(state.elapsed_seconds, 2), "lr": lr,
                              "loss": mean_across_ranks(float(loss.detach()))}
    for key, value in logs.items():
        record[key] = round(float(value.detach()), 6) if torch.is_tensor(value) else value
    return record
