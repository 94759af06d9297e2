"""Hand shapes do what their names say, measured by finger tip distances."""

from __future__ import annotations

import numpy as np
import pytest

from semgest.errors import SemgestError
from semgest.library.handshapes import HAND_SHAPES, SHAPES, hand_shape, shape_rotations

from .helpers import extended_fingers, finger_tips, posed_hand

SIDES = ("left", "right")


def tips(shape: str, side: str) -> dict[str, np.ndarray]:
    return finger_tips(posed_hand(shape, side), 0, side)


def tip_to_wrist(points: dict[str, np.ndarray], finger: int) -> float:
    return float(np.linalg.norm(points[f"tip{finger}"] - points["wrist"]))


@pytest.mark.parametrize("side", SIDES)
def test_point_index_reaches_farthest(side):
    points = tips("point", side)
    index = tip_to_wrist(points, 1)
    assert all(index > tip_to_wrist(points, f) + 3.0 for f in (0, 2, 3, 4))


@pytest.mark.parametrize("side", SIDES)
def test_fist_tips_close_to_the_palm(side):
    points = tips("fist", side)
    open_points = tips("open", side)
    palm = np.mean([points["wrist"], *[points[f"base{f}"] for f in (1, 2, 3, 4)]], axis=0)
    for f in range(1, 5):
        closed = np.linalg.norm(points[f"tip{f}"] - palm)
        spread = np.linalg.norm(open_points[f"tip{f}"] - palm)
        assert closed < 6.0 and spread > 2 * closed, (f, closed, spread)


@pytest.mark.parametrize("count", [1, 2, 3, 4, 5])
def test_counts_extend_exactly_that_many_fingers(count):
    for side in SIDES:
        assert len(extended_fingers(f"count{count}", side)) == count


def test_count_three_is_index_middle_ring():
    assert extended_fingers("count3") == {"index", "middle", "ring"}


@pytest.mark.parametrize("name", HAND_SHAPES)
def test_every_shape_extends_the_fingers_it_declares(name):
    for side in SIDES:
        assert extended_fingers(name, side) == set(SHAPES[name].extended)


@pytest.mark.parametrize("name, gap", [("ok", 2.0), ("pinch", 2.5)])
def test_thumb_meets_index_in_ring_and_pinch(name, gap):
    points = tips(name, "right")
    assert np.linalg.norm(points["tip0"] - points["tip1"]) < gap


def test_thumb_up_sticks_out_of_a_fist():
    assert extended_fingers("thumb_up") == {"thumb"}
    points = tips("thumb_up", "left")
    assert tip_to_wrist(points, 0) > max(tip_to_wrist(points, f) for f in (1, 2, 3, 4))


def test_the_required_shapes_exist():
    required = {"relaxed", "open", "flat", "fist", "point", "v", "thumb_up", "ok", "pinch",
                "count1", "count2", "count3", "count4", "count5", "claw", "cupped"}
    assert required <= set(HAND_SHAPES)


def test_right_hand_mirrors_the_left():
    for name in ("point", "ok", "claw", "crossed"):
        left, right = tips(name, "left"), tips(name, "right")
        for key in left:
            mirrored = right[key] * [-1.0, 1.0, 1.0]
            assert np.allclose(left[key], mirrored, atol=1e-6), (name, key)


def test_unknown_shape_names_the_known_ones():
    with pytest.raises(SemgestError, match=r"unknown hand shape 'spock'.*relaxed"):
        hand_shape("spock")
    with pytest.raises(SemgestError):
        shape_rotations("spock", "left")
