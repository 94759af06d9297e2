"""The parts derived from a skeleton, the camera, and the 2D hull."""

from __future__ import annotations

import numpy as np

from semgest.motion import Motion, Skeleton
from semgest.render.camera import MARGINS, fit_camera
from semgest.render.figure import CENTRE, LEFT, RIGHT, build_figure
from semgest.render.raster import convex_hull


def test_sides_from_names_and_from_geometry_agree(humanoid):
    from semgest.render.figure import _sides

    for named in (True, False):
        motion = humanoid(fingers=False, named_sides=named)
        mean = motion.positions().mean(axis=0)
        side = _sides(motion.skeleton.names, motion.skeleton.parents, mean, 170.0)
        names = motion.skeleton.names
        left, right = ("Left", "Right") if named else ("A", "B")
        expected = [LEFT if n.startswith(left) else RIGHT if n.startswith(right) else CENTRE
                    for n in names]
        assert side[: len(names)].tolist() == expected


def test_thumb_is_the_finger_rooted_nearest_the_wrist(humanoid):
    from semgest.render.figure import _thumb_points

    motion = humanoid()
    skel = motion.skeleton
    renamed = [n.replace("Thumb", "Digit0") for n in skel.names]  # no name to go by
    points = motion.positions()
    thumb = _thumb_points(skel.parents, skel.finger_mask, points, renamed)
    assert sorted(np.array(skel.names)[thumb]) == sorted(
        n for n in skel.names if "Thumb" in n
    )


def test_figure_parts(humanoid):
    motion = humanoid()
    fig = build_figure(motion)
    names = motion.skeleton.names
    n_joints = len(names)
    assert fig.points.shape[0] == motion.num_frames and fig.points.shape[1] > n_joints
    assert len(fig.segments) == len(fig.radii) == len(fig.colors) == len(fig.detail)
    # Finger bones are thin and marked as detail; palms and torso plates exist.
    finger_bones = fig.detail
    assert finger_bones.any() and (fig.radii[finger_bones].max() < fig.radii[~finger_bones].min())
    assert sum(p.detail for p in fig.plates) == 2  # two palms
    assert sum(not p.detail for p in fig.plates) == 2  # chest and pelvis
    # Legs are left out of the upper view; the head top End Site is not a bone.
    assert fig.legs[names.index("LeftKnee")] and not fig.legs[names.index("LeftElbow")]
    head_top = n_joints + sorted(motion.skeleton.end_sites).index(names.index("Head"))
    assert head_top not in fig.segments


def test_a_root_on_the_floor_carrying_the_hips_is_not_drawn(humanoid):
    base = humanoid(fingers=False)
    skel = base.skeleton
    names = ["Ground", *skel.names]
    parents = [-1, *(p + 1 for p in skel.parents)]
    offsets = [[0, 0, 0], *skel.offsets]
    channels = [skel.channels[0], *skel.channels]
    ends = {j + 1: v for j, v in skel.end_sites.items()}
    carried = Skeleton(names, parents, offsets, channels, ends)
    rot = np.concatenate([np.tile([0, 0, 0, 1.0], (base.num_frames, 1, 1)), base.rotations], 1)
    motion = Motion(carried, base.fps, np.zeros((base.num_frames, 3)), rot)
    fig = build_figure(motion)
    assert 0 not in fig.segments and not fig.body[0]
    assert fig.pelvis == names.index("Hips")


def test_camera_sees_the_front_with_left_on_the_right():
    points = np.array([[-50.0, 0, 0], [50, 0, 0], [0, 180, 0], [0, 90, 30]])
    cam = fit_camera(points, (400, 300))
    px, depth = cam.project(points)
    assert px[1, 0] > px[0, 0]  # +X (the character's left) is on the viewer's right
    assert px[2, 1] < px[0, 1]  # up is up
    assert depth[3] < depth[0]  # +Z (the character's front) faces the camera
    assert px[:, 0].min() >= MARGINS["left"] * 400 - 1e-6
    assert px[:, 0].max() <= (1 - MARGINS["right"]) * 400 + 1e-6
    assert px[:, 1].min() >= MARGINS["top"] * 300 - 1e-6
    assert px[:, 1].max() <= (1 - MARGINS["bottom"]) * 300 + 1e-6
    scaled = cam.scaled(2)
    assert np.allclose(scaled.project(points)[0], 2 * px)


def test_convex_hull():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.8]])
    hull = convex_hull(square)
    assert len(hull) == 4 and {tuple(p) for p in hull.tolist()} == {(0, 0), (1, 0), (1, 1), (0, 1)}
    assert len(convex_hull(np.array([[3.0, 4.0]]))) == 1
