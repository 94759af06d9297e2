"""Evaluation metrics, the dev split, the side-by-side render, and a real SeG clip."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fakes.tokenizer import synthetic_motion
from semgest.errors import SemgestError
from semgest.tokenizer import GestureTokenizer
from semgest.tokenizer.evaluate import (
    Metrics,
    evaluate_tokenizer,
    mean_jerk,
    on_skeleton,
    perplexity,
    render_comparison,
    wrist_frame_fingers,
)
from semgest.tokenizer.train import train_tokenizer


@pytest.fixture(scope="module")
def trained(synthetic_spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("trained")
    return train_tokenizer(synthetic_spec, out, "tiny", max_steps=6, progress=False)


def test_evaluate_reports_every_metric_on_the_dev_split(trained, synthetic_spec):
    m = evaluate_tokenizer(trained, synthetic_spec, "dev")
    assert m["clips"] == 2 and m["split"] == "dev"  # tiny holds out two of eight clips
    for key in ("mpjpe_body_cm", "mpjpe_hands_cm", "angle_error_deg", "jitter_ratio"):
        assert np.isfinite(m[key]) and m[key] >= 0
    tok = GestureTokenizer.from_pretrained(trained)
    for part in ("body", "hands"):
        assert len(m["perplexity"][part]) == len(m["dead_codes"][part]) == tok.config.codebooks
        assert all(0 <= d <= 1 for d in m["dead_codes"][part])
        assert len(m["dead_codes_training"][part]) == tok.config.codebooks
    everything = evaluate_tokenizer(trained, synthetic_spec, "all")
    assert everything["clips"] == 8


def test_unknown_split_and_foreign_data_are_errors(trained, synthetic_spec, tmp_path):
    with pytest.raises(SemgestError, match="split must be"):
        evaluate_tokenizer(trained, synthetic_spec, "test")
    from semgest.motion import save_bvh

    save_bvh(synthetic_motion(30), tmp_path / "other.bvh")
    with pytest.raises(SemgestError, match="no clip of the split"):
        evaluate_tokenizer(trained, f"folder:{tmp_path}", "dev")


def test_metric_helpers():
    assert perplexity(np.array([5, 5, 0, 0])) == pytest.approx(2.0)
    assert perplexity(np.array([7, 0])) == pytest.approx(1.0)
    line = np.arange(20, dtype=float)[:, None, None] * np.ones((1, 2, 3))
    assert mean_jerk(line, 60.0)[0] == pytest.approx(0.0)  # constant velocity: no jerk
    motion = synthetic_motion(5)
    rel = wrist_frame_fingers(motion)
    assert rel.shape == (5, 30, 3)
    moved = motion.copy()
    moved.root_translation += 50.0
    np.testing.assert_allclose(wrist_frame_fingers(moved), rel, atol=1e-9)


def test_render_comparison_writes_a_contact_sheet(trained, tmp_path):
    png = render_comparison(trained, synthetic_motion(40), tmp_path / "sheet.png", frames=2)
    assert png.is_file() and png.stat().st_size > 1000


def test_a_real_seg_clip_round_trips_through_an_untrained_tokenizer(seg_dir, trained):
    from semgest.data import open_dataset

    dataset = open_dataset(f"seg:{seg_dir}")
    clip = dataset.load(dataset.sources[0])
    tok = GestureTokenizer.from_pretrained(trained)
    out = tok.reconstruct(clip.motion)
    assert out.num_frames == clip.motion.num_frames
    assert out.skeleton.names == clip.motion.skeleton.names


def test_bone_lengths_of_the_clip_are_not_counted_as_reconstruction_error():
    gt = synthetic_motion(12)
    bones = replace(gt.skeleton, offsets=gt.skeleton.offsets * 1.2)
    rec = on_skeleton(gt, bones)  # perfect rotations, the tokenizer's longer bones
    assert np.allclose(on_skeleton(rec, gt.skeleton).positions(), gt.positions())
    metrics = Metrics(1, 4)
    metrics.add_positions(gt, on_skeleton(rec, gt.skeleton), "")
    metrics.add_positions(gt, rec, "_own_bones")
    assert metrics.mean("body") == pytest.approx(0.0, abs=1e-9)
    assert metrics.mean("body_own_bones") > 1.0  # the bones alone move the joints by cm
