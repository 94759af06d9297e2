"""Many inputs in one ``semgest synth``: transcripts found by name, one folder per input,
a failed input reported and skipped, the models loaded once per worker."""

from __future__ import annotations

import json
import shutil

import pytest

from semgest import batch
from semgest.cli import main
from semgest.errors import SemgestError


@pytest.fixture()
def talks(speech, tmp_path):
    wav, transcript = speech
    folder = tmp_path / "talks"
    folder.mkdir()
    for name in ("a", "b"):
        shutil.copyfile(wav, folder / f"{name}.wav")
    shutil.copyfile(transcript, folder / "a.json")  # b has none
    (folder / "broken.wav").write_bytes(b"RIFF not really audio")
    return folder


def test_items_find_transcripts_beside_the_audio(talks, tmp_path):
    items = batch.find_items([talks], tmp_path / "out")
    assert [i.audio.name for i in items] == ["a.wav", "b.wav", "broken.wav"]
    assert items[0].transcript == talks / "a.json" and items[1].transcript is None
    assert items[1].output == tmp_path / "out" / "b"


def test_two_inputs_with_one_name_clash(talks, tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    shutil.copyfile(talks / "a.wav", other / "a.wav")
    with pytest.raises(SemgestError, match="two inputs would write"):
        batch.find_items([talks / "a.wav", other / "a.wav"], tmp_path / "out")


def test_a_missing_input_fails_before_anything_runs(tmp_path):
    with pytest.raises(SemgestError, match="does not exist"):
        batch.find_items([tmp_path / "nope.wav"], tmp_path / "out")


def test_synth_many_writes_each_and_reports_the_failed_one(talks, tmp_path, model_dir, capsys,
                                                           monkeypatch):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "out"
    status = main(["synth", str(talks), "-o", str(out), "--model", str(model_dir),
                   "--no-semantic", "--no-video", "--no-viewer", "--json"])
    assert status == 1  # one input failed
    results = json.loads(capsys.readouterr().out)["results"]
    errors = {r["audio"].rsplit("/", 1)[1]: r["error"] for r in results}
    assert errors["a.wav"] is None and errors["b.wav"] is None
    assert "broken.wav" in errors["broken.wav"] and "audio" in errors["broken.wav"]
    for name in ("a", "b"):
        assert {"motion.bvh", "motion.glb", "timeline.json"} <= {
            p.name for p in (out / name).iterdir()}
    assert json.loads((out / "a" / "timeline.json").read_text())["words"]
    assert not json.loads((out / "b" / "timeline.json").read_text())["words"]
    assert not (out / "broken").exists()


def test_several_inputs_refuse_one_transcript(talks, capsys):
    assert main(["synth", str(talks / "a.wav"), str(talks / "b.wav"), "--text", "hi"]) == 2
    assert "beside its audio" in capsys.readouterr().err


def test_worker_processes_give_the_same_results(talks, tmp_path, model_dir, monkeypatch):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path / "cache"))
    (talks / "broken.wav").unlink()
    items = batch.find_items([talks], tmp_path / "two")
    options = batch_options()
    two = batch.synth_many(items, model_dir=model_dir, options=options, video=False,
                           viewer=False, jobs=2, progress=False)
    assert [o.error for o in two] == [None, None]
    one = batch.synth_many(batch.find_items([talks], tmp_path / "one"), model_dir=model_dir,
                           options=options, video=False, viewer=False, progress=False)
    assert [o.error for o in one] == [None, None]
    for name in ("a", "b"):
        assert (tmp_path / "two" / name / "motion.bvh").read_text() == (
            tmp_path / "one" / name / "motion.bvh").read_text()


def batch_options():
    from semgest.synth.options import SynthOptions

    return SynthOptions(semantic=False)
