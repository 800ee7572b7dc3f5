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
    """
    d = offset
    thf = qf[3:6]
    thf_dot = qf_dot[3:6]
    Rl, dRl = rotation_matrix_and_derivatives(thf)
    Q, dQ = q_matrix_and_derivatives(thf)
    R = R0 @ Rl
    dR = np.empty((3, 3, 3))
    for k in range(3):
        dR[k] = R0 @ dRl[k]
    arm = R @ d
    w = Q @ thf_dot
    om = R @ w
    du = qt[0:3] - qf[0:3] - (arm - d)
    dud = qt_dot[0:3] - qf_dot[0:3] - R @ np.cross(w, d)
    v = dud - np.cross(om, du)
    Ka = R @ Kb @ R.T
    Ca = R @ Cb @ R.T
    dth = qt[3:6] - qf[3:6]
    dthd = qt_dot[3:6] - qf_dot[3:6]
    Ft = -(Ka @ du) - Ca @ v
    Mt = -(Kt @ dth) - Ct @ dthd
    sep = d + qt[0:3] - qf[0:3]
    sxf = np.cross(sep, Ft)
    for a in range(3):
        loads[a] = Ft[a]
        loads[3 + a] = Mt[a]
        loads[6 + a] = -Ft[a]
        loads[9 + a] = -Mt[a] - sxf[a]
    eye = np.eye(3)
    ddu = np.zeros((3, 12))
    ddu[:, 0:3] = eye
    ddu[:, 6:9] = -eye
    for k in range(3):
        ddu[:, 9 + k] = -(dR[k] @ d)
    som = np.empty((3, 3))
    skew_into(om, som)
    dv = -(som @ ddu)
    dvd = np.zeros((3, 12))
    dvd[:, 0:3] = eye
    dvd[:, 6:9] = -eye
    for k in range(3):
        dwk = dQ[k] @ thf_dot
        d_dud = -(dR[k] @ np.cross(w, d) + R @ np.cross(dwk, d))
        d_om = dR[k] @ w + R @ dwk
        dv[:, 9 + k] += d_dud - np.cross(d_om, du)
    sd = np.empty((3, 3))
    skew_into(d, sd)
    sdu = np.empty((3, 3))
    skew_into(du, sdu)
    dvd[:, 9:12] = R @ sd @ Q + sdu @ R @ Q
    dF = -(Ka @ ddu) - Ca @ dv
    dFd = -(Ca @ dvd)
    for k in range(3):
        dKa = dR[k] @ Kb @ R.T + R @ Kb @ dR[k].T
        dCa = dR[k] @ Cb @ R.T + R @ Cb @ dR[k].T
        dF[:, 9 + k] -= dKa @ du + dCa @ v
    dq[:] = 0.0
    dqd[:] = 0.0
    dq[0:3] = dF
    dqd[0:3] = dFd
    dq[3:6, 3:6] = -Kt
    dq[3:6, 9:12] = Kt
    dqd[3:6, 3:6] = -Ct
    dqd[3:6, 9:12] = Ct
    dq[6:9] = -dF
    dqd[6:9] = -dFd
    ss = np.empty((3, 3))
    skew_into(sep, ss)
    sF = np.empty((3, 3))
    skew_into(Ft, sF)
    dq[9:12] = -dq[3:6] - ss @ dF
    dq[9:12, 0:3] += sF
    dq[9:12, 6:9] -= sF
    dqd[9:12] = -dqd[3:6] - ss @ dFd


@njit(cache=True, error_model="numpy")
def assemble_snubbers(x, xdot, R0, S, r, vx, vxd, k, want):
    """All snubbers ((T26), (T27)) into the equilibrium rows of their points
    (which share the chart of row ``charts[s]``); ``S`` the ``SnubberPack``.
    Pattern order: ``snubber_pattern``."""
    cols_t, cols_f, eq_t, eq_f, arm, charts = S.t_cols, S.f_cols, S.t_rows, S.f_rows, S.arm, S.charts
    Kb, Kt, Cb, Ct = S.k_u, S.k_theta, S.c_u, S.c_theta
    loads = np.empty(12)
    dq = np.empty((12, 12))
    dqd = np.empty((12, 12))
    for s in range(cols_t.shape[0]):
        qt = np.empty(6)
        qf = np.empty(6)
        vt = np.empty(6)
        vf = np.empty(6)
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
