"""The one training loop: checkpoint format, log, resume, deadline, damaged checkpoints."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
import torch
from safetensors.torch import load_file, save_file
from toy_task import ToyConfig, ToyTask, weights

from semgest.errors import SemgestError
from semgest.training import (
    WindowSampler,
    find_checkpoint,
    learning_rate,
    read_log,
    run_training,
    split_clips,
    truncate_log,
)
from semgest.training import loop as loop_module


def stopped_run(out, crash_at=14, **config):
    """A run stopped at ``crash_at`` (after its step-10 checkpoint and step-12 log line)."""
    with pytest.raises(KeyboardInterrupt):
        run_training(ToyTask(ToyConfig(**config), crash_at=crash_at), out, progress=False)


def steps(records, key="loss"):
    return [r["step"] for r in records if key in r]


def trainer(out):
    return json.loads((out / "checkpoint" / "trainer.json").read_text())


def test_checkpoint_is_safetensors_and_json_and_the_log_has_every_record(tmp_path):
    run_training(ToyTask(), tmp_path, progress=False)
    assert sorted(p.name for p in (tmp_path / "checkpoint").iterdir()) == [
        "config.json", "model.safetensors", "optimizer.safetensors", "trainer.json"]
    assert not [p for p in tmp_path.rglob("*") if p.suffix in (".pt", ".pth", ".bin", ".pkl")]
    state = trainer(tmp_path)
    assert state["format"] == "semgest.train_state.v1" and state["step"] == 30
    assert len(state["optimizer"]["param_groups"]) == 1
    assert "torch_rng_state" in load_file(str(tmp_path / "checkpoint" / "optimizer.safetensors"))
    records = read_log(tmp_path / "train_log.jsonl")
    assert steps(records) == list(range(3, 31, 3))
    assert steps(records, "dev_loss") == [15, 30]
    assert records[-2]["loss"] < records[0]["loss"]  # it learns
    assert isinstance(records[0]["max_error"], float) and records[0]["lr"] > 0


def test_a_stopped_run_resumes_to_exactly_the_uninterrupted_result(tmp_path):
    run_training(ToyTask(), tmp_path / "full", progress=False)
    stopped_run(tmp_path / "resumed")
    assert trainer(tmp_path / "resumed")["step"] == 10
    assert steps(read_log(tmp_path / "resumed" / "train_log.jsonl"))[-1] == 12
    run_training(ToyTask(), tmp_path / "resumed", resume=True, progress=False)
    full, resumed = weights(tmp_path / "full"), weights(tmp_path / "resumed")
    assert all(torch.equal(full[k], resumed[k]) for k in full)  # optimizer and RNG restored

    def losses(name):
        return [(r["step"], r.get("loss"), r.get("dev_loss"))
                for r in read_log(tmp_path / name / "train_log.jsonl")]
    assert losses("resumed") == losses("full")  # no step twice, none missing


def test_a_new_run_in_a_used_folder_starts_a_fresh_log(tmp_path):
    run_training(ToyTask(ToyConfig(max_steps=9)), tmp_path, progress=False)
    run_training(ToyTask(ToyConfig(max_steps=6)), tmp_path, progress=False)
    assert steps(read_log(tmp_path / "train_log.jsonl")) == [3, 6]


def test_max_minutes_stops_early_with_a_checkpoint(tmp_path):
    config = ToyConfig(max_steps=10**7, checkpoint_every=10**6)
    run_training(ToyTask(config), tmp_path, max_minutes=0.005, progress=False)
    assert 0 < trainer(tmp_path)["step"] < 10**7


def test_the_first_checkpoint_comes_by_time_before_the_step_count(tmp_path, monkeypatch):
    monkeypatch.setattr(loop_module, "FIRST_CHECKPOINT_MINUTES", 1e-9)
    stopped_run(tmp_path, crash_at=5, checkpoint_every=1000)
    assert trainer(tmp_path)["step"] == 1  # then every checkpoint_minutes (5) or 1000 steps


def _damage_trainer(ckpt, text):
    (ckpt / "trainer.json").write_text(text)


def _set_moment(ckpt, value):
    path = ckpt / "optimizer.safetensors"
    tensors = load_file(str(path))
    key = next(k for k in tensors if k.endswith("exp_avg"))
    tensors[key] = value(tensors[key])
    save_file(tensors, str(path))


DAMAGE = {
    "trainer not JSON": lambda c: _damage_trainer(c, '{"step": 1'),
    "trainer not UTF-8": lambda c: (c / "trainer.json").write_bytes(b"\xff\xfe{"),
    "trainer wrong types": lambda c: _damage_trainer(c, '{"step": "ten", "optimizer": 1}'),
    "trainer another format": lambda c: _damage_trainer(
        c, json.dumps({**json.loads((c / "trainer.json").read_text()), "format": "x"})),
    "optimizer truncated": lambda c: (c / "optimizer.safetensors").write_bytes(
        (c / "optimizer.safetensors").read_bytes()[:100]),
    "optimizer missing": lambda c: (c / "optimizer.safetensors").unlink(),
    "moment of another shape": lambda c: _set_moment(c, lambda t: torch.zeros(3)),
    "moment with NaN": lambda c: _set_moment(c, lambda t: torch.full_like(t, float("nan"))),
    "RNG state missing": lambda c: save_file(
        {k: v for k, v in load_file(str(c / "optimizer.safetensors")).items()
         if k != "torch_rng_state"}, str(c / "optimizer.safetensors")),
    "param groups of another model": lambda c: _damage_trainer(c, json.dumps(
        {**json.loads((c / "trainer.json").read_text()),
         "optimizer": {"param_groups": [{"params": [0]}]}})),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_checkpoint_on_resume_is_a_clear_error(tmp_path, damage):
    stopped_run(tmp_path)
    DAMAGE[damage](tmp_path / "checkpoint")
    with pytest.raises(SemgestError) as err:
        run_training(ToyTask(), tmp_path, resume=True, progress=False)
    assert "checkpoint" in str(err.value) and "--resume" in str(err.value)


def test_a_checkpoint_of_the_earlier_layout_resumes(tmp_path):
    stopped_run(tmp_path)
    path = tmp_path / "checkpoint" / "trainer.json"
    old = {k: v for k, v in json.loads(path.read_text()).items() if k not in ("format", "extra")}
    path.write_text(json.dumps(old))
    run_training(ToyTask(), tmp_path, resume=True, progress=False)
    assert trainer(tmp_path)["step"] == 30


def test_a_kill_between_the_renames_leaves_the_previous_checkpoint(tmp_path):
    stopped_run(tmp_path)
    (tmp_path / "checkpoint").rename(tmp_path / "checkpoint.old")
    (tmp_path / "checkpoint.new").mkdir()  # half written: no trainer.json, never used
    assert find_checkpoint(tmp_path) == tmp_path / "checkpoint.old"
    run_training(ToyTask(), tmp_path, resume=True, progress=False)
    assert trainer(tmp_path)["step"] == 30
    assert not (tmp_path / "checkpoint.old").exists()
    assert not (tmp_path / "checkpoint.new").exists()


def test_truncating_the_log_drops_later_steps_and_a_cut_line(tmp_path):
    log = tmp_path / "train_log.jsonl"
    log.write_text('{"step": 2, "loss": 1}\n{"step": 4, "loss": 1}\n{"step": 4, "dev_loss": 2}\n'
                   '{"step": 6, "loss": 1}\n{"step": 8, "lo')
    truncate_log(log, 4)
    assert [(r["step"], "loss" in r) for r in read_log(log)] == [(2, True), (4, True),
                                                                 (4, False)]


def test_learning_rate_warms_up_and_decays_by_steps_or_by_time():
    cfg = replace(ToyConfig(), learning_rate=1.0, warmup_steps=10, max_steps=110,
                  min_lr_ratio=0.1)
    assert learning_rate(0, cfg) == pytest.approx(0.1)
    assert learning_rate(10, cfg) == pytest.approx(1.0)
    assert learning_rate(110, cfg) == pytest.approx(0.1)
    assert learning_rate(10, cfg, time_fraction=1.0) == pytest.approx(0.1)


def test_split_and_sampler_are_deterministic():
    import numpy as np

    names = [f"c{i}" for i in range(100)]
    s1, s2 = split_clips(names, 44, 0), split_clips(names, 44, 0)
    assert s1 == s2 and len(s1["dev"]) == 44 and len(s1["train"]) == 56
    assert split_clips(names, 44, 1) != s1
    clips = [np.random.default_rng(i).normal(size=(n, 3)) for i, n in enumerate((5, 50, 80))]
    sampler = WindowSampler(clips, 30, seed=0)
    batch = sampler.batch(8, step=3)
    assert batch.shape == (8, 30, 3)
    np.testing.assert_array_equal(batch, sampler.batch(8, step=3))
    assert not np.array_equal(batch, sampler.batch(8, step=4))
