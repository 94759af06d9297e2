"""Skeletons and motions shaped like the published datasets, built in memory for tests.

Joint names and hierarchies follow BEAT's and ZEGGS's published skeletons; rest offsets
are derived from our default skeleton (so bone directions coincide with it), never copied
from any dataset file.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from semgest.motion import Motion, Skeleton
from semgest.motion.skeletons import BEAT_MAP, JOINT_CHANNELS, ROOT_CHANNELS, default_skeleton

_FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")


def _beat_hierarchy() -> list[tuple[str, str | None]]:
    """BEAT's 75 joints in file order: metacarpals for ring/pinky/index, ForeFoot, *End."""
    joints = _trunk()
    for side in ("Right", "Left"):
        hand = f"{side}Hand"
        joints += _arm(side)
        joints += _chain(f"{hand}Middle", hand, 4)
        joints += [(f"{hand}Ring", hand), *_chain(f"{hand}Ring", f"{hand}Ring", 4)]
        joints += [(f"{hand}Pinky", f"{hand}Ring"), *_chain(f"{hand}Pinky", f"{hand}Pinky", 4)]
        joints += [(f"{hand}Index", hand), *_chain(f"{hand}Index", f"{hand}Index", 4)]
        joints += _chain(f"{hand}Thumb", f"{hand}Index", 4)
    for side in ("Right", "Left"):
        joints += [(f"{side}UpLeg", "Hips"), (f"{side}Leg", f"{side}UpLeg")]
        joints += [(f"{side}Foot", f"{side}Leg"), (f"{side}ForeFoot", f"{side}Foot")]
        joints += [(f"{side}ToeBase", f"{side}ForeFoot"), (f"{side}ToeBaseEnd", f"{side}ToeBase")]
    return joints


def _zeggs_hierarchy() -> list[tuple[str, str | None]]:
    """ZEGGS's 75 joints: no metacarpals, twist helpers named *End on arms and legs."""
    joints = _trunk()
    for side in ("Right", "Left"):
        hand = f"{side}Hand"
        joints += _arm(side)
        for finger in _FINGERS:
            joints += _chain(f"{hand}{finger}", hand, 4)
        joints += [(f"{side}ForeArmEnd", f"{side}ForeArm"), (f"{side}ArmEnd", f"{side}Arm")]
    for side in ("Right", "Left"):
        joints += [(f"{side}UpLeg", "Hips"), (f"{side}Leg", f"{side}UpLeg")]
        joints += [(f"{side}Foot", f"{side}Leg"), (f"{side}ToeBase", f"{side}Foot")]
        joints += [(f"{side}ToeBaseEnd", f"{side}ToeBase"), (f"{side}LegEnd", f"{side}Leg")]
        joints += [(f"{side}UpLegEnd", f"{side}UpLeg")]
    return joints


def _trunk() -> list[tuple[str, str | None]]:
    """Hips to head, as BEAT and ZEGGS both name them."""
    joints = [("Hips", None), ("Spine", "Hips"), ("Spine1", "Spine"), ("Spine2", "Spine1")]
    joints += [("Spine3", "Spine2"), ("Neck", "Spine3"), ("Neck1", "Neck"), ("Head", "Neck1")]
    return [*joints, ("HeadEnd", "Head")]


def _arm(side: str) -> list[tuple[str, str]]:
    """Shoulder to hand of one side."""
    return [(f"{side}Shoulder", "Spine3"), (f"{side}Arm", f"{side}Shoulder"),
            (f"{side}ForeArm", f"{side}Arm"), (f"{side}Hand", f"{side}ForeArm")]


def _chain(prefix: str, parent: str, n: int) -> list[tuple[str, str]]:
    names = [f"{prefix}{k}" for k in range(1, n + 1)]
    return list(zip(names, [parent, *names[:-1]], strict=True))


def _positions_from_default(names: list[str]) -> dict[str, np.ndarray]:
    """Rest positions: mapped joints where the default has them, helpers in between."""
    default = default_skeleton()
    rest = default.rest_positions()
    pos = {src: rest[default.index(tgt)] for tgt, src in BEAT_MAP.items() if src in names}

    def tip(default_joint: str) -> np.ndarray:
        j = default.index(default_joint)
        return rest[j] + default.end_sites[j]

    pos["Spine"] = (pos["Hips"] + pos["Spine1"]) / 2
    pos["Spine2"] = (pos["Spine1"] + pos["Spine3"]) / 2
    pos["Neck1"] = (pos["Neck"] + pos["Head"]) / 2
    pos["HeadEnd"] = tip("Head")
    for side in ("Left", "Right"):
        hand = f"{side}Hand"
        for f, finger in enumerate(_FINGERS):
            pos[f"{hand}{finger}4"] = tip(f"{side}Finger{f}2")
        for finger in ("Ring", "Pinky", "Index"):
            pos[f"{hand}{finger}"] = (pos[hand] + pos[f"{hand}{finger}1"]) / 2
        pos[f"{side}ForeFoot"] = (pos[f"{side}Foot"] + pos[f"{side}ToeBase"]) / 2
        pos[f"{side}ToeBaseEnd"] = tip(f"{side}Toe")
        pos[f"{side}ForeArmEnd"] = (pos[f"{side}ForeArm"] + pos[hand]) / 2
        pos[f"{side}ArmEnd"] = (pos[f"{side}Arm"] + pos[f"{side}ForeArm"]) / 2
        pos[f"{side}LegEnd"] = (pos[f"{side}Leg"] + pos[f"{side}Foot"]) / 2
        pos[f"{side}UpLegEnd"] = (pos[f"{side}UpLeg"] + pos[f"{side}Leg"]) / 2
    return pos


def _skeleton(joints: list[tuple[str, str | None]]) -> Skeleton:
    names = [n for n, _ in joints]
    index = {n: i for i, n in enumerate(names)}
    parents = [-1 if p is None else index[p] for _, p in joints]
    pos = _positions_from_default(names)
    offsets = [pos[n] - (pos[p] if p else 0.0) for n, p in joints]
    channels = [ROOT_CHANNELS] + [JOINT_CHANNELS] * (len(names) - 1)
    has_child = set(parents)
    ends = {j: np.array([0.0, 1.0, 0.0]) for j in range(len(names)) if j not in has_child}
    return Skeleton(names, parents, offsets, channels, ends)


def beat_like_skeleton() -> Skeleton:
    return _skeleton(_beat_hierarchy())


def zeggs_like_skeleton() -> Skeleton:
    return _skeleton(_zeggs_hierarchy())


def random_motion(
    skeleton: Skeleton,
    frames: int = 12,
    fps: float = 30.0,
    degrees: float = 35.0,
    seed: int = 0,
    still: set[int] | None = None,
) -> Motion:
    """Random local rotations (up to ``degrees``) and root path; ``still`` joints stay put."""
    rng = np.random.default_rng(seed)
    rotvec = rng.normal(size=(frames, len(skeleton), 3))
    rotvec *= np.radians(degrees) / np.maximum(np.linalg.norm(rotvec, axis=-1, keepdims=True), 1)
    if still:
        rotvec[:, sorted(still)] = 0.0
    quats = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, -1, 4)
    root = skeleton.offsets[0] + rng.normal(scale=5.0, size=(frames, 3))
    return Motion(skeleton, fps, root, quats)


def sinusoidal_rotations(frames: int, fps: float, seed: int, amplitude: float) -> np.ndarray:
    """``[T, J, 4]`` smooth joint rotations of the default skeleton: per axis a sine of
    ``amplitude`` radians at a random frequency (0.3-1.5 Hz) and phase, different per seed."""
    rng = np.random.default_rng(seed)
    joints = len(default_skeleton())
    t = np.arange(frames)[:, None, None] / fps
    freq = rng.uniform(0.3, 1.5, (1, joints, 3))
    phase = rng.uniform(0, 2 * np.pi, (1, joints, 3))
    rotvec = amplitude * np.sin(2 * np.pi * freq * t + phase)
    return Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, joints, 4)
