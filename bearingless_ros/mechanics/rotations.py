"""Wiener–Milenkovic rotation parameters and their derivatives.

The beam unknowns carry rotations as Wiener–Milenkovic (WM) parameters
``p = 4 tan(phi/4) n`` (docs/theory.md (T1)): three numbers,
singular only at ``phi = 2 pi``, twice the reach of the Rodrigues parameters of
the paper's Eq. (3); ``R`` is (T2), ``Q`` and its inverse (T3).

Conventions (all matrices act on hub-frame *a* components):

* ``rotation_matrix(p)`` returns the rotation tensor ``R`` that turns the
  undeformed section frame *b* into the deformed frame *B*.  In the notation of
  docs/theory.md ``R = C(theta)^T`` so that ``C^T C^{ab} = R C^{ab}`` maps
  *B* components to *a*.
* ``Q(p)`` maps parameter rates to the body angular velocity of ``R``:
  ``axial(R^T dR/dt) = Q(p) dp/dt``.  The same matrix relates ``p'`` to the
  elastic curvature, ``kappa = C^{ab T} Q p'`` ((T7), (T13) ``f_M``).
* ``Q^{-1}(p) = (1 - s) I + p p^T / 8 + p~ / 2`` with ``s = p.p / 16`` — a
  polynomial, which is why the compatibility equation uses ``Q^{-1}``.

A *reference rotation* (chart) ``R0`` can be composed on the left:
``R_total = R0 R(p)``.  Because ``R0`` is constant, ``R_total^T dR_total =
R^T dR`` and ``Q`` is unchanged; re-centring ``R0`` between load steps keeps
``|p|`` far from the singularity for rotations of any size.  Each element and
each point of a model may have its own chart (``system.StructuralSystem``);
``chart_transfer`` re-expresses parameters of one chart in another, and its
Jacobian follows from the same invariance: the parameters ``p`` and
``p' = T(p)`` of one rotation path in two constant charts have the same body
angular velocity, ``Q(p') dp' = Q(p) dp``, so ``dT/dp = Q^{-1}(p') Q(p)``.

Quaternions here are ``(w, x, y, z)`` with ``w = cos(phi/2)``.  The WM map
``p -> q`` is continuous for ``|phi| < 2 pi`` (``w`` may be negative), which is
what keeps a rotation field continuous when the reference is re-centred.

Every function is compiled with numba so that the element kernel can call it;
all of them also work when called from Python on float64 arrays.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "skew",
    "axial",
    "rotation_into",
    "q_inverse_into",
    "q_into",
    "rotation_matrix",
    "rotation_matrix_and_derivatives",
    "q_matrix",
    "q_matrix_and_derivatives",
    "q_inverse",
    "q_inverse_and_derivatives",
    "wm_to_quaternion",
    "quaternion_to_wm",
    "quaternion_multiply",
    "quaternion_conjugate",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "rotation_vector_to_wm",
    "rotation_vector_to_quaternion",
    "wm_to_rotation_vector",
    "wm_angle",
    "wm_scale_angle",
    "chart_transfer",
    "quaternion_rows_multiply",
    "quaternion_rows_to_matrices",
    "wm_rows_to_quaternions",
    "quaternion_rows_to_wm",
    "q_matrix_rows",
    "q_inverse_rows",
    "azimuth_matrix",
    "azimuth_quaternion",
]


@njit(cache=True, error_model="numpy")
def skew(v):
    """Cross-product matrix ``v~`` with ``v~ w = v x w``; ``v`` shape (3,)."""
    out = np.zeros((3, 3))
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    return out


@njit(cache=True, error_model="numpy")
def axial(m):
    """Axial vector of the skew part of a 3x3 matrix (inverse of ``skew``)."""
    out = np.empty(3)
    out[0] = 0.5 * (m[2, 1] - m[1, 2])
    out[1] = 0.5 * (m[0, 2] - m[2, 0])
    out[2] = 0.5 * (m[1, 0] - m[0, 1])
    return out


@njit(cache=True, error_model="numpy")
def rotation_into(p, R, dR, want_derivatives):
    """Fill ``R(p)`` (3, 3) and, if asked, ``dR[k] = dR/dp_k`` (3, 3, 3).

    ``R = [(1 - 6s + s^2) I + p p^T / 2 + (1 - s) p~] / (1 + s)^2`` with
    ``s = p.p / 16``, from the quaternion ``w = (1 - s)/(1 + s)``,
    ``v = p / (2 (1 + s))``.  Allocation-free (called per element).
    """
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    a = 1.0 - 6.0 * s + s * s
    b = 1.0 - s
    d2 = 1.0 / ((1.0 + s) * (1.0 + s))
    R[0, 0] = (a + 0.5 * p[0] * p[0]) * d2
    R[1, 1] = (a + 0.5 * p[1] * p[1]) * d2
    R[2, 2] = (a + 0.5 * p[2] * p[2]) * d2
    R[0, 1] = (0.5 * p[0] * p[1] - b * p[2]) * d2
    R[1, 0] = (0.5 * p[0] * p[1] + b * p[2]) * d2
    R[0, 2] = (0.5 * p[0] * p[2] + b * p[1]) * d2
    R[2, 0] = (0.5 * p[0] * p[2] - b * p[1]) * d2
    R[1, 2] = (0.5 * p[1] * p[2] - b * p[0]) * d2
    R[2, 1] = (0.5 * p[1] * p[2] + b * p[0]) * d2
    if not want_derivatives:
        return
    da = -6.0 + 2.0 * s
    d3 = 2.0 / (1.0 + s)
    for k in range(3):
        sk = p[k] / 8.0
        for i in range(3):
            for j in range(3):
                # dN/dp_k of the numerator N = a I + p p^T / 2 + b p~
                dn = 0.5 * ((p[j] if i == k else 0.0) + (p[i] if j == k else 0.0))
                dn -= sk * _skew_entry(p, i, j)
                dn += b * _unit_skew_entry(k, i, j)
                if i == j:
                    dn += da * sk
                # d(N / D^2) = dN / D^2 - 2 N s_k / D^3, with N / D^2 = R
                dR[k, i, j] = dn * d2 - d3 * sk * R[i, j]


@njit(cache=True, error_model="numpy", inline="always")
def _skew_entry(v, i, j):
    """Entry (i, j) of ``skew(v)`` without building the matrix."""
    if i == j:
        return 0.0
    k = 3 - i - j
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    return -sign * v[k]


@njit(cache=True, error_model="numpy", inline="always")
def _unit_skew_entry(k, i, j):
    """Entry (i, j) of ``skew(e_k)``."""
    if i == j or k == i or k == j:
        return 0.0
    return -1.0 if (j - i) % 3 == 1 else 1.0


@njit(cache=True, error_model="numpy")
def rotation_matrix(p):
    """Rotation tensor ``R(p)`` (3, 3) of WM parameters ``p`` (3,)."""
    R = np.empty((3, 3))
    dR = np.empty((3, 3, 3))
    rotation_into(p, R, dR, False)
    return R


@njit(cache=True, error_model="numpy")
def rotation_matrix_and_derivatives(p):
    """``R(p)`` (3, 3) and ``dR[k] = dR/dp_k`` (3, 3, 3)."""
    R = np.empty((3, 3))
    dR = np.empty((3, 3, 3))
    rotation_into(p, R, dR, True)
    return R, dR


@njit(cache=True, error_model="numpy")
def q_inverse_into(p, Qi, dQi, want_derivatives):
    """Fill ``Q^{-1}(p) = (1 - s) I + p p^T / 8 + p~ / 2`` and ``dQi[k]``."""
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    for i in range(3):
        for j in range(3):
            v = p[i] * p[j] / 8.0 + 0.5 * _skew_entry(p, i, j)
            if i == j:
                v += 1.0 - s
            Qi[i, j] = v
    if not want_derivatives:
        return
    for k in range(3):
        for i in range(3):
            for j in range(3):
                v = ((p[j] if i == k else 0.0) + (p[i] if j == k else 0.0)) / 8.0
                v += 0.5 * _unit_skew_entry(k, i, j)
                if i == j:
                    v -= p[k] / 8.0
                dQi[k, i, j] = v


@njit(cache=True, error_model="numpy")
def q_into(p, Q, dQ, dQi, want_derivatives):
    """Fill ``Q(p) = [(1 - s) I + p p^T/8 - p~/2] / (1 + s)^2`` and ``dQ[k]``.

    ``dQ[k] = -Q dQinv[k] Q``; ``dQi`` must hold ``dQinv`` when derivatives
    are wanted (``q_inverse_into`` fills it).
    """
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    d2 = 1.0 / ((1.0 + s) * (1.0 + s))
    for i in range(3):
        for j in range(3):
            v = p[i] * p[j] / 8.0 - 0.5 * _skew_entry(p, i, j)
            if i == j:
                v += 1.0 - s
            Q[i, j] = v * d2
    if not want_derivatives:
        return
    for k in range(3):
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for a in range(3):
                    for b in range(3):
                        acc += Q[i, a] * dQi[k, a, b] * Q[b, j]
                dQ[k, i, j] = -acc


@njit(cache=True, error_model="numpy")
def q_inverse(p):
    """``Q^{-1}(p)`` (3, 3)."""
    qi = np.empty((3, 3))
    d = np.empty((3, 3, 3))
    q_inverse_into(p, qi, d, False)
    return qi


@njit(cache=True, error_model="numpy")
def q_inverse_and_derivatives(p):
    """``Q^{-1}(p)`` (3, 3) and its derivatives ``dQinv[k]`` (3, 3, 3)."""
    qi = np.empty((3, 3))
    d = np.empty((3, 3, 3))
    q_inverse_into(p, qi, d, True)
    return qi, d


@njit(cache=True, error_model="numpy")
def q_matrix(p):
    """``Q(p)`` (3, 3): body angular velocity per parameter rate."""
    q = np.empty((3, 3))
    d = np.empty((3, 3, 3))
    q_into(p, q, d, d, False)
    return q


@njit(cache=True, error_model="numpy")
def q_matrix_and_derivatives(p):
    """``Q(p)`` (3, 3) and ``dQ[k] = dQ/dp_k`` (3, 3, 3)."""
    qi = np.empty((3, 3))
    dqi = np.empty((3, 3, 3))
    q_inverse_into(p, qi, dqi, True)
    q = np.empty((3, 3))
    d = np.empty((3, 3, 3))
    q_into(p, q, d, dqi, True)
    return q, d


@njit(cache=True, error_model="numpy")
def wm_to_quaternion(p):
    """Unit quaternion (w, x, y, z) of WM parameters; ``w < 0`` beyond pi."""
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    out = np.empty(4)
    out[0] = (1.0 - s) / (1.0 + s)
    for i in range(3):
        out[i + 1] = p[i] / (2.0 * (1.0 + s))
    return out


@njit(cache=True, error_model="numpy")
def quaternion_to_wm(q):
    """WM parameters ``4 v / (1 + w)`` of a unit quaternion (no sign flip).

    Keeping the sign of ``w`` (instead of forcing ``w >= 0``) preserves the
    branch, so a field of rotations that passed pi stays continuous.
    """
    out = np.empty(3)
    den = 1.0 + q[0]
    for i in range(3):
        out[i] = 4.0 * q[i + 1] / den
    return out


@njit(cache=True, error_model="numpy")
def quaternion_multiply(a, b):
    """Hamilton product ``a b`` (apply ``b`` first, then ``a``)."""
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@njit(cache=True, error_model="numpy")
def quaternion_conjugate(q):
    """Inverse rotation of a unit quaternion."""
    out = np.empty(4)
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]
    return out


@njit(cache=True, error_model="numpy")
def quaternion_to_matrix(q):
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty((3, 3))
    out[0, 0] = w * w + x * x - y * y - z * z
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = w * w - x * x + y * y - z * z
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = w * w - x * x - y * y + z * z
    return out


@njit(cache=True, error_model="numpy")
def matrix_to_quaternion(m):
    """Unit quaternion with ``w >= 0`` of a rotation matrix (Shepperd)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    q = np.empty(4)
    if tr > m[0, 0] and tr > m[1, 1] and tr > m[2, 2]:
        r = np.sqrt(1.0 + tr) * 2.0
        q[0] = 0.25 * r
        q[1] = (m[2, 1] - m[1, 2]) / r
        q[2] = (m[0, 2] - m[2, 0]) / r
        q[3] = (m[1, 0] - m[0, 1]) / r
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        r = np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2.0
        q[0] = (m[2, 1] - m[1, 2]) / r
        q[1] = 0.25 * r
        q[2] = (m[0, 1] + m[1, 0]) / r
        q[3] = (m[0, 2] + m[2, 0]) / r
    elif m[1, 1] > m[2, 2]:
        r = np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2.0
        q[0] = (m[0, 2] - m[2, 0]) / r
        q[1] = (m[0, 1] + m[1, 0]) / r
        q[2] = 0.25 * r
        q[3] = (m[1, 2] + m[2, 1]) / r
    else:
        r = np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2.0
        q[0] = (m[1, 0] - m[0, 1]) / r
        q[1] = (m[0, 2] + m[2, 0]) / r
        q[2] = (m[1, 2] + m[2, 1]) / r
        q[3] = 0.25 * r
    if q[0] < 0.0:
        q = -q
    n = np.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    return q / n


@njit(cache=True, error_model="numpy")
def rotation_vector_to_wm(phi):
    """WM parameters of a rotation vector ``phi`` (axis times angle, rad)."""
    ang = np.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    if ang < 1e-12:
        return phi.copy()
    return (4.0 * np.tan(ang / 4.0) / ang) * phi


@njit(cache=True, error_model="numpy")
def rotation_vector_to_quaternion(phi):
    """Unit quaternion (w, x, y, z) of a rotation vector of any size (rad);
    ``w < 0`` past pi, so a growing rotation stays on one branch (unlike the
    WM parameters, singular at 2 pi)."""
    ang = np.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    out = np.empty(4)
    out[0] = np.cos(0.5 * ang)
    f = 0.5 if ang < 1e-12 else np.sin(0.5 * ang) / ang
    for i in range(3):
        out[i + 1] = f * phi[i]
    return out


@njit(cache=True, error_model="numpy")
def wm_to_rotation_vector(p):
    """Rotation vector (rad) of WM parameters, on the branch of ``p``."""
    n = np.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)
    if n < 1e-12:
        return p.copy()
    return (4.0 * np.arctan(n / 4.0) / n) * p


@njit(cache=True, error_model="numpy")
def wm_angle(p):
    """Rotation angle (rad, in [0, 2 pi)) represented by WM parameters."""
    n = np.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)
    return 4.0 * np.arctan(n / 4.0)


@njit(cache=True, error_model="numpy")
def wm_scale_angle(p, factor):
    """WM parameters of the rotation about the same axis by ``factor`` x angle."""
    n = np.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)
    if n < 1e-300:
        return p * factor
    ang = 4.0 * np.arctan(n / 4.0)
    return (4.0 * np.tan(factor * ang / 4.0) / n) * p


@njit(cache=True, error_model="numpy")
def chart_transfer(dq, p, out, jac, want_jacobian, Q, Qi, scratch):
    """Parameters ``out = T(p)`` (3,) of the rotation ``q(p)`` in another chart (docs/theory.md (T4)).

    ``dq = conj(q_new) q_old`` (4,) relates the charts: ``q(T(p)) = dq q(p)``
    (quaternion product, no sign flip, so the branch is kept).  If asked,
    ``jac`` (3, 3) = ``dT/dp = Q^{-1}(T(p)) Q(p)`` (module docstring).
    ``Q``, ``Qi`` (3, 3) and ``scratch`` (3, 3, 3) are work arrays.
    Allocation-free (called per element by the assembly).
    """
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    w = (1.0 - s) / (1.0 + s)
    f = 0.5 / (1.0 + s)
    vx, vy, vz = f * p[0], f * p[1], f * p[2]
    r0 = dq[0] * w - dq[1] * vx - dq[2] * vy - dq[3] * vz
    r1 = dq[0] * vx + dq[1] * w + dq[2] * vz - dq[3] * vy
    r2 = dq[0] * vy - dq[1] * vz + dq[2] * w + dq[3] * vx
    r3 = dq[0] * vz + dq[1] * vy - dq[2] * vx + dq[3] * w
    d = 4.0 / (1.0 + r0)
    out[0] = d * r1
    out[1] = d * r2
    out[2] = d * r3
    if not want_jacobian:
        return
    q_into(p, Q, scratch, scratch, False)
    q_inverse_into(out, Qi, scratch, False)
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += Qi[i, k] * Q[k, j]
            jac[i, j] = acc


# ----------------------------------------------------------------- row-wise (numpy)
# Vectorised forms over rows (k, .) for the chart bookkeeping done between
# solves (re-centring, rates), where a compiled kernel per call is not needed.

def wm_rows_to_quaternions(p: np.ndarray) -> np.ndarray:
    """Quaternions (k, 4) of WM parameters (k, 3) (``wm_to_quaternion`` per row)."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    s = np.sum(p * p, axis=1) / 16.0
    return np.column_stack([(1.0 - s) / (1.0 + s), p / (2.0 * (1.0 + s))[:, None]])


def quaternion_rows_to_wm(q: np.ndarray) -> np.ndarray:
    """WM parameters (k, 3) of quaternions (k, 4), keeping the branch (no sign flip)."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    return 4.0 * q[:, 1:] / (1.0 + q[:, 0])[:, None]


def quaternion_rows_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a b`` row by row, (k, 4) (either may be (4,))."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def quaternion_rows_to_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = w * w + x * x - y * y - z * z
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = w * w - x * x + y * y - z * z
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = w * w - x * x - y * y + z * z
    return out


def _skew_rows(p: np.ndarray) -> np.ndarray:
    out = np.zeros(p.shape[:-1] + (3, 3))
    out[..., 0, 1] = -p[..., 2]
    out[..., 0, 2] = p[..., 1]
    out[..., 1, 0] = p[..., 2]
    out[..., 1, 2] = -p[..., 0]
    out[..., 2, 0] = -p[..., 1]
    out[..., 2, 1] = p[..., 0]
    return out


def q_inverse_rows(p: np.ndarray) -> np.ndarray:
    """``Q^{-1}(p)`` (k, 3, 3) per row of ``p`` (k, 3)."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    s = np.sum(p * p, axis=1) / 16.0
    return ((1.0 - s)[:, None, None] * np.eye(3) + np.einsum("ki,kj->kij", p, p) / 8.0
            + 0.5 * _skew_rows(p))


def q_matrix_rows(p: np.ndarray) -> np.ndarray:
    """``Q(p)`` (k, 3, 3) per row of ``p`` (k, 3)."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    s = np.sum(p * p, axis=1) / 16.0
    num = ((1.0 - s)[:, None, None] * np.eye(3) + np.einsum("ki,kj->kij", p, p) / 8.0
           - 0.5 * _skew_rows(p))
    return num / ((1.0 + s) ** 2)[:, None, None]


def azimuth_matrix(psi: float) -> np.ndarray:
    """Rotation matrix Rz(psi) (3, 3) about hub z, blade frame -> hub frame
    of a blade at azimuth psi (rad; ``rotor.arrangement``)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def azimuth_quaternion(psi: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of Rz(psi)."""
    return np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])
