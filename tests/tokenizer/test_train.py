"""Tokenizer training: its model, checkpoint and log files, seeds, two-process DDP,
``init_from`` (the loop's resume, deadline and checkpoints: tests/training)."""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path

import numpy as np
import torch.multiprocessing as mp
from safetensors.numpy import load_file

from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.train import LOG_FILE, train_tokenizer


def read_log(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / LOG_FILE).read_text().splitlines()]


def trainer_step(run: Path) -> int:
    return json.loads((run / "checkpoint" / "trainer.json").read_text())["step"]


def test_training_writes_model_checkpoint_split_and_log(synthetic_spec, tmp_path):
    run = train_tokenizer(synthetic_spec, tmp_path / "run", "tiny", max_steps=6,
                          progress=False)
    assert trainer_step(run) == 6
    assert {"config.json", "model.safetensors", "feature_stats.safetensors",
            "split.json"} <= {p.name for p in run.iterdir()}
    ckpt = {p.name for p in (run / "checkpoint").iterdir()}
    assert ckpt == {"config.json", "model.safetensors", "feature_stats.safetensors",
                    "optimizer.safetensors", "trainer.json"}
    assert not list(run.rglob("*.pt")) and not list(run.rglob("*.bin"))
    split = json.loads((run / "split.json").read_text())
    assert split["dev"] and not set(split["dev"]) & set(split["train"])
    records = read_log(run)
    assert [r["step"] for r in records] == [2, 4, 6]
    assert all(np.isfinite(r["loss"]) for r in records)
    assert set(records[0]["code_usage"]) == {"body", "hands"}
    GestureTokenizer.from_pretrained(run)


def test_same_seed_same_model_other_seed_other_model(synthetic_spec, tmp_path):
    def weights(name, seed):
        run = train_tokenizer(synthetic_spec, tmp_path / name, "tiny", max_steps=4, seed=seed,
                              progress=False)
        return load_file(str(run / "model.safetensors"))

    a, b, c = weights("a", 1), weights("b", 1), weights("c", 2)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert any(not np.array_equal(a[k], c[k]) for k in a)


def _ddp_worker(rank: int, world: int, port: int, spec: str, out: str) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank),
                      WORLD_SIZE=str(world), LOCAL_RANK=str(rank))
    train_tokenizer(spec, out, "tiny", max_steps=4, progress=False)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_cpu_processes_train_data_parallel(synthetic_spec, tmp_path):
    run = tmp_path / "ddp"
    mp.spawn(_ddp_worker, args=(2, _free_port(), synthetic_spec, str(run)), nprocs=2,
             join=True)
    assert trainer_step(run) == 4
    assert [r["step"] for r in read_log(run)] == [2, 4]  # one log, written by rank 0
    GestureTokenizer.from_pretrained(run)


def test_init_from_fine_tunes_a_trained_tokenizer_on_combined_data(synthetic_spec, tmp_path):
    first = train_tokenizer(synthetic_spec, tmp_path / "first", "tiny", max_steps=4,
                            progress=False)
    combined = f"{synthetic_spec}+{synthetic_spec}"
    tuned = train_tokenizer(combined, tmp_path / "tuned", "tiny", max_steps=2,
                            init_from=first, progress=False)
    before, after = GestureTokenizer.from_pretrained(first), GestureTokenizer.from_pretrained(tuned)
    assert after.config == before.config
    changed = [k for k, v in after.model.state_dict().items()
               if v.dtype.is_floating_point and not np.allclose(v, before.model.state_dict()[k])]
    assert changed  # it trained on
    assert trainer_step(tuned) == 2
