"""Rotation conversions, on top of :mod:`scipy.spatial.transform`.

Conventions used across semgest:

* quaternions are ``(x, y, z, w)``, scalar last, as scipy has them;
* Euler orders are BVH channel orders, e.g. ``"ZXY"`` for ``Zrotation Xrotation Yrotation``:
  the matrix is ``Rz @ Rx @ Ry`` acting on column vectors (scipy's intrinsic, upper-case);
* angles in degrees where a name says ``deg``, radians otherwise;
* "6D" is the first two columns of the rotation matrix (Zhou et al. 2019), flattened
  column-major as ``(r00, r10, r20, r01, r11, r21)``.

The torch functions at the bottom exist where gradients are needed (losses on
positions); everything else is numpy.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
from scipy.spatial.transform import Rotation

__all__ = [
    "axis_angle_to_quat",
    "euler_to_quat",
    "matrix_to_quat",
    "matrix_to_sixd",
    "quat_angle_deg",
    "quat_inv",
    "quat_mul",
    "quat_to_axis_angle",
    "quat_to_euler",
    "quat_to_matrix",
    "sixd_to_matrix",
    "yaw_quat",
]


def _flat(x: np.ndarray, width: int) -> tuple[np.ndarray, tuple[int, ...]]:
    x = np.asarray(x, dtype=np.float64)
    return x.reshape(-1, width), x.shape[:-1]


_AXIS = {"X": 0, "Y": 1, "Z": 2}


def euler_to_quat(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """``[..., k]`` Euler angles in degrees (BVH ``order``, k axes) to ``[..., 4]`` quaternions.

    Composes one elementary quaternion per axis. Same result as scipy's intrinsic
    ``from_euler`` (the tests check it), and faster, which matters for BVH loading.
    """
    half = np.radians(np.asarray(angles_deg, dtype=np.float64)) * 0.5
    sin, cos = np.sin(half), np.cos(half)
    out = np.zeros((*half.shape[:-1], 4))
    out[..., 3] = 1.0
    for k, axis in enumerate(order.upper()):
        out = _mul_elementary(out, _AXIS[axis], sin[..., k], cos[..., k])
    return out


def _mul_elementary(q: np.ndarray, axis: int, sin: np.ndarray, cos: np.ndarray) -> np.ndarray:
    """``q * (sin * e_axis + cos)``: the Hamilton product with a rotation about one axis.

    Written out because most terms of the general product vanish; BVH loading spends
    much of its time here.
    """
    a, b, d = axis, (axis + 1) % 3, (axis + 2) % 3  # cyclic, so e_a x e_b = e_d
    out = np.empty_like(q)
    out[..., a] = cos * q[..., a] + sin * q[..., 3]
    out[..., b] = cos * q[..., b] + sin * q[..., d]
    out[..., d] = cos * q[..., d] - sin * q[..., b]
    out[..., 3] = cos * q[..., 3] - sin * q[..., a]
    return out


def quat_to_euler(quat: np.ndarray, order: str) -> np.ndarray:
    """``[..., 4]`` quaternions to ``[..., 3]`` Euler angles in degrees for a BVH ``order``."""
    flat, lead = _flat(quat, 4)
    with warnings.catch_warnings():
        # Gimbal lock still returns a valid decomposition; the warning is noise here.
        warnings.simplefilter("ignore", UserWarning)
        out = Rotation.from_quat(flat).as_euler(order.upper(), degrees=True)
    return out.reshape(*lead, len(order))


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Unit quaternions ``[..., 4]`` to matrices ``[..., 3, 3]`` (closed form, vectorised)."""
    q = np.asarray(quat, dtype=np.float64)
    x, y, z, w = np.moveaxis(q, -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    rows = [
        1 - 2 * (yy + zz),
        2 * (xy - wz),
        2 * (xz + wy),
        2 * (xy + wz),
        1 - 2 * (xx + zz),
        2 * (yz - wx),
        2 * (xz - wy),
        2 * (yz + wx),
        1 - 2 * (xx + yy),
    ]
    return np.stack(rows, axis=-1).reshape((*q.shape[:-1], 3, 3))


def matrix_to_quat(mat: np.ndarray) -> np.ndarray:
    mat = np.asarray(mat, dtype=np.float64)
    lead = mat.shape[:-2]
    return Rotation.from_matrix(mat.reshape(-1, 3, 3)).as_quat().reshape(*lead, 4)


def axis_angle_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """Axis-angle / exponential map (radians, ``[..., 3]``) to quaternions."""
    flat, lead = _flat(rotvec, 3)
    return Rotation.from_rotvec(flat).as_quat().reshape(*lead, 4)


def quat_to_axis_angle(quat: np.ndarray) -> np.ndarray:
    flat, lead = _flat(quat, 4)
    return Rotation.from_quat(flat).as_rotvec().reshape(*lead, 3)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (apply ``b`` first), broadcasting over leading axes."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_inv(q: np.ndarray) -> np.ndarray:
    """Inverse of unit quaternions (the conjugate)."""
    q = np.array(q, dtype=np.float64)
    q[..., :3] *= -1.0
    return q


def quat_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Geodesic angle in degrees between two sets of rotations (sign of q ignored)."""
    # 2*acos is ill-conditioned near 0; the half-angle atan2 form keeps 1e-6 degree accuracy.
    diff = quat_mul(quat_inv(a), b)
    sin_half = np.linalg.norm(diff[..., :3], axis=-1)
    return np.degrees(2.0 * np.arctan2(sin_half, np.abs(diff[..., 3])))


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """Rotations about +Y (up) by ``yaw`` radians, ``[...]`` -> ``[..., 4]``."""
    yaw = np.asarray(yaw, dtype=np.float64)
    half = 0.5 * yaw
    zeros = np.zeros_like(half)
    return np.stack([zeros, np.sin(half), zeros, np.cos(half)], axis=-1)


def matrix_to_sixd(mat: np.ndarray) -> np.ndarray:
    mat = np.asarray(mat)
    return np.concatenate([mat[..., :, 0], mat[..., :, 1]], axis=-1)


def sixd_to_matrix(sixd: np.ndarray) -> np.ndarray:
    """6D to rotation matrices by Gram-Schmidt (exact inverse of :func:`matrix_to_sixd`)."""
    sixd = np.asarray(sixd, dtype=np.float64)
    a, b = sixd[..., :3], sixd[..., 3:]
    x = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - np.sum(x * b, axis=-1, keepdims=True) * x
    y = b / np.linalg.norm(b, axis=-1, keepdims=True)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def sixd_to_matrix_torch(sixd):
    """Differentiable 6D -> matrix for losses (``torch.Tensor [..., 6]`` -> ``[..., 3, 3]``)."""
    a, b = sixd[..., :3], sixd[..., 3:]
    x = torch.nn.functional.normalize(a, dim=-1)
    y = torch.nn.functional.normalize(b - (x * b).sum(-1, keepdim=True) * x, dim=-1)
    z = torch.cross(x, y, dim=-1)
    return torch.stack([x, y, z], dim=-1)
