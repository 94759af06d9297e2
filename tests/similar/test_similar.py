"""Low-level matching: averaged encoder latents of windows, ranked, suppressed, added."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fakes.similar import GESTURE, PASTE_AT, tiny_tokenizer, wobble
from semgest.commands.library import similar_command
from semgest.errors import SemgestError
from semgest.library import load_library
from semgest.library.library import default_library_path
from semgest.similar import (
    Match,
    MotionBase,
    add_matches_as_variants,
    encode_base,
    find_similar,
    gesture_query,
    search,
)
from semgest.similar.match import encode_long, suppress, window_distances


def _overlap(a: Match, b: Match) -> bool:
    return a.file == b.file and a.start_s < b.end_s - 1e-6 and b.start_s < a.end_s - 1e-6


# -- encoding ---------------------------------------------------------------------------------
def test_chunked_encoding_equals_one_pass(tokenizer):
    motion = wobble(640, 5)
    whole = tokenizer.encode_latents(motion)
    chunked = encode_long(tokenizer, motion, chunk_tokens=16)
    for part in ("body", "hands"):
        assert chunked[part].shape == whole[part].shape
        np.testing.assert_allclose(chunked[part], whole[part], atol=1e-4)


def test_window_means_are_cumulative_sum_averages():
    rng = np.random.default_rng(0)
    z = {"body": rng.normal(size=(20, 3)), "hands": rng.normal(size=(20, 3))}
    query = {"body": np.zeros(3), "hands": np.ones(3)}
    starts, dists = window_distances(z, query, width=5, stride=3)
    assert starts.tolist() == [0, 3, 6, 9, 12, 15]
    for k, s in enumerate(starts):
        expect = np.linalg.norm(z["hands"][s:s + 5].mean(0) - 1.0)
        assert dists["hands"][k] == pytest.approx(expect)
    starts, _ = window_distances(z, query, width=6, stride=4)
    assert starts[-1] == 14  # the last window ends at the end of the sequence


# -- finding the gesture ----------------------------------------------------------------------
def test_the_gesture_clip_itself_matches_with_zero_distance(tokenizer, library):
    clip = library.motion(GESTURE)
    base = MotionBase.from_motions(tokenizer, {"itself": clip, "other": wobble(400, 3)})
    query = gesture_query(tokenizer, library, GESTURE)
    best = search(base, query, top=3, stride=1)[0]
    assert best.file == "itself"
    assert best.distance < 1e-4
    assert best.start_s == pytest.approx(query.window[0], abs=tokenizer.config.downsample / 60)


def test_pasted_stroke_is_found_first(tokenizer, library, base_folder):
    matches = find_similar(tokenizer, library, GESTURE, f"folder:{base_folder}", top=4)
    best, second = matches[0], matches[1]
    assert best.name == "b_pasted"
    query = gesture_query(tokenizer, library, GESTURE)
    # within one window stride (2 tokens): the context around the paste differs from the
    # clip's own edges, which shifts the best window by up to a token
    assert best.start_s == pytest.approx(PASTE_AT / 60 + query.window[0], abs=0.14)
    assert best.end_s - best.start_s == pytest.approx(1.0, abs=0.07)
    # context from the motion around the paste leaks in a little, nothing else comes close
    assert best.distance < 0.2 * second.distance
    assert set(best.part_distances) == {"body", "hands"}
    assert [m.distance for m in matches] == sorted(m.distance for m in matches)


def test_matches_do_not_overlap(tokenizer, library, base_folder):
    matches = find_similar(tokenizer, library, GESTURE, f"folder:{base_folder}", top=12)
    assert len(matches) == 12
    for k, a in enumerate(matches):
        for b in matches[k + 1:]:
            assert not _overlap(a, b), (a, b)


def test_suppression_keeps_the_best_of_overlapping_windows():
    files = np.array([0, 0, 0, 1])
    starts = np.array([0, 2, 6, 0])
    widths = np.array([4, 4, 4, 4])
    order = np.array([1, 0, 2, 3])  # window 1 is best; 0 overlaps it, 2 does not
    assert suppress(order, files, starts, widths, {0: 10, 1: 4}, top=None) == [1, 2, 3]
    assert suppress(order, files, starts, widths, {0: 10, 1: 4}, top=2) == [1, 2]
    assert suppress(order, files, starts, widths, {0: 10, 1: 4}, None, max_per_file=1) == [1, 3]


def test_threshold_limits_the_matches(tokenizer, library, base_folder):
    spec = f"folder:{base_folder}"
    base = encode_base(tokenizer, spec)
    query = gesture_query(tokenizer, library, GESTURE)
    everything = search(base, query, top=None)
    cut = everything[3].distance
    within = search(base, query, top=None, threshold=cut)
    assert [m.distance for m in within] == [m.distance for m in everything[:4]]
    assert search(base, query, top=None, threshold=everything[0].distance / 2) == []
    assert len(search(base, query, top=2, threshold=cut)) == 2
    assert len(search(base, query, top=None, max_per_file=1)) == 3


def test_parts_choose_what_is_compared(tokenizer, library, base_folder):
    base = encode_base(tokenizer, f"folder:{base_folder}")
    query = gesture_query(tokenizer, library, GESTURE)
    hands = search(base, query, top=3, parts=("hands",))
    assert set(hands[0].part_distances) == {"hands"}
    assert hands[0].distance == pytest.approx(hands[0].part_distances["hands"])
    with pytest.raises(SemgestError, match="parts"):
        search(base, query, parts=("legs",))


def test_centring_moves_the_query_into_the_base_domain(tokenizer, library, base_folder):
    from semgest.library.library import Library
    from semgest.similar.match import base_mean, centred_query, library_mean

    keep = [g for g in library.gestures if g.id in (GESTURE, "count_three", "shrug")]
    library = Library(library.inventory.model_copy(update={"gestures": keep}), library.folder,
                      library.path)  # a small library: the mean solves every gesture's clip
    base = encode_base(tokenizer, f"folder:{base_folder}")
    query = gesture_query(tokenizer, library, GESTURE)
    centre = library_mean(tokenizer, library)
    moved = centred_query(query, centre, base)
    target = base_mean(base)
    for p in ("body", "hands"):
        np.testing.assert_allclose(moved.mean[p] - query.mean[p], target[p] - centre[p],
                                   rtol=1e-5, atol=1e-5)
    matches = find_similar(tokenizer, library, GESTURE, base, top=2, centre=True)
    assert len(matches) == 2


# -- errors -----------------------------------------------------------------------------------
def test_unknown_gesture_is_named(tokenizer, library, base_folder):
    with pytest.raises(SemgestError, match="no_such_gesture"):
        find_similar(tokenizer, library, "no_such_gesture", f"folder:{base_folder}")


@pytest.mark.parametrize("spec, words", [
    ("nowhere", "not READER:FOLDER"),
    ("martian:/tmp", "unknown dataset reader 'martian'"),
    ("folder:/no/such/folder", "/no/such/folder"),
])
def test_bad_base_spec_is_named(tokenizer, library, spec, words):
    with pytest.raises(SemgestError) as err:
        find_similar(tokenizer, library, GESTURE, spec)
    assert words in str(err.value)


UNKNOWN_BVH = """HIERARCHY
ROOT Blob
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Tentacle
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0166667
0 90 0 0 0 0 0 0 0
0 90 0 0 0 0 0 0 0
"""


def test_a_motion_that_cannot_be_encoded_is_named(tokenizer, library, tmp_path):
    (tmp_path / "alien.bvh").write_text(UNKNOWN_BVH)
    with pytest.raises(SemgestError) as err:
        find_similar(tokenizer, library, GESTURE, f"folder:{tmp_path}")
    assert "alien.bvh" in str(err.value)


def test_a_base_from_another_tokenizer_is_refused(tokenizer, library):
    base = MotionBase.from_motions(tokenizer, {"x": wobble(200, 4)})
    other = tiny_tokenizer([library.motion(GESTURE), wobble(300, 1)], seed=7)
    with pytest.raises(SemgestError, match="different tokenizer"):
        find_similar(other, library, GESTURE, base)


# -- cache ------------------------------------------------------------------------------------
def test_encoded_bases_are_cached_by_tokenizer(tokenizer, library, base_folder, tmp_path):
    spec = f"folder:{base_folder}"
    first = encode_base(tokenizer, spec, cache_dir=tmp_path)
    again = encode_base(tokenizer, spec, cache_dir=tmp_path)
    assert (first.cached, again.cached) == (0, 3)
    for a, b in zip(first.motions, again.motions, strict=True):
        assert a.file == b.file and a.seconds == pytest.approx(b.seconds)
        np.testing.assert_array_equal(a.latents["hands"], b.latents["hands"])
    other = tiny_tokenizer([library.motion(GESTURE), wobble(300, 1)], seed=3)
    assert encode_base(other, spec, cache_dir=tmp_path).cached == 0
    assert len([p for p in tmp_path.iterdir() if p.is_dir()]) == 2  # one folder per tokenizer


# -- adding matches to a user library ---------------------------------------------------------
def test_matches_become_clips_of_a_copied_library(tokenizer, library, base_folder, tmp_path):
    shipped = (default_library_path() / "inventory.yaml").read_bytes()
    base = encode_base(tokenizer, f"folder:{base_folder}")
    matches = find_similar(tokenizer, library, GESTURE, base, top=2)
    user = tmp_path / "mine"
    names = add_matches_as_variants(user, GESTURE, matches)
    assert names == ["match-1", "match-2"]
    mine = load_library(user)  # checks every clip file exists
    gesture = mine.get(GESTURE)
    assert len(gesture.clips) == len(library.get(GESTURE).clips) + 2
    new = mine.clip(GESTURE, "match-1")
    motion = mine.motion(GESTURE, "match-1")
    stroke = mine.stroke(GESTURE, "match-1")
    assert stroke[1] - stroke[0] == pytest.approx(matches[0].end_s - matches[0].start_s)
    assert motion.seconds >= stroke[1] - 1e-6
    assert new.bvh.startswith("clips/") and (user / new.bvh).is_file()
    mine.motion("count_three")  # the other gestures still load from the copied keyframes
    assert (default_library_path() / "inventory.yaml").read_bytes() == shipped
    # the same windows again add nothing; a further one gets the next name
    assert add_matches_as_variants(user, GESTURE, matches) == []
    more = find_similar(tokenizer, library, GESTURE, base, top=3)[2:]
    assert add_matches_as_variants(user, GESTURE, more) == ["match-3"]


def test_the_shipped_library_is_not_changed_in_place(tokenizer, library, base_folder):
    matches = find_similar(tokenizer, library, GESTURE, f"folder:{base_folder}", top=1)
    with pytest.raises(SemgestError, match="not changed in place"):
        add_matches_as_variants(default_library_path(), GESTURE, matches)


# -- the command ------------------------------------------------------------------------------
@pytest.fixture
def tokenizer_dir(tokenizer, tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SEMGEST_CACHE", str(tmp_path_factory.mktemp("cache")))
    return tokenizer.save_pretrained(tmp_path_factory.mktemp("tok"))


def test_command_text_and_json(tokenizer_dir, base_folder, tmp_path):
    spec = f"folder:{base_folder}"
    text = similar_command(GESTURE, spec, tokenizer_dir=tokenizer_dir, top=3)
    lines = text.splitlines()
    assert "thumbs_up (THUMBS UP)" in lines[0] and "3 clips" in lines[0]
    assert "b_pasted" in lines[1]
    out = json.loads(similar_command(GESTURE, spec, tokenizer_dir=tokenizer_dir, top=3,
                                     json_out=True, add_to=tmp_path / "lib"))
    assert out["cached_clips"] == 3  # the first call filled the cache
    assert Match.from_dict(out["matches"][0]).name == "b_pasted"
    assert out["added"] == ["match-1", "match-2", "match-3"]
    assert out["search_s"] < 5
    assert len(load_library(tmp_path / "lib").get(GESTURE).clips) == 5


def test_command_errors_name_the_problem(tokenizer_dir, base_folder, monkeypatch):
    spec = f"folder:{base_folder}"
    with pytest.raises(SemgestError, match="wave_hullo"):
        similar_command("wave_hullo", spec, tokenizer_dir=tokenizer_dir)
    monkeypatch.setenv("SEMGEST_TOKENIZER", str(tokenizer_dir.parent / "no_tokenizer"))
    with pytest.raises(SemgestError, match="no_tokenizer"):
        similar_command(GESTURE, spec)
    with pytest.raises(SemgestError, match="top must be at least 1"):
        similar_command(GESTURE, spec, tokenizer_dir=tokenizer_dir, top=0)


# -- real data ----------------------------------------------------------------------------------
def test_seg_clips_as_a_base(tokenizer, library, seg_dir):
    base = encode_base(tokenizer, f"seg:{seg_dir}", limit=3)
    matches = search(base, gesture_query(tokenizer, library, GESTURE), top=3)
    assert len(matches) == 3
    assert all(m.label for m in matches)  # SeG labels come with every window


def test_bandai_clips_are_retargeted(tokenizer, library, bandai_dir):
    base = encode_base(tokenizer, f"bandai:{bandai_dir}", limit=2)
    assert base.seconds > 1
    matches = search(base, gesture_query(tokenizer, library, GESTURE), top=2)
    assert matches and matches[0].label  # Bandai's content (bow, wave, ...)
