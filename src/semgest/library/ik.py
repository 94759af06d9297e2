"""Two-bone arm IK with joint limits: shoulder, elbow hinge, wrist.

The elbow is a hinge: it only turns about one fixed axis of the upper arm, and only
towards flexion (0 .. ``MAX_ELBOW_FLEX_DEG``), so it can never bend backwards. The plane of
the arm (and with it the upper arm's twist) comes from an elbow hint: a direction the elbow
should point towards. The wrist takes the rest of the hand's orientation, with its swing
and twist clamped to what a forearm and wrist can do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.motion.rotations import matrix_to_quat
from semgest.motion.skeleton import Skeleton

MAX_ELBOW_FLEX_DEG = 150.0
MIN_ELBOW_FLEX_DEG = 4.0  # a hair short of straight: keeps the arm's plane well defined
MAX_WRIST_SWING_DEG = 80.0
MAX_WRIST_TWIST_DEG = 100.0  # forearm pronation/supination, carried by the wrist joint


@dataclass(frozen=True)
class ArmChain:
    """Joint indices and rest geometry of one arm (directions in the parent's frame)."""

    side: str
    collar: int
    shoulder: int
    elbow: int
    wrist: int
    upper_length: float
    lower_length: float
    bone_dir: np.ndarray  # the arm's rest direction (shoulder -> elbow -> wrist)
    hinge: np.ndarray  # the elbow's flexion axis in the upper arm's rest frame

    @property
    def reach(self) -> float:
        return self.upper_length + self.lower_length


def arm_chain(skeleton: Skeleton, side: str) -> ArmChain:
    """The arm of a T-pose skeleton (arms along +-X, palms down, elbows flex forwards)."""
    p = "Left" if side == "left" else "Right"
    idx = [skeleton.index(p + n) for n in ("Collar", "Shoulder", "Elbow", "Wrist")]
    upper = skeleton.offsets[idx[2]]
    lower = skeleton.offsets[idx[3]]
    bone_dir = upper / np.linalg.norm(upper)
    # Flexion swings the forearm forwards (+Z): rotating the bone direction about the hinge
    # must move it towards +Z, i.e. hinge x bone = +Z.
    hinge = np.cross(bone_dir, [0.0, 0.0, 1.0])
    hinge /= np.linalg.norm(hinge)
    return ArmChain(side, *idx, float(np.linalg.norm(upper)), float(np.linalg.norm(lower)),
                    bone_dir, hinge)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1, keepdims=True)


def rotation_about(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[..., 3, 3]`` about unit-able ``axis [..., 3]`` by ``angle [...]``."""
    axis = _unit(np.asarray(axis, dtype=float))
    angle = np.asarray(angle, dtype=float)
    axis, angle = np.broadcast_arrays(axis, angle[..., None])
    x, y, z = np.moveaxis(axis, -1, 0)
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                  np.stack([-y, x, zero], -1)], -2)
    c, s = np.cos(angle[..., 0]), np.sin(angle[..., 0])
    return np.eye(3) + s[..., None, None] * k + (1 - c)[..., None, None] * (k @ k)


def frame_from(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """Orthonormal columns ``[..., 3, 3]``: ``primary``, ``secondary`` made orthogonal to
    it, and their cross product."""
    a = _unit(primary)
    b = _unit(secondary - a * _dot(a, secondary))
    return np.stack([a, b, np.cross(a, b)], -1)


def elbow_angle(chain: ArmChain, distance: np.ndarray) -> np.ndarray:
    """Elbow flexion (radians) that puts the wrist ``distance`` from the shoulder, limited."""
    a, b = chain.upper_length, chain.lower_length
    cos_inner = (a * a + b * b - np.square(distance)) / (2 * a * b)
    flex = np.pi - np.arccos(np.clip(cos_inner, -1.0, 1.0))
    return np.clip(flex, np.radians(MIN_ELBOW_FLEX_DEG), np.radians(MAX_ELBOW_FLEX_DEG))


def solve_arm(chain: ArmChain, parent_rot: np.ndarray, shoulder_pos: np.ndarray,
              target: np.ndarray, pole: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local shoulder and elbow rotations and the elbow's global rotation, ``[T, 3, 3]``.

    ``parent_rot [T, 3, 3]`` is the global rotation of the shoulder's parent (the collar);
    ``target`` the wrist positions and ``pole`` the elbow hint directions, ``[T, 3]``,
    global. A target out of reach is approached along the same line.
    """
    to_target = target - shoulder_pos
    flex = elbow_angle(chain, np.linalg.norm(to_target, axis=-1))
    a, b = chain.upper_length, chain.lower_length
    reached = np.sqrt(a * a + b * b + 2 * a * b * np.cos(flex))[..., None]
    axis = _unit(to_target)
    # Angle at the shoulder between the upper arm and the shoulder-wrist line.
    cos_shoulder = np.clip((a * a + reached**2 - b * b) / (2 * a * reached), -1.0, 1.0)
    across = pole - axis * _dot(axis, pole)
    fallback = np.cross(axis, [0.0, 0.0, 1.0]) + np.array([0.0, -1e-3, 0.0])  # hint along arm
    bend_dir = _unit(np.where(np.linalg.norm(across, axis=-1, keepdims=True) < 1e-6,
                              fallback, across))
    upper_dir = axis * cos_shoulder + bend_dir * np.sqrt(1 - cos_shoulder**2)
    elbow_pos = shoulder_pos + a * upper_dir
    lower_dir = _unit(shoulder_pos + axis * reached - elbow_pos)
    hinge = _unit(np.cross(upper_dir, lower_dir))
    rest = frame_from(chain.bone_dir, chain.hinge)
    shoulder_global = frame_from(upper_dir, hinge) @ rest.T
    elbow_local = rotation_about(chain.hinge, flex)
    shoulder_local = np.swapaxes(parent_rot, -1, -2) @ shoulder_global
    return shoulder_local, elbow_local, shoulder_global @ elbow_local


def limit_wrist(local: np.ndarray, bone_dir: np.ndarray) -> np.ndarray:
    """Clamp wrist rotations ``[T, 3, 3]``: twist about the forearm, swing away from it."""
    q = matrix_to_quat(local)
    along = np.sum(q[..., :3] * bone_dir, axis=-1)
    twist_angle = 2 * np.arctan2(along, q[..., 3])
    twist_angle = (twist_angle + np.pi) % (2 * np.pi) - np.pi
    swing = local @ np.swapaxes(rotation_about(bone_dir, twist_angle), -1, -2)
    swing_angle = np.arccos(np.clip((np.trace(swing, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0))
    limit = np.radians(MAX_WRIST_SWING_DEG)
    too_far = swing_angle > limit
    if np.any(too_far):
        swing[too_far] = rotation_about(_swing_axis(swing[too_far]), np.full(too_far.sum(), limit))
    twist_angle = np.clip(twist_angle, -np.radians(MAX_WRIST_TWIST_DEG),
                          np.radians(MAX_WRIST_TWIST_DEG))
    return swing @ rotation_about(bone_dir, twist_angle)


def _swing_axis(m: np.ndarray) -> np.ndarray:
    return _unit(np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                           m[..., 1, 0] - m[..., 0, 1]], -1))
