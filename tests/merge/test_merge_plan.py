"""When and how to merge: beat snapping, conflicts, the latent blend, idle arms."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from semgest.audio.transcript import Word, Words
from semgest.merge import (
    keep_idle_arms,
    merge_latents,
    merge_time,
    place,
    plan_merges,
    ramp_steps,
    ramp_weights,
    restore_hand_shapes,
)
from semgest.motion import Motion
from semgest.motion.skeletons import default_skeleton


def words(n: int = 10, step: float = 0.5) -> Words:
    return Words(Word(f"w{i}", i * step, i * step + 0.4) for i in range(n))


def placement(index: int, gesture: str = "g") -> SimpleNamespace:
    return SimpleNamespace(word_index=index, gesture_id=gesture, label=gesture.upper())


def test_ramp_rises_from_0_3_to_0_7_along_a_half_cosine():
    w = ramp_weights(6)
    assert w[0] == pytest.approx(0.3) and w[-1] == pytest.approx(0.7)
    assert np.all(np.diff(w) > 0)
    assert w[1] - w[0] < w[3] - w[2]  # slow start, as a cosine, not a line
    assert ramp_steps(15.0) == 6 and ramp_steps(7.5) == 3


def test_merge_time_snaps_to_the_nearest_beat_only_within_the_window():
    beats = np.array([1.0, 2.0, 3.0])
    assert merge_time(2.2, beats) == (2.0, True)
    assert merge_time(2.5, beats, search_s=0.3) == (2.5, False)
    assert merge_time(2.2, beats, beat_snap=False) == (2.2, False)
    assert merge_time(2.2, np.zeros(0)) == (2.2, False)


def test_stroke_is_placed_three_quarters_before_the_merge_time():
    (g,), dropped = plan_merges([placement(4)], words(), np.array([2.15]), 10.0)
    assert not dropped and g.snapped_to_beat
    assert g.merge_time == pytest.approx(2.15)
    assert (g.start, g.end) == pytest.approx((1.4, 2.4))
    assert g.trigger_word == "w4"


def test_overlapping_gestures_keep_the_earlier_and_report_the_other():
    kept, dropped = plan_merges([placement(5, "late"), placement(4, "early")], words(),
                                np.zeros(0), 10.0)
    assert [g.gesture_id for g in kept] == ["early"]
    assert len(dropped) == 1 and "overlaps the earlier 'early'" in dropped[0].reason


def test_gestures_stay_inside_the_audio_and_bad_words_are_dropped():
    ws = Words([Word("a", 0.0, 0.2), Word("b", 2.8, 3.0), Word("c"), Word("d", 5.0, 5.5)])
    kept, dropped = plan_merges([placement(i) for i in range(5)], ws, np.zeros(0), 3.0)
    assert [g.word_index for g in kept] == [0, 1]
    assert kept[0].start == 0.0 and kept[1].end == pytest.approx(3.0)
    reasons = {d.word_index: d.reason for d in dropped}
    assert "no time" in reasons[2] and "after the audio ends" in reasons[3]
    assert "outside the transcript" in reasons[4]
    _, too_short = plan_merges([placement(0)], ws, np.zeros(0), 0.5)
    assert "longer than the audio" in too_short[0].reason


def latents(n: int, value: float) -> dict[str, np.ndarray]:
    return {"body": np.full((n, 3), value, np.float32), "hands": np.full((n, 2), value, np.float32)}


def test_replacement_and_symmetric_blend_around_it():
    (g,), _ = plan_merges([placement(4)], words(), np.zeros(0), 10.0)
    seg = place(g, latents(10, 1.0), 10.0, 60)
    assert seg.start_step == round(g.merge_time * 10 - 7.5)
    merged, weight = merge_latents(latents(60, 0.0), [seg], ramp=4)
    a, b = seg.start_step, seg.start_step + 10
    assert np.all(weight[a:b] == 1) and np.all(merged["body"][a:b] == 1)
    np.testing.assert_allclose(weight[a - 4:a], ramp_weights(4))
    np.testing.assert_allclose(weight[b:b + 4], ramp_weights(4)[::-1])
    np.testing.assert_allclose(merged["hands"][a - 4:a, 0], ramp_weights(4), rtol=1e-6)
    assert np.all(weight[:a - 4] == 0) and np.all(merged["body"][b + 4:] == 0)
    hard, hard_w = merge_latents(latents(60, 0.0), [seg], ramp=4, blend=False)
    assert np.all(hard_w[a - 4:a] == 0) and np.all(hard["body"][b:] == 0)
    assert place(g, latents(10, 1.0), 10.0, 8) is None


def test_one_handed_gesture_keeps_the_idle_arm_rhythmic():
    sk = default_skeleton()
    frames, d = 40, 4
    raw_q = np.tile([0.0, 0.0, 0.0, 1.0], (frames, len(sk), 1))
    sem_q = np.tile([0.0, 0.0, np.sin(0.5), np.cos(0.5)], (frames, len(sk), 1))
    raw = Motion(sk, 60.0, np.zeros((frames, 3)), raw_q)
    merged = Motion(sk, 60.0, np.zeros((frames, 3)), sem_q)
    (g,), _ = plan_merges([placement(1)], words(), np.zeros(0), 10.0,
                          hands_of=lambda gid, v: "right")
    seg = place(g, latents(4, 1.0), 15.0, 10)
    weight = np.zeros(10)
    weight[seg.start_step:seg.start_step + 4] = 1
    out = keep_idle_arms(merged, raw, [seg], weight, d)
    left, right = sk.names.index("LeftElbow"), sk.names.index("RightElbow")
    inside = seg.start_step * d + 1
    np.testing.assert_allclose(out.rotations[inside, left], raw_q[inside, left], atol=1e-9)
    np.testing.assert_allclose(out.rotations[inside, right], sem_q[inside, right])
    assert g.hands == "right"


def test_hand_shapes_come_from_the_library_clip_on_the_gesturing_hand_only():
    sk = default_skeleton()
    d, steps, ramp = 4, 20, 3
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (steps * d, len(sk), 1))
    decoded = Motion(sk, 60.0, np.zeros((steps * d, 3)), identity)
    (g,), _ = plan_merges([placement(2)], words(), np.zeros(0), steps / 15.0,
                          hands_of=lambda gid, v: "right")
    seg = place(g, latents(5, 1.0), 15.0, steps)
    _, weight = merge_latents(latents(steps, 0.0), [seg], ramp=ramp)
    bent = np.tile([np.sin(0.4), 0.0, 0.0, np.cos(0.4)], (5 * d, len(sk), 1))
    shape = Motion(sk, 60.0, np.zeros((5 * d, 3)), bent)
    out = restore_hand_shapes(decoded, [seg], [shape], weight, d)
    finger, other = sk.names.index("RightFinger11"), sk.names.index("LeftFinger11")
    wrist = sk.names.index("RightWrist")
    a, b = seg.start_step * d, (seg.start_step + seg.length) * d
    np.testing.assert_allclose(out.rotations[a:b, finger], bent[:, finger], atol=1e-9)
    assert np.allclose(out.rotations[:, other], identity[:, other])  # the idle hand
    assert np.allclose(out.rotations[:, wrist], identity[:, wrist])  # only fingers
    before = (seg.start_step - ramp) * d - 1
    assert np.allclose(out.rotations[before, finger], identity[before, finger])
    ramp_frame = (seg.start_step - 1) * d  # weight 0.7: most of the way to the clip's edge
    angle = 2 * np.arccos(np.clip(out.rotations[ramp_frame, finger, 3], -1, 1))
    assert 0.4 < angle < 0.8
    untouched = restore_hand_shapes(decoded, [seg], [None], weight, d)
    assert np.array_equal(untouched.rotations, identity)


def test_library_arms_over_the_stroke_eased_in_and_out():
    from semgest.merge.how import ARM_EASE_S

    sk = default_skeleton()
    d, steps = 4, 60
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (steps * d, len(sk), 1))
    decoded = Motion(sk, 60.0, np.zeros((steps * d, 3)), identity)
    (g,), _ = plan_merges([placement(4)], words(), np.zeros(0), steps / 15.0,
                          hands_of=lambda gid, v: "right")
    seg = place(g, latents(5, 1.0), 15.0, steps)
    _, weight = merge_latents(latents(steps, 0.0), [seg], ramp=3)
    bent = np.tile([np.sin(0.4), 0.0, 0.0, np.cos(0.4)], (5 * d, len(sk), 1))
    out = restore_hand_shapes(decoded, [seg], [Motion(sk, 60.0, np.zeros((5 * d, 3)), bent)],
                              weight, d, arms=True)
    elbow, idle = sk.names.index("RightElbow"), sk.names.index("LeftElbow")
    a, b = seg.start_step * d, (seg.start_step + seg.length) * d
    np.testing.assert_allclose(out.rotations[a:b, elbow], bent[:, elbow], atol=1e-9)
    assert np.allclose(out.rotations[:, idle], identity[:, idle])
    angle = 2 * np.arccos(np.clip(out.rotations[:, elbow, 3], -1, 1))
    ease = round(ARM_EASE_S * 60)
    assert angle[a - ease - 1] < 1e-9 and angle[b + ease] < 1e-9  # untouched beyond the ease
    assert np.abs(np.diff(angle)).max() < 0.8 * 2 * np.pi / (2 * ease)  # no jump: a half cosine
    plain = restore_hand_shapes(decoded, [seg], [Motion(sk, 60.0, np.zeros((5 * d, 3)), bent)],
                                weight, d)
    assert np.allclose(plain.rotations[:, elbow], identity[:, elbow])  # arms only when asked
    arms_only = restore_hand_shapes(decoded, [seg], [Motion(sk, 60.0, np.zeros((5 * d, 3)),
                                                            bent)], weight, d, arms=True,
                                    fingers=False)  # --decoded-hands keeps the library arms
    np.testing.assert_allclose(arms_only.rotations[a:b, elbow], bent[:, elbow], atol=1e-9)
    finger = sk.names.index("RightFinger11")
    assert np.allclose(arms_only.rotations[:, finger], identity[:, finger])
