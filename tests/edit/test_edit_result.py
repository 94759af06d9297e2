"""Editing a result folder: replace, remove, add; only merge + decode rerun."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from semgest.commands.edit import edit_command
from semgest.edit.result import Edit, load_result, parse_clip
from semgest.errors import SemgestError
from semgest.motion.bvh import load_bvh, save_bvh
from semgest.synth.outputs import write_outputs
from semgest.synth.run import synthesize


@pytest.fixture()
def result_dir(models, speech, tmp_path, monkeypatch):
    wav, transcript = speech
    out = tmp_path / "result"
    write_outputs(synthesize(wav, transcript=transcript, models=models), out, video=False,
                  viewer=False, progress=False)
    timeline = json.loads((out / "timeline.json").read_text())
    timeline["models"]["folder"] = str(models.folder)
    (out / "timeline.json").write_text(json.dumps(timeline))
    return out


def gestures(folder) -> list[dict]:
    return json.loads((folder / "timeline.json").read_text())["gestures"]


def test_replace_keeps_the_merge_time_and_changes_the_motion(result_dir):
    before, motion_before = gestures(result_dir)[0], load_bvh(result_dir / "motion.bvh")
    tokens_before = (result_dir / "tokens.json").read_text()
    edit_command(result_dir, [Edit("replace", index=0, gesture="shrug")], video=False,
                 viewer=False, progress=False)
    (after,) = gestures(result_dir)
    assert after["id"] == "shrug" and after["merge_time"] == before["merge_time"]
    assert after["word_index"] == before["word_index"]
    assert (result_dir / "tokens.json").read_text() == tokens_before  # rhythm untouched
    motion_after = load_bvh(result_dir / "motion.bvh")
    assert motion_after.num_frames == motion_before.num_frames
    assert not np.allclose(motion_after.rotations, motion_before.rotations)
    timeline = json.loads((result_dir / "timeline.json").read_text())
    assert timeline["edits"] == ["replace gesture 0 with shrug"]


def test_remove_then_add_at_a_word(result_dir):
    edit_command(result_dir, [Edit("remove", index=0)], video=False, viewer=False,
                 progress=False)
    assert gestures(result_dir) == []
    edit_command(result_dir, [Edit("add", gesture="count_three", word=7)], video=False,
                 viewer=False, progress=False)
    (g,) = gestures(result_dir)
    assert g["id"] == "count_three" and g["trigger_word"] == "three"
    with pytest.raises(SemgestError, match="would overlap 'count_three'"):
        edit_command(result_dir, [Edit("add", gesture="thumbs_up", word=8)], video=False,
                     viewer=False, progress=False)


def test_replace_with_a_clip_cut_from_a_bvh(result_dir, models, tmp_path):
    clip = tmp_path / "wave.bvh"
    save_bvh(models.library.motion("thumbs_up"), clip)
    edit_command(result_dir, [Edit("replace", index=0, clip=f"{clip}:0.2-1.0")], video=False,
                 viewer=False, progress=False)
    (g,) = gestures(result_dir)
    assert g["id"] == "clip:wave.bvh:0.2-1"
    assert g["end"] - g["start"] == pytest.approx(0.8, abs=0.15)
    assert parse_clip("a/b.bvh") == (Path("a/b.bvh"), None, None)


def test_bad_edits_fail_clearly_and_leave_the_folder_alone(result_dir, tmp_path):
    before = (result_dir / "timeline.json").read_text()
    with pytest.raises(SemgestError, match=r"has gestures 0\.\.0"):
        edit_command(result_dir, [Edit("remove", index=3)], video=False, viewer=False)
    with pytest.raises(SemgestError, match="no_such_gesture"):
        edit_command(result_dir, [Edit("replace", index=0, gesture="no_such_gesture")],
                     video=False, viewer=False)
    with pytest.raises(SemgestError, match="clip span"):
        parse_clip("x.bvh:2-1")
    assert (result_dir / "timeline.json").read_text() == before
    with pytest.raises(SemgestError, match="result folder not found"):
        load_result(tmp_path / "nothing")
