"""Rendered frames: size, content, screen geometry, colours, compare mode, captions."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.errors import SemgestError
from semgest.motion import Motion, Skeleton, load_bvh
from semgest.render import FrameRenderer, render_frames


def test_frames_have_the_requested_size_and_show_a_character(humanoid, pixels):
    images = render_frames(humanoid(), [0, 15, 29], size=(320, 240))
    assert [im.size for im in images] == [(320, 240)] * 3
    for im in images:
        mask = pixels.drawn(im)
        assert 0.03 < mask.mean() < 0.6
        rows = np.flatnonzero(mask.any(axis=1))
        assert rows.max() - rows.min() > 0.6 * im.height  # framed to fill the height


def test_upper_view_crops_the_legs_and_full_view_shows_the_feet(humanoid, pixels):
    motion = humanoid()
    upper = render_frames(motion, [0], size=(200, 200))[0]
    full = render_frames(motion, [0], size=(200, 200), view="full")[0]
    def limbs(im):
        return pixels.blue(im) | pixels.red(im)
    assert limbs(upper)[-1].any()  # legs run off the bottom edge
    feet = np.flatnonzero(limbs(full).any(axis=1)).max()
    assert 150 < feet < 190  # feet stand inside the frame, above the caption margin
    def torso_pixels(view):
        panel = FrameRenderer(motion, view=view).panels[0]
        head, hips = motion.skeleton.index("Head"), motion.skeleton.index("Hips")
        px, _ = panel.camera.project(panel.figure.points[0, [head, hips]])
        return np.linalg.norm(px[0] - px[1])
    assert torso_pixels("upper") > 1.3 * torso_pixels("full")  # the upper view is closer


def test_moving_along_plus_x_moves_the_character_right_on_screen(humanoid, pixels):
    first, last = render_frames(humanoid(walk_x=60.0), [0, 29], size=(256, 256))
    assert pixels.centroid_x(pixels.drawn(last)) > pixels.centroid_x(pixels.drawn(first)) + 20


@pytest.mark.parametrize("named_sides", [True, False])
def test_the_characters_left_appears_on_the_viewers_right(humanoid, pixels, named_sides):
    image = render_frames(humanoid(fingers=False, named_sides=named_sides), [0])[0]
    left, right = pixels.blue(image), pixels.red(image)
    assert left.sum() > 500 and right.sum() > 500
    assert pixels.centroid_x(left) > image.width / 2 > pixels.centroid_x(right)


def test_fingers_are_drawn_in_their_own_colour(humanoid, pixels):
    with_fingers = render_frames(humanoid(fingers=True), [10])[0]
    without = render_frames(humanoid(fingers=False), [10])[0]
    assert pixels.finger(with_fingers).sum() > 300
    assert pixels.finger(without).sum() == 0


def test_compare_mode_puts_a_second_character_beside_the_first(humanoid, pixels):
    image = render_frames(humanoid(), [5], compare=humanoid(fingers=False), size=(200, 180))[0]
    assert image.size == (400, 180)
    mask = pixels.drawn(image)
    left_half, right_half = mask[:, 10:190], mask[:, 210:390]
    assert left_half.mean() > 0.03 and right_half.mean() > 0.03
    assert pixels.finger(image)[:, :200].sum() > 0 and pixels.finger(image)[:, 200:].sum() == 0


def test_compare_motion_is_matched_by_time_and_holds_its_last_frame(humanoid):
    short = humanoid(frames=10)
    renderer = FrameRenderer(humanoid(frames=30), compare=short)
    assert renderer.panels[1].frame_at(0.2) == 6
    assert renderer.panels[1].frame_at(0.9) == 9


def test_captions_show_only_while_active(humanoid):
    motion = humanoid()
    captions = [(0.0, 0.5, "hello world")]
    plain, active, over = (
        np.asarray(im, dtype=np.int64)
        for im in [
            render_frames(motion, [0])[0],
            render_frames(motion, [0], captions=captions)[0],
            render_frames(motion, [20], captions=captions)[0],
        ]
    )
    bottom = slice(int(0.85 * plain.shape[0]), None)
    assert np.abs(active[bottom] - plain[bottom]).sum() > 1000
    later = np.asarray(render_frames(motion, [20])[0], dtype=np.int64)
    assert np.array_equal(over, later)


def test_title_and_labels_are_drawn_at_the_top(humanoid):
    motion = humanoid()
    plain = np.asarray(render_frames(motion, [0])[0], dtype=np.int64)
    titled = np.asarray(render_frames(motion, [0], title="A title", labels=["ours"])[0],
                        dtype=np.int64)
    assert np.abs(titled[:60] - plain[:60]).sum() > 1000


def test_framing_is_fixed_for_the_whole_clip(humanoid):
    motion = humanoid()
    alone = np.asarray(render_frames(motion, [12])[0])
    among = np.asarray(render_frames(motion, [0, 12, 29])[1])
    assert np.array_equal(alone, among)


def test_nearer_parts_are_brighter(humanoid, pixels):
    motion = humanoid(fingers=False)
    toward = motion.copy()
    toward.root_translation[:, 2] += np.linspace(0, 40, motion.num_frames)
    renderer = FrameRenderer(toward)
    far, near = renderer.render(0), renderer.render(motion.num_frames - 1)
    def brightness(im):
        return np.asarray(im, dtype=np.float64)[pixels.blue(im)].mean()
    assert brightness(near) > brightness(far)


def test_a_skeleton_without_end_sites_or_names_renders(pixels):
    skel = Skeleton(["a", "b", "c", "d"], [-1, 0, 1, 2],
                    [[0, 0, 0], [0, 30, 0], [0, 30, 0], [10, 20, 0]], [("Xrotation",)] * 4)
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (3, 4, 1))
    motion = Motion(skel, 30.0, np.zeros((3, 3)), rot)
    for view in ("upper", "full"):
        image = render_frames(motion, [1], size=(120, 120), view=view)[0]
        assert pixels.drawn(image).mean() > 0.01


def test_bad_arguments_raise_semgest_errors(humanoid):
    motion = humanoid()
    with pytest.raises(SemgestError, match="frame 30"):
        render_frames(motion, [30])
    with pytest.raises(SemgestError, match="view"):
        render_frames(motion, [0], view="side")
    with pytest.raises(SemgestError, match="caption 0"):
        render_frames(motion, [0], captions=[(1.0, "x")])
    with pytest.raises(SemgestError, match="before it starts"):
        render_frames(motion, [0], captions=[(2.0, 1.0, "x")])
    with pytest.raises(SemgestError, match="size"):
        render_frames(motion, [0], size=(10, 640))


# -- real clips ------------------------------------------------------------------------------
def test_real_seg_clip_shows_fingers_and_thumb(seg_dir, pixels):
    motion = load_bvh(seg_dir / "bvh" / "THUMB_UP-1.bvh")
    image = render_frames(motion, [100])[0]
    rgb = np.asarray(image, dtype=np.int64)
    r, g, b = np.moveaxis(rgb, -1, 0)
    thumb = (r > 150) & (r - g > 80) & (g - b > 30)  # orange, distinct from gold fingers
    assert pixels.finger(image).sum() > 300
    assert thumb.sum() > 20


def test_real_bandai_clip_has_no_floor_bone_and_no_fingers(bandai_dir, pixels):
    motion = load_bvh(bandai_dir / "dataset-1_bye_normal_001.bvh")
    renderer = FrameRenderer(motion)
    assert 0 not in renderer.panels[0].figure.segments  # joint_Root on the floor is no bone
    image = renderer.render(40)
    assert pixels.finger(image).sum() == 0
    assert pixels.drawn(image).mean() > 0.05


def test_compare_draws_both_motions_through_one_camera(humanoid):
    """A character twice as large is drawn twice as large beside the other, not refitted."""
    small = humanoid()
    large = small.copy()
    large.skeleton = small.skeleton.copy()
    large.skeleton.offsets = small.skeleton.offsets * 2.0
    large.root_translation = small.root_translation * 2.0
    renderer = FrameRenderer(small, compare=large, view="full", size=(200, 200))
    heights = []
    for panel in renderer.panels:
        head, hips = panel.motion.skeleton.index("Head"), panel.motion.skeleton.index("Hips")
        px, _ = panel.camera.project(panel.figure.points[0, [head, hips]])
        heights.append(np.linalg.norm(px[0] - px[1]))
    assert heights[1] == pytest.approx(2.0 * heights[0], rel=0.15)
