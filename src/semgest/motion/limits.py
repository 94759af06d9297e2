"""Joint limits applied to any motion on the default skeleton, without moving a joint.

A forearm turns the hand (pronation, supination) along its whole length, but a skeleton
has only an elbow and a wrist: a twist left on the wrist joint collapses a skinned wrist.
:func:`spread_forearm_twist` moves most of each wrist's twist about the forearm axis onto
the elbow, about the same axis, so that every joint position and the hand's orientation
stay exactly as they were.
"""

from __future__ import annotations

import numpy as np

from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat, quat_mul

MAX_WRIST_TWIST_DEG = 70.0
WRIST_TWIST_SHARE = 0.3  # of the forearm's twist, what the wrist joint keeps


def signed_twist(quat: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Twist angles (radians, in -pi..pi) of rotations ``[..., 4]`` (xyzw) about ``axis``."""
    angle = 2.0 * np.arctan2(quat[..., :3] @ axis, quat[..., 3])
    return (angle + np.pi) % (2 * np.pi) - np.pi


def spread_forearm_twist(motion: Motion, share: float = WRIST_TWIST_SHARE,
                         max_deg: float = MAX_WRIST_TWIST_DEG) -> Motion:
    """A copy with each wrist keeping ``share`` of its twist (at most ``max_deg``) and the
    elbow taking the rest. Skeletons without the default arm joints come back unchanged."""
    sk = motion.skeleton
    out = motion.copy()
    for side in ("Left", "Right"):
        elbow, wrist = sk.get(side + "Elbow"), sk.get(side + "Wrist")
        if elbow is None or wrist is None or sk.parents[wrist] != elbow:
            continue
        axis = np.asarray(sk.offsets[wrist], float)
        if np.linalg.norm(axis) < 1e-9:
            continue
        axis = axis / np.linalg.norm(axis)
        twist = signed_twist(out.rotations[:, wrist], axis)
        kept = np.clip(share * twist, -np.radians(max_deg), np.radians(max_deg))
        moved = axis_angle_to_quat(np.outer(twist - kept, axis))
        back = axis_angle_to_quat(np.outer(kept - twist, axis))
        out.rotations[:, elbow] = quat_mul(out.rotations[:, elbow], moved)
        out.rotations[:, wrist] = quat_mul(back, out.rotations[:, wrist])
    return out
