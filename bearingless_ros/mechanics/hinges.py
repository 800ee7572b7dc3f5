"""Hinges: a point turns freely about one axis relative to another point (or
the hub), optionally against a torsional spring and damper (the law in
``Hinge``).

Each hinge adds a translation ``joints.Joint`` (role ``hinge``) and two
rotation rows with their multipliers (``indices.SystemIndices.hinge_rows``).
``pack_hinges`` turns them into the ``HingePack`` the compiled assembly
reads; ``assemble_hinges`` adds the rotation rows and moments,
``hinge_pattern`` declares where its Jacobian entries go, ``hinge_states``
reports angle, rate and moment.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from .beam import PointRef
from .joints import Joint
from .rotations import q_matrix_and_derivatives, rotation_matrix_and_derivatives

__all__ = ["Hinge", "HingePack", "pack_hinges", "hinge_pattern", "hinge_frame", "hinge_equations",
           "assemble_hinges", "hinge_states"]


@dataclass(frozen=True)
class Hinge:
    """A hinge: ``slave`` turns freely relative to ``master`` (``None`` = the
    hub) about one axis, optionally against a torsional spring and damper.

    Translations are tied as by a rigid ``Joint`` (its three rows, offset
    ``d = X_slave - X_master`` carried by the master section); the rotations
    by two rows that keep the slave's copy of the hinge axis normal to the
    master's two other axes (an exact revolute joint)::

        a_s = S a0,  c_i = M b_i   (S, M total rotations of slave, master;
                                    M = I for the hub)
        C_i = c_i . a_s = 0,  i = 1, 2

    with ``(b1, b2, a0)`` a right-handed orthonormal triad of the undeformed
    hinge (``axis`` = a0, frame a).  The multipliers ``lambda_i`` are moments:
    the slave receives ``m = sum_i lambda_i a_s x c_i`` (normal to the axis:
    the hinge transmits no moment about it), the master ``-m`` (virtual work
    of the constraint).  Hinge angle and its rate::

        phi     = atan2(c2 . S b1, c1 . S b1)
        phi_dot = a_m . (omega_s - omega_m),  a_m = M a0, omega = R Q(p) p_dot

    (exact on the hinge: there ``S = M R(phi about a0)``).  The spring and
    damper add ``-(k phi + c phi_dot) a_m`` to the slave's moment and the
    opposite to the master's.

    stiffness : k (N m/rad);  damping : c (N m s/rad);  axis : unit vector a0
    in frame a (undeformed; it turns with the master);  offset : d (m)
    """

    name: str
    slave: PointRef
    master: PointRef | None = None
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    stiffness: float = 0.0
    damping: float = 0.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def translation_joint(self) -> Joint:
        """The rigid joint of its translations (role ``hinge``)."""
        return Joint(self.name, self.slave, self.master, offset=np.asarray(self.offset, dtype=float),
                     rotation=False, role="hinge")


def hinge_frame(axis) -> np.ndarray:
    """Rows ``(b1, b2, a0)``: a right-handed orthonormal triad with ``a0`` the
    unit hinge axis (``b1`` the hub axis least aligned with it, made normal)."""
    a = np.asarray(axis, dtype=float)
    n = np.linalg.norm(a)
    if not (np.isfinite(n) and n > 0):
        raise ValueError("the hinge axis must be a non-zero finite vector")
    a = a / n
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    b1 = e - (e @ a) * a
    b1 /= np.linalg.norm(b1)
    return np.array([b1, np.cross(a, b1), a])


class HingePack(NamedTuple):
    """Every hinge's arrays for the compiled assembly (n_h hinges).

    slave_cols, master_cols : (n_h, 3) columns of the points' theta; master -1: the hub
    multipliers, rows : (n_h, 2) the two rotation multipliers (N m) and rows
    slave_rows, master_rows : (n_h, 3) the points' moment rows (master -1 at the hub)
    frames : (n_h, 3, 3) rows (b1, b2, a0): the undeformed hinge triad (``hinge_frame``)
    stiffness : (n_h,) k (N m/rad);  damping : (n_h,) c (N m s/rad)
    charts : (n_h,) chart row the two points share
    """

    slave_cols: np.ndarray
    master_cols: np.ndarray
    multipliers: np.ndarray
    rows: np.ndarray
    slave_rows: np.ndarray
    master_rows: np.ndarray
    frames: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    charts: np.ndarray


def pack_hinges(hinges: list[Hinge], indices, charts) -> HingePack:
    """The ``HingePack`` of ``hinges`` in the layout ``indices`` and charts
    ``charts``; ``ValueError`` for a negative or non-finite law."""
    nh = len(hinges)
    p = HingePack(slave_cols=np.zeros((nh, 3), dtype=np.int64), master_cols=np.full((nh, 3), -1, dtype=np.int64),
                  multipliers=np.zeros((nh, 2), dtype=np.int64), rows=np.zeros((nh, 2), dtype=np.int64),
                  slave_rows=np.zeros((nh, 3), dtype=np.int64), master_rows=np.full((nh, 3), -1, dtype=np.int64),
                  frames=np.zeros((nh, 3, 3)), stiffness=np.zeros(nh), damping=np.zeros(nh),
                  charts=np.array([charts.point(h.slave) for h in hinges], dtype=np.int64))
    for i, h in enumerate(hinges):
        p.slave_cols[i] = indices.point_columns(h.slave)[3:6]
        p.slave_rows[i] = indices.point_rows(h.slave)[3:6]
        if h.master is not None:
            p.master_cols[i] = indices.point_columns(h.master)[3:6]
            p.master_rows[i] = indices.point_rows(h.master)[3:6]
        p.multipliers[i] = indices.hinge_cols[i]
        p.rows[i] = indices.hinge_rows[i]
        p.frames[i] = hinge_frame(h.axis)
        if not (np.isfinite(h.stiffness) and np.isfinite(h.damping)) or h.stiffness < 0 or h.damping < 0:
            raise ValueError(f"hinge '{h.name}': stiffness and damping must be finite and >= 0")
        p.stiffness[i] = h.stiffness
        p.damping[i] = h.damping
    return p


def hinge_pattern(H: HingePack) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the hinges' Jacobian entries in the order
    ``assemble_hinges`` writes them: per hinge its two rotation rows x the
    rotations, then the moment rows x (multipliers, rotations)."""
    out = []
    for i in range(H.slave_cols.shape[0]):
        grounded = H.master_cols[i, 0] < 0
        th = H.slave_cols[i] if grounded else np.concatenate([H.slave_cols[i], H.master_cols[i]])
        out.append((np.repeat(H.rows[i], len(th)), np.tile(th, 2)))
        eq = H.slave_rows[i] if grounded else np.concatenate([H.slave_rows[i], H.master_rows[i]])
        kin = np.concatenate([H.multipliers[i], th])
        out.append((np.repeat(eq, len(kin)), np.tile(kin, len(eq))))
    return out


def hinge_states(hinges: list[Hinge], H: HingePack, x, xdot, R0) -> dict[str, tuple[float, float, float]]:
    """Per hinge: ``(angle rad, rate rad/s, spring-damper moment N m)`` at
    state ``x``, rates ``xdot`` and chart matrices ``R0``: the rotation of
    the slave relative to the master about the hinge axis, its rate, and
    ``k angle + c rate`` (the moment about the axis that the spring-damper
    exerts on the master, minus on the slave)."""
    out = {}
    con, dcon, m, dm, dmd = np.empty(2), np.empty((2, 6)), np.empty(3), np.empty((3, 8)), np.empty((3, 8))
    for i, h in enumerate(hinges):
        grounded = H.master_cols[i, 0] < 0
        pm = np.zeros(3) if grounded else x[H.master_cols[i]]
        pmd = np.zeros(3) if grounded else xdot[H.master_cols[i]]
        phi, rate, T = hinge_equations(x[H.slave_cols[i]], pm, xdot[H.slave_cols[i]], pmd, np.zeros(2),
                                       R0[H.charts[i]], np.eye(3), H.frames[i], H.stiffness[i], H.damping[i],
                                       grounded, con, dcon, m, dm, dmd)
        out[h.name] = (float(phi), float(rate), float(T))
    return out


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy")
def hinge_equations(ps, pm, ps_dot, pm_dot, lam, R0, Rg, frame, k, c, grounded, con, dcon, m, dm, dmd):
    """Hinge rotation rows and moments (``Hinge``, docs/theory.md (T23) – (T25)) with their derivatives.

    ``ps, pm`` (3,) chart parameters of slave and master (``pm`` ignored when
    ``grounded``; then ``Rg`` is the master's rotation), their rates, the two
    multipliers ``lam``; ``R0`` the chart both share; ``frame`` rows
    (b1, b2, a0).  Outputs (overwritten): ``con`` (2,), ``dcon`` (2, 6) w.r.t.
    (ps, pm); ``m`` (3,) moment on the slave (the master gets ``-m``); ``dm``
    (3, 8) w.r.t. (lam, ps, pm), ``dmd`` (3, 8) w.r.t. their rates (lam
    columns zero).  Returns ``(phi, phi_dot, spring_moment)``.
    """
    b1 = frame[0]
    b2 = frame[1]
    a0 = frame[2]
    Rs, dRs = rotation_matrix_and_derivatives(ps)
    Qs, dQs = q_matrix_and_derivatives(ps)
    S = R0 @ Rs
    Rm, dRm = rotation_matrix_and_derivatives(pm)
    Qm, dQm = q_matrix_and_derivatives(pm)
    M = Rg.copy() if grounded else R0 @ Rm
    a_s = S @ a0
    s1 = S @ b1
    c1 = M @ b1
    c2 = M @ b2
    a_m = M @ a0
    ws = S @ (Qs @ ps_dot)
    om = ws.copy()
    if not grounded:
        om -= M @ (Qm @ pm_dot)
    X = c1 @ s1
    Y = c2 @ s1
    phi = np.arctan2(Y, X)
    phi_dot = a_m @ om
    T = k * phi + c * phi_dot
    con[0] = c1 @ a_s
    con[1] = c2 @ a_s
    x1 = np.cross(a_s, c1)
    x2 = np.cross(a_s, c2)
    for i in range(3):
        m[i] = lam[0] * x1[i] + lam[1] * x2[i] - T * a_m[i]
    dcon[:] = 0.0
    dm[:] = 0.0
    dmd[:] = 0.0
    for i in range(3):
        dm[i, 0] = x1[i]
        dm[i, 1] = x2[i]
    den = X * X + Y * Y
    # slave parameters
    for q in range(3):
        dS = R0 @ dRs[q]
        da = dS @ a0
        ds1 = dS @ b1
        dcon[0, q] = c1 @ da
        dcon[1, q] = c2 @ da
        dphi = (X * (c2 @ ds1) - Y * (c1 @ ds1)) / den
        dom = dS @ (Qs @ ps_dot) + S @ (dQs[q] @ ps_dot)
        dT = k * dphi + c * (a_m @ dom)
        t1 = np.cross(da, c1)
        t2 = np.cross(da, c2)
        for i in range(3):
            dm[i, 2 + q] = lam[0] * t1[i] + lam[1] * t2[i] - dT * a_m[i]
    # slave rates
    G = S @ Qs
    for q in range(3):
        g = 0.0
        for i in range(3):
            g += a_m[i] * G[i, q]
        for i in range(3):
            dmd[i, 2 + q] = -c * g * a_m[i]
    if not grounded:
        for q in range(3):
            dM = R0 @ dRm[q]
            dc1 = dM @ b1
            dc2 = dM @ b2
            dam = dM @ a0
            dcon[0, 3 + q] = dc1 @ a_s
            dcon[1, 3 + q] = dc2 @ a_s
            dphi = (X * (dc2 @ s1) - Y * (dc1 @ s1)) / den
            dom = -(dM @ (Qm @ pm_dot) + M @ (dQm[q] @ pm_dot))
            dT = k * dphi + c * (dam @ om + a_m @ dom)
            t1 = np.cross(a_s, dc1)
            t2 = np.cross(a_s, dc2)
            for i in range(3):
                dm[i, 5 + q] = lam[0] * t1[i] + lam[1] * t2[i] - dT * a_m[i] - T * dam[i]
        G = M @ Qm
        for q in range(3):
            g = 0.0
            for i in range(3):
                g += a_m[i] * G[i, q]
            for i in range(3):
                dmd[i, 5 + q] = c * g * a_m[i]
    return phi, phi_dot, T


@njit(cache=True, error_model="numpy")
def assemble_hinges(x, xdot, R0, H, r, vx, vxd, k, want):
    """Rotation rows and moments of all hinges (``Hinge``; their
    translations are joints).  Pattern order: rows (2) x (th_s[, th_m]),
    then moment rows (slave[, master]) x (lam (2), th_s[, th_m])
    (``hinge_pattern``); ``H`` the ``HingePack``."""
    s_cols, m_cols, lam_cols, con_rows, eq_s, eq_m = (H.slave_cols, H.master_cols, H.multipliers, H.rows,
                                                       H.slave_rows, H.master_rows)
    frames, K, C, charts = H.frames, H.stiffness, H.damping, H.charts
    nh = s_cols.shape[0]
    if nh == 0:
        return k                            # nothing configured: no work, no allocations
    con = np.empty(2)
    dcon = np.empty((2, 6))
    m = np.empty(3)
    dm = np.empty((3, 8))
    dmd = np.empty((3, 8))
    ps = np.empty(3)
    pm = np.zeros(3)
    psd = np.empty(3)
    pmd = np.zeros(3)
    lam = np.empty(2)
    eye = np.eye(3)
    for h in range(nh):
        grounded = m_cols[h, 0] < 0
        for a in range(3):
            ps[a] = x[s_cols[h, a]]
            psd[a] = xdot[s_cols[h, a]]
            if not grounded:
                pm[a] = x[m_cols[h, a]]
                pmd[a] = xdot[m_cols[h, a]]
        lam[0] = x[lam_cols[h, 0]]
        lam[1] = x[lam_cols[h, 1]]
        hinge_equations(ps, pm, psd, pmd, lam, R0[charts[h]], eye, frames[h], K[h], C[h], grounded,
                        con, dcon, m, dm, dmd)
        r[con_rows[h, 0]] += con[0]
        r[con_rows[h, 1]] += con[1]
        for a in range(3):
            r[eq_s[h, a]] += m[a]
            if not grounded:
                r[eq_m[h, a]] -= m[a]
        if want:
            nth = 3 if grounded else 6
            for i in range(2):
                for q in range(nth):
                    vx[k] = dcon[i, q]
                    vxd[k] = 0.0
                    k += 1
            nside = 1 if grounded else 2
            for side in range(nside):
                sg = 1.0 if side == 0 else -1.0
                for a in range(3):
                    for q in range(2 + nth):
                        vx[k] = sg * dm[a, q]
                        vxd[k] = sg * dmd[a, q]
                        k += 1
    return k
