"""Inventory files: schema errors listed all at once by gesture and field; build; commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from semgest.errors import SemgestError
from semgest.library import (
    LibraryError,
    build_library,
    list_text,
    load_library,
    render_gesture,
    show_text,
)

KEYS = """
wave:
  duration: 2.0
  phases: {stroke: [0.5, 0.9], hold: 1.3}
  keys:
    - t: 0.5
      right: {at: [20, 24, 16], shape: open, palm: forward, fingers: up}
    - t: 0.9
      right: {fingers: up out}
    - t: 1.3
      right: {fingers: up}
"""


def gesture(gid: str, label: str, **extra) -> dict:
    entry = {"id": gid, "label": label, "description": "d", "meaning": "m",
             "examples": ["one", "two", "three"], "source": "tests",
             "clips": [{"name": "right", "authored": "keys.yaml#wave"},
                       {"name": "left", "authored": "keys.yaml#wave", "mirror": True}]}
    return entry | extra


def write_library(folder: Path, gestures: list[dict], keys: str = KEYS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "keys.yaml").write_text(keys)
    (folder / "inventory.yaml").write_text(yaml.safe_dump({"gestures": gestures}))
    return folder


def problems_of(folder: Path) -> list[str]:
    with pytest.raises(LibraryError) as caught:
        load_library(folder)
    return caught.value.problems


def test_a_small_library_loads(tmp_path):
    lib = load_library(write_library(tmp_path, [gesture("wave", "WAVE")]))
    assert lib.ids == ["wave"]
    assert lib.stroke("wave", "left") == (0.5, 0.9)
    assert lib.hands("wave", "left") == "left" and lib.hands("wave", 0) == "right"
    assert lib.motion("wave", 1).num_frames == 121


def test_all_schema_problems_are_listed_at_once_by_gesture_and_field(tmp_path):
    bad = [
        gesture("wave", "WAVE", examples=[]),
        gesture("no_label", ""),
        gesture("BAD ID", "BAD"),
        gesture("two_sources", "TWO", clips=[{"bvh": "a.bvh", "authored": "keys.yaml#wave"}]),
        gesture("slow", "SLOW", clips=[{"authored": "keys.yaml#wave", "tempo": 0}]),
        gesture("extra", "EXTRA", colour="red"),
    ]
    problems = problems_of(write_library(tmp_path, bad))
    text = "\n".join(problems)
    assert len(problems) == 6
    for expected in ["gesture 'wave' (#1), field examples",
                     "gesture 'no_label' (#2), field label",
                     "gesture 'BAD ID' (#3), field id",
                     "gesture 'two_sources' (#4), field clips[0]: a clip needs exactly one",
                     "gesture 'slow' (#5), field clips[0].tempo",
                     "gesture 'extra' (#6), field colour"]:
        assert expected in text


def test_duplicates_and_missing_files_are_reported_together(tmp_path):
    gestures = [
        gesture("wave", "WAVE"),
        gesture("wave", "HELLO"),
        gesture("greet", "wave"),
        gesture("lost", "LOST", clips=[{"bvh": "clips/missing.bvh"}]),
        gesture("no_clip", "NO CLIP", clips=[{"authored": "keys.yaml#nothing"}]),
    ]
    problems = problems_of(write_library(tmp_path, gestures))
    text = "\n".join(problems)
    assert "gesture 'wave' (#2), field id: duplicate identifier 'wave'" in text
    assert "gesture 'greet' (#3), field label: duplicate label 'WAVE'" in text
    assert "gesture 'lost' (#4), field clips[0].bvh: file not found" in text
    assert "gesture 'no_clip' (#5), field clips[0].authored: no authored clip 'nothing'" in text
    assert len(problems) == 4


def test_unknown_hand_shape_names_gesture_clip_and_shape(tmp_path):
    keys = KEYS.replace("shape: open", "shape: jazz_hands").replace("palm: forward", "palm: sky")
    problems = problems_of(write_library(tmp_path, [gesture("wave", "WAVE")], keys))
    text = "\n".join(problems)
    assert "gesture 'wave' (#1), field clips[0].authored" in text
    assert "unknown hand shape 'jazz_hands'" in text
    assert "unknown direction 'sky'" in text


def test_malformed_files_say_where(tmp_path):
    (tmp_path / "inventory.yaml").write_text("gestures:\n  - id: [unclosed\n")
    with pytest.raises(SemgestError, match=r"inventory.yaml:line \d+: not valid YAML"):
        load_library(tmp_path)
    (tmp_path / "inventory.yaml").write_text("- just a list\n")
    with pytest.raises(LibraryError, match="must be a mapping"):
        load_library(tmp_path)
    with pytest.raises(SemgestError, match="no such library"):
        load_library(tmp_path / "nowhere")


def test_bad_key_times_are_rejected(tmp_path):
    keys = KEYS.replace("t: 0.9", "t: 0.4").replace("hold: 1.3", "hold: 2.5")
    text = "\n".join(problems_of(write_library(tmp_path, [gesture("wave", "WAVE")], keys)))
    assert "key times must increase" in text
    assert "the hold ends after the clip" in text


def test_lookup_by_label_and_suggestions(tmp_path):
    lib = load_library(write_library(tmp_path, [gesture("wave", "WAVE")]))
    assert lib.get("wave").id == lib.get("Wave").id == "wave"
    with pytest.raises(SemgestError, match="did you mean wave"):
        lib.get("wav")
    with pytest.raises(SemgestError, match="no clip 'middle'"):
        lib.clip("wave", "middle")


def test_build_solves_authored_clips_to_bvh(tmp_path):
    src = write_library(tmp_path / "src", [gesture("wave", "WAVE")])
    built = build_library(src, tmp_path / "out")
    lib = load_library(built)
    clip = lib.clip("wave", "left")
    assert clip.bvh == "clips/wave-left.bvh" and clip.hands == "left"
    assert lib.stroke("wave", "left") == (0.5, 0.9)
    original = load_library(src).motion("wave", "left")
    assert np.allclose(lib.motion("wave", "left").positions(), original.positions(), atol=1e-3)


def test_commands_describe_the_default_library(tmp_path):
    lib = load_library()
    listing = list_text(lib)
    assert "count_three" in listing and listing.endswith(f"{len(lib)} gestures")
    shown = show_text(lib, "thumbs_up")
    assert "THUMBS UP" in shown and "stroke 0.60-0.95 s" in shown
    sheet = render_gesture(lib, "thumbs_up", tmp_path / "sheet.png", variants=[0], tile=64)
    assert sheet.stat().st_size > 1000


def test_a_library_of_captured_clips_renders(seg_dir, tmp_path):
    bvh = sorted((seg_dir / "bvh").glob("*THUMB*.bvh"))[0]
    entry = gesture("captured", "CAPTURED", clips=[{"bvh": str(bvh), "stroke": [0.5, 1.5]},
                                                     {"bvh": str(bvh)}])
    with pytest.raises(LibraryError, match="outside the library folder and every trusted root"):
        load_library(write_library(tmp_path / "lib", [entry]))  # an untrusted absolute path
    lib = load_library(tmp_path / "lib", roots=[seg_dir])  # the SeG copy, named as trusted
    assert lib.stroke("captured", 0) == (0.5, 1.5) and lib.stroke("captured", 1) is None
    assert lib.hands("captured", 1) == "both"
    sheet = render_gesture(lib, "captured", tmp_path / "seg.png", tile=64)
    assert sheet.stat().st_size > 1000


def test_build_refuses_a_folder_that_is_not_a_library(tmp_path):
    import pytest

    from semgest.errors import SemgestError
    from semgest.library.commands import build_library as build
    from semgest.library.library import DEFAULT_LIBRARY

    out = tmp_path / "home"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(SemgestError, match="not a library"):
        build(DEFAULT_LIBRARY, out)
    assert (out / "notes.txt").read_text() == "mine"
