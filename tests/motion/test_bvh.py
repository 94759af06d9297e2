"""BVH reading and writing: real-data round trips, format variants, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from semgest.errors import MotionFormatError
from semgest.motion import Motion, Skeleton, load_bvh, save_bvh
from semgest.motion.bvh import MAX_DEPTH, parse_bvh
from semgest.motion.rotations import euler_to_quat, quat_angle_deg, quat_to_matrix

# A small file that uses what real exporters write: a 6-channel root, a 3-channel joint
# in another Euler order, a 6-channel joint with interleaved channels, End Sites.
SAMPLE_HIERARCHY = """\
HIERARCHY
ROOT Hips
{
  OFFSET 0.0 90.0 0.0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0.0 10.0 0.0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0.0 5.0 0.0
    }
  }
  JOINT LeftHip
  {
    OFFSET 8.0 0.0 0.0
    CHANNELS 6 Yrotation Xposition Zrotation Yposition Xrotation Zposition
    End Site
    {
      OFFSET 0.0 -40.0 0.0
    }
  }
}
"""
SAMPLE_FRAMES = [
    "1.0 2.0 3.0 10.0 20.0 30.0 5.0 -5.0 15.0 40.0 8.5 50.0 0.5 60.0 -0.25",
    "1.5 2.5 3.5 11.0 21.0 31.0 6.0 -6.0 16.0 41.0 8.0 51.0 0.0 61.0 0.25",
    "2.0 3.0 4.0 12.0 22.0 32.0 7.0 -7.0 17.0 42.0 7.5 52.0 -0.5 62.0 0.75",
]
N_SAMPLE_CHANNELS = 15


def sample_text(
    frames: list[str] = SAMPLE_FRAMES,
    n_frames: int | None = None,
    frame_time: str = "0.016667",
    newline: str = "\n",
) -> str:
    n = len(frames) if n_frames is None else n_frames
    lines = [
        *SAMPLE_HIERARCHY.splitlines(),
        "MOTION",
        f"Frames: {n}",
        f"Frame Time: {frame_time}",
        *frames,
    ]
    return newline.join(lines) + newline


def line_of(text: str, needle: str, nth: int = 0) -> int:
    """1-based number of the ``nth`` line containing ``needle``."""
    hits = [k + 1 for k, line in enumerate(text.splitlines()) if needle in line]
    return hits[nth]


def write(tmp_path: Path, content: str | bytes, name: str = "clip.bvh") -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8", newline="")
    return path


def load_error(path: Path, line: int | None = None) -> MotionFormatError:
    """The one MotionFormatError ``load_bvh`` raises; checks it names the file and line."""
    with pytest.raises(MotionFormatError) as info:
        load_bvh(path)
    message = str(info.value)
    assert path.name in message
    if line is not None:
        assert f"line {line}" in message, message
        assert info.value.where == f"line {line}"
    return info.value


def elementary(axis: str, degrees: float) -> np.ndarray:
    """Right-handed rotation matrix about one axis, written out by hand."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return {
        "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def assert_round_trip(motion: Motion, tmp_path: Path, name: str) -> None:
    out = tmp_path / name
    save_bvh(motion, out)
    again = load_bvh(out)
    assert again.num_frames == motion.num_frames, name
    assert again.skeleton.channels == motion.skeleton.channels, name
    assert again.skeleton.names == motion.skeleton.names, name
    assert again.fps == motion.fps, name
    angle = quat_angle_deg(motion.rotations, again.rotations)
    assert angle.max(initial=0.0) < 1e-4, (name, angle.max())
    gap = np.abs(motion.positions() - again.positions())
    assert gap.max(initial=0.0) < 1e-3, (name, gap.max())
    out.unlink()


# -- real data ------------------------------------------------------------------------------
def test_every_seg_clip_round_trips(seg_dir, tmp_path):
    paths = sorted((seg_dir / "bvh").glob("*.bvh"))
    assert len(paths) == 441
    for path in paths:
        motion = load_bvh(path)
        assert motion.fps == 60.0 and len(motion.skeleton) == 51, path.name
        assert motion.local_translations is None
        assert_round_trip(motion, tmp_path, path.name)


def test_every_bandai_clip_round_trips(bandai_dir, tmp_path):
    paths = sorted(bandai_dir.glob("*.bvh"))
    assert paths  # 22 clips; the folder's 23rd file is its LICENSE
    for path in paths:
        motion = load_bvh(path)
        assert motion.fps == 30.0 and len(motion.skeleton) == 22, path.name
        # Bandai animates translations on every joint; they must survive the round trip.
        assert motion.local_translations is not None
        assert all(len(c) == 6 for c in motion.skeleton.channels)
        assert_round_trip(motion, tmp_path, path.name)


def test_seg_clip_reads_the_same_with_lf_line_ends(seg_dir, tmp_path):
    path = sorted((seg_dir / "bvh").glob("*.bvh"))[0]
    raw = path.read_bytes()
    assert b"\r\n" in raw
    lf = load_bvh(write(tmp_path, raw.replace(b"\r\n", b"\n")))
    crlf = load_bvh(path)
    np.testing.assert_array_equal(lf.rotations, crlf.rotations)
    np.testing.assert_array_equal(lf.root_translation, crlf.root_translation)


def test_seg_channel_layout(seg_dir):
    motion = load_bvh(sorted((seg_dir / "bvh").glob("*.bvh"))[0])
    channels = motion.skeleton.channels
    assert channels[0] == (
        "Xposition",
        "Yposition",
        "Zposition",
        "Zrotation",
        "Xrotation",
        "Yrotation",
    )
    assert all(c == ("Zrotation", "Xrotation", "Yrotation") for c in channels[1:])


# -- format variants ------------------------------------------------------------------------
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_sample_parses_with_either_line_end(newline):
    motion = parse_bvh(sample_text(newline=newline))
    assert motion.num_frames == 3 and motion.fps == 60.0
    assert motion.skeleton.names == ["Hips", "Spine", "LeftHip"]
    assert motion.skeleton.parents.tolist() == [-1, 0, 0]
    np.testing.assert_array_equal(motion.root_translation[0], [1.0, 2.0, 3.0])


def test_crlf_and_lf_give_identical_motions():
    lf, crlf = parse_bvh(sample_text()), parse_bvh(sample_text(newline="\r\n"))
    np.testing.assert_array_equal(lf.rotations, crlf.rotations)
    np.testing.assert_array_equal(lf.local_translations, crlf.local_translations)


def test_scientific_notation():
    frame = "1.5e-03 2E+01 -3.0e0 0 0 0 0 0 0 0 1.25e1 0 -7.5E-1 0 4e2"
    text = sample_text([frame], frame_time="1.6667e-02").replace("OFFSET 8.0", "OFFSET 8e0")
    motion = parse_bvh(text)
    np.testing.assert_array_equal(motion.root_translation[0], [1.5e-3, 20.0, -3.0])
    np.testing.assert_array_equal(motion.local_translations[0, 2], [12.5, -0.75, 400.0])
    assert motion.skeleton.offsets[2, 0] == 8.0
    assert motion.fps == 60.0


def test_interleaved_six_channels_go_to_the_right_axes():
    motion = parse_bvh(sample_text())
    # LeftHip: Yrotation Xposition Zrotation Yposition Xrotation Zposition
    np.testing.assert_array_equal(motion.local_translations[0, 2], [8.5, 0.5, -0.25])
    expected = elementary("Y", 40.0) @ elementary("Z", 50.0) @ elementary("X", 60.0)
    np.testing.assert_allclose(quat_to_matrix(motion.rotations[0, 2]), expected, atol=1e-12)


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_any_rotation_order(order):
    names = " ".join(f"{axis}rotation" for axis in order)
    text = (
        "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  CHANNELS 3 " + names + "\n"
        "  JOINT B\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 " + names + "\n"
        "    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.033333\n10 20 30 -70 45 100\n"
    )
    glob = parse_bvh(text).forward_kinematics()[0][0]
    root = elementary(order[0], 10) @ elementary(order[1], 20) @ elementary(order[2], 30)
    child = elementary(order[0], -70) @ elementary(order[1], 45) @ elementary(order[2], 100)
    np.testing.assert_allclose(glob[0], root, atol=1e-12)
    np.testing.assert_allclose(glob[1], root @ child, atol=1e-12)


def test_end_sites_are_kept():
    skeleton = parse_bvh(sample_text()).skeleton
    assert sorted(skeleton.end_sites) == [1, 2]
    np.testing.assert_array_equal(skeleton.end_sites[1], [0.0, 5.0, 0.0])
    np.testing.assert_array_equal(skeleton.end_sites[2], [0.0, -40.0, 0.0])


def test_root_with_only_rotation_channels_stays_at_its_offset():
    text = (
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 1 2 3\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n"
        "0 0 0\n90 0 0\n"
    )
    motion = parse_bvh(text)
    assert motion.fps == 25.0 and motion.local_translations is None
    np.testing.assert_array_equal(motion.root_translation, [[1, 2, 3], [1, 2, 3]])
    ends, owners = motion.end_site_positions()
    assert owners == [0]
    np.testing.assert_allclose(ends[1, 0], [0, 2, 3], atol=1e-12)  # Rz(90) turns +Y to -X


def test_joint_without_channels_is_rigid():
    frames = [" ".join(f.split()[:6] + f.split()[9:]) for f in SAMPLE_FRAMES]
    text = sample_text(frames).replace("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 0")
    motion = parse_bvh(text)
    assert motion.skeleton.channels[1] == ()
    np.testing.assert_array_equal(motion.rotations[:, 1], [[0, 0, 0, 1]] * 3)


@pytest.mark.parametrize(
    ("frame_time", "fps"),
    [
        ("0.016667", 60.0),
        ("0.0166667", 60.0),
        ("0.033333", 30.0),
        ("0.0333333", 30.0),
        ("0.04", 25.0),
        ("0.008333", 120.0),
        ("0.0123", 1 / 0.0123),
    ],
)
def test_fps_from_frame_time(frame_time, fps):
    assert parse_bvh(sample_text(frame_time=frame_time)).fps == pytest.approx(fps, abs=1e-12)


def test_fk_two_joint_example_from_a_file():
    text = (
        "HIERARCHY\nROOT Root\n{\n  OFFSET 0 0 0\n"
        "  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
        "  JOINT Child\n  {\n    OFFSET 1 0 0\n    CHANNELS 3 Yrotation Xrotation Zrotation\n"
        "    End Site\n    {\n      OFFSET 1 0 0\n    }\n  }\n}\n"
        "MOTION\nFrames: 2\nFrame Time: 0.016667\n0 0 0 90 0 0 0 0 0\n5 0 0 90 0 0 0 0 0\n"
    )
    motion = parse_bvh(text)
    pos = motion.positions()
    np.testing.assert_allclose(pos[0, 1], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(pos[1, 1], [5.0, 0.0, -1.0], atol=1e-12)
    ends, _ = motion.end_site_positions()
    np.testing.assert_allclose(ends[0, 0], [0.0, 0.0, -2.0], atol=1e-12)


def test_byte_order_mark_is_ignored(tmp_path):
    path = write(tmp_path, b"\xef\xbb\xbf" + sample_text().encode())
    assert load_bvh(path).num_frames == 3


def test_zero_frames():
    motion = parse_bvh(sample_text([]))
    assert motion.num_frames == 0 and motion.rotations.shape == (0, 3, 4)


def test_save_writes_lf_and_round_trips_the_sample(tmp_path):
    motion = parse_bvh(sample_text(newline="\r\n"))
    save_bvh(motion, tmp_path / "out.bvh")
    raw = (tmp_path / "out.bvh").read_bytes()
    assert b"\r" not in raw
    again = load_bvh(tmp_path / "out.bvh")
    assert quat_angle_deg(motion.rotations, again.rotations).max() < 1e-4
    np.testing.assert_allclose(again.local_translations, motion.local_translations, atol=1e-6)
    assert sorted(again.skeleton.end_sites) == [1, 2]


def standing_default_motion() -> Motion:
    from semgest.motion.skeletons import default_skeleton

    skel = default_skeleton()
    rotations = np.zeros((3, len(skel), 4))
    rotations[..., 3] = 1.0
    root = skel.offsets[0] + np.array([[0.0, 0.0, 0.0], [5.0, -2.0, 1.0], [10.0, -4.0, 2.0]])
    return Motion(skel, 30.0, root, rotations)


def test_root_offset_is_zero_so_readers_that_add_it_agree(tmp_path):
    motion = standing_default_motion()
    save_bvh(motion, tmp_path / "out.bvh")
    text = (tmp_path / "out.bvh").read_text()
    root_offset = text.splitlines()[3].split()
    assert root_offset == ["OFFSET", "0.000000", "0.000000", "0.000000"]
    back = load_bvh(tmp_path / "out.bvh")
    # A reader that adds the root OFFSET to its position channels (three.js) sees the same
    # root as one that replaces it (Blender, bvhio, ours): the offset is zero.
    added = back.root_translation + back.skeleton.offsets[0]
    np.testing.assert_allclose(added, motion.root_translation, atol=1e-6)
    np.testing.assert_allclose(back.positions(), motion.positions(), atol=1e-5)
    lowest = back.positions()[0, :, 1].min()
    assert 0.0 < lowest < 15.0  # the ankles of the standing frame, near the floor


def test_units_in_metres_round_trip(tmp_path):
    motion = standing_default_motion()
    save_bvh(motion, tmp_path / "m.bvh", units="m")
    text = (tmp_path / "m.bvh").read_text()
    assert "OFFSET 0.000000 0.420000 0.000000" not in text  # not cm
    assert "OFFSET 0.000000 -0.420000 0.000000" in text  # the shin, in metres
    in_metres = load_bvh(tmp_path / "m.bvh")
    assert in_metres.positions()[0, :, 1].max() < 2.0
    back = load_bvh(tmp_path / "m.bvh", units="m")
    np.testing.assert_allclose(back.positions(), motion.positions(), atol=1e-3)


def test_unknown_units_are_a_clear_error(tmp_path):
    with pytest.raises(MotionFormatError, match="units must be one of cm, m"):
        save_bvh(standing_default_motion(), tmp_path / "x.bvh", units="inch")
    assert not (tmp_path / "x.bvh").exists()


# -- bad input ------------------------------------------------------------------------------
def test_truncated_mid_frame(tmp_path):
    text = sample_text()
    cut = text[: text.rindex(SAMPLE_FRAMES[-1]) + 20]
    err = load_error(write(tmp_path, cut), line=len(cut.splitlines()))
    assert "values" in str(err) and "15 channels" in str(err)


def test_truncated_before_the_last_frames(tmp_path):
    text = sample_text()
    cut = text[: text.index(SAMPLE_FRAMES[1])]
    err = load_error(write(tmp_path, cut), line=len(cut.splitlines()))
    assert "3 frames" in str(err) and "truncated" in str(err)


@pytest.mark.parametrize("needle", ["JOINT LeftHip", "OFFSET 0.0 5.0", "CHANNELS 6 Y", "MOTION"])
def test_truncated_inside_the_hierarchy(tmp_path, needle):
    text = sample_text()
    cut = text[: text.index(needle)]
    err = load_error(write(tmp_path, cut), line=len(cut.splitlines()))
    assert "truncated hierarchy" in str(err)


@pytest.mark.parametrize("needle", ["JOINT LeftHip", "OFFSET 0.0 5.0", "CHANNELS 6 Y"])
def test_truncated_mid_line_in_the_hierarchy(tmp_path, needle):
    text = sample_text()
    cut = text[: text.index(needle) + 5]
    load_error(write(tmp_path, cut), line=len(cut.splitlines()))


@pytest.mark.parametrize("delta", [-1, 1])
def test_frame_with_wrong_number_of_values(tmp_path, delta):
    frames = list(SAMPLE_FRAMES)
    tokens = frames[1].split()
    frames[1] = " ".join(tokens[:-1] if delta < 0 else [*tokens, "7.0"])
    text = sample_text(frames)
    err = load_error(write(tmp_path, text), line=line_of(text, frames[1]))
    assert f"has {N_SAMPLE_CHANNELS + delta} values" in str(err)


def test_channels_count_disagrees_with_its_list(tmp_path):
    text = sample_text().replace("CHANNELS 3 Xrotation", "CHANNELS 4 Xrotation")
    err = load_error(write(tmp_path, text), line=line_of(text, "CHANNELS 4"))
    assert "says 4 but lists 3" in str(err)


@pytest.mark.parametrize("token", ["nan", "NaN", "inf", "-inf", "1e999"])
def test_non_finite_values(tmp_path, token):
    frames = list(SAMPLE_FRAMES)
    frames[2] = frames[2].replace("22.0", token)
    text = sample_text(frames)
    err = load_error(write(tmp_path, text), line=line_of(text, token))
    assert "not finite" in str(err) and "channel 5" in str(err)


@pytest.mark.parametrize("token", ["abc", "1.2.3", "0x10", "1,5", "--1"])
def test_non_numeric_values(tmp_path, token):
    frames = list(SAMPLE_FRAMES)
    frames[0] = frames[0].replace("20.0", token)
    text = sample_text(frames)
    err = load_error(write(tmp_path, text), line=line_of(text, token))
    assert f"{token!r} is not a number" in str(err)


def test_missing_frames_line(tmp_path):
    text = sample_text().replace("Frames: 3\n", "")
    err = load_error(write(tmp_path, text), line=line_of(text, "Frame Time") + 1)
    assert "'Frames:'" in str(err)


def test_missing_frame_time_line(tmp_path):
    text = sample_text().replace("Frame Time: 0.016667\n", "")
    err = load_error(write(tmp_path, text), line=line_of(text, "Frames:") + 1)
    assert "'Frame Time:'" in str(err)


def test_file_ends_after_motion(tmp_path):
    text = SAMPLE_HIERARCHY + "MOTION\n"
    err = load_error(write(tmp_path, text), line=len(text.splitlines()))
    assert "'Frames:'" in str(err)


@pytest.mark.parametrize(
    ("header", "what"),
    [("Frames: three", "whole number"), ("Frames: -2", "negative"), ("Frames: 2.5", "whole")],
)
def test_bad_frame_count(tmp_path, header, what):
    text = sample_text().replace("Frames: 3", header)
    err = load_error(write(tmp_path, text), line=line_of(text, "Frames:"))
    assert what in str(err)


@pytest.mark.parametrize("frame_time", ["0", "-0.01", "nan", "inf", "fast", "1e-320"])
def test_bad_frame_time(tmp_path, frame_time):
    # 1e-320 is positive, but 1 / 1e-320 overflows (it used to crash with OverflowError).
    text = sample_text(frame_time=frame_time)
    load_error(write(tmp_path, text), line=line_of(text, "Frame Time"))


def test_more_frames_declared_than_present(tmp_path):
    text = sample_text(n_frames=10)
    err = load_error(write(tmp_path, text), line=len(text.splitlines()))
    assert "10 frames" in str(err) and "only 3" in str(err)


def test_fewer_frames_declared_than_present(tmp_path):
    text = sample_text(n_frames=2)
    load_error(write(tmp_path, text), line=line_of(text, SAMPLE_FRAMES[2]))


def test_missing_closing_brace(tmp_path):
    lines = sample_text().splitlines(keepends=True)
    del lines[line_of("".join(lines), "}", nth=1) - 1]  # closes Spine
    text = "".join(lines)
    err = load_error(write(tmp_path, text), line=line_of(text, "MOTION"))
    assert "'}'" in str(err)


def test_extra_closing_brace(tmp_path):
    text = sample_text().replace("  JOINT LeftHip", "  }\n  }\n  JOINT LeftHip")
    load_error(write(tmp_path, text), line=line_of(text, "JOINT LeftHip") - 1)


def test_missing_opening_brace(tmp_path):
    lines = sample_text().splitlines(keepends=True)
    spine = line_of("".join(lines), "JOINT Spine")
    del lines[spine]  # the "{" after JOINT Spine
    text = "".join(lines)
    err = load_error(write(tmp_path, text), line=spine + 1)
    assert "expected '{'" in str(err) and "Spine" in str(err)


def test_offset_with_two_numbers(tmp_path):
    text = sample_text().replace("OFFSET 8.0 0.0 0.0", "OFFSET 8.0 0.0")
    err = load_error(write(tmp_path, text), line=line_of(text, "OFFSET 8.0"))
    assert "three numbers" in str(err)


def test_unknown_channel(tmp_path):
    text = sample_text().replace("Xrotation Yrotation Zrotation", "Xrotation Yrotation Wrotation")
    err = load_error(write(tmp_path, text), line=line_of(text, "Wrotation"))
    assert "'Wrotation'" in str(err)


def test_binary_garbage(tmp_path):
    rng = np.random.default_rng(7)
    garbage = rng.integers(0, 256, 4096, dtype=np.uint8).tobytes()
    err = load_error(write(tmp_path, garbage))
    assert "not a text file" in str(err) and err.where.startswith("line ")


def test_text_garbage(tmp_path):
    load_error(write(tmp_path, "\x00\x01\x02 hello\nworld\n"), line=1)


def test_garbage_after_a_valid_header(tmp_path):
    text = sample_text()
    load_error(
        write(tmp_path, text.replace("JOINT Spine", "JOINT Spine\n\x07\x08")),
        line=line_of(text, "JOINT Spine") + 1,
    )


@pytest.mark.parametrize("content", ["", "\n\n  \r\n"])
def test_empty_file(tmp_path, content):
    err = load_error(write(tmp_path, content), line=1)
    assert "empty" in str(err)


def test_missing_file(tmp_path):
    err = load_error(tmp_path / "nowhere.bvh")
    assert "not found" in str(err)


def test_directory(tmp_path):
    folder = tmp_path / "clip.bvh"
    folder.mkdir()
    err = load_error(folder)
    assert "directory" in str(err)


def test_unreadable_file(tmp_path, monkeypatch):
    # chmod would not stop root, so the permission error is simulated.
    def refuse(self):
        raise PermissionError(13, "Permission denied", str(self))

    path = write(tmp_path, sample_text())
    monkeypatch.setattr(Path, "read_bytes", refuse)
    err = load_error(path)
    assert "Permission denied" in str(err)


# -- failed saves leave nothing behind ------------------------------------------------------
def _with_nan(field: str) -> Motion:
    motion = parse_bvh(sample_text())
    getattr(motion, field)[1, ...] = np.nan
    return motion


@pytest.mark.parametrize("field", ["rotations", "root_translation", "local_translations"])
def test_save_with_nan_raises_and_writes_nothing(tmp_path, field):
    out = tmp_path / "out.bvh"
    with pytest.raises(MotionFormatError) as info:
        save_bvh(_with_nan(field), out)
    assert "out.bvh" in str(info.value) and "NaN" in str(info.value)
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary


def test_failed_save_keeps_the_existing_file(tmp_path):
    out = tmp_path / "out.bvh"
    save_bvh(parse_bvh(sample_text()), out)
    before = out.read_bytes()
    with pytest.raises(MotionFormatError):
        save_bvh(_with_nan("rotations"), out)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out.bvh"]


def test_save_refuses_two_rotation_channels(tmp_path):
    text = sample_text([]).replace(
        "CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 2 Xrotation Yrotation"
    )
    with pytest.raises(MotionFormatError):
        save_bvh(parse_bvh(text), tmp_path / "out.bvh")
    assert list(tmp_path.iterdir()) == []


# -- regressions found by the property and fuzz tests ---------------------------------------
def test_one_second_frame_time_is_the_slowest_rate():
    assert parse_bvh(sample_text(frame_time="1")).fps == 1.0


@pytest.mark.parametrize("frame_time", ["1000", "1e6", "1e-9", "0.0005"])
def test_frame_rate_out_of_range_is_refused(frame_time):
    with pytest.raises(MotionFormatError, match="fps"):
        parse_bvh(sample_text(frame_time=frame_time))


def test_huge_root_translation_is_refused():
    text = sample_text()
    frame_line = text.strip().splitlines()[-1].split()
    bad = text.replace(" ".join(frame_line), " ".join(["1e300", *frame_line[1:]]))
    with pytest.raises(MotionFormatError, match="out of range"):
        parse_bvh(bad)


def _chain_text(depth: int) -> str:
    rot = "CHANNELS 3 Zrotation Xrotation Yrotation\n"
    head = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n" + rot
    body = "".join(f"JOINT j{i}\n{{\nOFFSET 0 1 0\n" + rot for i in range(depth))
    frames = "MOTION\nFrames: 1\nFrame Time: 0.04\n" + " ".join(["0"] * 3 * (depth + 1))
    return head + body + "}\n" * (depth + 1) + frames + "\n"


def test_deep_nesting_is_refused_with_its_line():
    with pytest.raises(MotionFormatError, match="nested more than"):
        parse_bvh(_chain_text(MAX_DEPTH + 5))


def test_deepest_allowed_chain_round_trips_without_recursion(tmp_path):
    motion = parse_bvh(_chain_text(MAX_DEPTH - 1))
    save_bvh(motion, tmp_path / "deep.bvh")  # the writer used to recurse once per joint
    assert len(load_bvh(tmp_path / "deep.bvh").skeleton) == MAX_DEPTH


def test_non_ascii_joint_names_round_trip(tmp_path):
    text = sample_text().replace("Spine", "Rücken_背骨")
    save_bvh(parse_bvh(text), tmp_path / "out.bvh")  # used to raise UnicodeEncodeError
    assert load_bvh(tmp_path / "out.bvh").skeleton.names[1] == "Rücken_背骨"


def test_save_of_a_skeleton_not_in_depth_first_order(tmp_path):
    # Topological but not depth-first: the file lists A, B, D, C. The frame values
    # used to be written in the skeleton's order, so D's rotation landed on C.
    chans = [("Zrotation", "Xrotation", "Yrotation")] * 4
    skel = Skeleton(["A", "B", "C", "D"], [-1, 0, 0, 1], np.eye(4, 3), chans)
    rotations = euler_to_quat(np.array([[[0, 0, 0], [10, 0, 0], [0, 20, 0], [0, 0, 30]]]), "ZXY")
    save_bvh(Motion(skel, 30, np.zeros((1, 3)), rotations), tmp_path / "out.bvh")
    back = load_bvh(tmp_path / "out.bvh")
    assert back.skeleton.names == ["A", "B", "D", "C"]
    assert quat_angle_deg(back.rotations[0], rotations[0, [0, 1, 3, 2]]).max() < 1e-4
