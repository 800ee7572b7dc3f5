"""Axial spring-dampers (lag dampers) between two beam points or a beam
point and the hub (the law in ``Damper``).

``pack_dampers`` turns them into the ``DamperPack`` the compiled assembly
reads; ``assemble_dampers`` adds their loads, ``damper_pattern`` declares
where its Jacobian entries go, ``damper_states`` reports stroke, rate and
force.  The pitch links use the same axial law (``pitch_links.py``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from .beam import PointRef

__all__ = ["Damper", "DamperPack", "pack_dampers", "damper_pattern", "damper_equations", "assemble_dampers",
           "damper_points", "damper_states"]


@dataclass(frozen=True)
class Damper:
    """Axial spring-damper (lag damper) between beam point ``a`` and beam
    point ``b`` or, when ``b`` is ``None``, the fixed hub point ``hub_point``
    (m, frame a).

    It acts along the line joining the two deformed attachment points
    ``x = X + u`` (frame a)::

        d = x_b - x_a,  l = |d|,  n = d / l
        stroke  s     = l - L0                  (L0: undeformed distance), m
        rate    s_dot = n . (u_b_dot - u_a_dot), m/s
        tension T     = K s + c s_dot,          N (positive pulls the points together)
        load on a: +T n,   load on b: -T n      (frame a)

    ``s_dot`` is the objective elongation rate: the hub-frame rotation adds
    ``omega x d`` to the relative velocity, which is normal to ``n``.  The
    loads lie on the line of the points, so they are in exact moment balance
    and the damper dissipates exactly ``c s_dot^2``.

    ``stiffness`` K (N/m) and ``damping`` c (N s/m); ``Damper.elastomeric``
    builds them from an elastomer's storage stiffness K', loss factor eta and
    reference frequency: K = K', c = eta K' / omega_ref (the loss stiffness
    K'' = eta K' matched at omega_ref).
    """

    name: str
    a: PointRef
    b: PointRef | None = None
    stiffness: float = 0.0
    damping: float = 0.0
    hub_point: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @staticmethod
    def elastomeric(name: str, a: PointRef, b: PointRef | None, storage_stiffness: float, loss_factor: float,
                    reference_frequency_hz: float, hub_point=(0.0, 0.0, 0.0)) -> "Damper":
        """An elastomeric damper: ``K = K'`` (N/m), ``c = eta K' / (2 pi f_ref)`` (N s/m)."""
        if reference_frequency_hz <= 0:
            raise ValueError("the reference frequency must be positive")
        c = loss_factor * storage_stiffness / (2.0 * np.pi * reference_frequency_hz)
        return Damper(name, a, b, float(storage_stiffness), float(c), np.asarray(hub_point, dtype=float))


class DamperPack(NamedTuple):
    """Every axial damper's arrays for the compiled assembly (n_d dampers).

    a_cols, b_cols : (n_d, 3) columns of the points' u; b -1: the hub point
    a_rows, b_rows : (n_d, 3) their force rows (b -1 at the hub)
    a_position, b_position : (n_d, 3) undeformed positions X (m, frame a;
        b the hub point when it has no beam point)
    free_length : (n_d,) L0 (m);  stiffness : (n_d,) K (N/m);  damping : (n_d,) c (N s/m)
    """

    a_cols: np.ndarray
    b_cols: np.ndarray
    a_rows: np.ndarray
    b_rows: np.ndarray
    a_position: np.ndarray
    b_position: np.ndarray
    free_length: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray


def pack_dampers(dampers: list[Damper], indices, undeformed_position, length_scale: float) -> DamperPack:
    """The ``DamperPack`` of ``dampers`` in the layout ``indices``;
    ``undeformed_position(ref)`` gives a point's (3,) position (m, frame a).
    ``ValueError`` for coincident points (below ``1e-9 length_scale``) or a
    negative or non-finite law."""
    nd = len(dampers)
    p = DamperPack(a_cols=np.zeros((nd, 3), dtype=np.int64), b_cols=np.full((nd, 3), -1, dtype=np.int64),
                   a_rows=np.zeros((nd, 3), dtype=np.int64), b_rows=np.full((nd, 3), -1, dtype=np.int64),
                   a_position=np.zeros((nd, 3)), b_position=np.zeros((nd, 3)), free_length=np.zeros(nd),
                   stiffness=np.zeros(nd), damping=np.zeros(nd))
    for i, dp in enumerate(dampers):
        p.a_cols[i] = indices.point_columns(dp.a)[0:3]
        p.a_rows[i] = indices.point_rows(dp.a)[0:3]
        p.a_position[i] = undeformed_position(dp.a)
        if dp.b is None:
            p.b_position[i] = np.asarray(dp.hub_point, dtype=float)
        else:
            p.b_cols[i] = indices.point_columns(dp.b)[0:3]
            p.b_rows[i] = indices.point_rows(dp.b)[0:3]
            p.b_position[i] = undeformed_position(dp.b)
        p.free_length[i] = np.linalg.norm(p.b_position[i] - p.a_position[i])
        if p.free_length[i] < 1e-9 * length_scale:
            raise ValueError(f"damper '{dp.name}': its two attachment points coincide "
                             "(an axial damper needs a line of action)")
        if not (np.isfinite(dp.stiffness) and np.isfinite(dp.damping)) or dp.stiffness < 0 or dp.damping < 0:
            raise ValueError(f"damper '{dp.name}': stiffness and damping must be finite and >= 0")
        p.stiffness[i] = dp.stiffness
        p.damping[i] = dp.damping
    return p


def damper_pattern(D: DamperPack) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the dampers' Jacobian entries in the order
    ``assemble_dampers`` writes them: force rows of both points x the
    displacements of both points (one point at the hub)."""
    out = []
    for i in range(D.a_cols.shape[0]):
        pts = [(D.a_cols[i], D.a_rows[i])]
        if D.b_cols[i, 0] >= 0:
            pts.append((D.b_cols[i], D.b_rows[i]))
        kin = np.concatenate([c for c, _ in pts])
        eq = np.concatenate([e for _, e in pts])
        out.append((np.repeat(eq, len(kin)), np.tile(kin, len(eq))))
    return out


def damper_points(D: DamperPack, i: int, x) -> tuple[np.ndarray, np.ndarray]:
    """Deformed positions ``x = X + u`` (m, frame a) of damper ``i``'s two
    points (the second one the fixed hub point when it has no beam point)."""
    xa = D.a_position[i] + x[D.a_cols[i]]
    xb = D.b_position[i].copy() if D.b_cols[i, 0] < 0 else D.b_position[i] + x[D.b_cols[i]]
    return xa, xb


def damper_states(dampers: list[Damper], D: DamperPack, x, xdot) -> dict[str, tuple[float, float, float]]:
    """Per axial damper: ``(stroke m, rate m/s, force N)`` at state ``x``
    and rates ``xdot``.  Stroke is the elongation from the undeformed
    length, rate its time derivative, force the tension ``K stroke + c
    rate`` (positive pulls the points together)."""
    out = {}
    loads, G, Gd = np.empty(6), np.empty((3, 3)), np.empty((3, 3))
    for i, dp in enumerate(dampers):
        xa, xb = damper_points(D, i, x)
        va = xdot[D.a_cols[i]]
        vb = np.zeros(3) if D.b_cols[i, 0] < 0 else xdot[D.b_cols[i]]
        s, v, t = damper_equations(xa, xb, va, vb, D.free_length[i], D.stiffness[i], D.damping[i], loads, G, Gd)
        out[dp.name] = (float(s), float(v), float(t))
    return out


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy")
def damper_equations(xa, xb, va, vb, free_length, K, c, loads, G, Gd):
    """Axial damper (``Damper``, docs/theory.md (T28)): tension and its derivatives.

    ``xa, xb`` deformed positions (3,), ``va, vb`` their rates (frame a).
    Outputs (overwritten): ``loads`` (6,) = force on a then on b;
    ``G = d(T n)/d d`` and ``Gd = d(T n)/d d_dot`` (3, 3), ``d = xb - xa``
    (so d loads_a / d u_b = G, d loads_a / d u_a = -G, and opposite for b).
    Returns ``(stroke, rate, tension)``.
    """
    l2 = 0.0
    for i in range(3):
        l2 += (xb[i] - xa[i]) ** 2
    ln = np.sqrt(l2)
    n = np.empty(3)
    dd = np.empty(3)
    for i in range(3):
        n[i] = (xb[i] - xa[i]) / ln
        dd[i] = vb[i] - va[i]
    rate = n[0] * dd[0] + n[1] * dd[1] + n[2] * dd[2]
    stroke = ln - free_length
    T = K * stroke + c * rate
    dT = np.empty(3)
    for i in range(3):
        dT[i] = K * n[i] + c * (dd[i] - n[i] * rate) / ln
    for i in range(3):
        loads[i] = T * n[i]
        loads[3 + i] = -T * n[i]
        for j in range(3):
            p = (1.0 if i == j else 0.0) - n[i] * n[j]
            G[i, j] = n[i] * dT[j] + T * p / ln
            Gd[i, j] = c * n[i] * n[j]
    return stroke, rate, T


@njit(cache=True, error_model="numpy")
def assemble_dampers(x, xdot, D, r, vx, vxd, k, want):
    """All axial dampers (``connections.Damper``) into the force rows of
    their points; a point ``b`` with columns ``-1`` is the fixed hub point
    ``Xb``; ``D`` the ``DamperPack``.  Pattern order (``damper_pattern``):
    rows (eq_a, eq_b) x columns (u_a, u_b)."""
    cols_a, cols_b, eq_a, eq_b, Xa, Xb = D.a_cols, D.b_cols, D.a_rows, D.b_rows, D.a_position, D.b_position
    L0, K, C = D.free_length, D.stiffness, D.damping
    if cols_a.shape[0] == 0:
        return k                            # nothing configured: no work, no allocations
    loads = np.empty(6)
    G = np.empty((3, 3))
    Gd = np.empty((3, 3))
    xa = np.empty(3)
    xb = np.empty(3)
    va = np.empty(3)
    vb = np.empty(3)
    for d in range(cols_a.shape[0]):
        hub = cols_b[d, 0] < 0
        for a in range(3):
            xa[a] = Xa[d, a] + x[cols_a[d, a]]
            va[a] = xdot[cols_a[d, a]]
            if hub:
                xb[a] = Xb[d, a]
                vb[a] = 0.0
            else:
                xb[a] = Xb[d, a] + x[cols_b[d, a]]
                vb[a] = xdot[cols_b[d, a]]
        damper_equations(xa, xb, va, vb, L0[d], K[d], C[d], loads, G, Gd)
        for a in range(3):
            r[eq_a[d, a]] += loads[a]
            if not hub:
                r[eq_b[d, a]] += loads[3 + a]
        if want:
            nb = 1 if hub else 2
            for side in range(nb):          # rows: a (+T n), then b (-T n)
                sr = 1.0 if side == 0 else -1.0
                for a in range(3):
                    for pt in range(nb):    # columns: u_a (-d), then u_b (+d)
                        sc = -1.0 if pt == 0 else 1.0
                        for q in range(3):
                            vx[k] = sr * sc * G[a, q]
                            vxd[k] = sr * sc * Gd[a, q]
                            k += 1
    return k
