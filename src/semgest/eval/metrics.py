"""Motion metrics on joint positions (pure numpy): BeatAlign, L1 diversity, jerk/acceleration.

**BeatAlign** follows BEAT (Liu et al., ECCV 2022), which adapted the AIST++ beat score to
speech: *motion beats* are the local minima of the mean joint speed over the upper body
(after light smoothing) -- the instants where a stroke stops -- and

    BeatAlign = 1/|B_m| * sum_{b in B_m} exp(-min_{a in B_a} (b - a)^2 / (2 sigma^2))

with ``B_a`` the audio beats (:func:`semgest.audio.beats.audio_beats`). ``sigma`` is in
seconds; we use 0.3 s as BEAT's evaluation does for 15-30 fps speech data (AIST++'s dance
score uses 3 frames at 60 fps, far stricter than gesture timing warrants). The score lies in
[0, 1]; it averages over *motion* beats, so idle motion that never stops scores nothing and
a motion that stops at every frame is not rewarded (minima need ``order`` frames each side).
Minima are at least ``order_s`` apart, and shallow ones are dropped: a minimum's prominence
(how far the speed rises on both sides before a lower valley) must reach ``min_rise`` of the
clip's median speed and ``min_rise_abs`` (1 cm/s on our skeleton), so that sensor noise in
a held pose does not count as beats.

**Upper body** = the skeleton's non-finger joints minus the root and the legs (names with
Hip, Knee, Ankle, Toe, Foot, Leg), i.e. spine, neck, head, collars, arms, wrists.

**L1 diversity** (BEAT's L1div, per segment): the mean over pairs of segments of the mean
absolute difference of their root-relative joint positions (skeleton units, cm for ours),
frame by frame over the shorter length. Higher = more varied motion.

**Jerk / acceleration** (GENEA practice): magnitudes of the 2nd and 3rd finite differences
of global joint positions, times fps^2 and fps^3 (units/s^2, units/s^3), averaged over
joints and frames; reported with their std over frames.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from semgest.errors import SemgestError
from semgest.motion.motion import Motion

DEFAULT_SIGMA_S = 0.3
SMOOTH_S = 0.05  # Gaussian sigma of the speed smoothing, seconds
MINIMA_ORDER_S = 0.1  # a minimum is the smallest value within +-this
MIN_RISE = 0.1  # fraction of the median speed the curve must rise around a minimum
MIN_RISE_ABS = 1.0  # ... and at least this, in skeleton units per second (cm/s for ours)
_LEG_WORDS = ("hip", "knee", "ankle", "toe", "foot", "leg")


def upper_body_joints(motion_or_skeleton) -> list[int]:
    """Spine, neck, head, collars, arms and wrists: no root, legs or fingers."""
    sk = getattr(motion_or_skeleton, "skeleton", motion_or_skeleton)
    root = [j for j in range(len(sk)) if sk.parents[j] < 0]
    keep = [j for j in sk.body_joints
            if j not in root and not any(w in sk.names[j].lower() for w in _LEG_WORDS)]
    if not keep:
        raise SemgestError("the skeleton has no upper-body joints to measure")
    return keep


def _positions(motion: Motion | np.ndarray) -> np.ndarray:
    return motion.positions() if isinstance(motion, Motion) else np.asarray(motion, np.float64)


def _gaussian_smooth(x: np.ndarray, sigma_frames: float) -> np.ndarray:
    if sigma_frames <= 0 or len(x) < 3:
        return x

    return gaussian_filter1d(x, sigma_frames, mode="nearest")


def joint_speed(motion: Motion, joints: Sequence[int] | None = None,
                smooth_s: float = SMOOTH_S) -> np.ndarray:
    """Mean speed of ``joints`` (default the upper body), ``[T]`` units/s, smoothed."""
    joints = upper_body_joints(motion) if joints is None else list(joints)
    pos = motion.positions()[:, joints]
    if len(pos) < 2:
        return np.zeros(len(pos))
    vel = np.gradient(pos, axis=0) * motion.fps  # central differences: no half-frame lag
    speed = np.linalg.norm(vel, axis=-1).mean(axis=1)
    return _gaussian_smooth(speed, smooth_s * motion.fps)


def speed_minima(speed: np.ndarray, fps: float, order_s: float = MINIMA_ORDER_S,
                 min_rise: float = MIN_RISE, min_rise_abs: float = MIN_RISE_ABS) -> np.ndarray:
    """Frame indices of the local minima of a speed curve (see the module doc): at least
    ``order_s`` apart, with a prominence (depth below the lower of the two surrounding
    maxima) of ``max(min_rise * median speed, min_rise_abs)``."""
    speed = np.asarray(speed, np.float64)
    order = max(1, round(order_s * fps))
    if len(speed) < 2 * order + 1:
        return np.zeros(0, dtype=np.int64)
    depth = max(min_rise * float(np.median(speed)), min_rise_abs)
    idx, _ = find_peaks(-speed, distance=order, prominence=depth)
    idx = idx[(idx >= order) & (idx < len(speed) - order)]  # both sides must be seen
    return idx.astype(np.int64)


def motion_beats(motion: Motion, joints: Sequence[int] | None = None,
                 smooth_s: float = SMOOTH_S, order_s: float = MINIMA_ORDER_S,
                 min_rise: float = MIN_RISE, min_rise_abs: float = MIN_RISE_ABS) -> np.ndarray:
    """Motion beat times in seconds: minima of the upper body's mean joint speed."""
    speed = joint_speed(motion, joints, smooth_s)
    return speed_minima(speed, motion.fps, order_s, min_rise, min_rise_abs) / motion.fps


def beat_align_score(motion_beat_times: np.ndarray, audio_beat_times: np.ndarray,
                     sigma: float = DEFAULT_SIGMA_S) -> float:
    """BEAT's BeatAlign of given beat times (seconds). ``nan`` when either side is empty."""
    mb = np.asarray(motion_beat_times, np.float64).ravel()
    ab = np.sort(np.asarray(audio_beat_times, np.float64).ravel())
    if sigma <= 0:
        raise SemgestError(f"BeatAlign sigma must be positive, got {sigma}")
    if len(mb) == 0 or len(ab) == 0:
        return float("nan")
    pos = np.clip(np.searchsorted(ab, mb), 1, max(len(ab) - 1, 1))
    dist = np.abs(mb - ab[pos - 1]) if len(ab) > 1 else np.abs(mb - ab[0])
    if len(ab) > 1:
        dist = np.minimum(dist, np.abs(mb - ab[pos]))
    return float(np.mean(np.exp(-dist**2 / (2.0 * sigma**2))))


def beat_align(motion: Motion, audio_beat_times: np.ndarray, sigma: float = DEFAULT_SIGMA_S,
               **beat_kwargs) -> float:
    """BeatAlign of a motion against audio beats (seconds from the motion's first frame),
    counting only audio beats inside the motion's time span."""
    ab = np.asarray(audio_beat_times, np.float64)
    ab = ab[(ab >= 0) & (ab <= motion.seconds)]
    return beat_align_score(motion_beats(motion, **beat_kwargs), ab, sigma)


# -- diversity ---------------------------------------------------------------------------
def root_relative_positions(motion: Motion | np.ndarray) -> np.ndarray:
    """Joint positions ``[T, J, 3]`` with each frame's root (joint 0) moved to the origin."""
    pos = _positions(motion)
    return pos - pos[:, :1]


def l1_diversity(segments: Sequence[Motion | np.ndarray]) -> float:
    """Mean pairwise L1 between segments (see the module doc). ``nan`` for < 2 segments."""
    arrays = [root_relative_positions(s) for s in segments]
    arrays = [a for a in arrays if len(a)]
    if len(arrays) < 2:
        return float("nan")
    shape = arrays[0].shape[1:]
    if any(a.shape[1:] != shape for a in arrays):
        raise SemgestError("L1 diversity needs segments of one skeleton")
    total, pairs = 0.0, 0
    for i in range(len(arrays)):
        for j in range(i + 1, len(arrays)):
            n = min(len(arrays[i]), len(arrays[j]))
            total += float(np.abs(arrays[i][:n] - arrays[j][:n]).mean())
            pairs += 1
    return total / pairs


# -- kinematic statistics -----------------------------------------------------------------
def kinematic_stats(motion: Motion, joints: Sequence[int] | None = None) -> dict[str, float]:
    """``acceleration_mean``/``_std`` (units/s^2) and ``jerk_mean``/``_std`` (units/s^3) of
    the joints' global positions (default: all joints), over frames."""
    pos = motion.positions()
    if joints is not None:
        pos = pos[:, list(joints)]
    out: dict[str, float] = {}
    for name, order in (("acceleration", 2), ("jerk", 3)):
        if len(pos) <= order:
            out[f"{name}_mean"] = out[f"{name}_std"] = float("nan")
            continue
        d = np.diff(pos, n=order, axis=0) * motion.fps**order
        per_frame = np.linalg.norm(d, axis=-1).mean(axis=1)
        out[f"{name}_mean"] = float(per_frame.mean())
        out[f"{name}_std"] = float(per_frame.std())
    return out


def motion_metrics(motion: Motion, audio_beat_times: np.ndarray | None = None,
                   sigma: float = DEFAULT_SIGMA_S) -> dict[str, float]:
    """Everything for one motion: kinematic statistics and, with audio beats, BeatAlign."""
    out = kinematic_stats(motion)
    out["motion_beats_per_second"] = float(len(motion_beats(motion)) / max(motion.seconds, 1e-9))
    if audio_beat_times is not None:
        out["beat_align"] = beat_align(motion, audio_beat_times, sigma)
    return out
