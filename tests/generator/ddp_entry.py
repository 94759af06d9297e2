"""``torchrun`` entry for the data-parallel test: train the tiny preset on fake pairs."""

import sys

import torch

import fakes.generator  # noqa: F401  (registers the fakepairs reader)
from semgest.generator.train import train_generator

if __name__ == "__main__":
    torch.set_num_threads(1)
    tokenizer, out = sys.argv[1], sys.argv[2]
    train_generator("fakepairs:unused", tokenizer, out, "tiny", max_steps=6, progress=False)
