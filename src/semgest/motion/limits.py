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


TORSO_CLEARANCE_CM = 8.0  # a wrist this close to the spine's axis is inside the torso


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points ``p`` from the segments ``a``-``b`` (broadcast over leading axes)."""
    ab = b - a
    u = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + u[..., None] * ab), axis=-1)


def limit_report(motion: Motion) -> dict[str, float]:
    """What a skinned character would show of a motion on the default skeleton: the largest
    wrist twist about the forearm (deg), the furthest an elbow bends backwards (deg, 0 when
    never), and the closest a wrist comes to the spine's axis from hips to neck (cm)."""
    sk = motion.skeleton
    glob, pos = motion.forward_kinematics()
    spine = pos[:, sk.index("Hips")], pos[:, sk.index("Neck")]
    twist, backwards, clearance = 0.0, 0.0, np.inf
    for side in ("Left", "Right"):
        shoulder, elbow, wrist = (sk.index(side + n) for n in ("Shoulder", "Elbow", "Wrist"))
        axis = sk.offsets[wrist] / np.linalg.norm(sk.offsets[wrist])
        twist = max(twist, float(np.degrees(np.abs(signed_twist(
            motion.rotations[:, wrist], axis))).max()))
        upper = pos[:, elbow] - pos[:, shoulder]
        fore = pos[:, wrist] - pos[:, elbow]
        hinge = glob[:, shoulder] @ np.cross(sk.offsets[elbow], [0.0, 0.0, 1.0])
        flex = np.degrees(np.arctan2(np.sum(np.cross(upper, fore) * hinge, -1)
                                     / np.maximum(np.linalg.norm(hinge, axis=-1), 1e-9),
                                     np.sum(upper * fore, -1)))
        backwards = max(backwards, float(np.maximum(-flex, 0.0).max()))
        clearance = min(clearance, float(segment_distance(pos[:, wrist], *spine).min()))
    return {"wrist_twist_max_deg": twist, "elbow_backwards_deg": backwards,
            "wrist_torso_clearance_cm": clearance}
