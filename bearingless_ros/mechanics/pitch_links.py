"""Pitch links from the pitch horns to the rotating swashplate (the law in
``PitchLink``), driven by the pitch controls (``controls.py``).

``pack_pitch_links`` turns them into the ``PitchLinkPack`` the compiled
assembly reads; ``assemble_pitch_links`` adds their loads on the horn
points, ``pitch_link_pattern`` declares where its Jacobian entries go,
``pitch_link_states`` reports stroke, tension and the commanded pitch.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from .beam import PointRef
from .controls import swashplate_height
from .dampers import damper_equations
from .linalg3 import cross, mm, mv
from .rotations import q_into, q_inverse_into, rotation_into

__all__ = ["PitchLink", "PitchLinkPack", "pack_pitch_links", "pitch_link_pattern", "pitch_link_equations",
           "assemble_pitch_links", "pitch_link_states", "PITCH_LINK_WORK"]


@dataclass(frozen=True)
class PitchLink:
    """Pitch link from the pitch horn to the rotating swashplate.

    The horn is a rigid arm ``horn_arm`` h (m, frame a, undeformed) from beam
    point ``horn`` (usually the torque tube's inboard end); it turns with
    that section, so the link's upper end is ``x_a = X + u + R h``.  The
    lower end is on the swashplate, at ``swashplate_point`` X_b (m, frame a,
    undeformed) moved vertically by the commanded pitch::

        theta(psi) = theta0 + theta1c cos psi + theta1s sin psi
        x_b = X_b + z e_z,  z = kappa sin theta(psi)
        kappa = n0 . (e_p x h) / (n0 . e_z),  n0 = (X_b - X_a) / |X_b - X_a|

    ``e_p`` the blade's pitch (feathering) axis ``pitch_axis`` and psi the
    blade azimuth (rotor azimuth + the azimuth of ``e_p`` in frame a).
    ``kappa`` is the horn's effective arm: turning the section rigidly by
    theta about ``e_p`` keeps a rigid link's length to first order, so a
    rigid link on a torsionally rigid blade gives the commanded pitch.  The
    link itself is an axial spring-damper (``Damper`` law, ``stiffness`` K
    N/m, ``damping`` c N s/m): tension ``T = K (l - L0) + c l_dot`` along the
    deformed link; the horn point receives ``F = T n`` and ``M = (R h) x F``
    (n from the upper to the lower end); the swashplate's reaction is not
    part of the model (prescribed motion).
    """

    name: str
    horn: PointRef
    horn_arm: np.ndarray
    swashplate_point: np.ndarray
    stiffness: float
    damping: float = 0.0
    pitch_axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))


class PitchLinkPack(NamedTuple):
    """Every pitch link's arrays for the compiled assembly (n_p links).

    cols, rows : (n_p, 6) columns of the horn point's (u, theta) and its
        equilibrium rows
    horn_position : (n_p, 3) the horn point's undeformed position X (m, frame a)
    horn_arm : (n_p, 3) the horn arm h (m);  swashplate_point : (n_p, 3) X_b (m)
    free_length : (n_p,) L0 (m);  stiffness : (n_p,) K (N/m);  damping : (n_p,) c (N s/m)
    kappa : (n_p,) the horn's effective arm (m);  azimuth : (n_p,) the
        blade's azimuth in frame a (rad, of its pitch axis)
    charts : (n_p,) chart row of the horn point
    """

    cols: np.ndarray
    rows: np.ndarray
    horn_position: np.ndarray
    horn_arm: np.ndarray
    swashplate_point: np.ndarray
    free_length: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    kappa: np.ndarray
    azimuth: np.ndarray
    charts: np.ndarray


def pack_pitch_links(links: list[PitchLink], indices, charts, undeformed_position,
                     length_scale: float) -> PitchLinkPack:
    """The ``PitchLinkPack`` of ``links`` in the layout ``indices`` and
    charts ``charts``; ``undeformed_position(ref)`` gives a point's (3,)
    position (m, frame a).  ``ValueError`` for a degenerate geometry or law."""
    npl = len(links)
    p = PitchLinkPack(cols=np.zeros((npl, 6), dtype=np.int64), rows=np.zeros((npl, 6), dtype=np.int64),
                      horn_position=np.zeros((npl, 3)), horn_arm=np.zeros((npl, 3)),
                      swashplate_point=np.zeros((npl, 3)), free_length=np.zeros(npl), stiffness=np.zeros(npl),
                      damping=np.zeros(npl), kappa=np.zeros(npl), azimuth=np.zeros(npl),
                      charts=np.array([charts.point(pl.horn) for pl in links], dtype=np.int64))
    for i, pl in enumerate(links):
        p.cols[i] = indices.point_columns(pl.horn)
        p.rows[i] = indices.point_rows(pl.horn)
        p.horn_position[i] = undeformed_position(pl.horn)
        p.horn_arm[i] = np.asarray(pl.horn_arm, dtype=float)
        p.swashplate_point[i] = np.asarray(pl.swashplate_point, dtype=float)
        d = p.swashplate_point[i] - (p.horn_position[i] + p.horn_arm[i])
        p.free_length[i] = np.linalg.norm(d)
        ep = np.asarray(pl.pitch_axis, dtype=float)
        if not (np.all(np.isfinite(ep)) and np.linalg.norm(ep) > 0):
            raise ValueError(f"pitch link '{pl.name}': the pitch axis must be a non-zero vector")
        ep = ep / np.linalg.norm(ep)
        if p.free_length[i] < 1e-9 * length_scale:
            raise ValueError(f"pitch link '{pl.name}': the horn end and the swashplate point coincide")
        n0 = d / p.free_length[i]
        if abs(n0[2]) < 0.1:
            raise ValueError(f"pitch link '{pl.name}': the link is within 6 deg of the hub plane; the "
                             "swashplate moves its lower end along hub z, so the link must be closer "
                             "to vertical")
        if not (np.isfinite(pl.stiffness) and np.isfinite(pl.damping)) or pl.stiffness <= 0 or pl.damping < 0:
            raise ValueError(f"pitch link '{pl.name}': stiffness must be finite and > 0, damping >= 0")
        p.kappa[i] = n0 @ np.cross(ep, p.horn_arm[i]) / n0[2]
        p.azimuth[i] = float(np.arctan2(ep[1], ep[0]))
        p.stiffness[i] = pl.stiffness
        p.damping[i] = pl.damping
    return p


def pitch_link_pattern(L: PitchLinkPack) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the pitch links' Jacobian entries in the order
    ``assemble_pitch_links`` writes them: the horn point's equilibrium rows
    x its (u, theta)."""
    return [(np.repeat(L.rows[i], 6), np.tile(L.cols[i], 6)) for i in range(L.cols.shape[0])]


def pitch_link_states(links: list[PitchLink], L: PitchLinkPack, x, xdot, R0, ctl, inputs) -> dict[str, dict]:
    """Per pitch link at state ``x`` (rates ``xdot``), chart matrices ``R0``,
    control state ``ctl`` (``controls.py``) and the pitch controls of
    ``inputs``: ``stroke`` (m, elongation from the undeformed length),
    ``rate`` (m/s), ``tension`` (N, positive pulls the horn towards the
    swashplate), ``force`` (3,) and ``moment`` (3,) on the horn point
    (frame a, N and N m), ``swashplate_height`` (m) and ``pitch_command``
    (rad, theta at the blade's azimuth)."""
    out = {}
    loads, dq, dqd = np.empty(6), np.empty((6, 6)), np.empty((6, 6))
    for i, pl in enumerate(links):
        z, zd = swashplate_height(L.kappa[i], L.azimuth[i], ctl)
        c = L.cols[i]
        st, rate, T = pitch_link_equations(x[c], xdot[c], L.horn_position[i], L.horn_arm[i], R0[L.charts[i]],
                                           L.swashplate_point[i], z, zd, L.free_length[i], L.stiffness[i],
                                           L.damping[i], loads, dq, dqd, np.empty(PITCH_LINK_WORK))
        psi = inputs.azimuth + L.azimuth[i]
        out[pl.name] = {"stroke": float(st), "rate": float(rate), "tension": float(T),
                        "force": loads[0:3].copy(), "moment": loads[3:6].copy(), "swashplate_height": float(z),
                        "pitch_command": float(inputs.collective + inputs.cyclic_cos * np.cos(psi)
                                               + inputs.cyclic_sin * np.sin(psi))}
    return out


# --------------------------------------------------------------------- kernels
PITCH_LINK_WORK = 240        # float64 scratch of ``pitch_link_equations``


@njit(cache=True, error_model="numpy")
def pitch_link_equations(q, q_dot, X, arm, R0, Xb, z, z_dot, L0, K, c, loads, dq, dqd, wk):
    """Pitch link (``PitchLink``, docs/theory.md (T31)) loads on the horn point and their derivatives.

    ``q = (u, p)`` (6,) of the horn's beam point and rates, ``X`` its
    undeformed position, ``arm`` the horn arm h, ``R0`` its chart, ``Xb`` the
    swashplate point, ``z, z_dot`` its prescribed height and rate.  The axial
    law is ``damper_equations`` (one place).  Outputs (overwritten):
    ``loads`` (6,) force and moment on the point (frame a), ``dq``/``dqd``
    (6, 6) w.r.t. ``q`` and ``q_dot``.  ``wk`` is scratch
    (``PITCH_LINK_WORK`` floats: no allocation here, it runs every residual).
    Returns ``(stroke, rate, tension)``.

    Kinematics: upper end ``x_a = X + u + R h`` (``R = R0 R(p)``), its
    velocity ``u_dot + R (w x h)`` with ``w = Q(p) p_dot``; force on the
    horn ``F = T n``, moment ``(R h) x F``.
    """
    want = wk.size > 0         # a runtime True: a literal would be its own numba type (another compile)
    return _pitch_link_equations(q, q_dot, X, arm, R0, Xb, z, z_dot, L0, K, c, loads, dq, dqd, wk, want)


@njit(cache=True, error_model="numpy")
def _pitch_link_equations(q, q_dot, X, arm, R0, Xb, z, z_dot, L0, K, c, loads, dq, dqd, wk, want):
    """``pitch_link_equations``; ``want`` False leaves ``dq, dqd`` unwritten
    (the residual alone: the same arithmetic for ``loads``)."""
    Rl = wk[0:9].reshape(3, 3)
    dRl = wk[9:36].reshape(3, 3, 3)
    Q = wk[36:45].reshape(3, 3)
    dQ = wk[45:72].reshape(3, 3, 3)
    Qi = wk[72:81].reshape(3, 3)
    dQi = wk[81:108].reshape(3, 3, 3)
    R = wk[108:117].reshape(3, 3)
    dR = wk[117:126].reshape(3, 3)
    G = wk[126:135].reshape(3, 3)
    Gd = wk[135:144].reshape(3, 3)
    r = wk[144:147]
    w = wk[147:150]
    wxh = wk[150:153]
    xa = wk[153:156]
    va = wk[156:159]
    xb = wk[159:162]
    vb = wk[162:165]
    lab = wk[165:171]
    t1 = wk[171:174]
    t2 = wk[174:177]
    t3 = wk[177:180]
    dxa = wk[180:189].reshape(3, 3)     # d x_a / d p   (d x_a / d u = I)
    dva = wk[189:198].reshape(3, 3)     # d v_a / d p   (d v_a / d u = 0)
    dvp = wk[198:207].reshape(3, 3)     # d v_a / d p_dot (d v_a / d u_dot = I)
    p = q[3:6]
    pd = q_dot[3:6]
    damped = c != 0.0                     # the rate enters the force (and its derivatives) only through c
    rotation_into(p, Rl, dRl, want)
    q_inverse_into(p, Qi, dQi, damped and want)
    q_into(p, Q, dQ, dQi, damped and want)
    mm(R0, Rl, R)
    mv(R, arm, r)
    mv(Q, pd, w)
    cross(w, arm, wxh)
    mv(R, wxh, t1)
    for i in range(3):
        xa[i] = X[i] + q[i] + r[i]
        va[i] = q_dot[i] + t1[i]
        xb[i] = Xb[i]
        vb[i] = 0.0
    xb[2] += z
    vb[2] = z_dot
    st, rate, T = damper_equations(xa, xb, va, vb, L0, K, c, lab, G, Gd)
    F0, F1, F2 = lab[0], lab[1], lab[2]
    loads[0] = F0
    loads[1] = F1
    loads[2] = F2
    loads[3] = r[1] * F2 - r[2] * F1
    loads[4] = r[2] * F0 - r[0] * F2
    loads[5] = r[0] * F1 - r[1] * F0
    if not want:
        return st, rate, T
    for k in range(3):
        mm(R0, dRl[k], dR)
        mv(dR, arm, t1)
        for i in range(3):
            dxa[i, k] = t1[i]
            dva[i, k] = 0.0
            dvp[i, k] = 0.0
        if not damped:
            continue                        # Gd = 0: the rate's derivatives drop out
        mv(dR, wxh, t2)
        mv(dQ[k], pd, t3)
        cross(t3, arm, xb)                  # (xb is free now)
        mv(R, xb, t3)
        for i in range(3):
            dva[i, k] = t2[i] + t3[i]
            vb[i] = Q[i, k]
        cross(vb, arm, t1)                  # R (Q e_k x h): d v_a / d p_dot_k
        mv(R, t1, t2)
        for i in range(3):
            dvp[i, k] = t2[i]
    # force F = lab[0:3] depends on d = x_b - x_a and its rate: dF = -G dx_a - Gd dv_a
    for i in range(3):
        for j in range(3):
            dq[i, j] = -G[i, j]                          # u
            dqd[i, j] = -Gd[i, j]                        # u_dot
            a = 0.0
            b = 0.0
            for m in range(3):
                a += G[i, m] * dxa[m, j] + Gd[i, m] * dva[m, j]
                b += Gd[i, m] * dvp[m, j]
            dq[i, 3 + j] = -a
            dqd[i, 3 + j] = -b
    # moment M = r x F: dM = r x dF - F x dr (dr = dx_a columns for p only)
    for j in range(6):
        a0, a1, a2 = dq[0, j], dq[1, j], dq[2, j]
        dq[3, j] = r[1] * a2 - r[2] * a1
        dq[4, j] = r[2] * a0 - r[0] * a2
        dq[5, j] = r[0] * a1 - r[1] * a0
        b0, b1, b2 = dqd[0, j], dqd[1, j], dqd[2, j]
        dqd[3, j] = r[1] * b2 - r[2] * b1
        dqd[4, j] = r[2] * b0 - r[0] * b2
        dqd[5, j] = r[0] * b1 - r[1] * b0
    for k in range(3):
        d0, d1, d2 = dxa[0, k], dxa[1, k], dxa[2, k]
        dq[3, 3 + k] -= F1 * d2 - F2 * d1
        dq[4, 3 + k] -= F2 * d0 - F0 * d2
        dq[5, 3 + k] -= F0 * d1 - F1 * d0
    return st, rate, T


@njit(cache=True, error_model="numpy")
def assemble_pitch_links(x, xdot, R0, L, ctl, r, vx, vxd, k, want):
    """All pitch links (``PitchLink``, ``L`` the ``PitchLinkPack``) into their
    horn points' equilibrium rows; the swashplate heights from the control
    state ``ctl`` (``controls.swashplate_height``).  Pattern
    (``pitch_link_pattern``): rows (6) x (u, theta)."""
    cols, eq, X, arm, Xb = L.cols, L.rows, L.horn_position, L.horn_arm, L.swashplate_point
    L0, K, C, kappa, az, charts = L.free_length, L.stiffness, L.damping, L.kappa, L.azimuth, L.charts
    npl = cols.shape[0]
    if npl == 0:
        return k
    q = np.empty(6)
    qd = np.empty(6)
    loads = np.empty(6)
    dq = np.empty((6, 6))
    dqd = np.empty((6, 6))
    wk = np.empty(PITCH_LINK_WORK)
    for i in range(npl):
        for a in range(6):
            q[a] = x[cols[i, a]]
            qd[a] = xdot[cols[i, a]]
        z, zd = swashplate_height(kappa[i], az[i], ctl)
        _pitch_link_equations(q, qd, X[i], arm[i], R0[charts[i]], Xb[i], z, zd, L0[i], K[i], C[i], loads, dq, dqd,
                              wk, want)
        for a in range(6):
            r[eq[i, a]] += loads[a]
        if want:
            for a in range(6):
                for b in range(6):
                    vx[k] = dq[a, b]
                    vxd[k] = dqd[a, b]
                    k += 1
    return k
