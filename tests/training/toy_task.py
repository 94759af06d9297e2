"""A toy task for the loop: a linear map learnt from seeded noisy batches, with dropout
(so that resuming must restore the RNG)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file

from semgest.training import BaseTrainConfig, TrainTask, read_checkpoint_config


@dataclass(frozen=True)
class ToyConfig(BaseTrainConfig):
    batch_size: int = 8
    max_steps: int = 30
    learning_rate: float = 0.05
    warmup_steps: int = 3
    log_every: int = 3
    checkpoint_every: int = 10


class ToyTask(TrainTask):
    name = "toy"

    def __init__(self, config: ToyConfig | None = None, crash_at: int | None = None):
        self.config, self.crash_at = config or ToyConfig(), crash_at

    def configure(self, checkpoint: Path | None) -> None:
        if checkpoint is not None:
            saved = read_checkpoint_config(checkpoint)
            self.config = ToyConfig.from_dict({**saved["config"],
                                               "max_steps": self.config.max_steps})

    def build(self, checkpoint: Path | None) -> None:
        self.model = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.Dropout(0.2),
                                         torch.nn.Linear(16, 2))
        if checkpoint is not None:
            self.model.load_state_dict(load_file(str(checkpoint / "model.safetensors")))
        self.target = torch.arange(8.0).reshape(4, 2) / 8

    def batch(self, step: int) -> torch.Tensor:
        if step == self.crash_at:
            raise KeyboardInterrupt  # a run stopped after its checkpoint
        return torch.randn(self.config.batch_size, 4, generator=torch.Generator().manual_seed(step))

    def loss(self, batch):
        error = self.net(batch) - batch @ self.target
        return (error ** 2).mean(), {"max_error": error.abs().max()}

    def evaluate(self, state):
        return {"dev_loss": 0.5} if state.step % 15 == 0 else None

    def save_model(self, folder: Path, state) -> None:
        save_file({k: v.contiguous() for k, v in self.model.state_dict().items()},
                  str(folder / "model.safetensors"))
        (folder / "config.json").write_text(json.dumps({"config": self.config.to_dict()}))


def weights(folder: Path) -> dict[str, torch.Tensor]:
    return load_file(str(folder / "model.safetensors"))
