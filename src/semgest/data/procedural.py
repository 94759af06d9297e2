"""Procedural rhythmic co-speech motion: beat gestures timed to a speech recording.

This is what the ``synthetic`` dataset pairs with TTS speech (no real speech-gesture
corpus can ship with semgest). From the word timings, the audio beats and the loudness
envelope of one utterance it plans *gesture units* (McNeill, Kendon): each unit starts
from a rest pose with a preparation, has one or more *strokes* that land on audio beats
or stressed (long content) words, a short post-stroke hold, and a retraction to rest (or,
between close units, to a low hold). Stroke size follows loudness; a unit uses one hand
or both, somewhere across the whole gesture space (midline to periphery, belly to above
the chest), with its own stroke direction (down-and-forward beats, outward sweeps,
forward pushes) and hand shapes that vary from stroke to stroke.

The plan becomes keyframes of :mod:`semgest.library.authoring`, whose IK solver, hand
shapes, breathing and sway turn it into a Motion on the default skeleton. On top come:
the spine's sway, twist and lean into each stroke and the head's drift and turns, both
livelier while gesturing (:func:`liven_spine`); and *posture shifts* every several
seconds (:func:`plan_postures`), each with its own rest pose (hands hanging, in front,
clasped, one of each) and the weight moved from foot to foot, the pelvis turning a little,
the feet planted apart (:func:`shift_weight`). Every speaker (:class:`SpeakerStyle`) has
its own energy, handedness, gesture-space size, tempo, rests and stance.

The ranges of :func:`random_style` were calibrated against *summary statistics* of a real
speaker (BEAT2 scott ``0_1_1``: wrist speed, pose variety, gesture space, head, spine and
wrist twist; ``benchmarks/procedural_calibration.py``); no frame of real motion is used.

Keyframe positions are wrist targets [side, up, forward] in cm from the upper chest,
side-relative (``side`` grows towards that hand's own side), as in the authoring format.
Every stroke key is a local extremum of the wrist path (the interpolation is shape
preserving), so the wrist stops exactly on the stroke time: a speed minimum on the beat.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, field

import librosa
import numpy as np

from semgest.audio.transcript import Words, normalize_word
from semgest.errors import SemgestError
from semgest.library.authoring import (
    AuthoredClip,
    HandKey,
    Key,
    Phases,
    body_angles_to_quats,
    solve_clip,
)
from semgest.motion.motion import Motion, gaussian_over_time
from semgest.motion.rotations import axis_angle_to_quat, matrix_to_quat, quat_mul, quat_to_matrix
from semgest.motion.skeleton import Skeleton
from semgest.motion.skeletons import default_skeleton
from semgest.retrieval.corpus import STOPWORDS

FPS = 60.0
PROCEDURAL_VERSION = 3  # recorded in each synthetic clip: a change re-animates a corpus
HANDS = ("left", "right")

MAX_STROKE_CM = 36.0  # real strokes peak near 250 cm/s
STROKE_S = 0.2  # the stroke: from the raised preparation pose down onto the beat
PREPARATION_S = 0.45  # from rest (or a low hold) up to the first raised pose of a unit
RETRACTION_S = 0.6
MIN_LEAD_S = 0.8  # no stroke before this (room for the preparation from rest)
MIN_TAIL_S = 0.75  # ... nor this close to the end (room for the retraction)
STRESS_MIN_LETTERS = 5
STRESS_MIN_SECONDS = 0.28
BEAT_IN_WORD_S = 0.08  # a beat this far outside a word still counts as on it
# Seconds a hand needs between two units' strokes for a full rest, or for a low hold.
FULL_REST_GAP_S = 0.3 + RETRACTION_S + 0.25 + PREPARATION_S + STROKE_S
LOW_HOLD_GAP_S = 0.25 + 0.45 + 0.1 + 0.35 + STROKE_S
END_REST_S = 0.3  # the last retraction ends this long before the clip does


REST_KINDS = ("front", "sides", "clasped", "one_side")


@dataclass(frozen=True)
class SpeakerStyle:
    """How one synthetic "speaker" gestures. Distances in cm, angles in degrees."""

    name: str = "speaker"
    amplitude: float = 1.0  # stroke size
    preferred_hand: str = "right"
    one_hand_share: float = 0.5  # share of units made with one hand (mostly the preferred)
    stroke_gap_s: float = 0.36  # shortest time between two strokes: the tempo of units
    unit_break_s: float = 1.8  # strokes further apart than this start a new unit
    beat_share: float = 0.8  # share of loud-enough unstressed beats that get a stroke
    gesture_height_cm: float = 0.0  # the gesture space higher (+) or lower (-)
    gesture_forward_cm: float = 0.0
    gesture_space: float = 1.0  # how far units spread across and up the gesture space
    rest_offset_cm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [side, up, forward]
    rest_kinds: tuple[str, ...] = REST_KINDS  # the rests this speaker returns to
    nod_deg: float = 7.0
    openness: float = 0.6  # 0: relaxed hands at strokes .. 1: open, spread hands
    lean_deg: float = 3.0  # forward lean while gesturing
    spine_deg: float = 5.0  # the spine's sway, twist and lean with the speech
    head_deg: float = 7.0  # the head's drift and turns
    weight_shift_cm: float = 3.0
    stance_cm: float = 6.0  # each foot this far out from under its hip
    posture_shift_s: float = 6.0  # mean time between shifts of weight and rest pose
    head_turn_deg: float = 8.0

    def __post_init__(self) -> None:
        if self.preferred_hand not in HANDS:
            raise SemgestError(f"preferred_hand must be 'left' or 'right', "
                               f"not {self.preferred_hand!r}")
        if not 0.2 <= self.stroke_gap_s <= 3.0:
            raise SemgestError(f"stroke_gap_s {self.stroke_gap_s} is outside 0.2 .. 3 s")
        if not 0.0 < self.amplitude <= 2.0:
            raise SemgestError(f"amplitude {self.amplitude} is outside (0, 2]")
        unknown = [k for k in self.rest_kinds if k not in REST_KINDS]
        if unknown or not self.rest_kinds:
            raise SemgestError(f"rest_kinds must be some of {', '.join(REST_KINDS)}, "
                               f"not {list(self.rest_kinds)}")

    def to_json(self) -> dict:
        return asdict(self)


def random_style(rng: np.random.Generator, name: str) -> SpeakerStyle:
    """A plausible speaker drawn at random: variety for a synthetic corpus."""
    def u(a: float, b: float) -> float:
        return round(float(rng.uniform(a, b)), 3)

    kinds = [k for k in REST_KINDS if rng.random() < 0.6] or [REST_KINDS[0]]
    return SpeakerStyle(
        name=name, amplitude=u(1.05, 1.55),
        preferred_hand="right" if rng.random() < 0.75 else "left",
        one_hand_share=u(0.3, 0.65), stroke_gap_s=u(0.28, 0.44), unit_break_s=u(1.4, 2.4),
        beat_share=u(0.75, 1.0), gesture_height_cm=u(-4, 4), gesture_forward_cm=u(-3, 5),
        gesture_space=u(0.8, 1.3),
        rest_offset_cm=(u(-1.5, 2.0), u(-1.5, 2.0), u(-1.0, 3.0)), rest_kinds=tuple(kinds),
        nod_deg=u(4.0, 10.0), openness=u(0.2, 0.95), lean_deg=u(1.5, 5.0),
        spine_deg=u(4.5, 8.0), head_deg=u(6.0, 11.0), weight_shift_cm=u(1.5, 4.5),
        stance_cm=u(2.0, 12.0), posture_shift_s=u(4.0, 9.0), head_turn_deg=u(4.0, 12.0),
    )


# -- loudness --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Loudness:
    """An RMS envelope, normalised so that loud speech is about 1."""

    times: np.ndarray
    values: np.ndarray

    def at(self, t: np.ndarray | float) -> np.ndarray:
        return np.interp(t, self.times, self.values, left=0.0, right=0.0)


def loudness_envelope(audio: np.ndarray, sample_rate: int, hop_s: float = 0.01) -> Loudness:
    """RMS (librosa) of mono audio, divided by its 95th percentile over voiced frames."""
    hop = max(1, round(hop_s * sample_rate))
    rms = librosa.feature.rms(y=np.asarray(audio, np.float32), frame_length=4 * hop,
                              hop_length=hop, center=True)[0].astype(np.float64)
    voiced = rms[rms > 0.1 * rms.max()] if rms.size and rms.max() > 0 else rms
    scale = float(np.percentile(voiced, 95)) if voiced.size else 1.0
    values = np.clip(rms / max(scale, 1e-9), 0.0, 1.5)
    return Loudness(np.arange(len(values)) * hop / sample_rate, values)


# -- the plan ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stroke:
    time: float
    strength: float  # 0 .. ~1.3, from loudness (and stress)
    stressed: bool
    word: str | None = None


@dataclass
class Unit:
    strokes: list[Stroke]
    hands: tuple[str, ...]  # ("right",), ("left",) or both
    home: np.ndarray  # [side, up, forward] centre of the unit's strokes
    beat: np.ndarray  # unit [side, up, forward]: the way each stroke moves onto its beat
    palm: str
    fingers: str | None
    shape: str  # hand shape at the strokes
    prep_shape: str

    @property
    def start(self) -> float:
        return self.strokes[0].time

    @property
    def end(self) -> float:
        return self.strokes[-1].time


@dataclass
class GesturePlan:
    duration: float
    units: list[Unit] = field(default_factory=list)

    @property
    def strokes(self) -> list[Stroke]:
        return [s for u in self.units for s in u.strokes]

    def summary(self) -> dict:
        """What a clip's metadata records: strokes and units, in seconds."""
        return {
            "strokes": [{"time": round(s.time, 4), "strength": round(s.strength, 3),
                         "stressed": s.stressed, "word": s.word} for s in self.strokes],
            "units": [{"start": round(u.start, 4), "end": round(u.end, 4),
                       "hands": list(u.hands), "shape": u.shape} for u in self.units],
        }


def is_stressed(word: str, start: float, end: float) -> bool:
    """A content word that is long in letters or in time: likely to carry a stress."""
    bare = normalize_word(word)
    if not bare or bare in STOPWORDS:
        return False
    return len(bare) >= STRESS_MIN_LETTERS or end - start >= STRESS_MIN_SECONDS


def _check_inputs(words: Words, duration: float) -> None:
    if not (duration > 0 and np.isfinite(duration)):
        raise SemgestError(f"the motion's duration must be positive, got {duration}")
    untimed = [w.word for w in words if not w.has_time]
    if untimed:
        raise SemgestError(f"{len(untimed)} words have no times (e.g. {untimed[0]!r}); "
                           "procedural motion needs word timings")


def candidate_strokes(words: Words, beats: np.ndarray, loudness: Loudness
                      ) -> tuple[list[Stroke], list[Stroke]]:
    """Stressed-word strokes (on the word's first beat, else a third into it) and
    strokes on the other beats that fall inside a word."""
    beats = np.sort(np.asarray(beats, dtype=float))
    stressed, used = [], set()
    for w in words:
        if w.end - w.start <= 0 or not is_stressed(w.word, w.start, w.end):
            continue
        first_part = w.start + 0.6 * (w.end - w.start)
        inside = np.flatnonzero((beats >= w.start - BEAT_IN_WORD_S) & (beats <= first_part))
        t = float(beats[inside[0]]) if inside.size else w.start + 0.33 * (w.end - w.start)
        used.update(inside.tolist()[:1])
        stressed.append(Stroke(t, float(loudness.at(t)) + 0.2, True, w.word))
    others = []
    spans = np.array([(w.start, w.end) for w in words if w.end > w.start]).reshape(-1, 2)
    for k, t in enumerate(beats):
        on_word = np.any((spans[:, 0] - BEAT_IN_WORD_S <= t) & (t <= spans[:, 1]))
        if k not in used and on_word:
            others.append(Stroke(float(t), float(loudness.at(t)), False))
    return stressed, others


def select_strokes(stressed: list[Stroke], others: list[Stroke], style: SpeakerStyle,
                   duration: float, rng: np.random.Generator) -> list[Stroke]:
    """Greedy: stressed words first, then loud beats, never closer than the style's gap."""
    loud = [s for s in others if s.strength > 0.25 and rng.random() < style.beat_share]
    ranked = stressed + sorted(loud, key=lambda s: -s.strength)
    chosen: list[Stroke] = []
    for s in ranked:
        if not MIN_LEAD_S <= s.time <= duration - MIN_TAIL_S:
            continue
        if all(abs(s.time - c.time) >= style.stroke_gap_s for c in chosen):
            chosen.append(s)
    return sorted(chosen, key=lambda s: s.time)


def _pauses(words: Words, min_gap: float = 0.3) -> list[tuple[float, float]]:
    return [(a.end, b.start) for a, b in itertools.pairwise(words) if b.start - a.end >= min_gap]


def group_units(strokes: list[Stroke], words: Words, style: SpeakerStyle,
                rng: np.random.Generator) -> list[list[Stroke]]:
    """Consecutive strokes in one unit unless far apart or split by a speech pause."""
    pauses = _pauses(words)
    groups: list[list[Stroke]] = []
    for s in strokes:
        if groups:
            last = groups[-1][-1].time
            paused = any(last < a and b < s.time for a, b in pauses)
            long_unit = len(groups[-1]) >= 3 and rng.random() < 0.25  # change hands now and then
            apart = s.time - last >= LOW_HOLD_GAP_S  # room to lower the hands between
            if not apart or (s.time - last <= style.unit_break_s and not paused
                             and not long_unit):
                groups[-1].append(s)
                continue
        groups.append([s])
    return groups


_STROKE_SHAPES = ("relaxed", "half_open", "cupped", "open", "flat")  # by openness
_PALMS = ("in up", "in", "down in", "up")


def _unit_for(strokes: list[Stroke], style: SpeakerStyle, rng: np.random.Generator) -> Unit:
    other = "left" if style.preferred_hand == "right" else "right"
    if rng.random() < style.one_hand_share:
        hands: tuple[str, ...] = (style.preferred_hand if rng.random() < 0.8 else other,)
    else:
        hands = HANDS
    # Across the whole gesture space: near the midline to the periphery, from the belly
    # to above the chest (McNeill's centre-centre to periphery).
    space = style.gesture_space
    side = (rng.uniform(10.0, 30.0) if len(hands) == 2 else rng.uniform(2.0, 30.0)) * space
    home = np.array([side, rng.uniform(-25.0, 0.0) * space + style.gesture_height_cm,
                     rng.uniform(24.0, 38.0) + style.gesture_forward_cm])
    level = np.clip(style.openness + rng.normal(0.0, 0.2), 0.0, 0.999)
    shape = _STROKE_SHAPES[int(level * len(_STROKE_SHAPES))]
    palm = _PALMS[int(rng.integers(len(_PALMS)))]
    fingers = "forward" if rng.random() < 0.6 else None
    return Unit(strokes, hands, home, _beat_direction(rng), palm, fingers, shape,
                prep_shape="half_open" if level > 0.3 else "relaxed")


def _beat_direction(rng: np.random.Generator) -> np.ndarray:
    """Mostly down-and-forward beats; now and then an outward sweep or a forward push."""
    kind = rng.choice(3, p=[0.6, 0.25, 0.15])
    base = ([0.0, -1.0, 0.5], [1.0, -0.4, 0.2], [0.0, -0.3, 1.0])[kind]
    direction = np.asarray(base) + rng.normal(0.0, 0.2, 3)
    return direction / np.linalg.norm(direction)


def plan_gestures(words: Words, beats: np.ndarray, loudness: Loudness, style: SpeakerStyle,
                  duration: float, seed: int = 0) -> GesturePlan:
    """Which strokes, grouped into which units, made by which hands, where."""
    _check_inputs(words, duration)
    rng = np.random.default_rng(seed)
    stressed, others = candidate_strokes(words, beats, loudness)
    strokes = select_strokes(stressed, others, style, duration, rng)
    units = [_unit_for(g, style, rng) for g in group_units(strokes, words, style, rng)]
    return GesturePlan(duration, units)


# -- keyframes -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Postures:
    """Posture shifts: stretches of the clip, each with a rest pose and a pelvis offset."""

    starts: np.ndarray  # [n] seconds, the first 0
    kinds: tuple[str, ...]  # rest pose of each stretch (REST_KINDS)
    pelvis_cm: np.ndarray  # [n] sideways pelvis offset of each stretch
    yaw_deg: np.ndarray  # [n] the pelvis's turn

    def at(self, t: float) -> int:
        return int(np.searchsorted(self.starts, t, side="right") - 1)


def plan_postures(duration: float, style: SpeakerStyle, seed: int = 0) -> Postures:
    rng = np.random.default_rng([seed, 3])
    starts = [0.0]
    while starts[-1] < duration:
        starts.append(starts[-1] + style.posture_shift_s * rng.uniform(0.6, 1.4))
    n = len(starts) - 1
    kinds = tuple(str(k) for k in rng.choice(style.rest_kinds, n))
    side = rng.choice([-1.0, 1.0]) * (-1.0) ** np.arange(n)  # weight from foot to foot
    pelvis = side * style.weight_shift_cm * rng.uniform(0.4, 1.0, n)
    return Postures(np.array(starts[:n]), kinds, pelvis, rng.uniform(-4.0, 4.0, n))


# Rest poses, wrist [side, up, forward] from the upper chest, elbow hint and palm.
_RESTS = {
    "sides": ([19.0, -35.0, 2.0], "out back"),  # arms hanging
    "front": ([10.0, -26.0, 15.0], "out down back"),  # hands loosely in front of the belly
    "clasped": ([7.0, -27.0, 16.0], "out down back"),  # hands together in front
}


def _rest_key(style: SpeakerStyle, hand: str, kind: str, low: bool = False) -> HandKey:
    """The speaker's rest of this ``kind`` for ``hand`` (``one_side``: the preferred hand
    hangs, the other rests in front); ``low``: a relaxed low hold in front, between close
    units."""
    if kind == "one_side":
        kind = "sides" if hand == style.preferred_hand else "front"
    at, elbow = _RESTS[kind]
    at = np.asarray(at) + np.asarray(style.rest_offset_cm)
    if low:
        lift = np.array([-2.0, 5.0, 10.0]) if kind == "sides" else np.array([1.0, 3.0, 5.0])
        return _hand_key(at + lift, "relaxed", "in", None, elbow="out down down back")
    return _hand_key(at, "relaxed", "in", None, elbow=elbow)


class _Timeline:
    """Per-part key lists, strictly increasing by at least one frame.

    The planner leaves room between keys; a key that would still land on or before the
    part's previous one is dropped (moving it instead would make the part jump)."""

    def __init__(self, duration: float, fps: float, style: SpeakerStyle, postures: Postures):
        self.duration, self.fps = duration, fps
        self.style, self.postures = style, postures
        self.parts: dict[str, list[tuple[int, object]]] = {}

    def rest(self, hand: str, t: float, low: bool = False) -> HandKey:
        return _rest_key(self.style, hand, self.postures.kinds[self.postures.at(t)], low)

    def last_time(self, part: str) -> float:
        keys = self.parts.get(part)
        return keys[-1][0] / self.fps if keys else 0.0

    def add(self, part: str, t: float, value) -> None:
        frame = round(t * self.fps)
        keys = self.parts.setdefault(part, [])
        if (not keys or frame > keys[-1][0]) and 1 <= frame < round(self.duration * self.fps):
            keys.append((frame, value))

    def keys(self) -> list[Key]:
        by_frame: dict[int, dict] = {}
        for part, keys in self.parts.items():
            for frame, value in keys:
                by_frame.setdefault(frame, {})[part] = value
        return [Key(t=f / self.fps, **parts) for f, parts in sorted(by_frame.items())]


SHOULDER = np.array([17.0, 18.0, 0.0])  # the shoulder joint, from the upper chest
MAX_REACH_CM = 46.0  # of the arm's 54: a gesture never locks the elbow straight


def _hand_key(at, shape: str, palm: str, fingers: str | None, elbow: str = "down out",
              lift: float = 0.0) -> HandKey:
    return HandKey(at=[float(v) for v in at], elbow=elbow, shape=shape, palm=palm,
                   fingers=fingers or "along", lift=lift)


def _next_use(units: list[Unit], k: int, hand: str) -> float | None:
    """The first stroke time of the next unit after ``k`` that uses ``hand``."""
    return next((u.start for u in units[k + 1:] if hand in u.hands), None)


def _add_hand_unit(line: _Timeline, unit: Unit, hand: str, style: SpeakerStyle, scale: float,
                   next_use: float | None, rng: np.random.Generator) -> None:
    """Preparation, strokes (raised pose -> down on the beat), hold, retraction."""
    amp = style.amplitude * scale
    first = unit.strokes[0].time
    # From rest (or a low hold) up to the first raised pose; none when the hand is
    # still holding from the last unit: it then goes straight to the raised pose.
    if first - STROKE_S - PREPARATION_S > line.last_time(hand) + 0.1:
        line.add(hand, first - STROKE_S - PREPARATION_S, _current_key(line, hand))
    for i, s in enumerate(unit.strokes):
        size = min(amp * (11.0 + 18.0 * min(s.strength, 1.3)), MAX_STROKE_CM)
        # Successive strokes of a unit wander about its home, so that no two are alike.
        centre = unit.home + rng.normal(0.0, 6.0, 3) * amp * np.array([1.5, 0.5, 0.7])
        raised = _apart(centre - 0.6 * size * unit.beat, unit)
        down = _apart(centre + 0.4 * size * unit.beat, unit)
        shape = unit.shape if rng.random() < 0.6 else _STROKE_SHAPES[int(rng.integers(5))]
        if s.time - STROKE_S > line.last_time(hand) + 0.1:  # else it rebounds off the last
            line.add(hand, s.time - STROKE_S,
                     _hand_key(raised, unit.prep_shape, unit.palm, unit.fingers))
        line.add(hand, s.time, _hand_key(down, shape, unit.palm, unit.fingers,
                                         lift=1.5 * s.strength * amp))
        following = unit.strokes[i + 1].time if i + 1 < len(unit.strokes) else next_use
        room = (following if following is not None else line.duration - END_REST_S) - s.time
        rebound = _apart(down - 0.25 * size * unit.beat, unit)
        if i + 1 < len(unit.strokes):
            if room > 2 * STROKE_S + 0.15:
                line.add(hand, s.time + min(0.3, 0.3 * room),
                         _hand_key(rebound, unit.prep_shape, unit.palm, unit.fingers))
        else:
            _end_unit(line, unit, hand, style, s.time, rebound, next_use, rng)


def _apart(at: np.ndarray, unit: Unit, min_side_cm: float = 8.0) -> np.ndarray:
    """A gesture's wrist target within reach (the elbow never locks straight), both hands
    of a two-handed unit each on their own side of the midline."""
    at = np.array(at, float)
    if len(unit.hands) == 2:
        at[0] = max(at[0], min_side_cm)
    reach = np.linalg.norm(at - SHOULDER)
    if reach > MAX_REACH_CM:
        at = SHOULDER + (at - SHOULDER) * MAX_REACH_CM / reach
    return at


def _end_unit(line: _Timeline, unit: Unit, hand: str, style: SpeakerStyle, last: float,
              rebound: list[float], next_use: float | None, rng: np.random.Generator) -> None:
    """Post-stroke hold, then retraction to rest, to a low hold, or none (close units)."""
    gap = (next_use - last) if next_use is not None else np.inf
    end_room = line.duration - END_REST_S - last
    hold = min(0.3 + rng.uniform(0.0, 0.2), 0.35 * min(gap, end_room))
    line.add(hand, last + hold, _hand_key(rebound, unit.prep_shape, unit.palm, unit.fingers))
    if gap >= FULL_REST_GAP_S:
        t = last + hold + min(RETRACTION_S, end_room - hold)
        line.add(hand, t, line.rest(hand, t))
    elif gap >= LOW_HOLD_GAP_S:
        line.add(hand, last + hold + 0.45, line.rest(hand, last, low=True))


def _current_key(line: _Timeline, hand: str) -> HandKey:
    keys = line.parts.get(hand)
    return keys[-1][1] if keys else line.rest(hand, 0.0)


def _add_torso(line: _Timeline, unit: Unit, style: SpeakerStyle) -> None:
    yaw = 0.0
    if len(unit.hands) == 1:  # turn a little towards the gesturing hand (+ yaw: its left)
        yaw = 2.0 if unit.hands[0] == "left" else -2.0
    start = unit.start - STROKE_S - 0.2
    if start > line.last_time("torso") + 0.3:
        line.add("torso", start, [style.lean_deg, yaw, 0.0])
    line.add("torso", unit.end + 0.3, [0.6 * style.lean_deg, 0.5 * yaw, 0.0])


def _add_head(line: _Timeline, plan: GesturePlan, style: SpeakerStyle,
              rng: np.random.Generator) -> None:
    """Nods on strokes (full on stressed words), and a slow turn per unit."""
    strokes = plan.strokes
    yaw = 0.0
    for unit in plan.units:
        if len(unit.hands) == 1:
            toward = 1.0 if unit.hands[0] == "left" else -1.0
            yaw = toward * style.head_turn_deg * rng.uniform(0.3, 1.0)
        else:
            yaw = style.head_turn_deg * rng.uniform(-0.6, 0.6)
        for s in unit.strokes:
            k = strokes.index(s)
            after = strokes[k + 1].time - s.time if k + 1 < len(strokes) else 0.8
            nod = style.nod_deg * (1.0 if s.stressed else 0.35) * min(s.strength, 1.2)
            if s.time - 0.15 > line.last_time("head") + 0.1:
                line.add("head", s.time - 0.15, [-0.2 * nod, yaw, 0.0])
            line.add("head", s.time, [nod, yaw, 0.0])
            line.add("head", s.time + min(0.3, 0.45 * after), [0.2 * nod, yaw, 0.0])
    if plan.units:
        line.add("head", plan.units[-1].end + 0.8, [0.0, 0.3 * yaw, 0.0])


def plan_keys(plan: GesturePlan, style: SpeakerStyle, postures: Postures, seed: int = 0,
              fps: float = FPS) -> list[Key]:
    rng = np.random.default_rng([seed, 1])
    line = _Timeline(plan.duration, fps, style, postures)
    settle = min(0.35, plan.duration / 3)
    if not plan.units or plan.units[0].start - STROKE_S - PREPARATION_S > settle + 0.1:
        for hand in HANDS:  # settle from the neutral rest into this speaker's rest
            line.add(hand, settle, line.rest(hand, settle))
    _add_rest_changes(line, plan)
    for k, unit in enumerate(plan.units):
        for hand in unit.hands:
            scale = 1.0 if hand == style.preferred_hand or len(unit.hands) == 1 else 0.8
            _add_hand_unit(line, unit, hand, style, scale, _next_use(plan.units, k, hand), rng)
        _add_torso(line, unit, style)
    _add_head(line, plan, style, rng)
    for hand in HANDS:
        if line.last_time(hand) < plan.duration - END_REST_S - 0.3:
            line.add(hand, plan.duration - END_REST_S, line.rest(hand, plan.duration))
    return line.keys()


def _add_rest_changes(line: _Timeline, plan: GesturePlan) -> None:
    """A hand at rest when the posture shifts moves to the new rest (keys in time order:
    only into the stretches of the clip before the first unit that uses it)."""
    for hand in HANDS:
        first = next((u.start for u in plan.units if hand in u.hands), plan.duration)
        for start in line.postures.starts[1:]:
            if start + 0.8 < first - STROKE_S - PREPARATION_S - 0.1:
                line.add(hand, start + 0.8, line.rest(hand, start))


# -- motion ------------------------------------------------------------------------------------
def plan_to_motion(plan: GesturePlan, style: SpeakerStyle, seed: int = 0,
                   skeleton: Skeleton | None = None, fps: float = FPS) -> Motion:
    skeleton = skeleton if skeleton is not None else default_skeleton()
    postures = plan_postures(plan.duration, style, seed)
    keys = plan_keys(plan, style, postures, seed, fps)
    # model_construct: a procedural clip may be longer than a library gesture (12 s cap);
    # the keys themselves are validated Key objects.
    clip = AuthoredClip.model_construct(duration=plan.duration, keys=keys or [Key(t=0.1)],
                                        phases=Phases(stroke=(0.0, 0.1), hold=0.1))
    motion = solve_clip(clip, skeleton, fps, seed=f"procedural-{seed}")
    motion = liven_spine(motion, plan, style, np.random.default_rng([seed, 4]))
    return shift_weight(motion, postures, style, np.random.default_rng([seed, 2]))


def procedural_motion(words: Words, beats: np.ndarray, loudness: Loudness,
                      style: SpeakerStyle, duration: float, seed: int = 0,
                      skeleton: Skeleton | None = None, fps: float = FPS
                      ) -> tuple[Motion, GesturePlan]:
    """Rhythmic co-speech motion for one utterance, and the plan it follows."""
    plan = plan_gestures(words, beats, loudness, style, duration, seed)
    return plan_to_motion(plan, style, seed, skeleton, fps), plan


# -- the spine and head ---------------------------------------------------------------------
SPINE_NOISE_S = 0.4  # time scale of the spine's drift
HEAD_NOISE_S = 0.3
FINGER_NOISE_S = 0.25
FINGER_FLUTTER_DEG = 3.0


def smooth_noise(frames: int, fps: float, scale_s: float, rng: np.random.Generator,
                 dims: int = 3) -> np.ndarray:
    """Gaussian-filtered white noise ``[frames, dims]`` with unit std per dimension."""
    pad = round(3 * scale_s * fps)
    noise = gaussian_over_time(rng.normal(size=(frames + 2 * pad, dims)), scale_s * fps)
    noise = noise[pad:pad + frames]
    return noise / np.maximum(noise.std(axis=0, keepdims=True), 1e-9)


def gesturing(plan: GesturePlan, t: np.ndarray, fps: float, margin_s: float = 0.6
              ) -> np.ndarray:
    """0 .. 1 per time: how much the speaker is inside a gesture unit (smoothed)."""
    inside = np.zeros(len(t))
    for unit in plan.units:
        inside[(t >= unit.start - margin_s) & (t <= unit.end + margin_s)] = 1.0
    return gaussian_over_time(inside, 0.25 * fps)


def liven_spine(motion: Motion, plan: GesturePlan, style: SpeakerStyle,
                rng: np.random.Generator) -> Motion:
    """The spine sways, twists and leans into each stroke, the head drifts and turns; both
    more while gesturing. Rotations are added on top of the solved ones, so the arms ride
    along with the chest as a body's do."""
    n, fps = motion.num_frames, motion.fps
    t = np.arange(n) / fps
    active = gesturing(plan, t, fps)
    spine = style.spine_deg * (0.5 + 0.5 * active)[:, None] * np.array([1.0, 1.3, 0.6]) \
        * smooth_noise(n, fps, SPINE_NOISE_S, rng)  # [pitch, yaw, roll]
    for s in plan.strokes:  # lean into the stroke: a pitch bump that peaks on the beat
        spine[:, 0] += 0.6 * style.spine_deg * min(s.strength, 1.2) \
            * np.exp(-0.5 * ((t - s.time) / 0.15) ** 2)
    head = style.head_deg * (0.4 + 0.6 * active)[:, None] * np.array([0.8, 1.2, 0.5]) \
        * smooth_noise(n, fps, HEAD_NOISE_S, rng)
    sk, out = motion.skeleton, motion.copy()
    for name, part, share in (("Chest", spine, 0.45), ("Chest2", spine, 0.55),
                              ("Neck", head, 0.4), ("Head", head, 0.6)):
        j = sk.index(name)
        out.rotations[:, j] = quat_mul(out.rotations[:, j], body_angles_to_quats(share * part))
    for j in sk.finger_joints:  # fingers never quite still
        flutter = np.radians(FINGER_FLUTTER_DEG) * smooth_noise(n, fps, FINGER_NOISE_S, rng)
        out.rotations[:, j] = quat_mul(out.rotations[:, j], axis_angle_to_quat(flutter))
    return out


# -- weight shifts ---------------------------------------------------------------------------
SHIFT_S = 1.0  # how long a posture shift takes
HIPS_SWAY_DEG = 1.2  # the pelvis's small rocking between shifts


def _stepped(postures: Postures, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Values of the stretches, each change eased over SHIFT_S from the stretch's start."""
    out = np.full(len(t), float(values[0]))
    for k in range(1, len(values)):
        u = np.clip((t - postures.starts[k]) / SHIFT_S, 0.0, 1.0)
        out += (values[k] - values[k - 1]) * u * u * (3 - 2 * u)
    return out


def shift_weight(motion: Motion, postures: Postures, style: SpeakerStyle,
                 rng: np.random.Generator) -> Motion:
    """The pelvis moves sideways from foot to foot at each posture shift, sways a little
    between, rolls with the shift and turns; the legs are re-aimed so that the feet stay
    planted and flat, and the chest counter-rolls to keep the torso upright."""
    sk = motion.skeleton
    t = np.arange(motion.num_frames) / motion.fps
    amount = max(style.weight_shift_cm, 1e-6)
    period, phase = rng.uniform(5.0, 9.0), rng.uniform(0, 2 * np.pi)
    shift = _stepped(postures, postures.pelvis_cm, t) \
        + 0.25 * amount * np.sin(2 * np.pi * t / period + phase)
    sway = np.radians(HIPS_SWAY_DEG) * smooth_noise(len(t), motion.fps, SPINE_NOISE_S, rng)
    yaw = np.radians(_stepped(postures, postures.yaw_deg, t)) + sway[:, 1]
    ankles_before = motion.positions()[:, [sk.index("LeftAnkle"), sk.index("RightAnkle")]]
    out = motion.copy()
    out.root_translation[:, 0] += shift
    roll = np.radians(1.5) * shift / amount + sway[:, 2]  # hips drop on the unloaded side
    zero = 0 * roll
    hips_turn = axis_angle_to_quat(np.stack([sway[:, 0], yaw, roll], 1))
    chest_counter = axis_angle_to_quat(np.stack([zero, zero, -0.8 * roll], 1))
    hips, chest = sk.index("Hips"), sk.index("Chest")
    out.rotations[:, hips] = quat_mul(hips_turn, out.rotations[:, hips])
    out.rotations[:, chest] = quat_mul(chest_counter, out.rotations[:, chest])
    stance = np.array([[style.stance_cm, 0.0, 0.0], [-style.stance_cm, 0.0, 0.0]])
    _plant_feet(out, ankles_before[0] + stance)
    return out


def _plant_feet(motion: Motion, ankle_targets: np.ndarray) -> None:
    """Aim each straight leg at its planted ankle; the ankle undoes the leg's rotation."""
    sk = motion.skeleton
    glob, pos = motion.forward_kinematics()
    for k, side in enumerate(("Left", "Right")):
        hip, knee, ankle = (sk.index(side + n) for n in ("Hip", "Knee", "Ankle"))
        parent_rot = glob[:, sk.parents[hip]]
        rest_leg = sk.offsets[knee] + sk.offsets[ankle]
        wanted = np.einsum("tba,tb->ta", parent_rot, ankle_targets[k] - pos[:, hip])
        aim = _shortest_arc(np.broadcast_to(rest_leg, wanted.shape), wanted)
        motion.rotations[:, hip] = matrix_to_quat(aim)
        leg_rot = parent_rot @ aim @ quat_to_matrix(motion.rotations[:, knee])
        motion.rotations[:, ankle] = matrix_to_quat(np.swapaxes(leg_rot, -1, -2))


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrices ``[T, 3, 3]`` turning directions ``a`` onto ``b`` the short way."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    axis = np.cross(a, b)
    angle = np.arctan2(np.linalg.norm(axis, axis=-1), np.sum(a * b, axis=-1))
    rotvec = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
    return quat_to_matrix(axis_angle_to_quat(rotvec * angle[:, None]))
