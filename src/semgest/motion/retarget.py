"""Retargeting motion between skeletons with different rest poses, and motion loading.

Rotation retargeting: for every mapped joint the target's *global* rotation is the
source's global rotation times a fixed rest alignment ``A`` (``G_tgt = G_src @ A``).
``A`` takes the target's rest bone directions onto the source's (both from zero-rotation
forward kinematics), so a source in its own rest pose, whatever that is (T-pose, A-pose,
Bandai's bones-along-X), turns the target into the same shape. Global rotations are then
turned back into the target's local rotations. Unmapped target joints keep a neutral
local pose (a relaxed hand for fingers).

How ``A`` is found per joint:

* two or more non-parallel bone directions (a branching joint: hips, chest, wrist):
  the best rotation between the two sets (Kabsch), which also fixes the twist;
* a single direction (a chain joint): the smallest rotation from the parent's alignment
  that fixes the bone direction, so twist is inherited down a chain. A bone that points
  the opposite way is first turned half-way round about the body's forward axis (a limb
  swung through the frontal plane), since the smallest rotation is ambiguous there;
* no direction (nothing to aim at): the parent's alignment.

Rigs whose rest pose is not a standing pose (Bandai's: every bone along its local X) bake
their joint orientations into the animation; for them the twist of spine, collar and leg
joints is corrected by quarter turns taken from the motion (:func:`_rig_twist`). Joint
positions never depend on twist: only the local rotations written out do.
"""

from __future__ import annotations

import math
import re
import zipfile
import zlib
from pathlib import Path

import numpy as np

from semgest.errors import MotionFormatError, SemgestError
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import (
    SMPLX_JOINTS,
    default_skeleton,
    detect_skeleton,
    joint_map_for,
    neutral_pose,
    smplx_skeleton,
)

_FORWARD = np.array([0.0, 0.0, 1.0])  # the target's facing direction (Y up, facing +Z)
_SIDEWAYS = np.array([1.0, 0.0, 0.0])
_OPPOSITE_DEG = 150.0  # beyond this a bone counts as pointing the opposite way
_EPS = 1e-9
_ARM_WORDS = re.compile(r"shoulder|elbow|wrist|arm|hand", re.IGNORECASE)


# -- public API ----------------------------------------------------------------------------
def retarget(
    motion: Motion, target: Skeleton | None = None, joint_map: dict[str, str] | None = None
) -> Motion:
    """``motion`` on the ``target`` skeleton (default: :func:`default_skeleton`).

    ``joint_map`` maps target joint names to source joint names; by default it is the map
    of the source skeleton found by :func:`~semgest.motion.skeletons.detect_skeleton`.
    The root translation is scaled by the ratio of hip heights (:func:`size_ratio`), which
    also converts units (SMPL-X metres to the default skeleton's centimetres). The frame
    rate is kept; resample with :meth:`Motion.resample`.
    """
    target = default_skeleton() if target is None else target
    if not (np.isfinite(motion.rotations).all() and np.isfinite(motion.root_translation).all()):
        raise SemgestError("motion has NaN or inf values; cannot retarget it")
    if joint_map is None:
        joint_map = joint_map_for(motion.skeleton)
    pairs = resolve_joint_map(joint_map, motion.skeleton, target)
    src_glob, src_pos = motion.forward_kinematics()
    align = rest_alignment(motion.skeleton, target, pairs, src_glob)
    tgt_glob = _target_globals(src_glob, align, pairs, target)
    local = _to_local(tgt_glob, target.parents)
    root = src_pos[:, pairs[0]] * size_ratio(motion.skeleton, target, pairs)
    return Motion(target, motion.fps, root, matrix_to_quat(local))


def to_default(motion: Motion) -> Motion:
    """Retarget a motion of any known skeleton (SeG, BEAT, ZEGGS, Bandai, SMPL-X) to ours."""
    return retarget(motion, default_skeleton(), joint_map_for(motion.skeleton))


# -- joint maps ----------------------------------------------------------------------------
def resolve_joint_map(
    joint_map: dict[str, str], source: Skeleton, target: Skeleton
) -> dict[int, int]:
    """``{target joint index: source joint index}``, checking both sets of names."""
    bad_target = [t for t in joint_map if target.get(t) is None]
    if bad_target:
        raise SemgestError(f"joint map names {bad_target[0]!r}, not a joint of the target")
    bad_source = [s for s in joint_map.values() if source.get(s) is None]
    if bad_source:
        raise SemgestError(
            f"joint map needs source joint {bad_source[0]!r}, which the skeleton lacks"
        )
    pairs = {target.index(t): source.index(s) for t, s in joint_map.items()}
    if 0 not in pairs:
        raise SemgestError(f"joint map must map the target root {target.names[0]!r}")
    return pairs


# -- rest alignment ------------------------------------------------------------------------
def rest_alignment(
    source: Skeleton, target: Skeleton, pairs: dict[int, int], src_glob: np.ndarray | None = None
) -> np.ndarray:
    """Per target joint, the rotation ``A [J, 3, 3]`` with ``A @ target dir = source dir``.

    With ``src_glob``, the source motion's global rotations ``[T, J, 3, 3]``, the twist of
    chain joints is taken from the motion for rigs whose rest pose is not standing (see
    :func:`_rig_twist`).
    """
    src_rest, tgt_rest = source.rest_positions(), target.rest_positions()
    from_motion = src_glob is not None and not _rest_pose_is_standing(source, target, pairs)
    neutral = quat_to_matrix(neutral_pose(target))
    glob = np.empty((0 if src_glob is None else src_glob.shape[0], len(target), 3, 3))
    align = np.tile(np.eye(3), (len(target), 1, 1))
    for j in range(len(target)):
        parent = align[target.parents[j]] if j > 0 else np.eye(3)
        us, vs = _direction_pairs(j, source, target, pairs, src_rest, tgt_rest)
        if len(us) >= 2 and _spans_plane(us):
            align[j] = _best_rotation(us, vs)
        elif len(us) >= 1:  # one direction, or several along one line
            align[j] = _swing(parent, us[0], vs[0])
            if from_motion and not _ARM_WORDS.search(target.names[j]):
                parent_glob = glob[:, target.parents[j]] if j > 0 else np.eye(3)
                local = np.swapaxes(parent_glob, -1, -2) @ src_glob[:, pairs[j]]
                align[j] = align[j] @ _rig_twist(local, align[j], us[0])
        else:  # unmapped, or nothing to aim at
            align[j] = parent
        if from_motion:
            glob[:, j] = _target_global(j, glob, src_glob, align, pairs, target, neutral)
    return align


def _direction_pairs(j, source, target, pairs, src_rest, tgt_rest):
    """Unit bone directions out of target joint ``j`` and of its source joint, paired."""
    if j not in pairs:
        return np.zeros((0, 3)), np.zeros((0, 3))
    s = pairs[j]
    us, vs = [], []
    for c in _nearest_mapped_descendants(target, j, pairs):
        _append_pair(us, vs, tgt_rest[c] - tgt_rest[j], src_rest[pairs[c]] - src_rest[s])
    if not us:  # nothing mapped below: aim at the end site or the unmapped children
        u = _leaf_direction(target, j, tgt_rest)
        v = _leaf_direction(source, s, src_rest)
        if u is not None and v is not None:
            _append_pair(us, vs, u, v)
    return np.array(us).reshape(-1, 3), np.array(vs).reshape(-1, 3)


def _append_pair(us: list, vs: list, u: np.ndarray, v: np.ndarray) -> None:
    nu, nv = np.linalg.norm(u), np.linalg.norm(v)
    if nu > _EPS and nv > _EPS:  # a zero-length bone has no direction
        us.append(u / nu)
        vs.append(v / nv)


def _nearest_mapped_descendants(skel: Skeleton, j: int, pairs: dict[int, int]) -> list[int]:
    """The first mapped joint down each child branch of ``j``."""
    found = []
    stack = list(reversed(skel.children(j)))
    while stack:
        c = stack.pop()
        if c in pairs:
            found.append(c)
        else:
            stack.extend(reversed(skel.children(c)))
    return found


def _leaf_direction(skel: Skeleton, j: int, rest: np.ndarray) -> np.ndarray | None:
    if j in skel.end_sites:
        return np.asarray(skel.end_sites[j], dtype=float)
    kids = skel.children(j)
    if kids:
        return rest[kids].mean(axis=0) - rest[j]
    return None


def _spans_plane(us: np.ndarray) -> bool:
    sv = np.linalg.svd(us, compute_uv=False)
    return sv[1] > 1e-2 * sv[0]


def _best_rotation(us: np.ndarray, vs: np.ndarray) -> np.ndarray:
    """The rotation ``R`` minimising ``sum |R u - v|^2`` (Kabsch), a proper rotation."""
    u_, _, vt = np.linalg.svd(us.T @ vs)
    d = np.sign(np.linalg.det(vt.T @ u_.T)) or 1.0
    return vt.T @ np.diag([1.0, 1.0, d]) @ u_.T


def _swing(base: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The rotation closest to ``base`` that takes ``u`` onto ``v``."""
    w = base @ u
    if np.degrees(np.arccos(np.clip(w @ v, -1.0, 1.0))) > _OPPOSITE_DEG:
        base = _half_turn(_flip_axis(base, v)) @ base
        w = base @ u
    return _shortest_arc(w, v) @ base


def _flip_axis(base: np.ndarray, v: np.ndarray) -> np.ndarray:
    for axis in (base @ _FORWARD, base @ _SIDEWAYS):
        perp = axis - (axis @ v) * v
        if np.linalg.norm(perp) > 0.1:
            return perp / np.linalg.norm(perp)
    raise AssertionError("two orthogonal axes cannot both be parallel to one direction")


def _half_turn(axis: np.ndarray) -> np.ndarray:
    return 2.0 * np.outer(axis, axis) - np.eye(3)


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    axis = np.cross(a, b)
    sin, cos = np.linalg.norm(axis), float(np.clip(a @ b, -1.0, 1.0))
    if sin < _EPS:
        return np.eye(3)  # parallel (the opposite case was turned round before)
    rotvec = axis / sin * np.arctan2(sin, cos)
    return quat_to_matrix(axis_angle_to_quat(rotvec))


# -- rigs whose rest pose says nothing about twist ------------------------------------------
def _rest_pose_is_standing(source: Skeleton, target: Skeleton, pairs: dict[int, int]) -> bool:
    """Whether the source's rest pose stands upright like the target's (head up, feet down).

    Some rigs (Bandai's) have every bone along its local X axis at rest and keep their real
    joint orientations in the animation; their rest pose fixes bone directions but not the
    twist of a chain joint, which must then come from the motion.
    """
    src, tgt = source.rest_positions(), target.rest_positions()
    root = src[pairs[0]]
    top = max(pairs, key=lambda j: tgt[j, 1])
    up = src[pairs[top]] - root
    standing = bool(up[1] > 0.7 * np.linalg.norm(up))
    below = [j for j in pairs if tgt[j, 1] < tgt[0, 1] - _EPS]
    if below:  # legs mapped: they must hang down too
        down = src[pairs[min(below, key=lambda j: tgt[j, 1])]] - root
        standing &= bool(-down[1] > 0.7 * np.linalg.norm(down))
    return standing


def _rig_twist(local: np.ndarray, align_j: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The quarter turn about the bone ``axis`` that best straightens the joint's motion.

    A rig's joint orientations differ by axis swaps (multiples of 90 degrees about the
    bone), while the average twist of a spine, collar or leg joint over a clip stays well
    under 45 degrees; so the twist that makes the target's local rotations closest to
    identity on average, rounded to a quarter turn, recovers the rig's convention without
    removing real motion. Arm joints are left alone: upper-arm rotation and pronation are
    large and vary from clip to clip, so a quarter turn could not be told from real twist.
    """
    return _quarter_turn_twist(np.mean(local, axis=0) @ align_j, axis)


def _quarter_turn_twist(mean_local: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """``R_axis(k * 90 deg)`` that maximises ``trace(mean_local @ R)``, i.e. the smallest angle."""
    skew = np.cross(np.eye(3), axis)  # [axis]_x, so that R = cI + s[axis]_x + (1-c) a a^T
    b = np.trace(mean_local) - axis @ mean_local @ axis
    c = np.trace(mean_local @ skew)
    quarter = np.round(np.arctan2(c, b) / (np.pi / 2)) * (np.pi / 2)
    return quat_to_matrix(axis_angle_to_quat(axis * quarter))


# -- applying it ---------------------------------------------------------------------------
def _target_globals(src_glob, align, pairs, target: Skeleton) -> np.ndarray:
    neutral = quat_to_matrix(neutral_pose(target))
    out = np.empty((src_glob.shape[0], len(target), 3, 3))
    for j in range(len(target)):
        out[:, j] = _target_global(j, out, src_glob, align, pairs, target, neutral)
    return out


def _target_global(j, out, src_glob, align, pairs, target, neutral) -> np.ndarray:
    """Joint ``j``'s global rotations: the source's re-aligned, or the parent's plus neutral."""
    if j in pairs:
        return src_glob[:, pairs[j]] @ align[j]
    return out[:, target.parents[j]] @ neutral[j]


def _to_local(glob: np.ndarray, parents: np.ndarray) -> np.ndarray:
    local = glob.copy()
    for j in range(1, glob.shape[1]):
        local[:, j] = np.swapaxes(glob[:, parents[j]], -1, -2) @ glob[:, j]
    return local


def size_ratio(source: Skeleton, target: Skeleton, pairs: dict[int, int]) -> float:
    """Target over source size: the ratio of hip heights, which also converts units.

    Hip height is measured with both skeletons standing in the *target's* rest pose (the
    source posed by the inverse rest alignment), because a source rest pose need not be
    standing (Bandai's bones all point along +X). It is the height of the root above the
    lowest mapped joint (the toes). Without mapped joints below the root (an upper-body
    skeleton), the ratio of the lengths of all mapped bones.
    """
    tgt = target.rest_positions()
    src = _posed_like_target(source, target, pairs)
    below = [j for j in pairs if tgt[j, 1] < tgt[0, 1] - _EPS]
    if below:
        low = min(below, key=lambda j: tgt[j, 1])
        tgt_size, src_size = tgt[0, 1] - tgt[low, 1], src[pairs[0], 1] - src[pairs[low], 1]
    else:
        bones = [(a, j) for j in pairs if (a := _mapped_ancestor(target, j, pairs)) is not None]
        tgt_size = sum(np.linalg.norm(tgt[j] - tgt[a]) for a, j in bones)
        src_size = sum(np.linalg.norm(src[pairs[j]] - src[pairs[a]]) for a, j in bones)
    return float(tgt_size / src_size) if src_size > _EPS and tgt_size > _EPS else 1.0


def _posed_like_target(source: Skeleton, target: Skeleton, pairs: dict[int, int]) -> np.ndarray:
    """Source joint positions ``[J, 3]`` in the pose that retargets to the target's rest."""
    align = rest_alignment(source, target, pairs)
    glob = np.tile(np.eye(3), (len(source), 1, 1))
    mapped = {s: t for t, s in pairs.items()}
    pos = np.zeros((len(source), 3))
    for s in range(len(source)):
        p = source.parents[s]
        # G_src @ A = identity for mapped joints; unmapped ones follow their parent.
        glob[s] = align[mapped[s]].T if s in mapped else glob[p] if p >= 0 else np.eye(3)
        pos[s] = source.offsets[s] if p < 0 else pos[p] + glob[p] @ source.offsets[s]
    return pos


def _mapped_ancestor(skel: Skeleton, j: int, pairs: dict[int, int]) -> int | None:
    p = skel.parents[j]
    while p >= 0 and p not in pairs:
        p = skel.parents[p]
    return int(p) if p >= 0 else None


# -- SMPL-X --------------------------------------------------------------------------------
_FRAME_RATE_KEYS = ("mocap_frame_rate", "mocap_framerate", "fps")


def load_smplx_npz(path: str | Path) -> Motion:
    """An SMPL-X ``.npz`` (BEAT2, AMASS-style) as a :class:`Motion` on :func:`smplx_skeleton`.

    Keys: ``poses`` ``(T, 165)`` axis-angle of the 55 joints (radians), ``trans`` ``(T, 3)``
    in metres, ``mocap_frame_rate``. The motion is in metres (SMPL-X units); retarget it to
    get centimetres. Hands are read as absolute poses (no hand mean added).
    """
    path = Path(path)
    data = _open_npz(path)
    with data:
        poses = _array(data, "poses", path)
        trans = _array(data, "trans", path)
        fps = _frame_rate(data, path)
    n_joints = len(SMPLX_JOINTS)
    if poses.ndim != 2 or poses.shape[1] != 3 * n_joints:
        raise MotionFormatError(
            f"'poses' has shape {poses.shape}, expected (frames, {3 * n_joints}): "
            f"axis-angle of the {n_joints} SMPL-X joints",
            path,
            "key 'poses'",
        )
    if trans.shape != (poses.shape[0], 3):
        raise MotionFormatError(
            f"'trans' has shape {trans.shape}, expected ({poses.shape[0]}, 3)",
            path,
            "key 'trans'",
        )
    skeleton = smplx_skeleton()
    rotations = axis_angle_to_quat(poses.reshape(-1, n_joints, 3))
    # SMPL-X puts the pelvis at trans + the template's pelvis joint.
    root = trans + skeleton.offsets[0]
    return Motion(skeleton, fps, root, rotations)


MAX_NPZ_MEMBER_BYTES = 2_000_000_000  # hours of SMPL-X poses at 60 fps
MAX_NPZ_MEMBERS = 64


def _open_npz(path: Path):
    """The archive, opened only after its declared sizes were checked: a zip's members
    are inflated on reading, so a small file may hold a bomb of many gigabytes."""
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except FileNotFoundError:
        raise MotionFormatError("file not found", path) from None
    except IsADirectoryError:
        raise MotionFormatError("is a directory, expected an .npz file", path) from None
    except (OSError, zipfile.BadZipFile, ValueError, EOFError) as exc:
        raise MotionFormatError(f"not a readable .npz archive ({exc})", path) from None
    if len(members) > MAX_NPZ_MEMBERS:
        raise MotionFormatError(f"{len(members)} arrays, more than {MAX_NPZ_MEMBERS}", path)
    for member in members:
        if member.file_size > MAX_NPZ_MEMBER_BYTES:
            raise MotionFormatError(
                f"array {member.filename[:60]!r} declares {member.file_size} bytes, "
                f"more than {MAX_NPZ_MEMBER_BYTES}", path)
    _check_array_headers(path, members)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise MotionFormatError(f"not a readable .npz file ({exc})", path) from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise MotionFormatError("is a single .npy array, expected an .npz archive", path)
    return data


def _check_array_headers(path: Path, members: list[zipfile.ZipInfo]) -> None:
    """Each ``.npy`` member's header declares no more data than the member holds (numpy
    allocates the declared shape before reading)."""
    try:
        with zipfile.ZipFile(path) as archive:
            for member in members:
                if not member.filename.endswith(".npy"):
                    continue
                with archive.open(member) as stream:
                    shape, dtype = _npy_header(stream)
                declared = math.prod(shape) * dtype.itemsize
                if not dtype.hasobject and declared > member.file_size:
                    raise MotionFormatError(
                        f"array {member.filename[:60]!r} declares shape {shape[:4]}, more "
                        "data than it holds (damaged file?)", path)
    except MotionFormatError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error,
            NotImplementedError, RuntimeError) as exc:
        raise MotionFormatError(f"not a readable .npz file ({exc})", path) from None


def _npy_header(stream) -> tuple[tuple[int, ...], np.dtype]:
    readers = {(1, 0): np.lib.format.read_array_header_1_0,
               (2, 0): np.lib.format.read_array_header_2_0}
    version = np.lib.format.read_magic(stream)
    if version not in readers:
        raise ValueError(f".npy format version {version} is not supported")
    shape, _, dtype = readers[version](stream)
    return shape, dtype


def _array(data, key: str, path: Path) -> np.ndarray:
    if key not in data.files:
        raise MotionFormatError(
            f"no {key!r} array (keys: {', '.join(data.files) or 'none'})", path, f"key {key!r}"
        )
    try:
        arr = np.asarray(data[key], dtype=np.float64)
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise MotionFormatError(f"{key!r} cannot be read (damaged archive: {exc})", path,
                                f"key {key!r}") from None
    except (ValueError, TypeError) as exc:
        raise MotionFormatError(f"{key!r} is not numeric ({exc})", path, f"key {key!r}") from None
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise MotionFormatError(
            f"{key!r} has a non-finite value at index {tuple(int(i) for i in bad)}",
            path,
            f"key {key!r}",
        )
    return arr


def _frame_rate(data, path: Path) -> float:
    key = next((k for k in _FRAME_RATE_KEYS if k in data.files), None)
    if key is None:
        raise MotionFormatError(
            f"no frame rate (looked for {', '.join(map(repr, _FRAME_RATE_KEYS))})",
            path,
            "key 'mocap_frame_rate'",
        )
    value = _array(data, key, path)
    if value.size != 1 or not value.reshape(-1)[0] > 0:
        raise MotionFormatError(
            f"{key!r} must be one positive number, got {value.reshape(-1)[:3]}",
            path,
            f"key {key!r}",
        )
    return float(value.reshape(-1)[0])


__all__ = [
    "detect_skeleton",
    "load_smplx_npz",
    "resolve_joint_map",
    "rest_alignment",
    "retarget",
    "size_ratio",
    "to_default",
]
