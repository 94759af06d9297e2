"""Kill -9 and resume: a tiny tokenizer and a tiny generator training, each killed with
SIGKILL at random moments ``--kills`` times (10 by default) and resumed, then run to the
end. Checks after every kill that the checkpoint loads and never went back; at the end
the final step count, that the model loads, and that the log's steps are unique and
increasing. Prints one line per kill and a JSON summary.

    PYTHONPATH=src python benchmarks/kill_resume.py [--kills 10] [--steps 200]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the shared test fakes: fakes.*
ENTRY = REPO / "tests" / "training" / "kill_entry.py"

from semgest.generator import GestureGenerator  # noqa: E402
from semgest.motion import save_bvh  # noqa: E402
from semgest.motion.features import FeatureStats, motion_to_features  # noqa: E402
from semgest.tokenizer import GestureTokenizer, get_preset  # noqa: E402
from semgest.training import find_checkpoint, read_log  # noqa: E402


def make_data(folder: Path) -> tuple[str, Path]:
    """Eight synthetic BVH clips and an untrained tiny tokenizer (as the tests use)."""
    from fakes.tokenizer import synthetic_motion

    for k in range(8):
        save_bvh(synthetic_motion(100 + 13 * k, seed=k), folder / "bvh" / f"clip{k}.bvh")
    torch.manual_seed(0)
    motion = synthetic_motion(120)
    tok = GestureTokenizer(get_preset("tiny").model, motion.skeleton,
                           FeatureStats.fit([motion_to_features(motion)[0]]))
    tok.encode(motion)
    return f"folder:{folder / 'bvh'}", tok.save_pretrained(folder / "tokenizer")


def saved_step(out: Path) -> int:
    ckpt = find_checkpoint(out)
    return json.loads((ckpt / "trainer.json").read_text())["step"] if ckpt else 0


def start(kind: str, data: str, out: Path, steps: int) -> subprocess.Popen:
    paths = os.pathsep.join([str(REPO / "src"), str(REPO / "tests")])  # semgest, fakes.*
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": paths}
    return subprocess.Popen([sys.executable, str(ENTRY), kind, data, str(out), str(steps)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def check_loads(kind: str, folder: Path) -> None:
    (GestureTokenizer if kind == "tokenizer" else GestureGenerator).from_pretrained(folder)


def training_past(out: Path, step: int, since: float) -> bool:
    """Whether this run (the log written since ``since``) has logged a step after ``step``."""
    log = out / "train_log.jsonl"
    return (log.is_file() and log.stat().st_mtime > since
            and any(r.get("step", 0) > step for r in read_log(log)))


def kill_while_training(proc: subprocess.Popen, out: Path, checkpoint_step: int,
                        rng: random.Random) -> float:
    """SIGKILL at a random moment (0-1.5 s) after the run trains past its checkpoint,
    so that kills land anywhere in the loop, checkpoint writes included."""
    since = time.time()
    while not training_past(out, checkpoint_step, since) and proc.poll() is None:
        time.sleep(0.02)
    delay = rng.uniform(0.0, 1.5)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return delay


def run(kind: str, data: str, out: Path, kills: int, steps: int, rng: random.Random) -> dict:
    rows, previous = [], 0
    for k in range(kills):
        time.sleep(0.05)  # the log's mtime must move past this moment
        proc = start(kind, data, out, steps)
        delay = kill_while_training(proc, out, previous, rng)
        step = saved_step(out)
        ckpt = find_checkpoint(out)
        if ckpt is not None:
            check_loads(kind, ckpt)
        assert step >= previous, f"the checkpoint went back from {previous} to {step}"
        rows.append({"kill": k + 1, "after_s": round(delay, 2), "checkpoint_step": step})
        print(f"{kind} kill {k + 1}: {delay:.2f} s into training, checkpoint at step {step}")
        previous = step
    began = time.monotonic()
    assert start(kind, data, out, steps).wait() == 0, "the final resumed run failed"
    log_steps = [r["step"] for r in read_log(out / "train_log.jsonl") if "loss" in r]
    check_loads(kind, out)
    return {"kills": kills, "final_step": saved_step(out), "max_steps": steps,
            "checkpoint_steps": [r["checkpoint_step"] for r in rows],
            "final_run_s": round(time.monotonic() - began, 1),
            "log_steps_unique_and_increasing": log_steps == sorted(set(log_steps)),
            "log_steps_complete": log_steps == list(range(2, steps + 1, 2))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=10)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        spec, tokenizer = make_data(Path(tmp))
        summary = {kind: run(kind, data, Path(tmp) / kind, args.kills, args.steps, rng)
                   for kind, data in (("tokenizer", spec), ("generator", str(tokenizer)))}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
