"""Find the stroke of a captured gesture clip: trim the rest pose, then the liveliest 1 s.

Captured clips (SeG) start and end standing in a rest pose (an A-pose, arms hanging), but
how long the performer stands there varies, and some clips never do. So the rest pose is
*detected*, not assumed:

1. Poses are taken in the hips' frame (root travel and turning are not gesture), as the
   positions of the *effectors*: both wrists and every finger joint.
2. A frame is at *rest* when both arms hang straight down (each shoulder-to-wrist vector
   within ``HANG_COS`` of straight down and at least ``STRAIGHT_RATIO`` of the arm's
   length: hands on hips or clasped in front are not rest) and the wrists are nearly still.
3. The leading and trailing runs of rest frames are trimmed, leaving the *active* span.
   A clip with no rest, or nothing but rest, keeps all its frames.

The stroke happens with the hands *out*: preparation and retraction are as fast as a
stroke but lead away from and back to rest. So the search is confined to the *apex* span:
the frames between the first and the last where a wrist is at least ``APEX_FRACTION`` of
its furthest distance from the rest pose (the median pose of the rest frames; a clip that
never rests, or whose hands travel less than ``MIN_EXCURSION_CM``, uses its whole active
span). Within it, the stroke is the 1 s window with the most *motion energy*:

    E(t) = sum over wrists |v_wrist|^2  +  sum over hands mean over its fingers |v_f - v_wrist|^2

with velocities in cm/s in the hips' frame. The finger term uses velocity relative to the
wrist, so it measures articulation (a hand opening, fingers rubbing) rather than the
whole hand being carried; it is averaged per hand so fifteen finger joints weigh about as
much as one wrist. A held emblem (thumbs up) has little energy anywhere in its apex span,
so its window is the hold; a beat or a chop gets the window around its fast part. A span
shorter than 1 s gets a window centred on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.errors import SemgestError
from semgest.motion.motion import Motion

STROKE_SECONDS = 1.0
HANG_COS = 0.9  # shoulder->wrist within ~25 degrees of straight down
STILL_CM_PER_S = 15.0  # wrist speed below which a hanging arm counts as resting
STRAIGHT_RATIO = 0.9  # shoulder-to-wrist distance over upper + lower arm length
APEX_FRACTION = 0.7  # a hand "out" is at least this fraction of its furthest from rest
MIN_EXCURSION_CM = 10.0  # hands that travel less (finger-only gestures) have no apex
ONE_HAND_RATIO = 0.35  # a wrist travelling less than this share of the other's is idle
SMOOTH_SECONDS = 0.1  # box filter on speeds: mocap jitter is not motion


@dataclass(frozen=True)
class StrokeResult:
    """Seconds from the clip's first frame: the stroke, the span after trimming rest, and the
    span with the hands out (where the stroke was searched)."""

    stroke: tuple[float, float]
    active: tuple[float, float]
    apex: tuple[float, float]
    rest_found: bool
    hands: str  # "left", "right" or "both": whose wrists travel in the active span
    energy: np.ndarray  # E(t) per frame, (cm/s)^2

    def stroke_frames(self, fps: float) -> tuple[int, int]:
        return round(self.stroke[0] * fps), round(self.stroke[1] * fps)


def detect_stroke(motion: Motion, seconds: float = STROKE_SECONDS) -> StrokeResult:
    """The clip's rest-trimmed active span and its most expressive ``seconds`` window."""
    if motion.num_frames < 2:
        raise SemgestError("a clip needs at least two frames to find its stroke")
    arms = _arm_joints(motion)
    world_rotations, world = motion.forward_kinematics()
    local = _hips_frame_positions(world_rotations, world)
    effectors = local[:, arms.effectors]
    rest = _rest_frames(motion, world, local, arms)
    rest_pose = _rest_pose(effectors, rest)
    start, stop = _active_span(rest)
    apex_start, apex_stop = _apex_span(effectors[:, : len(arms.wrists)], rest_pose, start, stop)
    energy = _motion_energy(local, arms, motion.fps)
    first, last = _best_window(energy, apex_start, apex_stop, round(seconds * motion.fps))
    fps = motion.fps
    return StrokeResult(
        stroke=(first / fps, last / fps),
        active=(start / fps, stop / fps),
        apex=(apex_start / fps, apex_stop / fps),
        rest_found=rest_pose is not None,
        hands=_moving_hands(effectors[start:stop, : len(arms.wrists)]),
        energy=energy,
    )


# -- joints and frames ----------------------------------------------------------------------
@dataclass(frozen=True)
class _Arms:
    shoulders: list[int]
    wrists: list[int]
    fingers: list[list[int]]  # per wrist, its finger joints

    @property
    def effectors(self) -> list[int]:
        return self.wrists + [f for hand in self.fingers for f in hand]


def _arm_joints(motion: Motion) -> _Arms:
    skel = motion.skeleton
    shoulders, wrists, fingers = [], [], []
    for side in ("Left", "Right"):
        shoulder, wrist = skel.get(f"{side}Shoulder"), skel.get(f"{side}Wrist")
        if shoulder is None or wrist is None:
            raise SemgestError(f"stroke detection needs {side}Shoulder and {side}Wrist joints")
        shoulders.append(shoulder)
        wrists.append(wrist)
        below = set(skel.descendants(wrist))
        fingers.append([j for j in skel.finger_joints if j in below])
    return _Arms(shoulders, wrists, fingers)


def _hips_frame_positions(world_rotations: np.ndarray, world: np.ndarray) -> np.ndarray:
    """Joint positions ``[T, J, 3]`` relative to the root, in the root joint's frame."""
    root_rotation = world_rotations[:, 0]  # [T, 3, 3]
    return np.einsum("tba,tjb->tja", root_rotation, world - world[:, :1])  # R^T (p - p_root)


def _smoothed_speed(points: np.ndarray, fps: float) -> np.ndarray:
    """Speed ``[T, N]`` in units per second, box-filtered over ``SMOOTH_SECONDS``."""
    vel = np.gradient(points, axis=0) * fps
    return _box(np.linalg.norm(vel, axis=-1), max(1, round(SMOOTH_SECONDS * fps)))


def _box(values: np.ndarray, width: int) -> np.ndarray:
    kernel = np.ones(width) / width
    return np.apply_along_axis(lambda v: np.convolve(v, kernel, mode="same"), 0, values)


# -- rest -----------------------------------------------------------------------------------
def _rest_frames(motion: Motion, world: np.ndarray, local: np.ndarray, arms: _Arms) -> np.ndarray:
    """``[T]`` bool: both arms hang straight down and the wrists are nearly still."""
    down = world[:, arms.shoulders] - world[:, arms.wrists]  # world frame: "down" is -Y
    reach = np.linalg.norm(down, axis=-1)
    hanging = down[..., 1] / np.maximum(reach, 1e-9) > HANG_COS
    straight = reach > STRAIGHT_RATIO * _arm_lengths(motion, arms)
    still = _smoothed_speed(local[:, arms.wrists], motion.fps) < STILL_CM_PER_S
    return np.all(hanging & straight & still, axis=1)


def _arm_lengths(motion: Motion, arms: _Arms) -> np.ndarray:
    """Shoulder-to-elbow plus elbow-to-wrist bone lengths, per arm."""
    offsets, parents = motion.skeleton.offsets, motion.skeleton.parents
    lengths = []
    for shoulder, wrist in zip(arms.shoulders, arms.wrists, strict=True):
        total, joint = 0.0, wrist
        while joint != shoulder and joint >= 0:
            total += float(np.linalg.norm(offsets[joint]))
            joint = parents[joint]
        lengths.append(total)
    return np.array(lengths)


def _active_span(rest: np.ndarray) -> tuple[int, int]:
    """``[start, stop)`` frames between the leading and trailing runs of rest."""
    moving = np.flatnonzero(~rest)
    if len(moving) == 0 or rest.sum() == 0:
        return 0, len(rest)  # never leaves rest, or never rests: keep everything
    return int(moving[0]), int(moving[-1]) + 1


def _rest_pose(effectors: np.ndarray, rest: np.ndarray) -> np.ndarray | None:
    """Median effector pose over the rest frames, the reference for "extension"."""
    return np.median(effectors[rest], axis=0) if rest.any() else None


def _moving_hands(wrists: np.ndarray) -> str:
    """Which hands carry the gesture, by the path length of each wrist (left, right)."""
    travel = np.linalg.norm(np.diff(wrists, axis=0), axis=-1).sum(axis=0)
    if travel.min() >= ONE_HAND_RATIO * travel.max():
        return "both"
    return "left" if travel[0] > travel[1] else "right"


# -- energy and the window ------------------------------------------------------------------
def _motion_energy(local: np.ndarray, arms: _Arms, fps: float) -> np.ndarray:
    """Per-frame E(t) of the module docstring, in (cm/s)^2."""
    vel = np.gradient(local, axis=0) * fps
    energy = np.sum(np.sum(vel[:, arms.wrists] ** 2, axis=-1), axis=1)
    for wrist, fingers in zip(arms.wrists, arms.fingers, strict=True):
        if fingers:
            articulation = vel[:, fingers] - vel[:, wrist : wrist + 1]
            energy = energy + np.mean(np.sum(articulation**2, axis=-1), axis=1)
    return _box(energy, max(1, round(SMOOTH_SECONDS * fps)))


def _apex_span(wrists: np.ndarray, rest_pose: np.ndarray | None, start: int,
               stop: int) -> tuple[int, int]:
    """``[first, last)`` frames of ``[start, stop)`` where the hands are out (see above)."""
    if rest_pose is None:
        return start, stop
    distance = np.linalg.norm(wrists[start:stop] - rest_pose[: wrists.shape[1]], axis=-1)
    distance = distance.max(axis=1)
    if distance.max() < MIN_EXCURSION_CM:
        return start, stop
    out = np.flatnonzero(distance >= APEX_FRACTION * distance.max())
    return start + int(out[0]), start + int(out[-1]) + 1


def _best_window(energy: np.ndarray, start: int, stop: int, width: int) -> tuple[int, int]:
    """``[first, last)`` of the ``width``-frame window in ``[start, stop)`` with most energy.

    A span shorter than the window gets a window centred on it, clamped to the clip.
    """
    n = len(energy)
    width = max(1, min(width, n))
    if stop - start <= width:
        first = min(max(0, (start + stop - width) // 2), n - width)
        return first, first + width
    sums = np.convolve(energy[start:stop], np.ones(width), mode="valid")
    first = start + int(np.argmax(sums))
    return first, first + width
