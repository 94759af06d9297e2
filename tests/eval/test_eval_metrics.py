"""BeatAlign (BEAT), L1 diversity and kinematic statistics on procedural motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fakes.eval import click_wav, stop_motion
from semgest.errors import SemgestError
from semgest.eval.metrics import (
    beat_align,
    beat_align_score,
    joint_speed,
    kinematic_stats,
    l1_diversity,
    motion_beats,
    upper_body_joints,
)
from semgest.motion.skeletons import default_skeleton

BEATS = np.array([0.6, 1.3, 1.8, 2.7, 3.3, 4.1, 4.6, 5.5, 6.2, 6.8, 7.7, 8.4])
SECONDS = 9.5


def test_upper_body_is_spine_arms_and_head_only():
    sk = default_skeleton()
    names = {sk.names[j] for j in upper_body_joints(sk)}
    assert {"Chest", "Neck", "Head", "LeftShoulder", "RightWrist"} <= names
    assert not names & {"Hips", "LeftKnee", "RightToe", "LeftHip", "LeftFinger1"}


def test_motion_beats_are_where_the_arms_stop():
    found = motion_beats(stop_motion(BEATS, SECONDS))
    nearest = np.abs(found[:, None] - BEATS[None]).min(1)
    assert len(found) >= len(BEATS) - 1
    assert nearest.max() <= 2.5 / 30  # within two frames (smoothing shifts uneven stops)
    assert np.median(nearest) <= 1.0 / 30


def test_still_motion_has_no_beats():
    m = stop_motion(np.array([]), SECONDS, amplitude=0.0)
    m.rotations += np.random.default_rng(0).normal(0, 1e-7, m.rotations.shape)
    assert len(motion_beats(m)) == 0
    assert math.isnan(beat_align(m, BEATS))


def test_beat_align_prefers_motion_whose_stops_are_on_the_beats():
    on = beat_align(stop_motion(BEATS, SECONDS), BEATS)
    shifted = beat_align(stop_motion(BEATS + 0.3, SECONDS), BEATS)
    rng = np.random.default_rng(3)
    random = beat_align(stop_motion(np.sort(rng.uniform(0.3, 9, len(BEATS))), SECONDS), BEATS)
    assert on > 0.95
    assert on > shifted + 0.25
    assert on > random + 0.1  # dense beats (0.7 s apart) make chance high at sigma 0.3


def test_beat_align_score_formula():
    assert beat_align_score([1.0, 2.0], [1.0, 2.0]) == pytest.approx(1.0)
    # one sigma away from the nearest beat: exp(-1/2); the far beat does not matter
    assert beat_align_score([1.3], [1.0, 5.0], sigma=0.3) == pytest.approx(math.exp(-0.5))
    # averaged over motion beats, not audio beats
    assert beat_align_score([1.0], [1.0, 3.0, 5.0]) == pytest.approx(1.0)
    assert math.isnan(beat_align_score([], [1.0]))
    assert math.isnan(beat_align_score([1.0], []))
    with pytest.raises(SemgestError):
        beat_align_score([1.0], [1.0], sigma=0.0)


def test_beat_align_with_beats_of_real_audio(tmp_path):
    from semgest.audio.beats import audio_beats

    beats = audio_beats(click_wav(tmp_path / "clicks.wav", BEATS, SECONDS))
    assert np.abs(BEATS[:, None] - beats[None]).min(1).max() < 0.05  # every click found
    assert beat_align(stop_motion(BEATS, SECONDS), beats) > \
        beat_align(stop_motion(BEATS + 0.35, SECONDS), beats) + 0.2


def test_l1_diversity_is_zero_for_copies_and_grows_with_difference():
    a = stop_motion(BEATS, 3.0)
    b = stop_motion(BEATS, 3.0, pose_offset=0.3)
    c = stop_motion(BEATS, 3.0, pose_offset=0.6)
    assert l1_diversity([a, a.copy(), a.copy()]) == pytest.approx(0.0, abs=1e-9)
    assert 0 < l1_diversity([a, b]) < l1_diversity([a, c])
    assert math.isnan(l1_diversity([a]))


def test_l1_diversity_ignores_where_the_character_stands():
    a = stop_motion(BEATS, 3.0)
    moved = a.copy()
    moved.root_translation[:, 0] += 100.0
    assert l1_diversity([a, moved]) == pytest.approx(0.0, abs=1e-6)


def test_jerk_and_acceleration_statistics():
    still = kinematic_stats(stop_motion(np.array([]), 3.0, amplitude=0.0))
    slow = kinematic_stats(stop_motion(np.arange(0.5, 3, 1.0), 3.0))
    fast = kinematic_stats(stop_motion(np.arange(0.25, 3, 0.25), 3.0))
    assert still["acceleration_mean"] == pytest.approx(0.0, abs=1e-6)
    assert still["jerk_mean"] == pytest.approx(0.0, abs=1e-6)
    assert fast["acceleration_mean"] > 2 * slow["acceleration_mean"] > 0
    assert fast["jerk_mean"] > 2 * slow["jerk_mean"] > 0
    assert set(slow) == {"acceleration_mean", "acceleration_std", "jerk_mean", "jerk_std"}


def test_joint_speed_has_one_value_per_frame():
    m = stop_motion(BEATS, 2.0)
    assert joint_speed(m).shape == (m.num_frames,)
