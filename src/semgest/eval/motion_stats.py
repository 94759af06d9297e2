"""How lifelike a motion is, in numbers a real speaker's capture can be held against.

Every measure is read off the default skeleton (other skeletons are retargeted first) at
:data:`MEASURE_FPS`, in cm, seconds and degrees. Positions are taken in the *body frame*:
relative to the hips joint, turned so that +x points from the right hip to the left, +y is
up and +z forward, so that a character who turns or walks still gestures in place.

- ``wrist_speed``: mean speed of both wrists (world frame), cm/s.
- ``pose_variety``: elbows and wrists in the body frame sampled once a second; the mean
  over pairs of samples of their mean joint distance, cm.
- ``still_frames``: share of frames with both wrists slower than 5 cm/s.
- ``wrist_height_std`` and ``lateral_wrist_range`` (5th to 95th percentile), cm.
- ``hand_above_waist`` / ``hand_above_chest``: share of frames with a wrist above the
  lower (Chest) or upper (Chest2) spine joint.
- ``head_speed``: speed of the head relative to the hips, cm/s.
- ``spine_angular_speed``, ``hips_angular_speed`` (the root's rotation), ``legs_angular_
  speed`` and ``finger_angular_speed``: mean angular speed of those joints' local
  rotations, deg/s.
- ``wrist_twist_median`` / ``_max``: the twist of each wrist's local rotation about the
  forearm axis (swing-twist decomposition), deg; ``elbow_angle_range``: 5th to 95th
  percentile of the elbow's inner angle, deg.
- ``beat_align`` (with audio beats): :func:`semgest.eval.metrics.beat_align`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semgest.audio.beats import audio_beats
from semgest.errors import SemgestError
from semgest.eval.metrics import beat_align
from semgest.motion.files import load_motion
from semgest.motion.motion import Motion
from semgest.motion.retarget import to_default
from semgest.motion.rotations import quat_angle_deg
from semgest.motion.skeletons import default_skeleton

MEASURE_FPS = 30.0
STILL_CM_S = 5.0
SIDES = ("Left", "Right")

# name -> (unit, what), in report order
MEASURES: dict[str, tuple[str, str]] = {
    "wrist_speed": ("cm/s", "mean wrist speed"),
    "pose_variety": ("cm", "pose variety (elbows + wrists, 1 sample/s)"),
    "still_frames": ("share", "frames with both wrists < 5 cm/s"),
    "wrist_height_std": ("cm", "wrist height std"),
    "lateral_wrist_range": ("cm", "lateral wrist range (p5-p95)"),
    "hand_above_waist": ("share", "a hand above the waist"),
    "hand_above_chest": ("share", "a hand above the chest"),
    "head_speed": ("cm/s", "head speed relative to the hips"),
    "spine_angular_speed": ("deg/s", "spine angular speed"),
    "hips_angular_speed": ("deg/s", "hips angular speed"),
    "legs_angular_speed": ("deg/s", "legs angular speed"),
    "finger_angular_speed": ("deg/s", "finger angular speed"),
    "wrist_twist_median": ("deg", "wrist twist about the forearm, median"),
    "wrist_twist_max": ("deg", "wrist twist about the forearm, max"),
    "elbow_angle_range": ("deg", "elbow angle range (p5-p95)"),
    "beat_align": ("score", "BeatAlign"),
}


def _default_motion(motion: Motion) -> Motion:
    if motion.skeleton.names != default_skeleton().names:
        motion = to_default(motion)
    return motion.resample(MEASURE_FPS) if abs(motion.fps - MEASURE_FPS) > 1e-6 else motion


def body_frame_positions(motion: Motion, pos: np.ndarray | None = None) -> np.ndarray:
    """Joint positions ``[T, J, 3]`` relative to the hips, in the body frame (module doc)."""
    sk = motion.skeleton
    pos = motion.positions() if pos is None else pos
    across = pos[:, sk.index("LeftHip")] - pos[:, sk.index("RightHip")]
    across[:, 1] = 0.0
    across /= np.maximum(np.linalg.norm(across, axis=-1, keepdims=True), 1e-9)
    up = np.broadcast_to([0.0, 1.0, 0.0], across.shape)
    forward = np.cross(across, up)
    frame = np.stack([across, up, forward], axis=1)  # rows: body axes in world coordinates
    rel = pos - pos[:, sk.index("Hips")][:, None]
    return np.einsum("tab,tjb->tja", frame, rel)


def _speed(x: np.ndarray, fps: float) -> np.ndarray:
    """Speed ``[T, ...]`` of positions ``[T, ..., 3]``, central differences."""
    if len(x) < 2:
        return np.zeros(x.shape[:-1])
    return np.linalg.norm(np.gradient(x, axis=0), axis=-1) * fps


def _angular_speed(motion: Motion, joints: Sequence[int]) -> float:
    if motion.num_frames < 2 or not joints:
        return 0.0
    rot = motion.rotations[:, list(joints)]
    return float(quat_angle_deg(rot[:-1], rot[1:]).mean() * motion.fps)


def twist_deg(quat: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """|twist| in degrees of rotations ``[..., 4]`` (xyzw) about a unit ``axis``."""
    along = quat[..., :3] @ axis
    return np.degrees(2.0 * np.arctan2(np.abs(along), np.abs(quat[..., 3])))


def _elbow_angles(pos: np.ndarray, sk) -> np.ndarray:
    out = []
    for side in SIDES:
        s, e, w = (pos[:, sk.index(side + n)] for n in ("Shoulder", "Elbow", "Wrist"))
        a, b = s - e, w - e
        cos = np.sum(a * b, -1) / np.maximum(np.linalg.norm(a, axis=-1)
                                             * np.linalg.norm(b, axis=-1), 1e-9)
        out.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.stack(out, axis=1)


def pose_variety(body: np.ndarray, fps: float, joints: Sequence[int]) -> float:
    samples = body[::max(1, round(fps)), list(joints)]
    if len(samples) < 2:
        return 0.0
    dist = np.linalg.norm(samples[:, None] - samples[None], axis=-1).mean(-1)
    return float(dist[np.triu_indices(len(samples), 1)].mean())


def motion_statistics(motion: Motion, audio_beat_times: np.ndarray | None = None
                      ) -> dict[str, float]:
    """The module doc's measures of one motion; ``beat_align`` only with audio beats."""
    motion = _default_motion(motion)
    if motion.num_frames < 2:
        raise SemgestError("a motion needs at least two frames to measure")
    sk, fps = motion.skeleton, motion.fps
    pos = motion.positions()
    body = body_frame_positions(motion, pos)
    wrists = [sk.index(s + "Wrist") for s in SIDES]
    arm = [sk.index(s + n) for s in SIDES for n in ("Elbow", "Wrist")]
    wrist_speed = _speed(pos[:, wrists], fps)
    height = body[:, wrists, 1]
    waist, chest = body[:, sk.index("Chest"), 1], body[:, sk.index("Chest2"), 1]
    lateral = body[:, wrists, 0]
    elbows = _elbow_angles(pos, sk)
    twist = np.concatenate([twist_deg(motion.rotations[:, w], _unit(sk.offsets[w]))
                            for w in wrists])
    stats = {
        "wrist_speed": float(wrist_speed.mean()),
        "pose_variety": pose_variety(body, fps, arm),
        "still_frames": float(np.mean(np.all(wrist_speed < STILL_CM_S, axis=1))),
        "wrist_height_std": float(height.std(axis=0).mean()),
        "lateral_wrist_range": float(np.mean(np.ptp(np.percentile(lateral, [5, 95], 0), 0))),
        "hand_above_waist": float(np.mean(np.any(height > waist[:, None], axis=1))),
        "hand_above_chest": float(np.mean(np.any(height > chest[:, None], axis=1))),
        "head_speed": float(_speed(body[:, sk.index("Head")], fps).mean()),
        "spine_angular_speed": _angular_speed(motion, _named(sk, ("Chest", "Chest2", "Neck"))),
        "hips_angular_speed": _angular_speed(motion, [sk.index("Hips")]),
        "legs_angular_speed": _angular_speed(
            motion, _named(sk, [s + n for s in SIDES for n in ("Hip", "Knee")])),
        "finger_angular_speed": _angular_speed(motion, sk.finger_joints),
        "wrist_twist_median": float(np.median(twist)),
        "wrist_twist_max": float(twist.max()),
        "elbow_angle_range": float(np.mean(np.ptp(np.percentile(elbows, [5, 95], 0), 0))),
    }
    if audio_beat_times is not None:
        stats["beat_align"] = float(beat_align(motion, np.asarray(audio_beat_times)))
    return stats


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, float) / max(float(np.linalg.norm(v)), 1e-9)


def _named(sk, names: Sequence[str]) -> list[int]:
    return [sk.index(n) for n in names if sk.get(n) is not None]


def compare_statistics(stats: dict[str, float], reference: dict[str, float] | None
                       ) -> dict[str, dict[str, float | None]]:
    """Each measure with the reference's value and the ratio to it (None where undefined)."""
    out: dict[str, dict[str, float | None]] = {}
    for name in MEASURES:
        if name not in stats:
            continue
        row: dict[str, float | None] = {"value": stats[name]}
        if reference is not None and name in reference:
            ref = reference[name]
            row["reference"] = ref
            row["ratio"] = stats[name] / ref if abs(ref) > 1e-9 else None
        out[name] = row
    return out


def _cell(value: float | None, unit: str) -> str:
    if value is None or not np.isfinite(value):
        return "-"
    return f"{100 * value:.1f}%" if unit == "share" else f"{value:.3g}"


def statistics_table(rows: dict[str, dict[str, float | None]], names: tuple[str, str]) -> str:
    """A markdown table of :func:`compare_statistics`' rows; ``names`` heads the columns."""
    has_ref = any("reference" in r for r in rows.values())
    head = f"| measure | unit | {names[0]} |" + (f" {names[1]} | ratio |" if has_ref else "")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, row in rows.items():
        unit, what = MEASURES[name]
        cells = [what, unit, _cell(row["value"], unit)]
        if has_ref:
            ratio = row.get("ratio")
            cells += [_cell(row.get("reference"), unit),
                      "-" if ratio is None else f"{ratio:.2f}x"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def evaluate_motion_files(motion_path: str | Path, reference_path: str | Path | None = None,
                          audio: str | Path | None = None) -> dict[str, Any]:
    """``semgest eval motion``: statistics of a file, beside a reference's when given."""
    paths = [Path(p) for p in (motion_path, reference_path, audio) if p is not None]
    for path in paths:
        if not path.is_file():
            raise SemgestError("no such file", path)
    motion = load_motion(motion_path)
    reference = load_motion(reference_path) if reference_path is not None else None
    beats = audio_beats(audio) if audio is not None else None
    stats = motion_statistics(motion, beats)
    ref_stats = motion_statistics(reference, beats) if reference is not None else None
    return {"motion": str(motion_path),
            "reference": None if reference_path is None else str(reference_path),
            "audio": None if audio is None else str(audio),
            "measures": compare_statistics(stats, ref_stats)}
