"""Semantic Score: the contrastive motion encoder against frozen text embeddings.

The frozen text side is replaced here by a bag-of-words hash embedder (same interface as
MiniLM: unit 384-d vectors), so the tests need neither sentence-transformers nor its
start-up time; everything on the motion side is the real code.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from fakes.eval import bag_of_words, stop_motion
from semgest.errors import SemgestError
from semgest.eval import semantic
from semgest.eval.semantic import (
    SemanticScorer,
    info_nce,
    load_sc_data,
    semantic_score,
    split_sc_data,
    train_sc_encoder,
)


@pytest.fixture(scope="module")
def fake_text(request):
    mp = pytest.MonkeyPatch()
    mp.setattr(semantic, "embed_text", bag_of_words)
    yield
    mp.undo()


@pytest.fixture(scope="module")
def trained(fake_text, tmp_path_factory):
    out = tmp_path_factory.mktemp("sc")
    train_sc_encoder("library", out, "tiny", max_clips=40, max_steps=150, progress=False)
    return out


def test_info_nce_is_low_for_matched_rows_and_high_for_shuffled():
    t = torch_unit(8)
    matched = info_nce(t, t, np_log(1 / 0.07))
    shuffled = info_nce(t, t.roll(1, 0), np_log(1 / 0.07))
    assert float(matched) < 0.1 < float(shuffled)


def torch_unit(n):
    import torch

    return torch.nn.functional.normalize(torch.randn(n, 384, generator=torch.Generator()
                                                     .manual_seed(0)), dim=-1)


def np_log(x):
    import torch

    return torch.tensor(float(np.log(x)))


def test_splits_hold_out_whole_gestures_and_one_clip_of_the_others(fake_text):
    clips, texts = load_sc_data("library", semantic.SCConfig(), max_clips=40)
    split = split_sc_data(clips, 0.2, seed=0)
    gestures = {name: {clips[i].gesture for i in idx} for name, idx in split.items()}
    assert gestures["heldout_gestures"] and not gestures["heldout_gestures"] & gestures["train"]
    assert gestures["heldout_clips"] <= gestures["train"]
    train_names = {clips[i].name for i in split["train"]}
    assert not train_names & {clips[i].name for i in split["heldout_clips"]}
    # texts: the gesture's own fields and examples; dev/test corpus sentences held out
    some = texts[clips[0].gesture]
    assert some.description in some.train and not set(some.train) & set(some.heldout)


def test_trained_encoder_ranks_matched_pairs_above_mismatched(trained):
    report = json.loads((trained / "sc_report.json").read_text())
    seen = report["train"]["description"]
    unseen_clips = report["heldout_clips"]["description"]
    assert seen["matched_mean"] > seen["mismatched_mean"] + 0.1
    # clips never trained on (mostly the mirror image or a tempo variant of a trained one)
    assert unseen_clips["matched_mean"] > unseen_clips["mismatched_mean"] + 0.08
    chance_top5 = 5 / report["heldout_clips"]["candidates"]
    assert report["heldout_clips"]["top5"] > 3 * chance_top5


def test_semantic_score_is_a_cosine_and_the_folder_reloads(trained):
    scorer = SemanticScorer.from_pretrained(trained)
    files = sorted(p.name for p in trained.iterdir())
    assert {"config.json", "model.safetensors", "feature_stats.safetensors"} <= set(files)
    long_motion = stop_motion(np.arange(0.5, 4, 0.5), 4.0)  # longer than a window
    score = semantic_score(scorer, long_motion, "wave hello to everyone")
    assert -1.0 <= score <= 1.0
    short = semantic_score(trained, long_motion.slice(0, 10), "wave hello to everyone")
    assert -1.0 <= short <= 1.0
    assert scorer.windows(scorer.features(long_motion)).shape[0] > 1


def test_scores_match_pairs_through_the_public_function(trained):
    from semgest.library import load_library

    scorer = SemanticScorer.from_pretrained(trained)
    library = load_library()
    meta = json.loads((trained / "config.json").read_text())
    train_clip_names = meta["split"]["train"][:6]
    wins, mism = 0, 0
    for k, name in enumerate(train_clip_names):
        gid, _, variant = name.partition("/")
        other = train_clip_names[(k + 3) % len(train_clip_names)].partition("/")[0]
        g, o = library.get(gid), library.get(other)
        if gid == other:
            continue
        stroke = library.stroke(gid, variant)
        motion = library.motion(gid, variant)
        a, b = (round(x * motion.fps) for x in stroke)
        seg = motion.slice(max(0, a - 10), b + 10)
        mine = semantic_score(scorer, seg, semantic.gesture_text_of(g))
        theirs = semantic_score(scorer, seg, semantic.gesture_text_of(o))
        wins += mine > theirs
        mism += 1
    assert wins >= mism - 1


def test_training_without_labelled_clips_fails_clearly(fake_text, tmp_path):
    with pytest.raises(SemgestError):
        train_sc_encoder(f"folder:{tmp_path / 'nothing'}", tmp_path, "tiny", progress=False)


def test_mirror_augmentation_reflects_the_body_exactly():
    from semgest.eval.data import mirror_motion

    m = stop_motion(np.array([0.3, 0.7]), 1.0)
    m.root_translation[:, 0] += 5.0
    twice = mirror_motion(mirror_motion(m))
    np.testing.assert_allclose(twice.positions(), m.positions(), atol=1e-9)
    pos, mir = m.positions(), mirror_motion(m).positions()
    sk = m.skeleton
    left, right = sk.index("LeftWrist"), sk.index("RightWrist")
    np.testing.assert_allclose(mir[:, right] * [-1, 1, 1], pos[:, left], atol=1e-6)
