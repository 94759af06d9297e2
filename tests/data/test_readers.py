"""Dataset readers on their published layouts (tiny fixtures) and on the real shared data."""

from __future__ import annotations

import logging

import numpy as np
import openpyxl
import pytest

from fakes.data import WORDS
from semgest.data import open_dataset, read_seg_inventory
from semgest.errors import SemgestError
from semgest.motion.skeletons import DEFAULT_JOINTS


def _triples(words):
    return [(w.word, w.start, w.end) for w in words]


def _by_name(dataset):
    return {clip.name: clip for clip in dataset}


# -- BEAT ----------------------------------------------------------------------------------
def test_beat_reads_speaker_folders_with_audio_and_textgrid_words(beat_dir):
    ds = open_dataset(f"beat:{beat_dir}")
    assert len(ds) == 4
    clips = _by_name(ds)
    clip = clips["1_wayne_0_1_1"]
    assert clip.audio.name == "1_wayne_0_1_1.wav"
    # the words come from the TextGrid, not the facial json
    assert _triples(clip.words) == [(w, s, e) for s, e, w in WORDS]
    assert clip.meta["facial"].endswith("1_wayne_0_1_1.json")
    assert clip.meta | {"speaker": "wayne", "speaker_id": 1, "language": "English"} == clip.meta
    assert clip.meta["recording"] == "speech" and clip.meta["emotion"] == "neutral"
    assert clips["1_wayne_0_66_66"].meta["emotion"] == "happiness"
    assert clips["1_wayne_1_3_3"].meta["recording"] == "conversation"
    assert clips["2_scott_0_2_2"].meta["speaker"] == "scott"
    assert clip.motion.fps == 120.0 and len(clip.motion.skeleton) == 75


def test_beat_retargets_to_the_default_skeleton(beat_dir):
    clip = next(iter(open_dataset(f"beat:{beat_dir}", retarget_to_default=True)))
    assert tuple(clip.motion.skeleton.names) == DEFAULT_JOINTS
    assert clip.meta["source_skeleton"] == "beat"
    assert clip.motion.fps == 120.0


# -- ZEGGS ---------------------------------------------------------------------------------
def test_zeggs_style_from_name_and_mirrored_takes_share_audio(zeggs_dir):
    clips = _by_name(open_dataset(f"zeggs:{zeggs_dir}"))
    assert sorted(clips) == ["001_Neutral_0_mirror_x_1_0", "001_Neutral_0_x_1_0", "006_Sad_0_x_1_0"]
    sad = clips["006_Sad_0_x_1_0"]
    assert sad.meta["style"] == "Sad" and sad.meta["index"] == 6 and not sad.meta["mirror"]
    mirror = clips["001_Neutral_0_mirror_x_1_0"]
    assert mirror.meta["mirror"] and mirror.meta["style"] == "Neutral"
    assert mirror.audio.name == "001_Neutral_0_x_1_0.wav"
    assert sad.words is None  # ZEGGS has no transcripts


def test_zeggs_retargets_to_the_default_skeleton(zeggs_dir):
    clips = list(open_dataset(f"zeggs:{zeggs_dir}", retarget_to_default=True))
    assert all(c.meta["source_skeleton"] == "zeggs" for c in clips)
    assert all(tuple(c.motion.skeleton.names) == DEFAULT_JOINTS for c in clips)


# -- BEAT2 ---------------------------------------------------------------------------------
def test_beat2_published_folders_and_split(beat2_layout_dir, caplog):
    with caplog.at_level(logging.INFO, logger="semgest.data"):
        ds = open_dataset(f"beat2:{beat2_layout_dir}")
    assert [s.motion.stem for s in ds.sources] == ["2_scott_0_1_1", "2_scott_0_2_2"]
    assert "not named like clips" in caplog.text  # weights/stats.npz is reported, not loaded
    clip = next(iter(ds))
    assert clip.audio.parent.name == "wave16k" and len(clip.words) == 3
    assert clip.meta["split"] == "test" and clip.meta["speaker"] == "scott"
    assert len(clip.motion.skeleton) == 55 and clip.motion.fps == 30.0


def test_beat2_real_clip(beat2_dir, caplog):
    with caplog.at_level(logging.INFO, logger="semgest.data"):
        ds = open_dataset(f"beat2:{beat2_dir}", retarget_to_default=True)
    assert len(ds) == 1  # the other two clips have audio and words but no motion
    assert "2 audio files have no motion" in caplog.text
    clip = next(iter(ds))
    assert clip.audio.name == "2_scott_0_1_1.wav" and len(clip.words) > 150
    assert clip.meta["source_skeleton"] == "smplx"
    assert tuple(clip.motion.skeleton.names) == DEFAULT_JOINTS
    assert 80.0 < np.median(clip.motion.root_translation[:, 1]) < 110.0  # cm


# -- SeG -----------------------------------------------------------------------------------
def test_seg_matches_every_clip_to_its_gesture(seg_dir):
    ds = open_dataset(f"seg:{seg_dir}")
    assert len(ds) == 441
    metas = [s.meta for s in ds.sources]
    assert all(m["matched"] for m in metas)
    assert all(len(m["index"]) == 4 and set(m["index"]) <= set("0123") for m in metas)
    akimbo = next(m for m in metas if m["name"] == "ARMS_AKIMBO-1")
    assert akimbo["label"] == "ARMS AKIMBO" and akimbo["take"] == 1  # " [1]" tag removed
    assert akimbo["copyright_source"] == "[1]" and akimbo["description"].startswith("The hands")
    assert akimbo["contextual_meaning"] and akimbo["example"]
    smoke = next(m for m in metas if m["name"] == "FOREFINGER_AND_MIDDLE_FINGERSMOKE-1")
    assert smoke["label"] == "FOREFINGER-AND-MIDDLE-FINGER'SMOKE'"
    untaken = next(m for m in metas if m["name"] == "FOREFINGER_RAISE")
    assert untaken["take"] is None and untaken["label"] == "FOREFINGER RAISE"


def test_seg_clip_loads_on_the_seg_skeleton(seg_dir):
    ds = open_dataset(f"seg:{seg_dir}")
    clip = ds.load(ds.sources[0])
    assert tuple(clip.motion.skeleton.names) == DEFAULT_JOINTS
    assert clip.motion.fps == 60.0 and clip.audio is None and clip.words is None


def test_seg_inventory_has_208_gestures(seg_dir):
    inventory = read_seg_inventory(seg_dir / "SeG_list.xlsx")
    assert len(inventory) == 208
    assert not any("[" in entry["label"] for entry in inventory.values())


def test_seg_inventory_with_a_wrong_header_names_row_3(tmp_path):
    book = openpyxl.Workbook()
    sheet = book.active
    sheet.append(["intro"])
    sheet.append(["sources"])
    sheet.append(["Index", "Label"])
    book.save(tmp_path / "list.xlsx")
    expected = r"list\.xlsx:row 3: the header lacks the column\(s\) 'semantics-aware index'"
    with pytest.raises(SemgestError, match=expected):
        read_seg_inventory(tmp_path / "list.xlsx")


# -- Bandai, any folder --------------------------------------------------------------------
def test_bandai_content_and_style_from_names(bandai_dir):
    ds = open_dataset(f"bandai:{bandai_dir}")
    assert len(ds) == 22
    meta = next(s.meta for s in ds.sources if s.motion.stem.startswith("dataset-2_raise-up-both"))
    assert meta["content"] == "raise-up-both-hands" and meta["style"] == "normal"
    assert meta["subset"] == 2 and meta["take"] == 1
    clip = next(iter(open_dataset(f"bandai:{bandai_dir}", retarget_to_default=True)))
    assert clip.meta["source_skeleton"] == "bandai"
    assert len(clip.motion.skeleton.finger_joints) == 30  # neutral hands added


def test_folder_pairs_motion_audio_and_words_by_stem(beat2_dir, bandai_dir):
    clips = list(open_dataset(f"folder:{beat2_dir}"))
    assert [c.name for c in clips] == ["2_scott_0_1_1"]
    assert clips[0].audio is not None and clips[0].words
    assert len(open_dataset(f"folder:{bandai_dir}")) == 22


def test_folder_prefers_textgrid_and_reads_json_words(tmp_path, bandai_dir):
    src = sorted(bandai_dir.glob("*.bvh"))[0]
    (tmp_path / "a.bvh").write_bytes(src.read_bytes())
    (tmp_path / "a.json").write_text('[{"word": "hi", "start": 0.0, "end": 0.5}]')
    clip = next(iter(open_dataset(f"folder:{tmp_path}")))
    assert _triples(clip.words) == [("hi", 0.0, 0.5)] and clip.audio is None


# -- errors and progress -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("nonsense:{tmp}", "unknown dataset reader 'nonsense'; known readers: seg, beat"),
        ("seg", "not READER:FOLDER"),
        ("seg:{tmp}/missing", "missing: dataset folder not found"),
        ("bandai:{tmp}", r"no \.bvh motion files for the 'bandai' reader"),
        ("beat2:{tmp}", r"no \.npz motion files"),
        ("folder:{tmp}/file.txt", "is not a folder"),
    ],
)
def test_open_dataset_errors(tmp_path, spec, message):
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(SemgestError, match=message):
        open_dataset(spec.format(tmp=tmp_path))


def test_progress_bar_can_be_forced(beat_dir, capsys):
    clips = list(open_dataset(f"beat:{beat_dir}", progress=True))
    assert len(clips) == 4
    assert "loading beat" in capsys.readouterr().err


def test_specs_joined_by_plus_read_as_one_dataset(beat_dir, zeggs_dir):
    beat, zeggs = open_dataset(f"beat:{beat_dir}"), open_dataset(f"zeggs:{zeggs_dir}")
    both = open_dataset(f"beat:{beat_dir}+zeggs:{zeggs_dir}")
    assert len(both) == len(beat) + len(zeggs) and both.reader == "beat+zeggs"
    assert [s.motion for s in both.sources] == [s.motion for s in beat.sources + zeggs.sources]
    with pytest.raises(SemgestError, match="not READER:FOLDER"):
        open_dataset(f"beat:{beat_dir}+nothing")
