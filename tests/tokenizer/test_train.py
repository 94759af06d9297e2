"""Training: checkpoints, resume after a stop and after a kill, seeds, two-process DDP."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch.multiprocessing as mp
from safetensors.numpy import load_file

from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.train import (
    LOG_FILE,
    WindowSampler,
    learning_rate,
    split_clips,
    train_tokenizer,
)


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


def test_resume_after_a_stop_continues_the_step_count_and_loss(synthetic_spec, tmp_path):
    run = tmp_path / "run"
    train_tokenizer(synthetic_spec, run, "tiny", max_steps=10, progress=False)
    before = read_log(run)
    train_tokenizer(synthetic_spec, run, "tiny", resume=True, max_steps=20, progress=False)
    assert trainer_step(run) == 20
    after = read_log(run)[len(before):]
    assert [r["step"] for r in after] == [12, 14, 16, 18, 20]
    # Continuing, not restarting: the loss stays near where it was, below the first loss.
    assert after[0]["loss"] < before[0]["loss"]


def test_resume_after_a_kill_starts_from_the_last_checkpoint(synthetic_spec, tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "semgest.tokenizer.train", "--data", synthetic_spec,
           "--preset", "tiny", "-o", str(run), "--max-steps", "100000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not (run / "checkpoint" / "trainer.json").is_file():
            assert time.monotonic() < deadline, "no checkpoint written"
            assert proc.poll() is None, "training died"
            time.sleep(0.2)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    saved = trainer_step(run)
    assert saved >= 10 and saved % 10 == 0  # tiny checkpoints every 10 steps
    train_tokenizer(synthetic_spec, run, "tiny", resume=True, max_steps=saved + 4,
                    progress=False)
    assert trainer_step(run) == saved + 4
    steps = [r["step"] for r in read_log(run)]
    assert steps[-2:] == [saved + 2, saved + 4]


def test_same_seed_same_model_other_seed_other_model(synthetic_spec, tmp_path):
    def weights(name, seed):
        run = train_tokenizer(synthetic_spec, tmp_path / name, "tiny", max_steps=4, seed=seed,
                              progress=False)
        return load_file(str(run / "model.safetensors"))

    a, b, c = weights("a", 1), weights("b", 1), weights("c", 2)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert any(not np.array_equal(a[k], c[k]) for k in a)


def test_split_and_sampler_are_deterministic():
    names = [f"c{i}" for i in range(100)]
    s1, s2 = split_clips(names, 44, 0), split_clips(names, 44, 0)
    assert s1 == s2 and len(s1["dev"]) == 44 and len(s1["train"]) == 56
    assert split_clips(names, 44, 1) != s1
    clips = [np.random.default_rng(i).normal(size=(n, 3)) for i, n in enumerate((5, 50, 80))]
    sampler = WindowSampler(clips, 30, seed=0)
    batch = sampler.batch(8, step=3)
    assert batch.shape == (8, 30, 3)
    np.testing.assert_array_equal(batch, sampler.batch(8, step=3))


def test_learning_rate_warms_up_and_decays():
    from semgest.tokenizer.config import TrainConfig

    cfg = TrainConfig(learning_rate=1.0, warmup_steps=10, max_steps=110, min_lr_ratio=0.1)
    assert learning_rate(0, cfg) == pytest.approx(0.1)
    assert learning_rate(10, cfg) == pytest.approx(1.0)
    assert learning_rate(110, cfg) == pytest.approx(0.1)
    assert learning_rate(10, cfg, time_fraction=1.0) == pytest.approx(0.1)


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


def test_max_minutes_stops_early_with_a_checkpoint(synthetic_spec, tmp_path):
    run = train_tokenizer(synthetic_spec, tmp_path / "run", "tiny", max_steps=100000,
                          max_minutes=0.02, progress=False)
    assert 0 < trainer_step(run) < 100000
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
