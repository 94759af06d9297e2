"""Rotation conversions: round trips (hypothesis) and agreement with scipy and torch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from semgest.motion.rotations import (
    axis_angle_to_quat,
    euler_to_quat,
    matrix_to_quat,
    matrix_to_sixd,
    quat_angle_deg,
    quat_inv,
    quat_mul,
    quat_to_axis_angle,
    quat_to_euler,
    quat_to_matrix,
    sixd_to_matrix,
    sixd_to_matrix_torch,
    yaw_quat,
)

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
FEW = settings(max_examples=60, deadline=None)

# Angles in degrees, with the gimbal-lock and wrap-around values random floats rarely hit.
special_angle = st.sampled_from([0.0, 90.0, -90.0, 180.0, -180.0, 270.0, 360.0, 1e-9])
angle = st.one_of(special_angle, st.floats(-720.0, 720.0))
euler_angles = st.tuples(angle, angle, angle).map(np.array)
unit = st.floats(-1.0, 1.0)


@st.composite
def quats(draw) -> np.ndarray:
    q = np.array(draw(st.tuples(unit, unit, unit, unit)))
    if np.linalg.norm(q) < 1e-3:
        q = np.array([0.0, 0.0, 0.0, 1.0])
    return q / np.linalg.norm(q)


@st.composite
def quat_batches(draw) -> np.ndarray:
    """A few quaternions at once, so that the vectorised paths are the ones tested."""
    return np.stack(draw(st.lists(quats(), min_size=1, max_size=5)))


def same_rotation(a: np.ndarray, b: np.ndarray, tol_deg: float = 1e-6) -> None:
    angle_deg = quat_angle_deg(a, b)
    assert np.max(angle_deg) < tol_deg, angle_deg


# -- Euler ----------------------------------------------------------------------------------
@FEW
@given(euler_angles, st.sampled_from(ORDERS))
def test_euler_to_quat_matches_scipy_intrinsic(angles, order):
    ours = euler_to_quat(angles, order)
    same_rotation(ours, Rotation.from_euler(order, angles, degrees=True).as_quat())
    assert abs(np.linalg.norm(ours) - 1.0) < 1e-12


@FEW
@given(euler_angles, st.sampled_from(ORDERS))
def test_euler_round_trip_gives_the_same_rotation(angles, order):
    # Angles are not unique (gimbal lock, +-180), so compare the rotations they make.
    q = euler_to_quat(angles, order)
    back = quat_to_euler(q, order)
    assert np.all(np.abs(back) <= 180.0 + 1e-9)
    same_rotation(euler_to_quat(back, order), q)


@FEW
@given(quat_batches(), st.sampled_from(ORDERS))
def test_quat_to_euler_round_trip(q, order):
    same_rotation(euler_to_quat(quat_to_euler(q, order), order), q)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_to_quat_keeps_leading_axes(order):
    angles = np.random.default_rng(0).uniform(-180, 180, size=(4, 5, 3))
    q = euler_to_quat(angles, order)
    assert q.shape == (4, 5, 4)
    same_rotation(q[2, 3], euler_to_quat(angles[2, 3], order))
    assert quat_to_euler(q, order).shape == (4, 5, 3)


def test_euler_with_fewer_axes_matches_scipy():
    same_rotation(
        euler_to_quat(np.array([30.0, 40.0]), "YX"),
        Rotation.from_euler("YX", [30, 40], degrees=True).as_quat(),
    )
    same_rotation(euler_to_quat(np.array([90.0]), "Z"), [0, 0, np.sqrt(0.5), np.sqrt(0.5)])


# -- quaternion <-> matrix ------------------------------------------------------------------
@FEW
@given(quat_batches())
def test_quat_to_matrix_is_a_rotation_matching_scipy(q):
    mat = quat_to_matrix(q)
    np.testing.assert_allclose(mat, Rotation.from_quat(q).as_matrix(), atol=1e-12)
    eye = np.broadcast_to(np.eye(3), mat.shape)
    np.testing.assert_allclose(mat @ np.swapaxes(mat, -1, -2), eye, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(mat), 1.0, atol=1e-12)


@FEW
@given(quat_batches())
def test_matrix_round_trip(q):
    same_rotation(matrix_to_quat(quat_to_matrix(q)), q)


def test_matrix_to_quat_keeps_leading_axes():
    q = np.random.default_rng(1).normal(size=(2, 3, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    assert matrix_to_quat(quat_to_matrix(q)).shape == (2, 3, 4)


# -- axis-angle -----------------------------------------------------------------------------
@FEW
@given(quat_batches())
def test_quat_axis_angle_round_trip(q):
    rotvec = quat_to_axis_angle(q)
    assert np.all(np.linalg.norm(rotvec, axis=-1) <= np.pi + 1e-9)
    same_rotation(axis_angle_to_quat(rotvec), q)


@FEW
@given(st.tuples(unit, unit, unit).map(np.array), st.floats(0.0, 3.1))
def test_axis_angle_round_trip_below_pi_is_exact(axis, angle_rad):
    # Below pi the rotation vector is unique, so it must come back as it was.
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([1.0, 0.0, 0.0])
    rotvec = axis / np.linalg.norm(axis) * angle_rad
    np.testing.assert_allclose(quat_to_axis_angle(axis_angle_to_quat(rotvec)), rotvec, atol=1e-9)


def test_axis_angle_quarter_turn():
    same_rotation(axis_angle_to_quat([0.0, np.pi / 2, 0.0]), yaw_quat(np.pi / 2))


# -- 6D -------------------------------------------------------------------------------------
@FEW
@given(quat_batches())
def test_sixd_is_an_exact_inverse_on_rotation_matrices(q):
    mat = quat_to_matrix(q)
    sixd = matrix_to_sixd(mat)
    assert sixd.shape == (*q.shape[:-1], 6)
    np.testing.assert_allclose(sixd_to_matrix(sixd), mat, atol=1e-12)
    np.testing.assert_array_equal(sixd[..., :3], mat[..., :, 0])  # column-major layout


@FEW
@given(st.lists(st.floats(-10.0, 10.0), min_size=6, max_size=6).map(np.array))
def test_sixd_from_any_vectors_is_a_rotation(sixd):
    a, b = sixd[:3], sixd[3:]
    if np.linalg.norm(a) < 1e-2 or np.linalg.norm(np.cross(a, b)) < 1e-2 * np.linalg.norm(a):
        return  # (nearly) parallel columns have no well-defined rotation
    mat = sixd_to_matrix(sixd)
    np.testing.assert_allclose(mat @ mat.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(mat) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(mat[:, 0], a / np.linalg.norm(a), atol=1e-12)


def test_sixd_torch_matches_numpy():
    torch = pytest.importorskip("torch")
    sixd = np.random.default_rng(2).normal(size=(5, 7, 6))
    ours = sixd_to_matrix_torch(torch.from_numpy(sixd)).numpy()
    np.testing.assert_allclose(ours, sixd_to_matrix(sixd), atol=1e-12)
    exact = matrix_to_sixd(quat_to_matrix(euler_to_quat(sixd[..., :3] * 50, "ZXY")))
    np.testing.assert_allclose(
        sixd_to_matrix_torch(torch.from_numpy(exact)).numpy(), sixd_to_matrix(exact), atol=1e-12
    )


def test_sixd_torch_has_gradients():
    torch = pytest.importorskip("torch")
    sixd = torch.randn(3, 6, dtype=torch.float64, requires_grad=True)
    sixd_to_matrix_torch(sixd).sum().backward()
    assert sixd.grad is not None and torch.isfinite(sixd.grad).all()


# -- products, inverse, angles --------------------------------------------------------------
@FEW
@given(quat_batches(), quat_batches())
def test_quat_mul_matches_scipy_composition(a, b):
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    # scipy's r1 * r2 applies r2 first, as quat_mul(a, b) does.
    expected = (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat()
    same_rotation(quat_mul(a, b), expected)
    np.testing.assert_allclose(
        quat_to_matrix(quat_mul(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12
    )


@FEW
@given(quat_batches())
def test_quat_inv_undoes_a_rotation(q):
    identity = np.zeros_like(q)
    identity[..., 3] = 1.0
    same_rotation(quat_mul(q, quat_inv(q)), identity)
    same_rotation(quat_mul(quat_inv(q), q), identity)


def test_quat_inv_does_not_modify_its_input():
    q = np.array([0.5, 0.5, 0.5, 0.5])
    quat_inv(q)
    np.testing.assert_array_equal(q, [0.5, 0.5, 0.5, 0.5])


@pytest.mark.parametrize("degrees", [1e-7, 1e-3, 1.0, 45.0, 90.0, 179.0, 180.0])
def test_quat_angle_deg_known_angles(degrees):
    q = Rotation.from_euler("X", degrees, degrees=True).as_quat()
    assert quat_angle_deg([0, 0, 0, 1], q) == pytest.approx(degrees, rel=1e-9, abs=1e-12)
    assert quat_angle_deg([0, 0, 0, 1], -q) == pytest.approx(degrees, rel=1e-9, abs=1e-12)


@FEW
@given(st.floats(-10.0, 10.0))
def test_yaw_quat_turns_about_up(yaw):
    expected = Rotation.from_euler("Y", yaw).as_quat()
    same_rotation(yaw_quat(yaw), expected)
    assert yaw_quat(np.array([yaw, yaw])).shape == (2, 4)
