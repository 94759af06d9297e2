"""The FGD and SC encoders shipped in ``semgest/eval/data``: own data only, and the default
of ``semgest eval synth``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semgest.audio.transcript import Words
from semgest.eval import synth_eval
from semgest.eval.data import iter_clips
from semgest.eval.fgd import FGDEncoder, fgd
from semgest.eval.semantic import SemanticScorer
from semgest.eval.synth_eval import THIRD_PARTY_READERS, packaged_encoder

OWN_READERS = {"library", "synthetic"}
MAX_FOLDER_BYTES = 8 * 2**20


@pytest.mark.parametrize("kind", ["fgd", "sc"])
def test_packaged_encoders_are_trained_on_our_own_data_only(kind):
    folder = packaged_encoder(kind)
    assert folder is not None, f"no packaged {kind} encoder"
    meta = json.loads((folder / "config.json").read_text())
    readers = {part.partition(":")[0] for part in meta["data"].split(",")}
    assert readers <= OWN_READERS and not readers & set(THIRD_PARTY_READERS)
    names = [n for part in meta["split"].values() if isinstance(part, list) for n in part]
    assert names and all(n.partition("/")[0] not in THIRD_PARTY_READERS for n in names)
    files = {p.name for p in folder.iterdir()}
    assert {"config.json", "model.safetensors", "feature_stats.safetensors"} <= files
    assert not any(name.startswith("features_cache") for name in files)  # no training data
    assert sum(p.stat().st_size for p in folder.iterdir()) < MAX_FOLDER_BYTES


def test_packaged_sc_encoder_separated_matched_from_mismatched_pairs():
    report = SemanticScorer.from_pretrained(packaged_encoder("sc")).meta["report"]
    held = report["heldout_clips"]["description"]
    assert held["matched_mean"] - held["mismatched_mean"] > 0.15
    assert report["heldout_clips"]["top1"] > 0.5


def test_packaged_fgd_encoder_scores_library_motion():
    encoder = FGDEncoder.from_pretrained(packaged_encoder("fgd"))
    clips = [c.motion for c in iter_clips("library", max_clips=12)]
    same = fgd(encoder, clips[:6], clips[:6])
    other = fgd(encoder, clips[:6], clips[6:])
    assert same == pytest.approx(0.0, abs=1e-6) and other > same
    assert np.isfinite(other)


def test_eval_synth_scores_with_the_packaged_encoders_unless_told_otherwise(monkeypatch,
                                                                            tmp_path):
    seen = []

    def fake_load(fgd_encoder, sc_encoder, reference=None):
        seen.append((fgd_encoder, sc_encoder))
        raise RuntimeError("stop here")

    monkeypatch.setattr(synth_eval, "load_scorers", fake_load)
    items = [synth_eval.EvalItem("x", tmp_path / "x.wav", Words())]
    for given, expected in ((None, packaged_encoder("fgd")), (tmp_path, tmp_path)):
        with pytest.raises(RuntimeError, match="stop here"):
            synth_eval.evaluate_synth(items=items, systems=(), fgd_encoder=given,
                                      out_dir=None, progress=False)
        assert seen[-1] == (expected, packaged_encoder("sc"))
