"""Training killed with SIGKILL at random points and resumed: a tokenizer and a generator.
The 10 x 10 version with its figures is ``benchmarks/kill_resume.py``."""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fakes import child_env
from semgest.generator import GestureGenerator
from semgest.tokenizer import GestureTokenizer
from semgest.training import find_checkpoint, read_log

ENTRY = Path(__file__).with_name("kill_entry.py")
MAX_STEPS = 60  # tiny presets: a checkpoint every 10 steps, a log line every 2


def start(kind: str, data: str, out: Path) -> subprocess.Popen:
    env = child_env(OMP_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, str(ENTRY), kind, data, str(out), str(MAX_STEPS)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def saved_step(out: Path) -> int:
    ckpt = find_checkpoint(out)
    return json.loads((ckpt / "trainer.json").read_text())["step"] if ckpt else 0


def kill_after_progress(proc: subprocess.Popen, out: Path, rng: random.Random) -> None:
    """SIGKILL at a random moment after the run has passed its starting checkpoint."""
    before, deadline = saved_step(out), time.monotonic() + 120
    while saved_step(out) <= before:
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        assert time.monotonic() < deadline, "no new checkpoint"
        time.sleep(0.05)
    time.sleep(rng.uniform(0.0, 0.4))
    proc.send_signal(signal.SIGKILL)
    proc.wait()


@pytest.mark.parametrize("kind", ["tokenizer", "generator"])
def test_killed_runs_resume_from_their_last_checkpoint(kind, synthetic_spec, tokenizer_dir,
                                                       tmp_path):
    data, out, rng = synthetic_spec if kind == "tokenizer" else str(tokenizer_dir), tmp_path, \
        random.Random(kind)
    saved = []
    for _ in range(2):
        proc = start(kind, data, out)
        kill_after_progress(proc, out, rng)
        saved.append(saved_step(out))
        assert saved[-1] % 10 == 0 and saved[-1] > (saved[-2] if len(saved) > 1 else 0)
    done = start(kind, data, out)
    assert done.wait(timeout=300) == 0, done.stderr.read().decode()[-2000:]
    assert saved_step(out) == MAX_STEPS
    log_steps = [r["step"] for r in read_log(out / "train_log.jsonl") if "loss" in r]
    assert log_steps == list(range(2, MAX_STEPS + 1, 2))  # unique, increasing, none lost
    (GestureTokenizer if kind == "tokenizer" else GestureGenerator).from_pretrained(out)
