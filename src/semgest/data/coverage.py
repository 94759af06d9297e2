"""Pose-space coverage: motion that visits the whole reachable space of the arms.

Co-speech motion, ours or a person's, keeps the hands in front of the body most of the
time; a tokenizer trained only on it rounds every rarer pose (hands above the head, behind
the back, crossed, on the face) to a common one. This module makes clips that wander
through the arms' whole reach with every hand shape, palm direction and elbow placement,
with the spine and head turning too, so that the tokenizer's codes cover the human range.
None of it imitates speech: it is for the tokenizer, not the generator.

Each clip is a chain of random keyframes (:mod:`semgest.library.authoring`), a new target
for each hand every 0.25 to 1.2 s, solved by IK; targets are drawn uniformly in the
hand's reachable volume in front of, beside, above and partly behind the body.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semgest.data.procedural import (
    GesturePlan,
    SpeakerStyle,
    liven_spine,
    plan_postures,
    shift_weight,
)
from semgest.errors import SemgestError
from semgest.library.authoring import AuthoredClip, HandKey, Key, Phases, solve_clip
from semgest.library.handshapes import SHAPES
from semgest.motion.bvh import save_bvh
from semgest.motion.motion import Motion
from semgest.motion.skeletons import default_skeleton

CLIP_SECONDS = 8.0
SHOULDER = np.array([17.0, 18.0, 0.0])  # [side, up, forward] from the upper chest
REACH_CM = (12.0, 50.0)  # wrist distance from the shoulder: folded .. nearly straight
TORSO_CM = 16.0  # no target closer than this to the spine's axis: not inside the body
ELBOWS = ("down out", "out", "down", "out back", "out down back", "up out", "down in")
PALMS = ("in", "down", "up", "forward", "back", "out", "in up", "down in")
FINGERS = ("along", "forward", "up", "in", "out", "down")


def reachable_target(rng: np.random.Generator) -> np.ndarray:
    """A wrist target [side, up, forward] (cm from the upper chest) within the arm's reach:
    a direction from the shoulder (not far behind the body) and a distance."""
    while True:
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        target = SHOULDER + direction * rng.uniform(*REACH_CM)
        behind = direction[2] < -0.35 or direction[0] < -0.8  # the back, the far side
        inside = -35.0 < target[1] < 25.0 and np.hypot(target[0], target[2]) < TORSO_CM
        if not (behind or inside):
            return target


def _hand(rng: np.random.Generator) -> HandKey:
    return HandKey(at=[float(v) for v in reachable_target(rng)],
                   elbow=ELBOWS[int(rng.integers(len(ELBOWS)))],
                   shape=list(SHAPES)[int(rng.integers(len(SHAPES)))],
                   palm=PALMS[int(rng.integers(len(PALMS)))],
                   fingers=FINGERS[int(rng.integers(len(FINGERS)))],
                   lift=float(rng.uniform(0.0, 15.0)) if rng.random() < 0.2 else 0.0)


def coverage_keys(seconds: float, rng: np.random.Generator) -> list[Key]:
    """Keys for both hands, the head and the torso, each part on its own random clock."""
    fps = 60.0
    by_frame: dict[int, dict] = {}
    for part in ("left", "right", "head", "torso"):
        t = rng.uniform(0.2, 0.6)
        while t < seconds - 0.4:
            if part in ("left", "right"):
                value = _hand(rng) if rng.random() < 0.85 else None  # now and then: rest
                value = value or HandKey(at=[19.0, -35.0, 2.0], elbow="out back",
                                         shape="relaxed", palm="in")
            else:
                scale = (15.0, 30.0, 10.0) if part == "head" else (12.0, 20.0, 8.0)
                value = [float(rng.uniform(-s, s)) for s in scale]
            by_frame.setdefault(round(t * fps), {})[part] = value
            t += rng.uniform(0.25, 1.2)
    return [Key(t=f / fps, **parts) for f, parts in sorted(by_frame.items())]


def coverage_clip(seed: int, seconds: float = CLIP_SECONDS) -> Motion:
    """One clip on the default skeleton at 60 fps."""
    rng = np.random.default_rng([seed, 17])
    clip = AuthoredClip.model_construct(duration=seconds, keys=coverage_keys(seconds, rng),
                                        phases=Phases(stroke=(0.0, 0.1), hold=0.1))
    motion = solve_clip(clip, default_skeleton(), 60.0, seed=f"coverage-{seed}")
    style = SpeakerStyle(weight_shift_cm=float(rng.uniform(1.0, 6.0)),
                         stance_cm=float(rng.uniform(0.0, 14.0)),
                         posture_shift_s=float(rng.uniform(2.0, 5.0)))
    motion = liven_spine(motion, GesturePlan(seconds), style, rng)
    return shift_weight(motion, plan_postures(seconds, style, seed), style, rng)


def build_coverage(out_dir: str | Path, minutes: float = 30.0, seed: int = 0,
                   progress: bool = True) -> int:
    """Write ``coverage_NNNN.bvh`` clips adding up to ``minutes`` into ``out_dir`` (a
    ``folder:`` dataset); clips already there are kept. Returns the number of clips."""
    from tqdm import tqdm

    if not 0 < minutes <= 600:
        raise SemgestError(f"minutes must be within (0, 600], got {minutes}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    count = max(1, round(minutes * 60 / CLIP_SECONDS))
    for k in tqdm(range(count), desc="coverage clips", unit="clip", disable=not progress):
        path = out_dir / f"coverage_{k:04d}.bvh"
        if not path.is_file():
            save_bvh(coverage_clip(seed * 100_000 + k), path, precision=4)
    return count
