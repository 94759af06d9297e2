"""Does a library gesture come out as authored once merged into rhythmic motion?

For each gesture, the stroke is merged into rhythmic tokens at a merge time and decoded
(:func:`semgest.pipeline.merge_and_decode`, the synthesis path); the decoded wrists at the
merge time are compared with the library clip's at the same point of its stroke (3/4 of
the way through), both relative to the hips. For a one-handed gesture the idle arm's
wrist is compared with the rhythmic motion decoded alone, in the frame of the upper chest
it hangs from (the torso itself may lean as the stroke does): it should keep its rhythm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.align.when import PlannedGesture

SPACING_S = 2.5  # between two gestures merged into the same rhythmic motion
FIRST_S = 1.5


@dataclass(frozen=True)
class Fidelity:
    gesture_id: str
    hands: str
    wrist_error_cm: dict[str, float]  # gesturing side(s) -> distance from the library's
    idle_error_cm: float | None  # one-handed: the idle wrist's distance from the rhythm's


def _hips_relative(motion, frame: int) -> dict[str, np.ndarray]:
    sk, pos = motion.skeleton, motion.positions()[frame]
    hips = pos[sk.index("Hips")]
    return {side: pos[sk.index(side + "Wrist")] - hips for side in ("Left", "Right")}


def _chest_frame(motion, frame: int) -> dict[str, np.ndarray]:
    sk = motion.skeleton
    glob, pos = motion.forward_kinematics()
    chest = sk.index("Chest2")
    return {side: glob[frame, chest].T @ (pos[frame, sk.index(side + "Wrist")] - pos[frame, chest])
            for side in ("Left", "Right")}


def gesture_fidelity(models, tokens, gesture_ids: list[str], options=None) -> list[Fidelity]:
    """Merge ``gesture_ids`` (variant 0) into ``tokens`` a few at a time and measure each."""
    from semgest.pipeline import SynthOptions, merge_and_decode

    options = options or SynthOptions()
    tok = models.tokenizer
    duration = tokens.num_frames / tok.config.fps
    per_pass = max(1, int((duration - FIRST_S - 1.0) // SPACING_S) + 1)
    out = []
    for start in range(0, len(gesture_ids), per_pass):
        batch = gesture_ids[start:start + per_pass]
        planned = [_planned(models.library, gid, FIRST_S + k * SPACING_S)
                   for k, gid in enumerate(batch)]
        motion, raw, kept = merge_and_decode(models, tokens, planned, [], duration, options)
        if raw is None:
            raw = tok.decode(tokens)
        for g in kept:
            frame = min(round(g.merge_time * tok.config.fps), motion.num_frames - 1)
            stroke = models.token_library.stroke_motion(g.gesture_id, g.variant)
            ours = _hips_relative(motion, frame)
            theirs = _hips_relative(stroke, min(round(0.75 * stroke.num_frames),
                                                stroke.num_frames - 1))
            sides = ("Left", "Right") if g.hands == "both" else (g.hands.title(),)
            idle = None
            if g.hands != "both":
                other = "Left" if g.hands == "right" else "Right"
                idle = float(np.linalg.norm(_chest_frame(motion, frame)[other]
                                            - _chest_frame(raw, frame)[other]))
            out.append(Fidelity(g.gesture_id, g.hands,
                                {s: float(np.linalg.norm(ours[s] - theirs[s])) for s in sides},
                                idle))
    return out


def _planned(library, gesture_id: str, merge_time: float) -> PlannedGesture:
    gesture = library.get(gesture_id)
    return PlannedGesture(gesture.id, gesture.label, 0, "", merge_time, merge_time,
                          merge_time - 0.75, merge_time + 0.25, False, 0,
                          library.hands(gesture_id, 0))
