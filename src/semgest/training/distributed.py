"""Data-parallel training under ``torchrun``: gloo on CPU, NCCL on GPUs."""

from __future__ import annotations

import os

import torch
import torch.distributed as dist


def setup_distributed() -> tuple[int, int]:
    """(rank, world size); joins the process group when started by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    if dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


def mean_across_ranks(value: float) -> float:
    """The mean of ``value`` over all ranks (itself when not distributed)."""
    if not dist.is_initialized():
        return value
    t = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(t)
    return float(t.item()) / dist.get_world_size()


def barrier() -> None:
    if dist.is_initialized():
        dist.barrier()


def in_process_group() -> bool:
    return dist.is_available() and dist.is_initialized()


def leave_distributed() -> None:
    """Leave the process group when torchrun started this process: its communication
    threads must end before the interpreter does, or a rank can abort at exit ("terminate
    called without an active exception"). Ranks started otherwise (``mp.spawn``) keep it:
    there, destroying it can wait for a peer that has already gone."""
    if in_process_group() and "TORCHELASTIC_RUN_ID" in os.environ:
        dist.destroy_process_group()


def wrap_data_parallel(model: torch.nn.Module, world: int) -> torch.nn.Module:
    """The module the forward pass goes through: DDP syncs the gradients across ranks."""
    if world <= 1:
        return model
    device = next(model.parameters()).device
    ids = [device.index] if device.type == "cuda" else None
    return torch.nn.parallel.DistributedDataParallel(model, device_ids=ids)
