"""A small synthetic humanoid (with or without fingers) and pixel classifiers for the
render tests."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.motion import Motion, Skeleton

ROOT = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT = ("Zrotation", "Xrotation", "Yrotation")
FINGERS = {  # base offset from the wrist (left hand; x is mirrored for the right)
    "Thumb": (2.5, -1.0, 2.5),
    "Index": (9.0, 0.0, 2.5),
    "Middle": (9.5, 0.0, 0.7),
    "Ring": (9.0, 0.0, -1.2),
    "Pinky": (8.5, 0.0, -3.0),
}


def _joints(fingers: bool) -> tuple[list[tuple], dict[str, tuple]]:
    joints = [
        ("Hips", None, (0.0, 95.0, 0.0)),
        ("Spine", "Hips", (0.0, 20.0, 0.0)),
        ("Chest", "Spine", (0.0, 25.0, 0.0)),
        ("Neck", "Chest", (0.0, 15.0, 0.0)),
        ("Head", "Neck", (0.0, 10.0, 0.0)),
    ]
    ends = {"Head": (0.0, 18.0, 0.0)}
    for side, s in (("Left", 1.0), ("Right", -1.0)):
        joints += [
            (f"{side}Collar", "Chest", (3 * s, 10.0, 0.0)),
            (f"{side}Shoulder", f"{side}Collar", (13 * s, 0.0, 0.0)),
            (f"{side}Elbow", f"{side}Shoulder", (28 * s, 0.0, 0.0)),
            (f"{side}Wrist", f"{side}Elbow", (25 * s, 0.0, 0.0)),
        ]
        if fingers:
            for finger, (x, y, z) in FINGERS.items():
                joints += [
                    (f"{side}{finger}1", f"{side}Wrist", (x * s, y, z)),
                    (f"{side}{finger}2", f"{side}{finger}1", (4.0 * s, 0.0, 0.0)),
                    (f"{side}{finger}3", f"{side}{finger}2", (2.5 * s, 0.0, 0.0)),
                ]
                ends[f"{side}{finger}3"] = (2.0 * s, 0.0, 0.0)
        else:
            ends[f"{side}Wrist"] = (8.0 * s, 0.0, 0.0)
        joints += [
            (f"{side}Hip", "Hips", (9 * s, -3.0, 0.0)),
            (f"{side}Knee", f"{side}Hip", (0.0, -42.0, 0.0)),
            (f"{side}Ankle", f"{side}Knee", (0.0, -42.0, 0.0)),
        ]
        ends[f"{side}Ankle"] = (0.0, -6.0, 12.0)
    return joints, ends


def make_skeleton(fingers: bool = True, named_sides: bool = True) -> Skeleton:
    joints, ends = _joints(fingers)
    names = [j[0] for j in joints]
    index = {n: k for k, n in enumerate(names)}
    parents = [-1 if p is None else index[p] for _, p, _ in joints]
    channels = [ROOT] + [JOINT] * (len(joints) - 1)
    end_sites = {index[n]: np.array(v) for n, v in ends.items()}
    if not named_sides:  # sides must then be found from geometry
        names = [n.replace("Left", "A").replace("Right", "B") for n in names]
    return Skeleton(names, parents, [j[2] for j in joints], channels, end_sites)


def quat_z(angle: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) for rotations about +Z by ``angle`` radians."""
    angle = np.asarray(angle, dtype=np.float64)
    q = np.zeros((*angle.shape, 4))
    q[..., 2], q[..., 3] = np.sin(angle / 2), np.cos(angle / 2)
    return q


def make_motion(frames: int = 30, fps: float = 30.0, fingers: bool = True,
                named_sides: bool = True, walk_x: float = 0.0) -> Motion:
    """Arms lowered into an A-pose, elbows waving; the root moves ``walk_x`` cm along +X."""
    skel = make_skeleton(fingers, named_sides)
    rot = np.zeros((frames, len(skel), 4))
    rot[..., 3] = 1.0
    t = np.arange(frames) / fps
    for side, s in (("Left", 1.0), ("Right", -1.0)):
        prefix = side if named_sides else {"Left": "A", "Right": "B"}[side]
        rot[:, skel.index(f"{prefix}Shoulder")] = quat_z(np.full(frames, -1.1 * s))
        rot[:, skel.index(f"{prefix}Elbow")] = quat_z(0.6 * s * (1 + np.sin(2 * np.pi * t)))
    root = np.tile([0.0, 95.0, 0.0], (frames, 1))
    root[:, 0] += np.linspace(0.0, walk_x, frames)
    return Motion(skel, fps, root, rot)


@pytest.fixture
def humanoid():
    return make_motion


# -- pixel classes ----------------------------------------------------------------------------
def as_array(image) -> np.ndarray:
    return np.asarray(image.convert("RGB")).astype(np.int64)


def drawn_mask(image) -> np.ndarray:
    """Pixels that differ from the background (whose colour only varies by row)."""
    rgb = as_array(image)
    return np.abs(rgb - rgb[:, :1]).sum(axis=-1) > 40


def finger_mask(image) -> np.ndarray:
    """Warm gold/orange: the finger colours (limbs are blue, red or grey)."""
    r, g, b = np.moveaxis(as_array(image), -1, 0)
    return (r > 150) & (r - b > 90) & (g - b > 30)


def blue_mask(image) -> np.ndarray:
    r, _, b = np.moveaxis(as_array(image), -1, 0)
    return (b - r > 60) & (b > 120)


def red_mask(image) -> np.ndarray:
    r, g, b = np.moveaxis(as_array(image), -1, 0)
    return (r - g > 60) & (b - g > -5) & (r > 120)


def centroid_x(mask: np.ndarray) -> float:
    return float(np.nonzero(mask)[1].mean())


@pytest.fixture
def pixels():
    """The classifiers above, as a namespace for tests."""
    import types

    return types.SimpleNamespace(
        drawn=drawn_mask, finger=finger_mask, blue=blue_mask, red=red_mask, centroid_x=centroid_x
    )
