"""The learning representation of a motion, its normalisation, and its exact inverse.

Per frame: four root features, then six per joint.

* root: horizontal velocity in the character's heading frame (x, z), root height, and
  heading (yaw) velocity. Velocities make the features invariant to where the character
  stands and which way it faces; the start position and heading are kept aside in a
  :class:`RootOrigin` so that decoding is exact.
* joints: the 6D rotation (first two matrix columns) of every joint's local rotation;
  the root's rotation with the heading taken out.

Animated non-root translations (``Motion.local_translations``) are not represented:
decoded motion puts every joint at its rest offset.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file, save_file

from semgest.errors import SemgestError
from semgest.io_utils import atomic_path
from semgest.motion.motion import Motion
from semgest.motion.rotations import (
    matrix_to_quat,
    matrix_to_sixd,
    quat_inv,
    quat_mul,
    quat_to_matrix,
    sixd_to_matrix,
    yaw_quat,
)
from semgest.motion.skeleton import Skeleton

ROOT_DIMS = 4
JOINT_DIMS = 6


@dataclass(frozen=True)
class RootOrigin:
    """Where the clip starts on the floor (x, z) and which way it faces (yaw, radians)."""

    x: float = 0.0
    z: float = 0.0
    yaw: float = 0.0


def feature_dims(num_joints: int) -> int:
    return ROOT_DIMS + JOINT_DIMS * num_joints


def joint_feature_columns(joints: list[int]) -> np.ndarray:
    """Column indices of the given joints' rotation features (for body / hand splits)."""
    cols = [ROOT_DIMS + JOINT_DIMS * j + np.arange(JOINT_DIMS) for j in joints]
    return np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)


def _heading(root_rot: np.ndarray) -> np.ndarray:
    """Yaw of the root's forward (+Z) axis projected on the floor, ``[T]`` radians."""
    mat = quat_to_matrix(root_rot)
    return np.arctan2(mat[:, 0, 2], mat[:, 2, 2])


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def _rotate_xz(vec_xz: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotate floor vectors ``[T, 2]`` (x, z) by ``yaw`` about +Y."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, z = vec_xz[:, 0], vec_xz[:, 1]
    return np.stack([c * x + s * z, -s * x + c * z], axis=1)


def motion_to_features(motion: Motion) -> tuple[np.ndarray, RootOrigin]:
    """``[T, 4 + 6J]`` float64 features and the origin needed to invert them exactly."""
    rot = motion.rotations
    yaw = _heading(rot[:, 0])
    pos = motion.root_translation
    step = np.diff(pos[:, [0, 2]], axis=0, prepend=pos[:1, [0, 2]])
    local_step = _rotate_xz(step, -yaw)
    yaw_step = _wrap(np.diff(yaw, prepend=yaw[:1]))
    root = np.concatenate([local_step, pos[:, 1:2], yaw_step[:, None]], axis=1)

    joint_rot = rot.copy()
    joint_rot[:, 0] = quat_mul(quat_inv(yaw_quat(yaw)), rot[:, 0])
    sixd = matrix_to_sixd(quat_to_matrix(joint_rot)).reshape(len(rot), -1)
    origin = (
        RootOrigin(float(pos[0, 0]), float(pos[0, 2]), float(yaw[0])) if len(rot) else RootOrigin()
    )
    return np.concatenate([root, sixd], axis=1), origin


def features_to_motion(
    features: np.ndarray, skeleton: Skeleton, fps: float, origin: RootOrigin | None = None
) -> Motion:
    """Inverse of :func:`motion_to_features` (exact up to float rounding)."""
    features = np.asarray(features, dtype=np.float64)
    expected = feature_dims(len(skeleton))
    if features.ndim != 2 or features.shape[1] != expected:
        raise SemgestError(f"features have shape {features.shape}, expected [T, {expected}]")
    origin = origin or RootOrigin()
    yaw_step = features[:, 3].copy()
    yaw_step[:1] = 0.0
    yaw = origin.yaw + np.cumsum(yaw_step)
    step = _rotate_xz(features[:, 0:2], yaw)
    step[:1] = 0.0
    xz = np.array([origin.x, origin.z]) + np.cumsum(step, axis=0)
    root_translation = np.stack([xz[:, 0], features[:, 2], xz[:, 1]], axis=1)

    t = len(features)
    mats = sixd_to_matrix(features[:, ROOT_DIMS:].reshape(t, len(skeleton), JOINT_DIMS))
    rotations = matrix_to_quat(mats) if t else np.zeros((0, len(skeleton), 4))
    if t:
        rotations[:, 0] = quat_mul(yaw_quat(yaw), rotations[:, 0])
    return Motion(skeleton, fps, root_translation, rotations)


@dataclass
class FeatureStats:
    """Per-dimension mean and standard deviation, saved beside a model (safetensors)."""

    mean: np.ndarray
    std: np.ndarray

    # Dimensions that never vary (e.g. a joint locked in the data) must not explode.
    MIN_STD = 1e-4
    # With ``person_floor``: a dimension the training data barely moves (a joint locked, a
    # root that never rises) must not turn a small real movement into thousands of
    # standard deviations, so its std is at least about what a person's motion varies by.
    # Root: velocity on the floor (units per frame), height (units), heading velocity
    # (radians per frame); joints: a 6D rotation component (a few degrees).
    PERSON_ROOT_STD = (0.05, 0.05, 2.0, 0.005)
    PERSON_JOINT_STD = 0.05

    @classmethod
    def fit(cls, arrays: list[np.ndarray], person_floor: bool = False) -> FeatureStats:
        if not arrays:
            raise SemgestError("cannot compute feature statistics from no data")
        data = np.concatenate([np.asarray(a, dtype=np.float64) for a in arrays], axis=0)
        floor = cls.person_std(data.shape[1]) if person_floor else cls.MIN_STD
        return cls(data.mean(axis=0), np.maximum(data.std(axis=0), floor))

    @classmethod
    def person_std(cls, dims: int) -> np.ndarray:
        floor = np.full(dims, cls.PERSON_JOINT_STD)
        floor[:ROOT_DIMS] = cls.PERSON_ROOT_STD[:dims]
        return floor

    def normalize(self, features: np.ndarray) -> np.ndarray:
        return (features - self.mean) / self.std

    def denormalize(self, features: np.ndarray) -> np.ndarray:
        return features * self.std + self.mean

    def save(self, path: str | Path) -> None:
        tensors = {"mean": self.mean.astype(np.float64), "std": self.std.astype(np.float64)}
        with atomic_path(path) as tmp:
            save_file(tensors, str(tmp), metadata={"format": "semgest.feature_stats.v1"})

    @classmethod
    def load(cls, path: str | Path) -> FeatureStats:
        path = Path(path)
        if not path.is_file():
            raise SemgestError("feature statistics file not found", path)
        try:
            tensors = load_file(str(path))
            return cls(tensors["mean"], tensors["std"])
        except KeyError as exc:
            raise SemgestError(f"missing tensor {exc.args[0]!r}", path) from None
        except Exception as exc:  # safetensors raises its own error types on corrupt files
            raise SemgestError(f"not a safetensors file ({exc})", path) from None
