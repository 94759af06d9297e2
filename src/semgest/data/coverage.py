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

IK picks one rotation per pose, with no twist in the upper arm, straight legs and a level
pelvis; a person's capture reaches the same places through other joint rotations (a
tilted pelvis, turned thighs, raised collars, twist split between shoulder and elbow).
So clips of the *joint-space* kind also carry a slowly wandering rotation offset on every
joint (:func:`wander_joints`), and the tokenizer learns to reproduce rotations, not only
our IK's choice among them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from semgest.data.procedural import (
    GesturePlan,
    SpeakerStyle,
    liven_spine,
    plan_postures,
    shift_weight,
)
from semgest.errors import SemgestError
from semgest.library.authoring import (
    AuthoredClip,
    HandKey,
    Key,
    Phases,
    eased_segments,
    solve_clip,
)
from semgest.library.handshapes import SHAPES
from semgest.motion.bvh import save_bvh
from semgest.motion.motion import Motion
from semgest.motion.rotations import axis_angle_to_quat, quat_mul
from semgest.motion.skeletons import default_skeleton

CLIP_SECONDS = 8.0
SHOULDER = np.array([17.0, 18.0, 0.0])  # [side, up, forward] from the upper chest
REACH_CM = (12.0, 50.0)  # wrist distance from the shoulder: folded .. nearly straight
TORSO_CM = 16.0  # no target closer than this to the spine's axis: not inside the body
ELBOWS = ("down out", "out", "down", "out back", "out down back", "up out", "down in")
PALMS = ("in", "down", "up", "forward", "back", "out", "in up", "down in")
FINGERS = ("along", "forward", "up", "in", "out", "down")
# Largest offset (degrees) the joint-space clips add to a joint's rotation, by joint name
# prefix; the first matching prefix wins, fingers last.
WANDER_DEG = (("Hips", 25.0), ("Chest", 15.0), ("Neck", 15.0), ("Head", 25.0),
              ("LeftCollar", 25.0), ("RightCollar", 25.0), ("LeftShoulder", 60.0),
              ("RightShoulder", 60.0), ("LeftElbow", 60.0), ("RightElbow", 60.0),
              ("LeftWrist", 45.0), ("RightWrist", 45.0), ("LeftHip", 35.0),
              ("RightHip", 35.0), ("LeftKnee", 40.0), ("RightKnee", 40.0),
              ("LeftAnkle", 25.0), ("RightAnkle", 25.0), ("LeftToe", 10.0),
              ("RightToe", 10.0), ("LeftFinger", 25.0), ("RightFinger", 25.0))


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


def hanging_arm(rng: np.random.Generator) -> HandKey:
    """The arm hanging nearly straight, from beside the thigh out to an A-pose."""
    angle = np.radians(rng.uniform(5.0, 50.0))  # away from the vertical, out to the side
    forward = rng.uniform(-0.15, 0.3)
    direction = np.array([np.sin(angle), -np.cos(angle), forward])
    target = SHOULDER + direction / np.linalg.norm(direction) * rng.uniform(48.0, 52.0)
    return HandKey(at=[float(v) for v in target], elbow="out back",
                   shape=("relaxed", "flat", "loose_fist", "half_open")[int(rng.integers(4))],
                   palm=("in", "back", "in up")[int(rng.integers(3))])


def coverage_keys(seconds: float, rng: np.random.Generator, hanging: bool = False
                  ) -> list[Key]:
    """Keys for both hands, the head and the torso, each part on its own random clock;
    ``hanging``: now and then an arm hangs nearly straight (:func:`hanging_arm`)."""
    fps = 60.0
    by_frame: dict[int, dict] = {}
    for part in ("left", "right", "head", "torso"):
        t = rng.uniform(0.2, 0.6)
        while t < seconds - 0.4:
            if part in ("left", "right"):
                draw = rng.random()  # mostly anywhere; now and then hanging or at rest
                anywhere, hang = (0.75, 0.88) if hanging else (0.85, 0.85)
                value = (_hand(rng) if draw < anywhere else hanging_arm(rng) if draw < hang
                         else HandKey(at=[19.0, -35.0, 2.0], elbow="out back",
                                      shape="relaxed", palm="in"))
            else:
                scale = (15.0, 30.0, 10.0) if part == "head" else (12.0, 20.0, 8.0)
                value = [float(rng.uniform(-s, s)) for s in scale]
            by_frame.setdefault(round(t * fps), {})[part] = value
            t += rng.uniform(0.25, 1.2)
    return [Key(t=f / fps, **parts) for f, parts in sorted(by_frame.items())]


def wander_limits(names: list[str]) -> np.ndarray:
    """Each joint's largest offset in radians (0 for a joint no prefix names)."""
    limits = [next((deg for prefix, deg in WANDER_DEG if name.startswith(prefix)), 0.0)
              for name in names]
    return np.radians(limits)


def wander_joints(motion: Motion, rng: np.random.Generator, scale: float = 1.0) -> Motion:
    """``motion`` with a smooth random rotation offset on every joint: a posture held for
    the whole clip (how a person stands: pelvis tilt, thighs turned, collars raised) plus
    keyframes every 0.3 to 1.5 s, eased between, within ``WANDER_DEG``."""
    frames, joints = motion.rotations.shape[:2]
    limits = wander_limits(motion.skeleton.names) * scale
    t = np.arange(frames) / motion.fps
    offsets = np.zeros((frames, joints, 3))
    for j in np.flatnonzero(limits):
        keys_t = np.cumsum(rng.uniform(0.3, 1.5, size=int(t[-1] / 0.3) + 2)) - 0.3
        axes = rng.normal(size=(len(keys_t), 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        keys = axes * rng.uniform(0.0, 0.6, size=(len(keys_t), 1)) ** 0.5
        held = rng.normal(size=3) * 0.5
        i, u = eased_segments(keys_t, t)
        offsets[:, j] = keys[i] * (1.0 - u[:, None]) + keys[i + 1] * u[:, None] + held
        offsets[:, j] *= limits[j] / max(1.0, np.linalg.norm(offsets[:, j], axis=1).max())
    rotations = quat_mul(motion.rotations, axis_angle_to_quat(offsets))
    return Motion(motion.skeleton, motion.fps, motion.root_translation.copy(), rotations)


def coverage_clip(seed: int, seconds: float = CLIP_SECONDS, joint_space: bool = False
                  ) -> Motion:
    """One clip on the default skeleton at 60 fps; ``joint_space``: with every joint's
    rotation wandering too (:func:`wander_joints`)."""
    rng = np.random.default_rng([seed, 17])
    keys = coverage_keys(seconds, rng, hanging=joint_space)
    clip = AuthoredClip.model_construct(duration=seconds, keys=keys,
                                        phases=Phases(stroke=(0.0, 0.1), hold=0.1))
    motion = solve_clip(clip, default_skeleton(), 60.0, seed=f"coverage-{seed}")
    style = SpeakerStyle(weight_shift_cm=float(rng.uniform(1.0, 6.0)),
                         stance_cm=float(rng.uniform(0.0, 14.0)),
                         posture_shift_s=float(rng.uniform(2.0, 5.0)))
    motion = liven_spine(motion, GesturePlan(seconds), style, rng)
    motion = shift_weight(motion, plan_postures(seconds, style, seed), style, rng)
    return wander_joints(motion, rng, float(rng.uniform(0.5, 1.0))) if joint_space else motion


def build_coverage(out_dir: str | Path, minutes: float = 30.0, seed: int = 0,
                   progress: bool = True, joint_space: float = 0.0) -> int:
    """Write ``coverage_NNNN.bvh`` clips adding up to ``minutes`` into ``out_dir`` (a
    ``folder:`` dataset); clips already there are kept. A ``joint_space`` fraction of them
    (every k-th clip) are of the joint-space kind. Returns the number of clips."""
    if not 0 < minutes <= 600:
        raise SemgestError(f"minutes must be within (0, 600], got {minutes}")
    if not 0.0 <= joint_space <= 1.0:
        raise SemgestError(f"the joint-space fraction must be within [0, 1], got {joint_space}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    count = max(1, round(minutes * 60 / CLIP_SECONDS))
    for k in tqdm(range(count), desc="coverage clips", unit="clip", disable=not progress):
        path = out_dir / f"coverage_{k:04d}.bvh"
        if not path.is_file():
            wander = joint_space > 0 and int((k + 1) * joint_space) > int(k * joint_space)
            save_bvh(coverage_clip(seed * 100_000 + k, joint_space=wander), path, precision=4)
    return count
