"""Authored gestures: a compact keyframe format, solved to a Motion by IK.

A keyframe file (YAML) maps clip names to clips::

    point_you:
      duration: 2.4                    # seconds; the clip starts and ends at the rest pose
      phases: {stroke: [0.55, 0.85], hold: 1.5}   # preparation = 0..stroke start,
                                                  # retraction = hold .. duration
      keys:
        - t: 0.55
          right: {at: [6, 2, 40], elbow: down, shape: point, palm: in, fingers: forward}
          head: [0, -4, 0]             # pitch (+ nods down), yaw (+ to its left), roll (deg)
        - t: 1.5
          right: {at: [6, 0, 38]}      # unspecified fields carry over from the last key

Hand keys, all in the body frame (the upper chest, moving with the torso) and *side
relative*, so that a clip mirrors by swapping ``left`` and ``right``:
  * ``at``: wrist target [side, up, forward] cm from the upper chest joint; ``side`` grows
    towards that hand's own side (negative crosses the midline);
  * ``elbow``: where the elbow should point (a direction), the IK's hint;
  * ``shape``: a hand shape name (:mod:`semgest.library.handshapes`);
  * ``palm``: the direction the palm faces; ``fingers``: where the fingers point (default:
    on from the forearm);
  * ``lift``: shoulder raise in degrees (a shrug).
Directions are words (up, down, forward, back, in, out, joined by spaces to mix them, e.g.
"forward up") or [side, up, forward] vectors. ``torso`` is [pitch, yaw, roll] like ``head``.

Motion between keys is shape-preserving cubic (eased, no overshoot) for positions and
angles, eased slerp for orientations and finger shapes. Fingers, wrists and the head trail
the arm by a few frames, and a slow breath and a faint sway keep holds alive.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from scipy.interpolate import PchipInterpolator

from semgest.library.handshapes import SHAPES, shape_rotations
from semgest.library.ik import ArmChain, arm_chain, frame_from, limit_wrist, solve_arm
from semgest.motion.limits import spread_forearm_twist
from semgest.motion.motion import Motion
from semgest.motion.rotations import euler_to_quat, matrix_to_quat
from semgest.motion.skeleton import Skeleton

SIDES = ("left", "right")
ALONG = "along"  # fingers word: carry on from the forearm (the default)
DIRECTIONS = {
    "up": (0.0, 1.0, 0.0), "down": (0.0, -1.0, 0.0), "forward": (0.0, 0.0, 1.0),
    "back": (0.0, 0.0, -1.0), "out": (1.0, 0.0, 0.0), "in": (-1.0, 0.0, 0.0),
}  # fmt: skip

# Delays (s) of the trailing parts behind the authored keys: overlapping action.
WRIST_DELAY = 0.03
FINGER_DELAY = 0.06
HEAD_DELAY = 0.07
BREATH_PERIOD = 3.8  # seconds per breath
BREATH_DEG = 0.8
SWAY_CM = 0.35

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Direction = str | Vec3


# -- the keyframe schema ------------------------------------------------------------------
class HandKey(BaseModel):
    model_config = ConfigDict(extra="forbid")
    at: Vec3 | None = None
    elbow: Direction | None = None
    shape: str | None = None
    palm: Direction | None = None
    fingers: Direction | None = None
    lift: float | None = Field(None, ge=-10, le=40)

    @field_validator("shape")
    @classmethod
    def _known_shape(cls, name):
        if name is not None and name not in SHAPES:
            raise ValueError(f"unknown hand shape {name!r} (known: {', '.join(SHAPES)})")
        return name

    @field_validator("elbow", "palm", "fingers")
    @classmethod
    def _known_direction(cls, value):
        if value is not None and value != ALONG:
            direction_vector(value)  # raises ValueError for unknown words or a zero vector
        return value


class Key(BaseModel):
    model_config = ConfigDict(extra="forbid")
    t: float = Field(gt=0)
    left: HandKey | None = None
    right: HandKey | None = None
    head: Vec3 | None = None
    torso: Vec3 | None = None


class Phases(BaseModel):
    model_config = ConfigDict(extra="forbid")
    stroke: tuple[float, float]
    hold: float

    @model_validator(mode="after")
    def _ordered(self):
        start, end = self.stroke
        if not 0 <= start < end <= self.hold:
            raise ValueError("phases need 0 <= stroke start < stroke end <= hold end")
        return self


class AuthoredClip(BaseModel):
    model_config = ConfigDict(extra="forbid")
    duration: float = Field(ge=0.5, le=12)
    phases: Phases
    keys: list[Key] = Field(min_length=1)

    @model_validator(mode="after")
    def _times_inside(self):
        times = [k.t for k in self.keys]
        problems = []
        if any(b <= a for a, b in itertools.pairwise(times)):
            problems.append("key times must increase")
        if times[-1] >= self.duration:
            problems.append(f"key at {times[-1]} s is not before the end ({self.duration} s)")
        if self.phases.hold > self.duration:
            problems.append("the hold ends after the clip")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @property
    def hands(self) -> str:
        used = [s for s in SIDES if any(getattr(k, s) is not None for k in self.keys)]
        return "both" if len(used) != 1 else used[0]


def direction_vector(value: Direction) -> np.ndarray:
    """A unit vector [side, up, forward] from words ("forward up") or three numbers."""
    if isinstance(value, str):
        words = value.replace("-", " ").replace("+", " ").split()
        unknown = [w for w in words if w not in DIRECTIONS]
        if unknown or not words:
            raise ValueError(f"unknown direction {value!r}; use {', '.join(DIRECTIONS)}")
        vec = np.sum([DIRECTIONS[w] for w in words], axis=0)
    else:
        vec = np.asarray(value, dtype=float)
    norm = float(np.linalg.norm(vec))
    if norm < 1e-9:
        raise ValueError(f"direction {value!r} has no length")
    return vec / norm


# -- the rest pose ------------------------------------------------------------------------
REST = HandKey(at=[19.0, -33.0, 4.0], elbow="out back", shape="relaxed", palm="in",
               fingers=ALONG, lift=0.0)
DEFAULT_ELBOW = "out down down back"


# -- variants -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Variation:
    """How a clip is varied: mirrored (hands swapped), faster/slower, larger/smaller."""

    mirror: bool = False
    tempo: float = 1.0  # > 1 plays faster
    amplitude: float = 1.0  # scales wrist paths about their centre, and head/torso angles


def stroke_seconds(clip: AuthoredClip, variation: Variation = Variation()) -> tuple[float, float]:
    """The stroke phase in the solved clip's time (tempo applied)."""
    start, end = clip.phases.stroke
    return start / variation.tempo, end / variation.tempo


def phase_seconds(clip: AuthoredClip, variation: Variation = Variation()) -> dict[str, tuple]:
    """All four phases as (start, end) seconds of the solved clip."""
    s, e = clip.phases.stroke
    bounds = {"preparation": (0.0, s), "stroke": (s, e), "hold": (e, clip.phases.hold),
              "retraction": (clip.phases.hold, clip.duration)}
    return {k: (a / variation.tempo, b / variation.tempo) for k, (a, b) in bounds.items()}


# -- tracks: filled keys per hand -----------------------------------------------------------
@dataclass
class HandTrack:
    times: np.ndarray  # [K] seconds, first 0 and last the clip end (both at rest)
    at: np.ndarray  # [K, 3] side-relative body frame
    elbow: np.ndarray  # [K, 3]
    palm: np.ndarray  # [K, 3]
    fingers: list[np.ndarray | None]  # None: on from the forearm
    shapes: list[str]
    lift: np.ndarray  # [K]


def hand_track(clip: AuthoredClip, side: str, variation: Variation) -> HandTrack:
    source = SIDES[1 - SIDES.index(side)] if variation.mirror else side
    keys = [(k.t, getattr(k, source)) for k in clip.keys if getattr(k, source) is not None]
    filled, current = [(0.0, REST)], REST.model_copy(update={"elbow": DEFAULT_ELBOW})
    for t, key in keys:
        current = current.model_copy(update=key.model_dump(exclude_none=True))
        filled.append((t, current))
    filled.append((clip.duration, REST))
    times = np.array([t for t, _ in filled]) / variation.tempo
    at = np.array([k.at for _, k in filled])
    at = _scale_about_centre(at, variation.amplitude)
    return HandTrack(
        times=times,
        at=at,
        elbow=np.array([direction_vector(k.elbow) for _, k in filled]),
        palm=np.array([direction_vector(k.palm) for _, k in filled]),
        fingers=[None if k.fingers in (None, ALONG) else direction_vector(k.fingers)
                 for _, k in filled],
        shapes=[k.shape for _, k in filled],
        lift=np.array([k.lift for _, k in filled]) * variation.amplitude,
    )


def _scale_about_centre(at: np.ndarray, amplitude: float) -> np.ndarray:
    """Scale the authored (inner) keys about their centre; the rest keys stay put."""
    if amplitude == 1.0 or len(at) <= 2:
        return at
    inner = at[1:-1]
    centre = inner.mean(0)
    out = at.copy()
    out[1:-1] = centre + amplitude * (inner - centre)
    return out


def angle_track(clip: AuthoredClip, part: str, variation: Variation) -> tuple[np.ndarray, ...]:
    """Times and [pitch, yaw, roll] degrees of the head or torso, zero at both ends."""
    keys = [(k.t, getattr(k, part)) for k in clip.keys if getattr(k, part) is not None]
    times = np.array([0.0, *[t for t, _ in keys], clip.duration]) / variation.tempo
    angles = np.array([[0.0, 0.0, 0.0], *[v for _, v in keys], [0.0, 0.0, 0.0]])
    angles *= variation.amplitude
    if variation.mirror:
        angles[:, 1:] *= -1.0  # yaw and roll change sides
    return times, angles


# -- interpolation --------------------------------------------------------------------------
def eased_cubic(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Shape-preserving cubic through the keys, at rest (zero velocity) at both ends."""
    pad = 0.25
    x = np.concatenate([[times[0] - pad], times, [times[-1] + pad]])
    y = np.concatenate([values[:1], values, values[-1:]])
    return PchipInterpolator(x, y, axis=0)(np.clip(t, times[0], times[-1]))


def eased_segments(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per time: key index ``i`` and smoothstep weight in [0, 1] between key i and i+1."""
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    span = np.maximum(times[i + 1] - times[i], 1e-9)
    u = np.clip((t - times[i]) / span, 0.0, 1.0)
    return i, u * u * (3 - 2 * u)


def nlerp(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Normalised lerp of unit vectors or quaternions ``[T, k]`` (quaternions the short way)."""
    if a.shape[-1] == 4:
        b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b)
    v = (1 - u)[:, None] * a + u[:, None] * b
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


# -- solving --------------------------------------------------------------------------------
@dataclass
class BodyFrames:
    chest_rot: np.ndarray  # [T, 3, 3] global rotation of the upper chest
    chest_pos: np.ndarray  # [T, 3]
    collar_rot: dict[str, np.ndarray]  # side -> [T, 3, 3]
    shoulder_pos: dict[str, np.ndarray]  # side -> [T, 3]


def _side_sign(side: str) -> np.ndarray:
    return np.array([1.0 if side == "left" else -1.0, 1.0, 1.0])


def solve_clip(clip: AuthoredClip, skeleton: Skeleton, fps: float = 60.0,
               variation: Variation = Variation(), seed: str = "") -> Motion:
    """The clip as a Motion on ``skeleton``: the default skeleton, or another T-pose one with
    its joint names and axis conventions (arms along +-X, palms down, facing +Z)."""
    n = round(clip.duration / variation.tempo * fps) + 1
    t = np.arange(n) / fps
    rot = np.zeros((n, len(skeleton), 4))
    rot[..., 3] = 1.0
    rng = np.random.default_rng(int(hashlib.sha1(seed.encode()).hexdigest()[:8], 16))
    tracks = {side: hand_track(clip, side, variation) for side in SIDES}
    _pose_spine(rot, skeleton, clip, variation, t, rng)
    _pose_collars(rot, skeleton, tracks, t)
    root = np.tile(skeleton.offsets[0], (n, 1))
    root[:, 0] += 0.3 * np.sin(2 * np.pi * t / 5.0 + rng.uniform(0, 2 * np.pi))  # weight shift
    frames = _body_frames(Motion(skeleton, fps, root, rot), skeleton)
    for side in SIDES:
        _pose_arm(rot, skeleton, tracks[side], frames, side, t, rng)
        _pose_fingers(rot, skeleton, tracks[side], side, t)
    return spread_forearm_twist(Motion(skeleton, fps, root, rot))


def body_angles_to_quats(angles_deg: np.ndarray) -> np.ndarray:
    """[pitch, yaw, roll] (our sign conventions) to quaternions, yaw then pitch then roll."""
    pitch, yaw, roll = angles_deg[:, 0], angles_deg[:, 1], angles_deg[:, 2]
    return euler_to_quat(np.stack([yaw, pitch, -roll], 1), "YXZ")


def _pose_spine(rot, skeleton, clip, variation, t, rng) -> None:
    times, torso = angle_track(clip, "torso", variation)
    torso = eased_cubic(times, torso, t)
    phase = rng.uniform(0, 2 * np.pi)
    torso[:, 0] += BREATH_DEG * np.sin(2 * np.pi * t / BREATH_PERIOD + phase)
    times, head = angle_track(clip, "head", variation)
    head = eased_cubic(times, head, t - HEAD_DELAY)
    head[:, 0] -= 0.6 * BREATH_DEG * np.sin(2 * np.pi * t / BREATH_PERIOD + phase)  # keep gaze
    for name, part, share in (("Chest", torso, 0.4), ("Chest2", torso, 0.6),
                              ("Neck", head, 0.4), ("Head", head, 0.6)):
        rot[:, skeleton.index(name)] = body_angles_to_quats(share * part)


def _pose_collars(rot, skeleton, tracks, t) -> None:
    for side in SIDES:
        lift = eased_cubic(tracks[side].times, tracks[side].lift, t)
        breath = 0.6 * np.sin(2 * np.pi * t / BREATH_PERIOD)
        axis = np.array([0.0, 0.0, 1.0 if side == "left" else -1.0])  # raises the arm
        angle = np.radians(lift + breath)
        half = angle[:, None] / 2
        rot[:, skeleton.index(f"{side.title()}Collar")] = np.concatenate(
            [np.sin(half) * axis, np.cos(half)], 1)


def _body_frames(motion: Motion, skeleton: Skeleton) -> BodyFrames:
    glob, pos = motion.forward_kinematics()
    chest = skeleton.index("Chest2")
    collars = {s: glob[:, skeleton.index(f"{s.title()}Collar")] for s in SIDES}
    shoulders = {s: pos[:, skeleton.index(f"{s.title()}Shoulder")] for s in SIDES}
    return BodyFrames(glob[:, chest], pos[:, chest], collars, shoulders)


def _pose_arm(rot, skeleton, track: HandTrack, frames: BodyFrames, side, t, rng) -> None:
    chain = arm_chain(skeleton, side)
    sign = _side_sign(side)
    at = eased_cubic(track.times, track.at, t) + _sway(t, rng)
    elbow_hint = eased_cubic(track.times, track.elbow, t)
    body = frames.chest_rot
    target = frames.chest_pos + np.einsum("tab,tb->ta", body, sign * at)
    pole = np.einsum("tab,tb->ta", body, sign * elbow_hint)
    shoulder, elbow, elbow_global = solve_arm(
        chain, frames.collar_rot[side], frames.shoulder_pos[side], target, pole)
    hand = _hand_rotation(track, chain, body, elbow_global, side, t - WRIST_DELAY)
    wrist = limit_wrist(np.swapaxes(elbow_global, -1, -2) @ hand, chain.bone_dir)
    rot[:, chain.shoulder] = matrix_to_quat(shoulder)
    rot[:, chain.elbow] = matrix_to_quat(elbow)
    rot[:, chain.wrist] = matrix_to_quat(wrist)


def _sway(t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A faint slow drift of the wrist (cm), different on each axis, so holds never freeze."""
    freq = rng.uniform(0.25, 0.6, size=3)
    phase = rng.uniform(0, 2 * np.pi, size=3)
    return SWAY_CM * np.sin(2 * np.pi * freq * t[:, None] + phase)


def _hand_rotation(track: HandTrack, chain: ArmChain, body: np.ndarray,
                   elbow_global: np.ndarray, side: str, time: np.ndarray) -> np.ndarray:
    """Global hand rotations ``[T, 3, 3]``: palm towards the keys' palm direction, fingers
    as asked (or on from the forearm)."""
    sign = _side_sign(side)
    i, u = eased_segments(track.times, time)
    forearm = elbow_global @ chain.bone_dir
    palm = np.einsum("tab,tb->ta", body, sign * nlerp(track.palm[i], track.palm[i + 1], u))
    given = np.array([np.zeros(3) if f is None else f for f in track.fingers])
    follows = np.array([f is None for f in track.fingers])
    ends = [np.where(follows[k][:, None], forearm,
                     np.einsum("tab,tb->ta", body, sign * given[k])) for k in (i, i + 1)]
    fingers = nlerp(ends[0], ends[1], u)
    degenerate = np.abs(np.sum(palm * fingers, axis=-1)) > 0.98
    fingers[degenerate] = forearm[degenerate]  # keep the forearm as the finger line
    rest_palm = np.array([0.0, -1.0, 0.0])
    return frame_from(palm, fingers) @ frame_from(rest_palm, chain.bone_dir).T


def _pose_fingers(rot, skeleton, track: HandTrack, side, t) -> None:
    per_key = [shape_rotations(name, side) for name in track.shapes]
    i, u = eased_segments(track.times, t - FINGER_DELAY)
    for name in per_key[0]:
        j = skeleton.get(name)
        if j is not None:
            quats = np.stack([k[name] for k in per_key])
            rot[:, j] = nlerp(quats[i], quats[i + 1], u)


def rest_pose(skeleton: Skeleton, fps: float = 60.0, seconds: float = 1.0) -> Motion:
    """The relaxed standing pose (arms down, hands relaxed), with its breathing."""
    clip = AuthoredClip(duration=max(seconds, 0.5), phases=Phases(stroke=(0.0, 0.1), hold=0.1),
                        keys=[Key(t=0.1, left=REST, right=REST)])
    return solve_clip(clip, skeleton, fps)


__all__ = [
    "AuthoredClip",
    "HandKey",
    "Key",
    "Phases",
    "Variation",
    "direction_vector",
    "phase_seconds",
    "rest_pose",
    "solve_clip",
    "stroke_seconds",
]
