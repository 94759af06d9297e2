"""A training to kill: ``kill_entry.py tokenizer|generator DATA OUT MAX_STEPS`` trains the
tiny preset with ``resume=True`` (``DATA``: a BVH spec, or the generator's tokenizer)."""

import sys
from pathlib import Path

import torch

TESTS = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS / "generator"))

import generator_fakes  # noqa: E402,F401  (registers the fakepairs reader)

from semgest.generator.train import train_generator  # noqa: E402
from semgest.tokenizer.train import train_tokenizer  # noqa: E402

if __name__ == "__main__":
    torch.set_num_threads(1)
    kind, data, out, max_steps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    if kind == "tokenizer":
        train_tokenizer(data, out, "tiny", resume=True, max_steps=max_steps, progress=False)
    else:
        train_generator("fakepairs:unused", data, out, "tiny", resume=True,
                        max_steps=max_steps, progress=False)
