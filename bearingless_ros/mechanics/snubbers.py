"""Snubbers: 6-DOF spring-dampers between a torque-tube and a flexbeam point.

Snubber (docs/theory.md (T26), (T27); the paper's Eqs. 13–14)
    A 6-DOF spring and damper between points *t* (torque tube) and *f*
    (flexbeam), diagonal in the snubber axes ``E`` (columns, frame *a*, given
    in the undeformed configuration).  The snubber is mounted on the
    flexbeam: the offset ``d = X_t - X_f`` is a rigid arm carried by the
    flexbeam section (as for the clevis, (T21)) and the axes turn with that
    section (``R_f``, the flexbeam point's rotation)::

        du       = u_t - u_f - (R_f - I) d                 relative displacement
        du_dot   = u_t_dot - u_f_dot - R_f (w_f x d),      w_f = Q(th_f) th_f_dot
        du_obj   = du_dot - omega_f x du,                  omega_f = R_f w_f
        K_a = R_f E K_u E^T R_f^T,  C_a likewise
        F_t = -K_a du - C_a du_obj,       M_t = -E K_th E^T dth - E C_th E^T dth_dot
        F_f = -F_t,                        M_f = -M_t - (x_t - x_f) x F_t

    with ``dth = th_t - th_f`` (the paper's Eq. 13 on rotation parameters, (T27)) and
    ``x`` the deformed positions.  Because the spring energy
    ``1/2 du . K_a du`` does not change under a rigid rotation of both points,
    the loads are in exact moment balance, and the translational damper's
    power is exactly ``-du_obj . C_a du_obj``.  The rotational part is
    balanced and energy consistent to first order in the rotations.

``pack_snubbers`` turns them into the ``SnubberPack`` the compiled assembly
reads; ``assemble_snubbers`` adds their loads, ``snubber_pattern`` declares
where its Jacobian entries go.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from .beam import PointRef
from .linalg3 import cross as _cross
from .linalg3 import mm as _mm
from .linalg3 import mv as _mv
from .linalg3 import skew_into
from .rotations import q_matrix_and_derivatives, rotation_matrix_and_derivatives

__all__ = ["Snubber", "SnubberPack", "pack_snubbers", "snubber_pattern", "snubber_equations",
           "snubber_relative_motion", "assemble_snubbers"]


@dataclass(frozen=True)
class Snubber:
    """Elastomeric snubber between torque-tube point ``t`` and flexbeam point ``f``.

    Stiffness ``k_u`` (N/m), ``k_theta`` (N m/rad), damping ``c_u`` (N s/m),
    ``c_theta`` (N m s/rad), each per axis of ``axes`` (rows = unit vectors in
    frame *a*; default hub axes).
    """

    name: str
    t: PointRef
    f: PointRef
    k_u: np.ndarray = field(default_factory=lambda: np.zeros(3))
    k_theta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    c_u: np.ndarray = field(default_factory=lambda: np.zeros(3))
    c_theta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))

    def matrices(self):
        """(K_u, K_theta, C_u, C_theta), each (3, 3) in frame *a*."""
        e = np.asarray(self.axes, dtype=float).T
        return tuple(e @ np.diag(np.asarray(v, dtype=float)) @ e.T
                     for v in (self.k_u, self.k_theta, self.c_u, self.c_theta))


class SnubberPack(NamedTuple):
    """Every snubber's arrays for the compiled assembly (n_s snubbers).

    t_cols, f_cols : (n_s, 6) columns of the (u, theta) of points t and f
    t_rows, f_rows : (n_s, 6) their equilibrium rows
    arm : (n_s, 3) the arm d = X_t - X_f (m, frame a, undeformed)
    k_u, k_theta, c_u, c_theta : (n_s, 3, 3) stiffness (N/m, N m/rad) and
        damping (N s/m, N m s/rad) in the undeformed axes, frame a
        (``Snubber.matrices``)
    charts : (n_s,) chart row the two points share
    """

    t_cols: np.ndarray
    f_cols: np.ndarray
    t_rows: np.ndarray
    f_rows: np.ndarray
    arm: np.ndarray
    k_u: np.ndarray
    k_theta: np.ndarray
    c_u: np.ndarray
    c_theta: np.ndarray
    charts: np.ndarray


def pack_snubbers(snubbers: list[Snubber], indices, charts, undeformed_position) -> SnubberPack:
    """The ``SnubberPack`` of ``snubbers`` in the layout ``indices`` and
    charts ``charts``; ``undeformed_position(ref)`` gives a point's (3,)
    position (m, frame a)."""
    ns = len(snubbers)
    mats = np.zeros((4, ns, 3, 3))
    p = SnubberPack(t_cols=np.zeros((ns, 6), dtype=np.int64), f_cols=np.zeros((ns, 6), dtype=np.int64),
                    t_rows=np.zeros((ns, 6), dtype=np.int64), f_rows=np.zeros((ns, 6), dtype=np.int64),
                    arm=np.zeros((ns, 3)), k_u=mats[0], k_theta=mats[1], c_u=mats[2], c_theta=mats[3],
                    charts=np.array([charts.point(sn.f) for sn in snubbers], dtype=np.int64))
    for i, sn in enumerate(snubbers):
        p.t_cols[i] = indices.point_columns(sn.t)
        p.f_cols[i] = indices.point_columns(sn.f)
        p.t_rows[i] = indices.point_rows(sn.t)
        p.f_rows[i] = indices.point_rows(sn.f)
        p.arm[i] = undeformed_position(sn.t) - undeformed_position(sn.f)
        mats[:, i] = np.array(sn.matrices())
    return p


def snubber_pattern(S: SnubberPack) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the snubbers' Jacobian entries in the order
    ``assemble_snubbers`` writes them: per snubber the equilibrium rows of
    t and f x the (u, theta) of t and f."""
    out = []
    for i in range(S.t_cols.shape[0]):
        kin = np.concatenate([S.t_cols[i], S.f_cols[i]])
        eq = np.concatenate([S.t_rows[i], S.f_rows[i]])
        out.append((np.repeat(eq, 12), np.tile(kin, 12)))
    return out


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy")
def snubber_relative_motion(qt, qf, qt_dot, qf_dot, offset, R0, Kb, Cb):
    """``(du, dth, du_obj, dth_dot, K_a, C_a)`` of a snubber as its spring and
    damper see them (module docstring; energy and dissipation bookkeeping)."""
    R, _ = rotation_matrix_and_derivatives(qf[3:6])
    Q, _ = q_matrix_and_derivatives(qf[3:6])
    Rt = R0 @ R
    w = Q @ qf_dot[3:6]
    du = qt[0:3] - qf[0:3] - (Rt @ offset - offset)
    dud = qt_dot[0:3] - qf_dot[0:3] - Rt @ np.cross(w, offset)
    v = dud - np.cross(Rt @ w, du)
    return du, qt[3:6] - qf[3:6], v, qt_dot[3:6] - qf_dot[3:6], Rt @ Kb @ Rt.T, Rt @ Cb @ Rt.T


@njit(cache=True, error_model="numpy")
def snubber_equations(qt, qf, qt_dot, qf_dot, offset, R0, Kb, Kt, Cb, Ct, loads, dq, dqd):
    """Snubber loads ((T26), (T27), module docstring) and their derivatives.

    ``q = (u, theta)`` (6,) of each point and their rates; ``offset`` the arm
    d = X_t - X_f; ``Kb, Cb`` translational stiffness/damping in the
    undeformed axes, ``Kt, Ct`` rotational (3, 3 each).  Outputs
    (overwritten): ``loads`` (12,) on t (f, m) then on f (f, m), frame a;
    ``dq``/``dqd`` (12, 12) w.r.t. (u_t, th_t, u_f, th_f) and their rates.

    Written as loops over 3-vectors and 3x3 blocks, not array expressions:
    numba compiles each ``@``, ``np.cross`` and slice expression into its own
    allocating loop nest, which made this the slowest kernel to compile and
    LLVM re-optimises it in every kernel that calls it (decision 029).
    """
    d = offset
    Rl, dRl = rotation_matrix_and_derivatives(qf[3:6])
    Q, dQ = q_matrix_and_derivatives(qf[3:6])
    # _m33 rows: R, Ka, Ca, RK, RC, sd (d~), sdu (du~), T, dKa, dCa, ss (sep~), sF (Ft~)
    _m = np.empty((12, 3, 3))
    R, Ka, Ca, RK, RC, sd, sdu, T, dKa, dCa, ss, sF = (_m[0], _m[1], _m[2], _m[3], _m[4], _m[5], _m[6], _m[7],
                                                      _m[8], _m[9], _m[10], _m[11])
    dR = np.empty((3, 3, 3))
    _v = np.empty((16, 3))
    w, om, wxd, arm, du, v, Ft, Mt, sep, sxf, t1, t2, t3, dwk, ddom, t4 = (
        _v[0], _v[1], _v[2], _v[3], _v[4], _v[5], _v[6], _v[7], _v[8], _v[9], _v[10], _v[11], _v[12], _v[13],
        _v[14], _v[15])
    _mm(R0, Rl, R)
    for k in range(3):
        _mm(R0, dRl[k], dR[k])
    _mv(R, d, arm)
    _mv(Q, qf_dot[3:6], w)
    _mv(R, w, om)
    _cross(w, d, wxd)
    _mv(R, wxd, t1)                                  # R (w x d)
    for a in range(3):
        du[a] = qt[a] - qf[a] - (arm[a] - d[a])
        t2[a] = qt_dot[a] - qf_dot[a] - t1[a]        # du_dot
        sep[a] = d[a] + qt[a] - qf[a]
    _cross(om, du, t3)
    for a in range(3):
        v[a] = t2[a] - t3[a]
    _mm(R, Kb, RK)
    _mm(R, Cb, RC)
    for a in range(3):
        for b in range(3):
            Ka[a, b] = RK[a, 0] * R[b, 0] + RK[a, 1] * R[b, 1] + RK[a, 2] * R[b, 2]
            Ca[a, b] = RC[a, 0] * R[b, 0] + RC[a, 1] * R[b, 1] + RC[a, 2] * R[b, 2]
    for a in range(3):
        f = 0.0
        m = 0.0
        for b in range(3):
            f -= Ka[a, b] * du[b] + Ca[a, b] * v[b]
            m -= Kt[a, b] * (qt[3 + b] - qf[3 + b]) + Ct[a, b] * (qt_dot[3 + b] - qf_dot[3 + b])
        Ft[a] = f
        Mt[a] = m
    _cross(sep, Ft, sxf)
    for a in range(3):
        loads[a] = Ft[a]
        loads[3 + a] = Mt[a]
        loads[6 + a] = -Ft[a]
        loads[9 + a] = -Mt[a] - sxf[a]

    # derivatives of du and v (3, 12) by (u_t, th_t, u_f, th_f) and of v by their rates
    J = np.zeros((4, 3, 12))
    ddu, dv, dvd, dF = J[0], J[1], J[2], J[3]
    for a in range(3):
        ddu[a, a] = 1.0
        ddu[a, 6 + a] = -1.0
        dvd[a, a] = 1.0
        dvd[a, 6 + a] = -1.0
    for k in range(3):
        _mv(dR[k], d, t1)
        for a in range(3):
            ddu[a, 9 + k] = -t1[a]
    skew_into(om, T)
    for a in range(3):                               # dv = -(om~ ddu)
        for j in range(12):
            dv[a, j] = -(T[a, 0] * ddu[0, j] + T[a, 1] * ddu[1, j] + T[a, 2] * ddu[2, j])
    for k in range(3):
        _mv(dQ[k], qf_dot[3:6], dwk)
        _cross(dwk, d, t1)
        _mv(R, t1, t2)                               # R (dw_k x d)
        _mv(dR[k], wxd, t1)                          # dR_k (w x d)
        _mv(dR[k], w, t3)
        _mv(R, dwk, t4)
        for a in range(3):
            ddom[a] = t3[a] + t4[a]                  # d om / d th_f_k
        _cross(ddom, du, t3)
        for a in range(3):
            dv[a, 9 + k] += -(t1[a] + t2[a]) - t3[a]
    skew_into(d, sd)
    skew_into(du, sdu)
    for a in range(3):                               # T = R d~ + du~ R (then times Q)
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += R[a, c] * sd[c, b] + sdu[a, c] * R[c, b]
            T[a, b] = s
    for a in range(3):
        for b in range(3):
            dvd[a, 9 + b] = T[a, 0] * Q[0, b] + T[a, 1] * Q[1, b] + T[a, 2] * Q[2, b]
    for a in range(3):
        for j in range(12):
            s = 0.0
            sd_ = 0.0
            for b in range(3):
                s -= Ka[a, b] * ddu[b, j] + Ca[a, b] * dv[b, j]
                sd_ -= Ca[a, b] * dvd[b, j]
            dF[a, j] = s
            dqd[a, j] = sd_                          # dFd, rows 0:3 of dqd
    for k in range(3):
        # dKa = dR_k Kb R^T + R Kb dR_k^T (and dCa): the axes turn with the flexbeam section
        _mm(dR[k], Kb, RK)
        _mm(dR[k], Cb, RC)
        for a in range(3):
            for b in range(3):
                dKa[a, b] = 0.0
                dCa[a, b] = 0.0
                for c in range(3):
                    dKa[a, b] += RK[a, c] * R[b, c]
                    dCa[a, b] += RC[a, c] * R[b, c]
        _mm(R, Kb, RK)
        _mm(R, Cb, RC)
        for a in range(3):
            for b in range(3):
                for c in range(3):
                    dKa[a, b] += RK[a, c] * dR[k, b, c]
                    dCa[a, b] += RC[a, c] * dR[k, b, c]
        for a in range(3):
            dF[a, 9 + k] -= (dKa[a, 0] * du[0] + dKa[a, 1] * du[1] + dKa[a, 2] * du[2]
                             + dCa[a, 0] * v[0] + dCa[a, 1] * v[1] + dCa[a, 2] * v[2])
    skew_into(sep, ss)
    skew_into(Ft, sF)
    for a in range(3):
        for j in range(12):
            dq[a, j] = dF[a, j]
            dq[3 + a, j] = 0.0
            dq[6 + a, j] = -dF[a, j]
            dqd[3 + a, j] = 0.0
            dqd[6 + a, j] = -dqd[a, j]
    for a in range(3):
        for b in range(3):
            dq[3 + a, 3 + b] = -Kt[a, b]
            dq[3 + a, 9 + b] = Kt[a, b]
            dqd[3 + a, 3 + b] = -Ct[a, b]
            dqd[3 + a, 9 + b] = Ct[a, b]
    for a in range(3):
        for j in range(12):
            dq[9 + a, j] = -dq[3 + a, j] - (ss[a, 0] * dF[0, j] + ss[a, 1] * dF[1, j] + ss[a, 2] * dF[2, j])
            dqd[9 + a, j] = -dqd[3 + a, j] - (ss[a, 0] * dqd[0, j] + ss[a, 1] * dqd[1, j] + ss[a, 2] * dqd[2, j])
        for b in range(3):
            dq[9 + a, b] += sF[a, b]
            dq[9 + a, 6 + b] -= sF[a, b]


@njit(cache=True, error_model="numpy")
def assemble_snubbers(x, xdot, R0, S, r, vx, vxd, k, want):
    """All snubbers ((T26), (T27)) into the equilibrium rows of their points
    (which share the chart of row ``charts[s]``); ``S`` the ``SnubberPack``.
    Pattern order: ``snubber_pattern``."""
    cols_t, cols_f, eq_t, eq_f, arm, charts = S.t_cols, S.f_cols, S.t_rows, S.f_rows, S.arm, S.charts
    Kb, Kt, Cb, Ct = S.k_u, S.k_theta, S.c_u, S.c_theta
    if cols_t.shape[0] == 0:
        return k
    loads = np.empty(12)
    dq = np.empty((12, 12))
    dqd = np.empty((12, 12))
    qt = np.empty(6)
    qf = np.empty(6)
    vt = np.empty(6)
    vf = np.empty(6)
    for s in range(cols_t.shape[0]):
        for a in range(6):
            qt[a] = x[cols_t[s, a]]
            qf[a] = x[cols_f[s, a]]
            vt[a] = xdot[cols_t[s, a]]
            vf[a] = xdot[cols_f[s, a]]
        snubber_equations(qt, qf, vt, vf, arm[s], R0[charts[s]], Kb[s], Kt[s], Cb[s], Ct[s], loads, dq, dqd)
        for a in range(6):
            r[eq_t[s, a]] += loads[a]
            r[eq_f[s, a]] += loads[6 + a]
        if want:
            for a in range(12):
                for q in range(12):
                    vx[k] = dq[a, q]
                    vxd[k] = dqd[a, q]
                    k += 1
    return k
