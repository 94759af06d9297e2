"""Named hand shapes as local finger rotations on the default skeleton.

A shape says, per finger, how much each of its three joints bends and how far the finger
spreads sideways; the thumb has its own parameters. Angles are authored for the left hand
of the default skeleton (fingers along +X, palm down, thumb towards +Z) and mirrored for the
right hand.

Axes, left hand, local (every finger joint's rest frame equals the wrist's):
  * finger curl towards the palm: rotation about -Z;
  * finger spread towards the thumb side: rotation about -Y;
  * thumb ``abduct``: swings it away from the index in the palm plane (about -Y);
  * thumb ``oppose``: swings it under the palm (about +X, the hand's long axis);
  * thumb ``flex``: bends each thumb joint towards the palm (about the thumb's bone
    direction crossed with the palm normal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.errors import SemgestError
from semgest.motion.rotations import axis_angle_to_quat, quat_mul

FINGERS = (1, 2, 3, 4)  # index, middle, ring, little; 0 is the thumb
SEGMENTS = ("", "1", "2")  # knuckle, middle, last joint suffixes of the SeG names

_CURL_AXIS = np.array([0.0, 0.0, -1.0])
_SPREAD_AXIS = np.array([0.0, -1.0, 0.0])
_THUMB_DIR = np.array([3.0, 0.0, 1.8]) / np.linalg.norm([3.0, 0.0, 1.8])
_THUMB_FLEX_AXIS = np.cross(_THUMB_DIR, [0.0, -1.0, 0.0])
_OPPOSE_AXIS = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Finger:
    """Bend of the knuckle, middle and last joint (degrees, + towards the palm), and spread."""

    curl: tuple[float, float, float]
    spread: float = 0.0


@dataclass(frozen=True)
class Thumb:
    abduct: float = 0.0
    oppose: float = 0.0
    flex: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class HandShape:
    name: str
    description: str
    thumb: Thumb
    fingers: tuple[Finger, Finger, Finger, Finger]  # index, middle, ring, little
    extended: tuple[str, ...] = ()  # fingers that are straight (tested by tip distance)


# -- finger building blocks ----------------------------------------------------------------
def straight(spread: float = 0.0) -> Finger:
    return Finger((0.0, 0.0, 0.0), spread)


def curled(spread: float = 0.0) -> Finger:
    return Finger((88.0, 100.0, 65.0), spread)


def bent(amount: float, spread: float = 0.0) -> Finger:
    """A finger bent a fraction ``amount`` (0 straight .. 1 curled) along all three joints."""
    return Finger(tuple(amount * c for c in curled().curl), spread)


# Thumbs that recur across shapes.
THUMB_RELAXED = Thumb(abduct=0.0, oppose=20.0, flex=(10.0, 15.0, 10.0))
THUMB_OUT = Thumb(abduct=25.0, oppose=0.0, flex=(0.0, 0.0, 0.0))
THUMB_ALONG = Thumb(abduct=-18.0, oppose=10.0, flex=(0.0, 5.0, 0.0))  # flat hand
THUMB_TUCKED = Thumb(abduct=-10.0, oppose=55.0, flex=(20.0, 45.0, 40.0))  # over curled fingers
THUMB_UP = Thumb(abduct=60.0, oppose=-10.0, flex=(0.0, 0.0, 0.0))
THUMB_TO_INDEX = Thumb(abduct=5.0, oppose=55.0, flex=(10.0, 20.0, 15.0))  # meets a bent index


def _shape(name, description, thumb, fingers, extended=()) -> HandShape:
    return HandShape(name, description, thumb, tuple(fingers), tuple(extended))


SHAPES: dict[str, HandShape] = {
    s.name: s
    for s in [
        _shape("relaxed", "resting hand, fingers softly bent, more towards the little finger",
               THUMB_RELAXED, [bent(0.15), bent(0.2), bent(0.25), bent(0.3)]),
        _shape("open", "all five fingers straight and spread", THUMB_OUT,
               [straight(8), straight(0), straight(-8), straight(-16)],
               ("thumb", "index", "middle", "ring", "little")),
        _shape("flat", "fingers straight and together, thumb alongside", THUMB_ALONG,
               [straight(2), straight(0), straight(-2), straight(-4)],
               ("thumb", "index", "middle", "ring", "little")),
        _shape("fist", "all fingers curled, thumb over them", THUMB_TUCKED,
               [curled(), curled(), curled(), curled()]),
        _shape("point", "index straight, the other fingers curled", THUMB_TUCKED,
               [straight(), curled(), curled(), curled()], ("index",)),
        _shape("v", "index and middle straight and spread, the others curled", THUMB_TUCKED,
               [straight(10), straight(-10), curled(), curled()], ("index", "middle")),
        _shape("thumb_up", "fist with the thumb straight out", THUMB_UP,
               [curled(), curled(), curled(), curled()], ("thumb",)),
        _shape("ok", "thumb and index tips touch in a ring, other fingers straight",
               Thumb(abduct=8.0, oppose=45.0, flex=(10.0, 25.0, 20.0)),
               [Finger((45.0, 62.0, 38.0), 4), straight(-2), straight(-8), straight(-14)],
               ("middle", "ring", "little")),
        _shape("pinch", "thumb and index tips close together, other fingers curled",
               THUMB_TO_INDEX, [Finger((42.0, 55.0, 35.0)), curled(), curled(), curled()]),
        _shape("pinch_open", "thumb and index a small gap apart, as if holding something thin",
               Thumb(abduct=12.0, oppose=35.0, flex=(5.0, 10.0, 5.0)),
               [Finger((35.0, 48.0, 25.0)), bent(0.8), curled(), curled()], ("thumb",)),
        _shape("count1", "one: the index up", THUMB_TUCKED,
               [straight(), curled(), curled(), curled()], ("index",)),
        _shape("count2", "two: index and middle", THUMB_TUCKED,
               [straight(6), straight(-6), curled(), curled()], ("index", "middle")),
        _shape("count3", "three: index, middle and ring", THUMB_TUCKED,
               [straight(6), straight(0), straight(-6), curled()], ("index", "middle", "ring")),
        _shape("count4", "four: all fingers but the thumb", THUMB_TUCKED,
               [straight(6), straight(0), straight(-6), straight(-12)],
               ("index", "middle", "ring", "little")),
        _shape("count5", "five: the whole hand open", THUMB_OUT,
               [straight(8), straight(0), straight(-8), straight(-16)],
               ("thumb", "index", "middle", "ring", "little")),
        _shape("claw", "fingers spread and bent at the middle joints, as if gripping a ball",
               Thumb(abduct=20.0, oppose=25.0, flex=(10.0, 25.0, 25.0)),
               [Finger((20.0, 60.0, 45.0), 10), Finger((20.0, 60.0, 45.0), 0),
                Finger((20.0, 60.0, 45.0), -10), Finger((20.0, 60.0, 45.0), -18)]),
        _shape("cupped", "fingers together and gently bent, palm hollow like a bowl",
               Thumb(abduct=0.0, oppose=25.0, flex=(5.0, 10.0, 5.0)),
               [Finger((25.0, 25.0, 10.0), 2), Finger((25.0, 25.0, 10.0)),
                Finger((25.0, 25.0, 10.0), -2), Finger((28.0, 28.0, 12.0), -4)], ("thumb",)),
        _shape("crossed", "middle finger crossed over the index, other fingers curled",
               THUMB_TUCKED, [straight(-6), Finger((8.0, 0.0, 0.0), 14), curled(), curled()],
               ("index", "middle")),
        _shape("call", "thumb and little finger out, the rest curled (a phone)", THUMB_UP,
               [curled(), curled(), curled(), straight(-15)], ("thumb", "little")),
        _shape("loose_fist", "fingers loosely curled, thumb resting on the side", THUMB_ALONG,
               [bent(0.7), bent(0.75), bent(0.8), bent(0.85)], ("thumb",)),
        _shape("half_open", "fingers half bent and apart, a relaxed presenting hand",
               Thumb(abduct=15.0, oppose=10.0, flex=(0.0, 10.0, 5.0)),
               [bent(0.2, 6), bent(0.25), bent(0.3, -6), bent(0.35, -12)], ("thumb",)),
        _shape("thumb_index_l", "thumb and index straight at a right angle (an L), rest curled",
               THUMB_UP, [straight(), curled(), curled(), curled()], ("thumb", "index")),
        _shape("hook", "index bent like a hook, the others curled", THUMB_TUCKED,
               [Finger((10.0, 80.0, 60.0)), curled(), curled(), curled()]),
    ]
}
HAND_SHAPES: tuple[str, ...] = tuple(SHAPES)


def hand_shape(name: str) -> HandShape:
    try:
        return SHAPES[name]
    except KeyError:
        raise SemgestError(
            f"unknown hand shape {name!r}; known: {', '.join(HAND_SHAPES)}"
        ) from None


# -- rotations ----------------------------------------------------------------------------
def _rot(axis: np.ndarray, degrees: float) -> np.ndarray:
    return axis_angle_to_quat(np.radians(degrees) * np.asarray(axis))


def _finger_quats(finger: Finger) -> list[np.ndarray]:
    knuckle = quat_mul(_rot(_SPREAD_AXIS, finger.spread), _rot(_CURL_AXIS, finger.curl[0]))
    return [knuckle, _rot(_CURL_AXIS, finger.curl[1]), _rot(_CURL_AXIS, finger.curl[2])]


def _thumb_quats(thumb: Thumb) -> list[np.ndarray]:
    base = quat_mul(
        _rot(_SPREAD_AXIS, thumb.abduct),
        quat_mul(_rot(_OPPOSE_AXIS, thumb.oppose), _rot(_THUMB_FLEX_AXIS, thumb.flex[0])),
    )
    return [base, _rot(_THUMB_FLEX_AXIS, thumb.flex[1]), _rot(_THUMB_FLEX_AXIS, thumb.flex[2])]


def _mirror_quat(q: np.ndarray) -> np.ndarray:
    # A reflection through the YZ plane keeps a rotation's x axis component, flips y and z.
    return np.array([q[0], -q[1], -q[2], q[3]])


def shape_rotations(name: str, side: str) -> dict[str, np.ndarray]:
    """Local rotations (xyzw quaternions) of the finger joints of one hand, by joint name."""
    shape = hand_shape(name)
    prefix = {"left": "Left", "right": "Right"}[side]
    out: dict[str, np.ndarray] = {}
    for seg, q in zip(SEGMENTS, _thumb_quats(shape.thumb), strict=True):
        out[f"{prefix}Finger0{seg}"] = q
    for f, finger in zip(FINGERS, shape.fingers, strict=True):
        for seg, q in zip(SEGMENTS, _finger_quats(finger), strict=True):
            out[f"{prefix}Finger{f}{seg}"] = q
    if side == "right":
        out = {n: _mirror_quat(q) for n, q in out.items()}
    return out
