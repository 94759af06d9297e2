"""Property test: any skeleton and motion survive ``format_bvh`` -> ``parse_bvh``.

Random trees (in any topological order, which the writer reorders depth-first), random
Euler orders and channel layouts per joint (3 rotation channels, or 6 interleaved),
random End Sites, random rotations including gimbal lock, random translations.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from semgest.motion import Motion, Skeleton
from semgest.motion.bvh import format_bvh, parse_bvh
from semgest.motion.rotations import euler_to_quat, quat_angle_deg
from semgest.motion.skeleton import POSITION_CHANNELS, ROTATION_CHANNELS

FPS = [24.0, 25.0, 30.0, 50.0, 60.0, 120.0]
NAME_CHARS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_:.-"
coordinate = st.floats(-500.0, 500.0, allow_nan=False)
angle = st.one_of(st.sampled_from([0.0, 90.0, -90.0, 180.0]), st.floats(-360.0, 360.0))


@st.composite
def joint_channels(draw) -> tuple[str, ...]:
    rotations = draw(st.permutations(ROTATION_CHANNELS))
    if not draw(st.booleans()):
        return tuple(rotations)
    # Six channels: positions and rotations interleaved; rotations keep their Euler order.
    slots = sorted(draw(st.lists(st.integers(0, 5), min_size=3, max_size=3, unique=True)))
    positions = iter(draw(st.permutations(POSITION_CHANNELS)))
    rots = iter(rotations)
    return tuple(next(positions) if k in slots else next(rots) for k in range(6))


@st.composite
def skeletons(draw) -> Skeleton:
    n = draw(st.integers(1, 7))
    parents = [-1] + [draw(st.integers(0, j - 1)) for j in range(1, n)]
    names = draw(
        st.lists(st.text(NAME_CHARS, min_size=1, max_size=8), min_size=n, max_size=n, unique=True)
    )
    offsets = [draw(st.tuples(coordinate, coordinate, coordinate)) for _ in range(n)]
    channels = [draw(joint_channels()) for _ in range(n)]
    with_end = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    ends = {
        j: np.array(draw(st.tuples(coordinate, coordinate, coordinate)))
        for j in range(n)
        if with_end[j]
    }
    return Skeleton(names, parents, offsets, channels, ends)


@st.composite
def motions(draw) -> Motion:
    skel = draw(skeletons())
    n_frames, n_joints = draw(st.integers(0, 4)), len(skel)
    angles = np.array(
        draw(st.lists(angle, min_size=n_frames * n_joints * 3, max_size=n_frames * n_joints * 3))
    )
    angles = angles.reshape(n_frames, n_joints, 3)
    rotations = np.stack(
        [euler_to_quat(angles[:, j], skel.rotation_order(j)) for j in range(n_joints)], axis=1
    ).reshape(n_frames, n_joints, 4)
    moved = np.array(
        draw(
            st.lists(coordinate, min_size=n_frames * n_joints * 3, max_size=n_frames * n_joints * 3)
        )
    )
    trans = np.broadcast_to(skel.offsets, (n_frames, n_joints, 3)).copy()
    for j in range(n_joints):
        if skel.has_position(j):  # joints without position channels sit at their offset
            trans[:, j] = moved.reshape(n_frames, n_joints, 3)[:, j]
    local = trans if any(skel.has_position(j) for j in range(1, n_joints)) else None
    return Motion(skel, draw(st.sampled_from(FPS)), trans[:, 0], rotations, local)


def by_name(motion: Motion, names: list[str]) -> np.ndarray:
    """Joint indices of ``motion`` in the order of ``names``."""
    return np.array([motion.skeleton.index(n) for n in names], dtype=int)


@settings(max_examples=80, deadline=None)
@given(motions())
def test_format_parse_round_trip(motion):
    back = parse_bvh(format_bvh(motion))
    skel, names = motion.skeleton, motion.skeleton.names
    order = by_name(back, names)
    assert sorted(back.skeleton.names) == sorted(names)
    assert back.num_frames == motion.num_frames and back.fps == motion.fps
    parent_names = [back.skeleton.names[p] if p >= 0 else None for p in back.skeleton.parents]
    for j, name in enumerate(names):
        expected_parent = names[skel.parents[j]] if skel.parents[j] >= 0 else None
        assert parent_names[order[j]] == expected_parent, name
        assert back.skeleton.channels[order[j]] == skel.channels[j], name
    expected_offsets = skel.offsets.copy()
    if skel.has_position(0):  # the root's position channels are absolute: OFFSET 0 0 0
        expected_offsets[0] = 0.0
    np.testing.assert_allclose(back.skeleton.offsets[order], expected_offsets, atol=1e-6)
    ends = {names[j]: v for j, v in skel.end_sites.items()}
    back_ends = {back.skeleton.names[j]: v for j, v in back.skeleton.end_sites.items()}
    assert ends.keys() == back_ends.keys()
    for name, offset in ends.items():
        np.testing.assert_allclose(back_ends[name], offset, atol=1e-6)
    angle_deg = quat_angle_deg(motion.rotations, back.rotations[:, order])
    assert angle_deg.max(initial=0.0) < 1e-4
    np.testing.assert_allclose(
        back.joint_translations()[:, order], motion.joint_translations(), atol=1e-5
    )
    np.testing.assert_allclose(back.positions()[:, order], motion.positions(), atol=1e-3)
