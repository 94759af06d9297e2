"""Evaluation tests: one thread (the CPU is shared)."""

from __future__ import annotations

import torch

torch.set_num_threads(1)
