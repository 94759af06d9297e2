"""``semgest eval synth`` with an injected synthesis function (procedural motion)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fakes.eval import (
    FakeOptions,
    FakeSynth,
    bag_of_words,
    click_wav,
    naive_adapter_dir,
    stop_motion,
    timed_words,
)
from semgest.errors import SemgestError
from semgest.eval import semantic
from semgest.eval.fgd import FGDConfig, FGDEncoder
from semgest.eval.semantic import SCConfig, SemanticScorer
from semgest.eval.synth_eval import EvalItem, Scorers, cut_segments, evaluate_synth
from semgest.motion.features import FeatureStats, motion_to_features
from semgest.motion.skeletons import default_skeleton

SECONDS = 6.0
SENTENCES = ["I want to show you this.", "It goes up and then it comes down.",
             "Nobody expected that, really."]


@pytest.fixture
def items(tmp_path):
    out = []
    for k in range(3):
        beats = np.sort(np.random.default_rng(k).uniform(0.5, SECONDS - 0.5, 8))
        beats = beats[np.concatenate([[True], np.diff(beats) > 0.35])]
        wav = click_wav(tmp_path / f"item{k}.wav", beats, SECONDS)
        out.append(EvalItem(f"item{k}", wav, timed_words(SENTENCES, SECONDS),
                            stop_motion(beats, SECONDS), beats=beats))
    return out


@pytest.fixture
def scorers(items, monkeypatch):
    monkeypatch.setattr(semantic, "embed_text", bag_of_words)
    stats = FeatureStats.fit([motion_to_features(it.motion)[0] for it in items])
    fgd_enc = FGDEncoder(FGDConfig(width=16, latent_dim=4, layers=1, kernel=3),
                         default_skeleton(), stats)
    sc_enc = SemanticScorer(SCConfig(width=16, layers=1, kernel=3), default_skeleton(), stats)
    return Scorers(fgd_enc, sc_enc)


def test_items_cut_into_sentence_segments(items):
    spans = items[0].sentence_spans()
    assert [s[2] for s in spans] == SENTENCES
    segs = cut_segments(items[0].motion, spans)
    assert len(segs) == 3 and all(m.seconds >= 0.5 for m, _ in segs)


def test_table_two_structure_and_the_ablations_order(items, scorers, tmp_path):
    fake = FakeSynth({it.audio.name: it.beats for it in items}, SECONDS)
    adapter = naive_adapter_dir(tmp_path / "naive")
    result = evaluate_synth(items=items, runs=3, seed=5, out_dir=tmp_path / "report",
                            synthesize=fake, options_factory=FakeOptions, scorers=scorers,
                            naive_adapter=adapter, progress=False)
    table = result["table"]
    assert list(table) == ["ground_truth", "ours", "ours_no_semantic", "ours_naive_indexer"]
    assert table["ground_truth"]["fgd"] is None  # the reference itself: the paper's "-"
    for system in ("ours", "ours_no_semantic", "ours_naive_indexer"):
        row = table[system]
        for metric in ("fgd", "sc", "beat_align", "l1_diversity"):
            assert len(row[metric]["values"]) == 3 and row[metric]["std"] >= 0
        assert row["fgd"]["mean"] >= 0 and -1 <= row["sc"]["mean"] <= 1
    ba = {s: table[s]["beat_align"]["mean"] for s in table}
    # the fake puts "ours" on the beats, the naive indexer 0.2 and no-semantic 0.5 beat off
    assert ba["ours"] > ba["ours_naive_indexer"] > ba["ours_no_semantic"]
    assert abs(ba["ours"] - ba["ground_truth"]) < 0.05
    assert table["ours"]["gestures_per_item"]["mean"] == 2
    assert table["ours_no_semantic"]["gestures_per_item"]["mean"] == 0
    assert len(fake.calls) == 3 * 3 * len(items)
    assert sorted({o.seed for _, o in fake.calls}) == [5, 6, 7]
    assert {o.semantic for _, o in fake.calls} == {True, False}
    adapters = {o.id_scheme: o.retriever_adapter for _, o in fake.calls}
    assert adapters == {"semantic": None, "naive": str(adapter)}
    assert result["omitted"] == {} and result["naive_adapter"] == str(adapter)
    json.dumps(result)

    stats = result["motion_statistics"]
    assert set(stats) == set(table)
    assert stats["ours"]["beat_align"] == pytest.approx(ba["ours"], abs=1e-9)
    assert stats["ours"]["wrist_speed"] > 0
    report = (tmp_path / "report" / "report.md").read_text()
    assert "| Ours (w/o semantic alignment) |" in report and "±" in report
    assert "## Motion statistics: ours" in report and "mean wrist speed" in report
    for png in ("metrics.png", "beats.png"):
        data = (tmp_path / "report" / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    saved = json.loads((tmp_path / "report" / "results.json").read_text())
    assert saved["table"]["ours"]["beat_align"]["mean"] == pytest.approx(ba["ours"])


def test_without_a_naive_adapter_the_naive_row_is_left_out_with_a_note(items, scorers,
                                                                       tmp_path):
    fake = FakeSynth({it.audio.name: it.beats for it in items}, SECONDS)
    result = evaluate_synth(items=items, runs=2, out_dir=tmp_path / "report", synthesize=fake,
                            options_factory=FakeOptions, scorers=scorers, progress=False)
    assert list(result["table"]) == ["ground_truth", "ours", "ours_no_semantic"]
    assert "ours_naive_indexer" not in result["per_run"]
    assert "--naive-adapter" in result["omitted"]["ours_naive_indexer"]
    assert len(fake.calls) == 2 * 2 * len(items)  # never synthesised, not copied from ours
    assert all(o.id_scheme == "semantic" for _, o in fake.calls)
    report = (tmp_path / "report" / "report.md").read_text()
    assert "| Ours (w/ naive indexer) |" not in report
    assert "**Ours (w/ naive indexer): not in the table.**" in report
    saved = json.loads((tmp_path / "report" / "results.json").read_text())
    assert set(saved["omitted"]) == {"ours_naive_indexer"}


def test_an_adapter_of_the_semantic_scheme_is_refused_for_the_naive_row(items, tmp_path):
    adapter = naive_adapter_dir(tmp_path / "semantic", scheme="semantic")
    with pytest.raises(SemgestError, match="'semantic' scheme"):
        evaluate_synth(items=items, runs=1, out_dir=None, synthesize=print,
                       options_factory=FakeOptions, scorers=Scorers(), naive_adapter=adapter)


def test_fgd_ranks_motion_far_from_the_ground_truth_worse(items, scorers):
    class Wild(FakeSynth):
        def __call__(self, audio, **kw):
            out = super().__call__(audio, **kw)
            if not kw["options"].semantic:  # "w/o semantic": a very different pose range
                out.motion = stop_motion(self.beats[audio.name], SECONDS, amplitude=2.5)
            return out

    fake = Wild({it.audio.name: it.beats for it in items}, SECONDS)
    result = evaluate_synth(items=items, runs=2, out_dir=None, synthesize=fake,
                            options_factory=FakeOptions, scorers=scorers, progress=False,
                            systems=("ours", "ours_no_semantic"))
    fgd = {s: result["table"][s]["fgd"]["mean"] for s in ("ours", "ours_no_semantic")}
    assert fgd["ours"] < fgd["ours_no_semantic"]


def test_without_encoders_fgd_and_sc_are_left_empty(items):
    fake = FakeSynth({it.audio.name: it.beats for it in items}, SECONDS)
    result = evaluate_synth(items=items[:2], runs=1, out_dir=None, synthesize=fake,
                            options_factory=FakeOptions, scorers=Scorers(), progress=False)
    assert result["table"]["ours"]["fgd"] is None and result["table"]["ours"]["sc"] is None
    assert result["table"]["ours"]["beat_align"]["mean"] > 0.8


def test_unknown_system_or_no_runs_fail_clearly(items):
    with pytest.raises(SemgestError, match="unknown systems"):
        evaluate_synth(items=items, systems=("theirs",), synthesize=print,
                       options_factory=FakeOptions, scorers=Scorers(), out_dir=None)
    with pytest.raises(SemgestError, match="runs"):
        evaluate_synth(items=items, runs=0, synthesize=print, options_factory=FakeOptions,
                       scorers=Scorers(), out_dir=None)


def test_beat2_clip_is_a_test_item_with_ground_truth(beat2_dir):
    from semgest.eval.synth_eval import load_test_items
    from semgest.motion.skeletons import default_skeleton

    (item,) = load_test_items(f"beat2:{beat2_dir}")
    assert item.motion.skeleton.names == default_skeleton().names
    assert item.words.has_times and len(item.sentence_spans()) >= 2
    assert len(item.audio_beat_times()) > 10


def test_cli_passes_the_naive_adapter_and_says_when_the_row_is_left_out(monkeypatch, capsys,
                                                                        tmp_path):
    from semgest import cli
    from semgest.eval import synth_eval

    seen = []

    def fake_evaluate(data, **kwargs):
        seen.append(kwargs)
        why = {} if kwargs["naive_adapter"] else {"ours_naive_indexer": "no adapter given"}
        return {"omitted": why}

    monkeypatch.setattr(synth_eval, "evaluate_synth", fake_evaluate)
    base = ["eval", "synth", "--data", "corpus:test", "-o", str(tmp_path)]
    assert cli.main([*base, "--naive-adapter", str(tmp_path / "naive")]) == 0
    assert seen[-1]["naive_adapter"] == tmp_path / "naive"
    assert "left out" not in capsys.readouterr().err
    assert cli.main(base) == 0
    assert seen[-1]["naive_adapter"] is None
    assert "naive-indexer row is left out: no adapter given" in capsys.readouterr().err


def test_encoder_description_flags_third_party_training_data(tmp_path):
    from semgest.eval.report import encoder_note
    from semgest.eval.synth_eval import describe_encoder

    for name, data in (("own", "library,synthetic:runs/synthetic-demo"),
                       ("seg", "library,seg:/data/seg")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "config.json").write_text(json.dumps({"data": data, "step": 7}))
    own, seg = describe_encoder(tmp_path / "own"), describe_encoder(tmp_path / "seg")
    assert not own["third_party_data"] and seg["third_party_data"]
    assert not own["packaged"] and own["step"] == 7
    assert "research use only" in encoder_note("SC", seg)
    assert "research" not in encoder_note("FGD", own) and "synthetic-demo" in encoder_note(
        "FGD", own)
    assert describe_encoder(None) is None and "none" in encoder_note("SC", None)
