"""Does a library gesture come out as authored once merged into rhythmic motion?

For each gesture, the stroke is merged into rhythmic tokens at a merge time and decoded
(:func:`semgest.synth.decode.merge_and_decode`, the synthesis path); the decoded wrists at the
merge time are compared with the library clip's at the same point of its stroke (3/4 of
the way through), both relative to the hips. For a one-handed gesture the idle arm's
wrist is compared with the rhythmic motion decoded alone, in the frame of the upper chest
it hangs from (the torso itself may lean as the stroke does): it should keep its rhythm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgest.merge.when import PlannedGesture
from semgest.synth.decode import merge_and_decode
from semgest.synth.options import SynthOptions

SPACING_S = 2.5  # between two gestures merged into the same rhythmic motion
FIRST_S = 1.5


@dataclass(frozen=True)
class Fidelity:
    gesture_id: str
    hands: str
    wrist_error_cm: dict[str, float]  # gesturing side(s) -> distance from the library's
    idle_error_cm: float | None  # one-handed: the idle wrist's distance from the rhythm's


SIDES = ("Left", "Right")


def _wrists(motion) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per side, the wrist ``[T, 3]`` relative to the hips, and in the upper chest's frame."""
    sk = motion.skeleton
    glob, pos = motion.forward_kinematics()
    hips, chest = sk.index("Hips"), sk.index("Chest2")
    wrist = {s: pos[:, sk.index(s + "Wrist")] for s in SIDES}
    to_chest = np.swapaxes(glob[:, chest], -1, -2)
    return ({s: w - pos[:, hips] for s, w in wrist.items()},
            {s: np.einsum("tab,tb->ta", to_chest, w - pos[:, chest]) for s, w in wrist.items()})


def gesture_fidelity(models, tokens, gesture_ids: list[str], options=None) -> list[Fidelity]:
    """Merge ``gesture_ids`` (variant 0) into ``tokens`` a few at a time and measure each."""

    options = options or SynthOptions()
    tok = models.tokenizer
    duration = tokens.num_frames / tok.config.fps
    per_pass = max(1, int((duration - FIRST_S - 1.0) // SPACING_S) + 1)
    out = []
    for start in range(0, len(gesture_ids), per_pass):
        batch = gesture_ids[start:start + per_pass]
        planned = [_planned(models.library, gid, FIRST_S + k * SPACING_S)
                   for k, gid in enumerate(batch)]
        motion, kept = merge_and_decode(models, tokens, planned, [], duration, options)
        raw = tok.decode(tokens)
        (ours, ours_chest), (_, raw_chest) = _wrists(motion), _wrists(raw)
        for g in kept:
            frame = min(round(g.merge_time * tok.config.fps), motion.num_frames - 1)
            stroke = models.token_library.stroke_motion(g.gesture_id, g.variant)
            theirs, _ = _wrists(stroke)
            at = min(round(0.75 * stroke.num_frames), stroke.num_frames - 1)
            sides = SIDES if g.hands == "both" else (g.hands.title(),)
            idle = None
            if g.hands != "both":
                other = "Left" if g.hands == "right" else "Right"
                idle = float(np.linalg.norm(ours_chest[other][frame] - raw_chest[other][frame]))
            out.append(Fidelity(g.gesture_id, g.hands,
                                {s: float(np.linalg.norm(ours[s][frame] - theirs[s][at]))
                                 for s in sides}, idle))
    return out


def _planned(library, gesture_id: str, merge_time: float) -> PlannedGesture:
    gesture = library.get(gesture_id)
    return PlannedGesture(gesture.id, gesture.label, 0, "", merge_time, merge_time,
                          merge_time - 0.75, merge_time + 0.25, False, 0,
                          library.hands(gesture_id, 0))
