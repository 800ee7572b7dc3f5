"""Rotation parameters (Wiener–Milenkovic): C, Q, Q^-1 and derivatives.

References: rotation-matrix identities (orthogonality, det = 1, composition),
scipy's Rotation for the axis-angle map, central finite differences
(step 1e-6, tolerance 1e-8) for every derivative.
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bearingless_ros.mechanics import rotations as rot


def _params(rng, n=20, scale=2.0):
    return [rng.normal(size=3) * scale for _ in range(n)]


def test_rotation_matrix_is_proper_orthogonal(rng):
    for p in _params(rng):
        R = rot.rotation_matrix(p)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


@pytest.mark.validation
def test_matches_axis_angle_rotation(rng):
    """Reference: scipy's ``Rotation.from_rotvec`` for 20 random rotation vectors up to 1.9 pi:
    the matrix within 1e-13, the angle and the rotation vector back within 1e-13 and 1e-12."""
    for _ in range(20):
        phi = rng.normal(size=3)
        phi *= rng.uniform(0.01, 1.9 * np.pi) / np.linalg.norm(phi)
        p = rot.rotation_vector_to_wm(phi)
        assert np.allclose(rot.rotation_matrix(p), Rotation.from_rotvec(phi).as_matrix(), atol=1e-13)
        assert rot.wm_angle(p) == pytest.approx(np.linalg.norm(phi), rel=1e-13)
        assert np.allclose(rot.wm_to_rotation_vector(p), phi, atol=1e-12)


def _fd(fun, p, k, h=1e-6):
    e = np.zeros(3)
    e[k] = h
    return (fun(p + e) - fun(p - e)) / (2 * h)


def test_derivatives_against_finite_differences(rng):
    for p in _params(rng, 10, 1.5):
        R, dR = rot.rotation_matrix_and_derivatives(p)
        Q, dQ = rot.q_matrix_and_derivatives(p)
        Qi, dQi = rot.q_inverse_and_derivatives(p)
        for k in range(3):
            assert np.allclose(dR[k], _fd(rot.rotation_matrix, p, k), atol=1e-8)
            assert np.allclose(dQ[k], _fd(rot.q_matrix, p, k), atol=1e-8)
            assert np.allclose(dQi[k], _fd(rot.q_inverse, p, k), atol=1e-8)


def test_q_is_body_angular_velocity_and_inverse(rng):
    """axial(R^T dR/dp_k) = Q[:, k] (Eq. 3: Omega = C^{ba} Q theta_dot)."""
    for p in _params(rng):
        R, dR = rot.rotation_matrix_and_derivatives(p)
        Q = rot.q_matrix(p)
        for k in range(3):
            W = R.T @ dR[k]
            assert np.allclose(W, -W.T, atol=1e-12)
            assert np.allclose(rot.axial(W), Q[:, k], atol=1e-12)
        assert np.allclose(rot.q_inverse(p) @ Q, np.eye(3), atol=1e-12)


def test_small_rotation_limit():
    """First-order expansions at |p| ~ 4e-5: C = I + p~, Q = I - p~/2 (body
    angular velocity of a small rotation vector, p ~ phi), Q^-1 = I + p~/2.
    The neglected terms are O(|p|^2) ~ 1e-9 (tolerance 1e-8), the first-order
    terms ~2e-5, so a wrong sign or factor there fails; at p = 0 all are I."""
    for scale in (1e-5, 1e-6):
        p = scale * np.array([1.0, -2.0, 3.0])
        S = rot.skew(p)
        tol = 10.0 * float(p @ p)
        assert np.allclose(rot.rotation_matrix(p), np.eye(3) + S, rtol=0, atol=tol)
        assert np.allclose(rot.q_matrix(p), np.eye(3) - 0.5 * S, rtol=0, atol=tol)
        assert np.allclose(rot.q_inverse(p), np.eye(3) + 0.5 * S, rtol=0, atol=tol)
        assert np.abs(S).max() > 100.0 * tol                   # the first-order term is resolved
    zero = np.zeros(3)
    for f in (rot.rotation_matrix, rot.q_matrix, rot.q_inverse):
        assert np.array_equal(f(zero), np.eye(3))


def test_quaternion_round_trip_and_composition(rng):
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        qa, qb = rot.wm_to_quaternion(a), rot.wm_to_quaternion(b)
        assert np.allclose(rot.quaternion_to_wm(qa), a, atol=1e-12)
        assert np.allclose(rot.quaternion_to_matrix(qa), rot.rotation_matrix(a), atol=1e-13)
        qab = rot.quaternion_multiply(qa, qb)
        assert np.allclose(rot.quaternion_to_matrix(qab),
                           rot.rotation_matrix(a) @ rot.rotation_matrix(b), atol=1e-12)
        m = rot.matrix_to_quaternion(rot.rotation_matrix(a))
        assert np.allclose(rot.quaternion_to_matrix(m), rot.rotation_matrix(a), atol=1e-12)


def test_branch_is_kept_past_pi():
    """Rotations past pi keep growing |p| (no flip to the short way round)."""
    axis = np.array([0.0, 1.0, 0.0])
    prev = 0.0
    for ang in np.linspace(0.1, 1.9 * np.pi, 40):
        p = rot.quaternion_to_wm(rot.wm_to_quaternion(rot.rotation_vector_to_wm(ang * axis)))
        assert p[1] > prev
        prev = p[1]
        assert rot.wm_angle(p) == pytest.approx(ang, rel=1e-12)


def test_scale_angle():
    p = rot.rotation_vector_to_wm(np.array([0.0, 0.0, 3.0]))
    half = rot.wm_scale_angle(p, 0.5)
    assert rot.wm_angle(half) == pytest.approx(1.5, rel=1e-13)
