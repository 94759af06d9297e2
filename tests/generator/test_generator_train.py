"""Generator training: loss drops, its checkpoint files, the best dev model, the token cache,
evaluation, torchrun (the loop's resume and deadline: tests/training)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fakes import child_env
from fakes.generator import READER_CALLS
from semgest.errors import SemgestError
from semgest.generator import GestureGenerator
from semgest.generator.evaluate import evaluate_generator, level_names
from semgest.generator.train import load_pairs, tokenizer_hash, train_generator

DATA = "fakepairs:unused"


def log(out, key="loss"):
    """The training log's records that carry ``key`` (training loss or dev loss)."""
    records = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
    return [r for r in records if key in r]


@pytest.fixture(scope="module")
def trained(tmp_path_factory, tokenizer_dir):
    out = tmp_path_factory.mktemp("gen")
    train_generator(DATA, tokenizer_dir, out, "tiny", max_steps=60, progress=False)
    return out


def test_training_lowers_the_loss_and_writes_a_loadable_model(trained):
    records = log(trained)
    assert records[-1]["step"] == 60
    assert records[-1]["loss"] < 0.7 * records[0]["loss"]
    gen = GestureGenerator.from_pretrained(trained)
    assert gen.config.codebooks == 2 and gen.config.codebook_size == 16  # from the tokenizer
    assert gen.audio_stats is not None and gen.tokenizer_dir is not None
    tokens = gen.generate(np.zeros((10, 48), np.float32))
    assert tokens.body.shape == (2, 10)


def test_the_model_with_the_lowest_dev_loss_is_kept_beside_the_last(trained):
    dev = log(trained, "dev_loss")
    assert [r["step"] for r in dev] == [10, 20, 30, 40, 50, 60]  # tiny: eval_every 10
    best = min(dev, key=lambda r: r["dev_loss"])
    kept = json.loads((trained / "best_dev" / "config.json").read_text())
    assert kept["step"] == best["step"]
    assert kept["best_dev_loss"] == pytest.approx(best["dev_loss"])
    assert json.loads((trained / "config.json").read_text())["step"] == 60  # the export
    GestureGenerator.from_pretrained(trained / "best_dev")  # loadable on its own


def test_checkpoint_is_safetensors_and_json_only(trained):
    files = sorted(p.name for p in (trained / "checkpoint").iterdir())
    assert files == ["audio_stats.json", "config.json", "model.safetensors",
                     "optimizer.safetensors", "trainer.json"]
    assert json.loads((trained / "checkpoint" / "trainer.json").read_text())["step"] == 60


def test_pairs_are_cached_per_tokenizer(tmp_path, tokenizer_dir):
    before = READER_CALLS["count"]
    first = load_pairs(DATA, tokenizer_dir, tmp_path)
    second = load_pairs(DATA, tokenizer_dir, tmp_path)
    assert READER_CALLS["count"] == before + 1  # the second came from the cache
    assert sorted(first) == sorted(second)
    for name in first:
        np.testing.assert_array_equal(first[name].codes, second[name].codes)
        np.testing.assert_array_equal(first[name].audio, second[name].audio)
    assert len(tokenizer_hash(tokenizer_dir)) == 64
    assert len(list(tmp_path.glob("pairs-*.safetensors"))) == 1


def test_evaluate_reports_accuracy_and_perplexity_per_level(trained):
    result = evaluate_generator(trained, DATA)
    assert result["clips"] == 1  # the held-out clip of the training split
    names = level_names(2)
    assert list(result["accuracy"]) == names == ["body_0", "body_1", "hands_0", "hands_1"]
    assert all(0.0 <= a <= 1.0 for a in result["accuracy"].values())
    assert all(1.0 <= p < 16.0 for p in result["perplexity"].values())  # better than uniform
    json.dumps(result)


def test_training_without_pairs_fails_clearly(tmp_path, tokenizer_dir):
    with pytest.raises(SemgestError):
        train_generator("folder:" + str(tmp_path / "missing"), tokenizer_dir, tmp_path / "o",
                        "tiny", progress=False)


def test_two_process_torchrun_data_parallel(tmp_path, tokenizer_dir):
    import socket

    with socket.socket() as sock:  # a free port for the rendezvous
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    entry = Path(__file__).with_name("ddp_entry.py")
    env = child_env(OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc-per-node", "2",
           "--master-port", str(port), str(entry), str(tokenizer_dir), str(tmp_path)]
    try:
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    except subprocess.TimeoutExpired as slow:  # keep what the ranks said before the hang
        said = slow.stderr.decode() if isinstance(slow.stderr, bytes) else slow.stderr or ""
        pytest.fail(f"torchrun did not finish in 240 s; its stderr ends:\n{said[-3000:]}")
    assert done.returncode == 0, done.stderr[-3000:]
    assert [r["step"] for r in log(tmp_path)] == [2, 4, 6]  # rank 0 logs alone
    gen = GestureGenerator.from_pretrained(tmp_path)
    assert gen.meta["step"] == 6


def test_real_beat2_clip_becomes_an_aligned_pair(beat2_dir, tokenizer_dir, tmp_path):
    """Smoke check of the dataset path: SMPL-X motion retargeted, encoded; wav featurised."""
    pairs = load_pairs(f"beat2:{beat2_dir}", tokenizer_dir, tmp_path, max_clips=1)
    (pair,) = pairs.values()
    rate = 60.0 / 4  # the tiny tokenizer: 60 fps, d = 4
    assert pair.codes.shape[0] == 4 and pair.audio.shape == (pair.codes.shape[1], 48)
    assert pair.codes.shape[1] > 10 * rate  # the clip is longer than ten seconds
    assert np.isfinite(pair.audio).all()
