"""One training loop for every stage (:mod:`semgest.training.loop`), with its checkpoints
(safetensors + JSON, atomic, resumable), log, schedule, settings and shared data helpers."""

from semgest.training.checkpoint import (
    CHECKPOINT,
    TrainState,
    find_checkpoint,
    read_checkpoint_config,
    replace_folder,
    resumed_configs,
    save_checkpoint,
)
from semgest.training.config import BaseTrainConfig, resolve_preset, with_overrides
from semgest.training.distributed import mean_across_ranks, setup_distributed
from semgest.training.log import LOG_FILE, append_jsonl, read_log, truncate_log
from semgest.training.loop import TrainTask, run_training
from semgest.training.sampling import WindowSampler, split_clips
from semgest.training.schedule import Deadline, learning_rate

__all__ = [
    "CHECKPOINT",
    "LOG_FILE",
    "BaseTrainConfig",
    "Deadline",
    "TrainState",
    "TrainTask",
    "WindowSampler",
    "append_jsonl",
    "find_checkpoint",
    "learning_rate",
    "mean_across_ranks",
    "read_checkpoint_config",
    "read_log",
    "replace_folder",
    "resolve_preset",
    "resumed_configs",
    "run_training",
    "save_checkpoint",
    "setup_distributed",
    "split_clips",
    "truncate_log",
    "with_overrides",
]
