"""A training to kill: ``kill_entry.py tokenizer|generator DATA OUT MAX_STEPS`` trains the
tiny preset with ``resume=True`` (``DATA``: a BVH spec, or the generator's tokenizer)."""

import sys

import torch

import fakes.generator  # noqa: F401  (registers the fakepairs reader)
from semgest.generator.train import train_generator
from semgest.tokenizer.train import train_tokenizer

if __name__ == "__main__":
    torch.set_num_threads(1)
    kind, data, out, max_steps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    if kind == "tokenizer":
        train_tokenizer(data, out, "tiny", resume=True, max_steps=max_steps, progress=False)
    else:
        train_generator("fakepairs:unused", data, out, "tiny", resume=True,
                        max_steps=max_steps, progress=False)
