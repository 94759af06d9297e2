"""Standard rigs for semgest's motion output: Mixamo, UE5 Mannequin, Unity Humanoid, SMPL-X.

Each rig has the joint names and hierarchy of its standard and our default skeleton's
proportions (Y up, facing +Z, centimetres, world-aligned joint frames as BVH has them):
every joint that stands for a default joint sits where the default has it, and the
standard's extra joints (spine and neck helpers, metacarpals) are spread evenly between
their neighbours. Mixamo and Unity Humanoid stand in a T-pose like the default; the UE5
Mannequin in its A-pose, arms 45 degrees down. Retargeting aligns rest poses, so a motion
keeps its *pose* on every rig: the same joint positions, whatever the rest pose.

SMPL-X is our approximate SMPL-X template (:func:`~semgest.motion.skeletons.smplx_skeleton`)
scaled to centimetres, and :func:`save_smplx_npz` writes the AMASS / BEAT2 ``.npz`` layout
(axis-angle ``poses``, ``trans`` in metres) that SMPL-X tools and
:func:`~semgest.motion.retarget.load_smplx_npz` read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semgest.errors import MotionFormatError, SemgestError
from semgest.io_utils import atomic_path
from semgest.motion.motion import Motion
from semgest.motion.retarget import retarget, to_default
from semgest.motion.rotations import quat_to_axis_angle
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import (
    JOINT_CHANNELS,
    JOINT_MAPS,
    RIG_TABLES,
    ROOT_CHANNELS,
    SMPLX_JOINTS,
    RigTable,
    default_skeleton,
    smplx_skeleton,
)

RIG_NAMES = ("default", "mixamo", "ue5", "unity-humanoid", "smplx")
A_POSE_DEG = 45.0  # the UE5 Mannequin's arms, below horizontal

# The BEAT2 layout (SMPL-X 2020 model: 300 shape and 100 expression coefficients).
SMPLX_NUM_BETAS = 300
SMPLX_NUM_EXPRESSIONS = 100
SMPLX_MODEL = "smplx2020"


# -- rig skeletons -------------------------------------------------------------------------
def rig_skeleton(name: str) -> Skeleton:
    """The skeleton of rig ``name`` (one of :data:`RIG_NAMES`), in centimetres."""
    if name == "default":
        return default_skeleton()
    if name == "smplx":
        return _scaled(smplx_skeleton(), 100.0)
    if name == "ue5":
        return _a_pose(_skeleton_from_table(RIG_TABLES[name]), ("upperarm_l", "upperarm_r"))
    if name in RIG_TABLES:
        return _skeleton_from_table(RIG_TABLES[name])
    raise SemgestError(f"unknown rig {name!r}; choose one of {', '.join(RIG_NAMES)}")


def rig_joint_map(name: str) -> dict[str, str]:
    """``{default joint: rig joint}`` for rig ``name`` (identity for ``default``)."""
    if name == "default":
        return dict(JOINT_MAPS["seg"])
    rig_skeleton(name)  # checks the name
    return dict(JOINT_MAPS[name])


def _skeleton_from_table(table: RigTable) -> Skeleton:
    default = default_skeleton()
    rest = default.rest_positions()
    names = [joint for joint, _, _ in table]
    index = {n: j for j, n in enumerate(names)}
    parents = np.array([-1 if p is None else index[p] for _, p, _ in table])
    pos = np.zeros((len(names), 3))
    for j, (_, _, stands_for) in enumerate(table):
        if stands_for is not None:
            pos[j] = rest[default.index(stands_for)]
    for j, (_, _, stands_for) in enumerate(table):
        if stands_for is None:
            pos[j] = _helper_position(j, table, parents, pos)
    offsets = pos - np.where(parents[:, None] >= 0, pos[parents], 0.0)
    ends = {
        j: default.end_sites[default.index(d)].copy()
        for j, (_, _, d) in enumerate(table)
        if d is not None and default.index(d) in default.end_sites
    }
    channels = [ROOT_CHANNELS] + [JOINT_CHANNELS] * (len(names) - 1)
    return Skeleton(names, parents, offsets, channels, ends)


def _helper_position(j: int, table: RigTable, parents: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Evenly between the parent and the next mapped joint down the helper's chain."""
    chain = [j]
    while table[chain[-1]][2] is None:
        kids = [k for k in range(len(table)) if parents[k] == chain[-1]]
        if len(kids) != 1:
            raise AssertionError(f"helper joint {table[chain[-1]][0]!r} must have one child")
        chain.append(kids[0])
    start, end = pos[parents[j]], pos[chain[-1]]
    return start + (end - start) / len(chain)


def _a_pose(skeleton: Skeleton, upper_arms: tuple[str, str]) -> Skeleton:
    """Both arms turned :data:`A_POSE_DEG` down about the forward axis at the shoulder."""
    out = skeleton.copy()
    for name in upper_arms:
        j = out.index(name)
        side = np.sign(out.rest_positions()[j, 0])  # +1 for the left arm (at +X)
        angle = np.radians(A_POSE_DEG) * -side
        c, s = np.cos(angle), np.sin(angle)
        about_forward = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for k in out.descendants(j):
            out.offsets[k] = about_forward @ out.offsets[k]
        for k in [j, *out.descendants(j)]:
            if k in out.end_sites:
                out.end_sites[k] = about_forward @ out.end_sites[k]
    return out


def _scaled(skeleton: Skeleton, factor: float) -> Skeleton:
    ends = {j: e * factor for j, e in skeleton.end_sites.items()}
    return Skeleton(skeleton.names, skeleton.parents, skeleton.offsets * factor,
                    skeleton.channels, ends)


# -- retargeting onto a rig ------------------------------------------------------------------
def to_rig(motion: Motion, name: str) -> Motion:
    """``motion`` (any known skeleton) on rig ``name``, in centimetres.

    A motion not on the default skeleton is retargeted to it first, so every rig gets the
    same pose; a motion already on exactly that rig is returned as a copy.
    """
    target = rig_skeleton(name)
    if _same_skeleton(motion.skeleton, target):
        return motion.copy()
    on_default = motion
    if not _same_skeleton(motion.skeleton, default_skeleton()):
        on_default = to_default(motion)
    if name == "default":
        return on_default
    rig_to_default = rig_joint_map(name)
    return retarget(on_default, target, {rig: d for d, rig in rig_to_default.items()})


def _same_skeleton(a: Skeleton, b: Skeleton) -> bool:
    return (
        a.names == b.names
        and np.array_equal(a.parents, b.parents)
        and np.allclose(a.offsets, b.offsets, atol=1e-6)
    )


# -- SMPL-X .npz output ----------------------------------------------------------------------
def save_smplx_npz(motion: Motion, path: str | Path) -> None:
    """Write ``motion`` (any known skeleton) as an SMPL-X ``.npz``, atomically.

    The layout is BEAT2's (AMASS-style): ``poses`` ``(T, 165)`` float32 axis-angle of the
    55 SMPL-X joints (radians, world-aligned T-pose frames, absolute hand poses),
    ``trans`` ``(T, 3)`` metres, ``betas`` (300 zeros: the mean shape), ``expressions``
    ``(T, 100)`` zeros, ``model``, ``gender`` (``neutral``) and ``mocap_frame_rate``.
    Joints the default skeleton lacks (spine2, jaw, eyes) are written at rest.
    """
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise MotionFormatError(f"an SMPL-X file must end in .npz, not {path.suffix!r}", path)
    if not (np.isfinite(motion.rotations).all() and np.isfinite(motion.root_translation).all()):
        raise MotionFormatError("motion has NaN or inf values, refusing to write", path)
    on_smplx = _on_smplx_metres(motion)
    frames = on_smplx.num_frames
    arrays = {
        "betas": np.zeros(SMPLX_NUM_BETAS, dtype=np.float32),
        "poses": quat_to_axis_angle(on_smplx.rotations).reshape(frames, -1).astype(np.float32),
        "expressions": np.zeros((frames, SMPLX_NUM_EXPRESSIONS)),
        # SMPL-X puts the pelvis at trans + the template's pelvis joint.
        "trans": on_smplx.root_translation - on_smplx.skeleton.offsets[0],
        "model": np.array(SMPLX_MODEL),
        "gender": np.array("neutral"),
        "mocap_frame_rate": _frame_rate_array(on_smplx.fps),
    }
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
    except OSError as exc:
        raise MotionFormatError(f"cannot be written ({exc.strerror or exc})", path) from None


def _on_smplx_metres(motion: Motion) -> Motion:
    """The motion on :func:`smplx_skeleton` (metres), from SMPL-X or any known skeleton."""
    smplx = smplx_skeleton()
    if motion.skeleton.names == list(SMPLX_JOINTS):  # SMPL-X already: metres or centimetres
        return retarget(motion, smplx, {n: n for n in SMPLX_JOINTS})
    on_default = to_rig(motion, "default")
    return retarget(on_default, smplx, {s: d for d, s in JOINT_MAPS["smplx"].items()})


def _frame_rate_array(fps: float) -> np.ndarray:
    """A whole rate as BEAT2 stores it (int32), any other as a float."""
    return np.array(round(fps), dtype=np.int32) if abs(fps - round(fps)) < 1e-9 else np.array(fps)


__all__ = ["RIG_NAMES", "rig_joint_map", "rig_skeleton", "save_smplx_npz", "to_rig"]
