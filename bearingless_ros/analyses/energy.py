"""Mechanical energy of a state and the power the snubber dampers dissipate.

With one-point integration each element stores (docs/theory.md (T56), with
the section laws (T5), (T6))::

    strain energy  U_i = Delta L / 2 (F, M) . S (F, M)
    kinetic energy T_i = Delta L / 2 (P, H) . M^+ (P, H)

(``M^+`` the pseudo-inverse of the sectional mass matrix: the momenta lie in
its range), and a snubber stores ``1/2 (du . K_u du + dth . K_th dth)``
(T27).  In the non-rotating frame their sum is conserved by the exact
equations without damping; the snubber dampers dissipate
``du_dot . C_u du_dot + dth_dot . C_th dth_dot`` (T57).  An axial damper
(``dampers.Damper``) stores ``1/2 K s^2`` and dissipates ``c s_dot^2``;
structural damping (T32) dissipates per element
``Delta L eps_dot . D K eps_dot = Delta L (S (F_dot, M_dot)) . D (F_dot, M_dot)``.

A mode's kinetic energy by motion (``kinetic_energy_shares``, what names a
mode: flap, lag, torsion or axial) is the same ``T_i`` of its motion
relative to the rotating frame, split by section-frame component (T58).
"""
from __future__ import annotations

import numpy as np

from ..mechanics import element as el
from ..mechanics.system import StructuralSystem

__all__ = ["strain_energy", "kinetic_energy", "snubber_energy", "mechanical_energy", "snubber_dissipation",
           "damper_energy", "damper_dissipation", "structural_dissipation", "MODE_KINDS", "kinetic_energy_shares"]

#: what a mode is named after (``modal.Mode.kind``), in the order of ``kinetic_energy_shares``
MODE_KINDS = ("flap", "lag", "torsion", "axial")
# section-frame velocity component (V1, V2, V3, Omega1, Omega2, Omega3) -> its motion: along e1 (axial),
# e2 (lag), e3 (flap); about e1 (torsion), e2 (the flap slope), e3 (the lag slope)
_KIND_OF = (3, 1, 0, 2, 0, 1)


def strain_energy(system: StructuralSystem, x: np.ndarray) -> float:
    """Total elastic strain energy of the beams (J)."""
    xe = x[system.elem_cols]
    fm = xe[:, el.F:el.M + 3]
    strains = np.einsum("nij,nj->ni", system.compliance, fm)
    return float(np.sum(system.half_lengths * np.einsum("ni,ni->n", fm, strains)))


def kinetic_energy(system: StructuralSystem, x: np.ndarray) -> float:
    """Total kinetic energy of the beams relative to an inertial frame when
    the hub does not rotate (J)."""
    xe = x[system.elem_cols]
    ph = xe[:, el.P:el.H + 3]
    minv = np.linalg.pinv(system.mass, hermitian=True)
    vel = np.einsum("nij,nj->ni", minv, ph)
    return float(np.sum(system.half_lengths * np.einsum("ni,ni->n", ph, vel)))


def _snubber_relative(system: StructuralSystem, s, x: np.ndarray, xdot: np.ndarray, q_ref):
    """The snubber's relative motion and its current (turned) K and C."""
    from ..mechanics.connections import snubber_relative_motion
    ct, cf = system.point_columns(s.t), system.point_columns(s.f)
    d = system.undeformed_position(s.t) - system.undeformed_position(s.f)
    Kb, _, Cb, _ = s.matrices()
    R0 = system.chart_matrix(q_ref)[system.point_chart(s.f)]     # t and f share this chart
    return snubber_relative_motion(x[ct], x[cf], xdot[ct], xdot[cf], d, np.ascontiguousarray(R0), Kb, Cb)


def snubber_energy(system: StructuralSystem, x: np.ndarray, q_ref=(1.0, 0.0, 0.0, 0.0)) -> float:
    """Elastic energy stored in the snubber springs (J), (T27)."""
    total = 0.0
    for s in system.snubbers:
        du, dth, _, _, Ka, _ = _snubber_relative(system, s, x, np.zeros_like(x), q_ref)
        _, Kt, _, _ = s.matrices()
        total += 0.5 * (du @ Ka @ du + dth @ Kt @ dth)
    return float(total)


def mechanical_energy(system: StructuralSystem, x: np.ndarray, q_ref=(1.0, 0.0, 0.0, 0.0)) -> float:
    """Strain + kinetic + snubber and axial damper spring energy (J)."""
    return (strain_energy(system, x) + kinetic_energy(system, x) + snubber_energy(system, x, q_ref)
            + damper_energy(system, x))


def damper_energy(system: StructuralSystem, x: np.ndarray) -> float:
    """Elastic energy ``1/2 K s^2`` of the axial dampers' springs (J)."""
    st = system.damper_states(x)
    return float(sum(0.5 * d.stiffness * st[d.name][0] ** 2 for d in system.dampers))


def damper_dissipation(system: StructuralSystem, x: np.ndarray, xdot: np.ndarray) -> float:
    """Power ``c s_dot^2`` dissipated by the axial dampers (W)."""
    st = system.damper_states(x, xdot)
    return float(sum(d.damping * st[d.name][1] ** 2 for d in system.dampers))


def structural_dissipation(system: StructuralSystem, xdot: np.ndarray) -> float:
    """Power dissipated by the beams' structural damping (W)."""
    rates = xdot[system.elem_cols][:, el.F:el.M + 3]
    eps_dot = np.einsum("nij,nj->ni", system.compliance, rates)
    return float(np.sum(2.0 * system.half_lengths * np.einsum("ni,ni->n", eps_dot, system.damping * rates)))


def snubber_dissipation(system: StructuralSystem, x: np.ndarray, xdot: np.ndarray,
                        q_ref=(1.0, 0.0, 0.0, 0.0)) -> float:
    """Power dissipated by the snubber dampers (W), (T57)."""
    total = 0.0
    for s in system.snubbers:
        _, _, v, dthd, _, Ca = _snubber_relative(system, s, x, xdot, q_ref)
        _, _, _, Ct = s.matrices()
        total += v @ Ca @ v + dthd @ Ct @ dthd
    return float(total)


def kinetic_energy_shares(system: StructuralSystem, rate_jacobian: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Shares (4,) of a mode's kinetic energy by motion, in ``MODE_KINDS``
    order (flap, lag, torsion, axial; they add up to 1; all 0 for a mode
    that moves no mass).

    The mode ``x = x0 + phi e^{s t}`` moves relative to the rotating frame
    with the rates ``s phi``.  The element-centre equations (element.py)
    ``f_P = P - M11 V - M12 Omega``, ``f_H = H - M21 V - M22 Omega``, with
    ``V = A^T (omega~ (r + u) + u_dot)`` and ``Omega = A^T omega + C^{abT} Q
    theta_dot``, give the momenta of that relative motion per unit ``s``,
    ``p = -J_xdot[f_P, f_H; u, theta] (phi_u, phi_theta)`` (B components),
    and its velocities ``y = M^+ p`` (``M^+`` the pseudo-inverse of the
    sectional mass: the momenta lie in its range).  Component i of an
    element holds ``h Re(conj(y_i) p_i)`` of ``T = sum_e h y^H p`` (``h =
    Delta L / 2``, as ``kinetic_energy``; the cross terms of a coupled mass
    split evenly).  Flap = translation along e3 + rotation about e2 (the
    flap slope), lag = along e2 + about e3, torsion = about e1, axial = along
    e1: e2 the lag and e3 the flap direction of the section (section.py).
    ``rate_jacobian``: the element blocks of ``J_xdot`` (n_elements, 30, 18)
    at the steady state (``system.residual(..., want_jacobian=True)``);
    ``phi`` the mode's unknowns (n,), unscaled."""
    xe = phi[system.elem_cols]
    rows, cols = slice(el.ROW_FP, el.ROW_FH + 3), slice(el.U, el.THETA + 3)
    p = -np.einsum("nij,nj->ni", rate_jacobian[:, rows, cols], xe[:, cols])
    y = np.einsum("nij,nj->ni", np.linalg.pinv(system.mass, hermitian=True), p)
    per = (system.half_lengths[:, None] * (np.conj(y) * p).real).sum(axis=0)
    out = np.zeros(len(MODE_KINDS))
    for component, kind in enumerate(_KIND_OF):
        out[kind] += per[component]
    total = out.sum()
    return out / total if total > 0 else np.zeros(len(MODE_KINDS))
