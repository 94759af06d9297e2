"""How to merge (paper Sec. 6.2): stroke tokens into the rhythmic tokens, blended in the
quantiser's latent space, then decoded.

For each planned gesture the rhythmic latents of the stroke's token steps are replaced by
the stroke's latents from the token library, placed so the merge time falls three
quarters of the way through them. Around the replacement, over ``ramp`` token steps on
each side, the two are mixed: the semantic weight rises from 0.3 to 0.7 along a half
cosine before the replacement and falls back symmetrically after it, and the raw weight is
one minus it. In the ramps the semantic latent is the stroke's first (before) or last
(after) latent held, so the ramps ease the rhythmic motion towards the stroke's edge poses.
``blend=False`` is the paper's hard-replace ablation (no ramps).

Body and hands are merged in their own latent spaces. A one-handed gesture (the library's
``hands`` is ``left`` or ``right``) keeps the other arm and hand of the rhythmic motion:
after decoding both, that side's joints are taken from the rhythmic decode with the same
weights, at frame rate.

Hand shapes and arms (our addition to the paper, on by default): the decoded fingers of
the gesturing hand(s) are replaced, with the same weights, by the library clip's own,
because a small tokenizer's hand codes lose rare shapes; so are the gesturing arms, eased
in and out over the ramps, because its body codes can move a rare arm pose by tens of
centimetres (:func:`restore_hand_shapes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.errors import SemgestError
from semgest.memory import release_freed_memory
from semgest.merge.when import BEAT_SEARCH_S, LEAD_FRACTION, Dropped, PlannedGesture
from semgest.motion.motion import Motion
from semgest.threads import Prefetched

W_LOW, W_HIGH = 0.3, 0.7
RAMP_SECONDS = 0.4  # each side; 6 steps at 15 tokens/s, 3 at the paper's 7.5
PARTS = ("body", "hands")
SIDE_JOINTS = ("Collar", "Shoulder", "Elbow", "Wrist", "Finger")


def ramp_steps(token_rate: float, seconds: float = RAMP_SECONDS) -> int:
    return max(1, round(seconds * token_rate))


def ramp_weights(steps: int) -> np.ndarray:
    """``steps`` semantic weights rising from 0.3 to 0.7 along a half cosine."""
    if steps <= 1:
        return np.full(max(steps, 0), 0.5 * (W_LOW + W_HIGH))
    x = np.arange(steps) / (steps - 1)
    return W_LOW + (W_HIGH - W_LOW) * 0.5 * (1 - np.cos(np.pi * x))


@dataclass
class Segment:
    """Where one gesture's stroke goes, in token steps."""

    gesture: PlannedGesture
    start_step: int
    latents: dict[str, np.ndarray]  # [Ls, C] per part

    @property
    def length(self) -> int:
        return len(self.latents["body"])


def place(gesture: PlannedGesture, stroke_latents: dict[str, np.ndarray], token_rate: float,
          num_steps: int) -> Segment | None:
    """The stroke's first step so that the merge time is 3/4 through it; None when the
    token sequence is shorter than the stroke."""
    length = len(stroke_latents["body"])
    if length > num_steps:
        return None
    first = round(gesture.merge_time * token_rate - 0.75 * length)
    return Segment(gesture, min(max(first, 0), num_steps - length), stroke_latents)


def place_strokes(planned: list[PlannedGesture], stroke_latents, token_rate: float,
                  num_steps: int, dropped: list[Dropped]
                  ) -> tuple[list[Segment], list[PlannedGesture]]:
    """The segments of the gestures whose stroke tokens exist and fit in ``num_steps``, and
    those gestures; the others go to ``dropped`` with the reason. ``stroke_latents(g)``
    gives a gesture's stroke latents per part, or raises :class:`SemgestError`."""
    segments, kept = [], []
    for g in planned:
        try:
            latents = stroke_latents(g)
        except SemgestError as exc:
            dropped.append(Dropped(g.gesture_id, g.word_index, f"no stroke tokens: {exc}"))
            continue
        seg = place(g, latents, token_rate, num_steps)
        if seg is None:
            dropped.append(Dropped(g.gesture_id, g.word_index, "the stroke is longer than "
                                   "the generated motion"))
            continue
        segments.append(seg)
        kept.append(g)
    return segments, kept


def merge_latents(raw: dict[str, np.ndarray], segments: list[Segment], *, ramp: int,
                  blend: bool = True) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Merged latents per part, and the semantic weight per token step (0 = rhythmic)."""
    num_steps = len(raw["body"])
    weight = np.zeros(num_steps)
    merged = {p: np.array(raw[p], dtype=np.float32, copy=True) for p in PARTS}
    rise = ramp_weights(ramp) if blend else np.zeros(0)
    for seg in segments:
        # A stroke may reach past either end of the steps given (a live window): clip it.
        a, b = seg.start_step, seg.start_step + seg.length
        lo, hi = min(max(a, 0), num_steps), min(max(b, 0), num_steps)
        for p in PARTS:
            merged[p][lo:hi] = seg.latents[p][lo - a:hi - a]
        weight[lo:hi] = 1.0
        for steps, edge in ((range(a - len(rise), a), 0), (range(b, b + len(rise)), -1)):
            ws = rise if edge == 0 else rise[::-1]
            for s, w in zip(steps, ws, strict=True):
                if 0 <= s < num_steps and weight[s] < w:  # never weaken another stroke
                    for p in PARTS:
                        merged[p][s] = (w * seg.latents[p][edge] + (1 - w) * raw[p][s])
                    weight[s] = w
    return merged, weight


def frame_weights(weight: np.ndarray, downsample: int, n_frames: int) -> np.ndarray:
    """Per-token weights at frame rate, linear between token centres (a step per token
    would make whatever follows the weights move in jerks); every frame of a token at
    full weight (a stroke's own) stays at full weight."""
    centres = (np.arange(len(weight)) + 0.5) * downsample - 0.5
    out = np.interp(np.arange(n_frames), centres, weight)
    out[np.repeat(weight, downsample)[:n_frames] >= 1.0] = 1.0
    return out


def side_joints(skeleton, side: str) -> np.ndarray:
    """Indices of the arm and finger joints of ``side`` ("Left" or "Right")."""
    return np.array([i for i, name in enumerate(skeleton.names)
                     if name.startswith(side) and any(k in name for k in SIDE_JOINTS)],
                    dtype=np.int64)


def idle_arm_blends(segments: list[Segment], weight: np.ndarray, downsample: int,
                    n_frames: int, skeleton) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    """``(lo, hi, idle joints, frame weights [hi - lo])`` of each one-handed gesture: where
    the idle arm's joints blend back to the rhythmic motion, in the segments' order."""
    frame_w = frame_weights(weight, downsample, n_frames)
    blends = []
    for seg in segments:
        if seg.gesture.hands not in ("left", "right"):
            continue
        idle = side_joints(skeleton, "Left" if seg.gesture.hands == "right" else "Right")
        lo, hi = _frame_span(seg, weight, downsample, n_frames)
        blends.append((lo, hi, idle, frame_w[lo:hi]))
    return blends


def apply_idle_arms(rotations: np.ndarray, first: int, raw: np.ndarray, blends) -> None:
    """Blend ``raw``'s idle arms into ``rotations`` in place; both hold frames
    ``first..first+len-1`` of the motion that ``blends`` (:func:`idle_arm_blends`) are for."""
    last = first + len(rotations)
    for lo, hi, idle, w in blends:
        a, b = max(lo, first), min(hi, last)
        if a < b:
            here = slice(a - first, b - first)
            rotations[here, idle] = _nlerp(rotations[here, idle], raw[here, idle],
                                           w[a - lo:b - lo, None, None])


def keep_idle_arms(merged: Motion, raw: Motion, segments: list[Segment], weight: np.ndarray,
                   downsample: int) -> Motion:
    """For one-handed gestures, the idle arm's joints from the rhythmic motion."""
    rotations = merged.rotations.copy()
    blends = idle_arm_blends(segments, weight, downsample, len(rotations), merged.skeleton)
    apply_idle_arms(rotations, 0, raw.rotations, blends)
    return Motion(merged.skeleton, merged.fps, merged.root_translation, rotations,
                  merged.local_translations)


def decode_merged(tokenizer, merged: dict[str, np.ndarray], raw: dict[str, np.ndarray],
                  segments: list[Segment], weight: np.ndarray, num_frames: int,
                  origin=None) -> Motion:
    """``keep_idle_arms(decode(merged), decode(raw))`` window by window: the rhythmic
    latents are decoded only where an idle arm needs them, one window ahead in a second
    thread, so that neither decode is ever held whole beside the other."""
    # The motion is the run's largest allocation: first give back what the earlier stages
    # freed (audio features, generation, the retriever's batches), so it does not add to it.
    release_freed_memory()
    frames = min(num_frames, len(merged["body"]) * tokenizer.config.downsample)
    blends = idle_arm_blends(segments, weight, tokenizer.config.downsample, frames,
                             tokenizer.skeleton)
    if not blends:
        return tokenizer.decode_latents(merged, num_frames, origin)
    spans = [(lo, hi) for lo, hi, _, _ in blends]
    with Prefetched(tokenizer.decode_rotations(raw, num_frames, spans)) as prefetched:
        pending = iter(prefetched)

        def adjust(first: int, rotations: np.ndarray) -> None:
            release_freed_memory()  # the last window's temporaries, in both threads
            last = first + len(rotations)
            if any(lo < last and first < hi for lo, hi in spans):
                raw_first, raw_rotations = next(pending)
                if raw_first != first:
                    raise SemgestError(f"decode windows out of step ({raw_first} != {first})")
                apply_idle_arms(rotations, first, raw_rotations, blends)

        return tokenizer.decode_latents(merged, num_frames, origin, adjust=adjust)


def restore_hand_shapes(merged: Motion, segments: list[Segment], shapes: list[Motion | None],
                        weight: np.ndarray, downsample: int, arms: bool = False,
                        fingers: bool = True, *, in_place: bool = False) -> Motion:
    """The gesturing hands' finger rotations from each stroke's library clip (``shapes``,
    one per segment, frame for frame with its stroke; None to skip), with the merge's
    weights at frame rate and the clip's edge frames held in the ramps. The tokenizer's
    hand codes round a rare hand shape to a common one (three raised fingers decode as
    one), which would change what a counting or emblem gesture says.

    ``arms``: the gesturing arms too (collar, shoulder, elbow, wrist), so that where the
    hands go is the library's (two palms pressed beside the head stay two). Their weight is
    1 over the stroke and eases to 0 along a half cosine over ``ARM_EASE_S`` on each side
    (longer than the latent ramps: a hand raised above the head needs time to get there).
    ``fingers=False`` leaves the decoded fingers (the arms alone, with ``arms``).
    ``in_place`` changes ``merged``'s rotations rather than a copy of them."""
    n = len(merged.rotations)
    frame_w = frame_weights(weight, downsample, n)
    rotations = merged.rotations if in_place else merged.rotations.copy()
    ease = max(1, round(ARM_EASE_S * merged.fps))
    for seg, shape in zip(segments, shapes, strict=True):
        if shape is None:
            continue
        first, last = seg.start_step * downsample, (seg.start_step + seg.length) * downsample
        lo, hi = _frame_span(seg, weight, downsample, n)
        parts = []
        if fingers:
            parts.append((_gesturing_joints(merged, seg.gesture.hands, fingers=True), lo, hi,
                          frame_w[lo:hi]))
        if arms:
            a, b = max(0, first - ease), min(n, last + ease)
            outside = np.maximum(first - np.arange(a, b), np.arange(a, b) - (last - 1))
            eased = 0.5 * (1 + np.cos(np.pi * np.clip(outside, 0, ease) / ease))
            parts.append((_gesturing_joints(merged, seg.gesture.hands, fingers=False), a, b,
                          eased))
        for joints, a, b, w in parts:
            index = np.clip(np.arange(a, b) - first, 0, shape.num_frames - 1)
            target = shape.rotations[index][:, joints]
            rotations[a:b, joints] = _nlerp(rotations[a:b, joints], target, w[:, None, None])
    return Motion(merged.skeleton, merged.fps, merged.root_translation, rotations,
                  merged.local_translations)


ARM_EASE_S = 0.6
ARM_JOINTS = ("Collar", "Shoulder", "Elbow", "Wrist")


def _gesturing_joints(motion: Motion, hands: str, fingers: bool) -> np.ndarray:
    """The finger joints (or the arm joints) of the side(s) that make the gesture."""
    sides = {"left": ("Left",), "right": ("Right",)}.get(hands, ("Left", "Right"))
    names = motion.skeleton.names
    if fingers:
        return np.array([j for j in motion.skeleton.finger_joints
                         if names[j].startswith(sides)], dtype=np.int64)
    return np.array([motion.skeleton.index(s + a) for s in sides for a in ARM_JOINTS],
                    dtype=np.int64)


def _frame_span(seg: Segment, weight: np.ndarray, downsample: int, n_frames: int):
    """Frames of the segment and its ramps (the contiguous non-zero weight around it)."""
    a, b = seg.start_step, seg.start_step + seg.length
    while a > 0 and 0 < weight[a - 1] < 1:
        a -= 1
    while b < len(weight) and 0 < weight[b] < 1:
        b += 1
    return max(a, 0) * downsample, min(max(b, 0) * downsample, n_frames)


def lookahead_seconds(stroke_s: float, ramp_s: float = RAMP_SECONDS,
                      search_s: float = BEAT_SEARCH_S) -> float:
    """How far before its trigger word a gesture can change the motion: the beat snap may
    move the merge time ``search_s`` earlier, the stroke starts 3/4 of its length before
    it, and the latent ramps (or the arms' longer ease) start before that. Motion earlier
    than this before the next unheard word is final: the bounded lookahead of live mode."""
    return search_s + LEAD_FRACTION * stroke_s + max(ramp_s, ARM_EASE_S)


def shifted(segments: list[Segment], offset: int) -> list[Segment]:
    """The segments in a window of steps that starts at step ``offset``."""
    return [Segment(s.gesture, s.start_step - offset, s.latents) for s in segments]


def _nlerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Normalised linear blend of unit quaternions (sign-aligned): 0 -> q0, 1 -> q1."""
    sign = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    q = (1 - w) * q0 + w * sign * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
