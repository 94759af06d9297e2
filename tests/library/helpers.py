"""Shared helpers for the library tests: posing hands and measuring fingers."""

from __future__ import annotations

import numpy as np

from semgest.library.handshapes import shape_rotations
from semgest.motion.motion import Motion
from semgest.motion.skeletons import default_skeleton

FINGER_NAMES = ("thumb", "index", "middle", "ring", "little")
EXTENDED = 0.985  # a finger this straight (tip distance / straight length) counts as extended


def posed_hand(shape: str | None, side: str = "left") -> Motion:
    """One frame of the default skeleton in its T-pose with ``shape`` on one hand (None:
    the rest pose's straight fingers)."""
    skel = default_skeleton()
    quats = np.zeros((1, len(skel), 4))
    quats[..., 3] = 1.0
    for joint, q in (shape_rotations(shape, side) if shape else {}).items():
        quats[0, skel.index(joint)] = q
    return Motion(skel, 60.0, skel.offsets[:1], quats)


def finger_tips(motion: Motion, frame: int, side: str) -> dict[str, np.ndarray]:
    """Tip, base-joint and wrist positions of one hand: {"tip0".."tip4", "base0".., "wrist"}."""
    skel = motion.skeleton
    prefix = side.title()
    ends, owners = motion.end_site_positions()
    tip_of = {skel.names[o]: ends[frame, k] for k, o in enumerate(owners)}
    pos = motion.positions()[frame]
    out = {"wrist": pos[skel.index(f"{prefix}Wrist")]}
    for f in range(5):
        out[f"tip{f}"] = tip_of[f"{prefix}Finger{f}2"]
        out[f"base{f}"] = pos[skel.index(f"{prefix}Finger{f}")]
    return out


def straightness(points: dict[str, np.ndarray], straight: dict[str, np.ndarray]) -> list[float]:
    """Per finger, how far its tip is from where it starts, relative to a straight finger:
    from the wrist for the four fingers (so a bent knuckle counts), from its base joint for
    the thumb (whose base swings freely)."""
    out = []
    for f in range(5):
        start = "base0" if f == 0 else "wrist"
        now = np.linalg.norm(points[f"tip{f}"] - points[start])
        full = np.linalg.norm(straight[f"tip{f}"] - straight[start])
        out.append(float(now / full))
    return out


def extended_fingers(shape: str, side: str = "left") -> set[str]:
    points = finger_tips(posed_hand(shape, side), 0, side)
    straight = finger_tips(posed_hand(None, side), 0, side)
    ratios = straightness(points, straight)
    return {FINGER_NAMES[f] for f, r in enumerate(ratios) if r >= EXTENDED}
