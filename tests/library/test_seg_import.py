"""SeG import: labels cleaned, clips matched by file name, unmatched reported, nothing copied."""

from __future__ import annotations

import re
from pathlib import Path

import openpyxl
import pytest

from semgest.errors import SemgestError
from semgest.library.inventory import inventory_file, parse_inventory, read_document
from semgest.library.seg_import import clean_text, gesture_slug, import_seg, read_seg

NO_CLIPS = {"ARMS FOLD", "BELLY PAT", "EARS BLOCK", "FINGERS KEYBOARD", "FIST CLENCH",
            "FOREFINGER RAISE-SKY", "FOREHEAD PRESS", "HANDS SHOOT", "THROAT GRASP",
            "THUMB HITCH"}


def small_seg_copy(seg_dir: Path, tmp: Path, clips: list[str], strays: list[str]) -> Path:
    """A SeG layout in ``tmp`` of symbolic links: the real sheet, a few real clips, and
    clips under names that match no gesture."""
    root = tmp / "seg"
    (root / "bvh").mkdir(parents=True)
    (root / "SeG_list.xlsx").symlink_to(seg_dir / "SeG_list.xlsx")
    for name in clips:
        (root / "bvh" / f"{name}.bvh").symlink_to(seg_dir / "bvh" / f"{name}.bvh")
    for name in strays:
        (root / "bvh" / f"{name}.bvh").symlink_to(seg_dir / "bvh" / f"{clips[0]}.bvh")
    return root


def test_full_sheet_matches_clips_by_file_name(seg_dir):
    result = read_seg(seg_dir, strokes=False)
    gestures = result.inventory.gestures
    assert len(gestures) == 198 and sum(len(g.clips) for g in gestures) == 441
    assert set(result.gestures_without_clips) == NO_CLIPS
    assert result.clips_without_gestures == []
    assert all(re.fullmatch(r"[0-3]{4}", g.official_id) for g in gestures)
    assert len({g.official_id for g in gestures}) == 198
    assert not any("[" in g.label or "[" in g.description for g in gestures)
    by_label = {g.label: g for g in gestures}
    assert [c.name for c in by_label["FINGERS 'FIVE'"].clips][:1] == ["seg-1"]
    assert all(Path(c.bvh).is_absolute() and Path(c.bvh).is_file()
               for g in gestures for c in g.clips)


def test_import_writes_an_inventory_that_points_at_the_clips(seg_dir, tmp_path):
    root = small_seg_copy(seg_dir, tmp_path, ["HAND_CHOP-2", "ARM_FLEX-1", "ARM_FLEX-2"],
                          ["NOT_A_GESTURE-1"])
    printed = []
    result = import_seg(root, tmp_path / "lib", ids="naive", echo=printed.append)

    assert [g.label for g in result.inventory.gestures] == ["ARM FLEX", "HAND CHOP"]
    assert [p.name for p in result.clips_without_gestures] == ["NOT_A_GESTURE-1.bvh"]
    assert len(result.gestures_without_clips) == 208 - 2
    assert "NOT_A_GESTURE-1.bvh" in printed[0] and "ARMS FOLD" in printed[0]

    written = parse_inventory(read_document(inventory_file(tmp_path / "lib")))
    assert sorted(p.name for p in (tmp_path / "lib").iterdir()) == ["inventory.yaml"]
    flex = written.gestures[0]
    assert flex.id == "arm_flex" and flex.official_id == "1120"
    assert [g.semantic_id for g in written.gestures] == ["00", "01"]
    assert flex.description.endswith("muscles.")  # the " [1]" source tag is gone
    assert [Path(c.bvh) for c in flex.clips] == [root / "bvh" / "ARM_FLEX-1.bvh",
                                                 root / "bvh" / "ARM_FLEX-2.bvh"]
    for clip in flex.clips:
        assert clip.stroke is not None and clip.stroke[1] - clip.stroke[0] == pytest.approx(1.0)


def test_a_sheet_without_the_expected_columns_lists_every_missing_one(tmp_path):
    book = openpyxl.Workbook()
    sheet = book.active
    sheet.append(["notes"])
    sheet.append(["sources"])
    sheet.append(["Semantics-Aware Index", "Label", "Example"])
    sheet.append(["0000", "HAND WAVE", "Hello!"])
    (tmp_path / "bvh").mkdir()
    book.save(tmp_path / "SeG_list.xlsx")
    with pytest.raises(SemgestError) as caught:
        read_seg(tmp_path, strokes=False)
    message = str(caught.value)
    for title in ("copyright source", "description", "contextual meaning"):
        assert title in message
    assert "row 3" in message


def test_a_folder_without_the_sheet_is_refused(tmp_path):
    with pytest.raises(SemgestError, match=r"SeG_list\.xlsx"):
        read_seg(tmp_path)


def test_label_cleaning_and_identifiers():
    assert clean_text("The arm is bent.  [1]") == "The arm is bent."
    assert clean_text("Arm [2] raised") == "Arm [2] raised"  # only a trailing tag is a tag
    assert gesture_slug("FINGERS 'FIVE'") == "fingers_five"
    assert gesture_slug("THUMB, FOREFINGER AND LITTLE-FINGER RAISE") == (
        "thumb_forefinger_and_little_finger_raise")
