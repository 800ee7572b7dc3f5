"""Inflow of the built-in aerodynamics, solved with the structure (docs/theory.md
(T41) – (T46)), and the air parameters the compiled kernels read.

The section loads themselves are in ``aerodynamics.py`` (the element kernel
calls them); here is how the air reaches the sections: the freestream, the
induced velocity and its own unknowns and equations.

Inflow (``inflow_equation``).  Uniform momentum inflow with Glauert's
forward-flight form, one extra unknown ``v_i`` (m/s, along -hub z through
the disc) with its own residual row, the momentum balance
``N_b T_blade = 2 rho pi R^2 v_i V'`` divided by ``2 rho pi R^2 V'``::

    r_inflow = v_i - T_blade / (K S),   K = 2 rho pi R^2 / N_b,
    S = sqrt(V_xy^2 + (V_z + v_i)^2 + eps^2)

(``C_T = 2 lambda_i sqrt(mu^2 + lambda^2)``; ``V_xy, V_z`` the hub velocity's
in-plane and axial parts, the rotor's thrust ``N_b`` times this blade's).
Written so, the row stays well conditioned at zero thrust (d r/d v_i = 1
at rest, about 2 in hover), where the product form ``K v_i S - T`` has a
double root; ``eps`` (a small velocity, default 0.01 m/s) keeps ``S > 0``
at rest and changes a hover inflow of a few m/s by ~1e-6 relatively.

Pitt-Peters dynamic inflow (``inflow="pitt_peters"``; Pitt & Peters 1981,
Peters & HaQuang 1988; Johnson, *Rotorcraft Aeromechanics* 2013, Sec. 11.3).
Three unknowns ``v = (v_0, v_s, v_c)`` (m/s, along -hub z through the disc):
the induced velocity at radius r and non-rotating (shaft-frame) azimuth psi is
``v_i = v_0 + v_s (r/R) sin psi + v_c (r/R) cos psi``, evaluated at each
aerodynamic element's undeformed centre X = Rz(psi_blade) c (shaft frame, so
``(r/R) sin psi = X_y / R``, ``(r/R) cos psi = X_x / R``; ``pitt_peters_induced``)
and handed to the element kernel as the element's own ``w_z`` offset.  With
the non-dimensional equations ``M lambda' + L^-1 lambda = C`` (time
``psi = Omega t``, ``lambda = v / (Omega R)``, ``C`` the thrust and first
thrust moments over ``rho A (Omega R)^2 (R)``) multiplied by ``(Omega R)^2``,
the rotor speed drops out::

    R M v_dot + L^-1 v = c,   c = (T, M_s / R, M_c / R) / (rho A),   A = pi R^2
    T = N_b sum_e F_z,e,   M_s = g N_b sum_e X_y,e F_z,e,   M_c = g N_b sum_e X_x,e F_z,e

(``M = diag(8/(3 pi), 16/(45 pi), 16/(45 pi))`` non-dimensional, so every
term is in m^2/s^2; ``M_s, M_c`` the rotor's thrust-weighted first moments,
N m: more thrust at psi = 90 deg makes ``M_s > 0`` and the air there goes
down faster, ``v_s > 0``; the thrust's moment about shaft x is ``M_s``, about
shaft y ``-M_c``).
Rotor loads from one blade system (each blade system carries its own three
states): the thrust is ``N_b`` times the blade's (as the momentum model); the
moments are left out (``g = 0``, ``inflow_moments: none``, the default: the
cyclic states then follow the thrust through the wake skew only, zero in
hover) or taken as the *single-blade estimate* ``N_b`` times this blade's
moment at its azimuth (``g = 1``, ``single_blade``).  That estimate has the
right mean over a revolution for the blade's 1/rev loading (N_b >= 3
identical blades: the hub moment is ``N_b / 2`` times the 1/rev harmonics of
the blade's moment), but a blade's steady thrust gives it a rotating moment
``N_b T_b r_T (cos, sin) psi`` that a rotor of identical blades does not have:
even in hover the blade then sees a steady inflow gradient ``(v_s sin psi +
v_c cos psi) r/R = k r/R`` along itself (``k`` about 1.8 ``v_0`` on the stiff
hover blade of test/test_pitt_peters.py, whose thrust it lowers by half).

The gain ``L = P^T Lw(chi) P S``: in wind axes (``psi_w`` from the downstream
direction, at shaft azimuth ``beta`` of ``-v_O,xy``; ``P`` turns the (s, c)
components by beta, isotropic at V_xy = 0)::

    Lw = [[1/2, 0, -15 pi/64 X], [0, 4/(1+cos chi), 0], [15 pi/64 X, 0, 4 cos chi/(1+cos chi)]]
    S = diag(1/V_T, 1/V_m, 1/V_m),   lambda_t = V_z + v_0,   X = tan(chi/2) = V_xy / (V_T + lambda_t)
    V_T = sqrt(V_xy^2 + lambda_t^2 + eps^2),   V_m = (V_xy^2 + eps^2 + lambda_t (lambda_t + v_0)) / V_T
    cos chi = lambda_t / V_T

(Peters & HaQuang's matrix with their moment signs turned into the thrust
moments above: the diagonal positive, ``L_c0 = +15 pi X / (64 V_T)`` gives more
inflow downstream, Coleman's longitudinal gradient, ``L_0c`` the opposite
sign).  The residual rows are written divided like the momentum row::

    r = v + L (R M v_dot - c)

so that the steady row 0 in hover is the momentum row itself (``v_0 = T /
(2 rho A V_T)``: the same solution, test/test_pitt_peters.py), the rows stay
well conditioned at zero thrust, and the rates enter through ``L R M``: in
time integration the states are first-order ODEs like the momenta; in the
modal analysis they add their eigenvalues (``pitt_peters_equations``).
``V_m`` is the mass-flow parameter of Peters & HaQuang; it is not kept
positive in the vortex-ring state, where the model (as momentum theory) does
not hold.

Blade-element momentum theory (``inflow="bemt"``; Leishman, *Principles of
Helicopter Aerodynamics* 2006, Sec. 3.3, Prandtl's loss in 3.3.9, the
solution of eq. 3.131ff; Johnson, *Rotorcraft Aeromechanics* 2013, hover).  One unknown ``v_e`` (m/s, along
-hub z) per aerodynamic element e, the induced velocity of the annulus the
element sweeps (mid radius ``r_e``, width ``dr_e``: the radii of its
undeformed end points from hub z), handed to the element kernel as its own
``w_z`` offset (``element_induced``).  The annulus' momentum balance against
the blade-element thrust of its ``N_b`` elements::

    N_b T_e = 4 pi rho F_e r_e dr_e v_e S_e,   S_e = sqrt(V_xy^2 + (V_z + v_e)^2 + eps^2)

(Leishman Sec. 3.3 with the loss of 3.3.9, ``dC_T = 4 F lambda (lambda -
lambda_c) r dr`` in hover and axial climb ``V_z = lambda_c Omega R``; ``V_xy`` is kept as
Glauert's form of the momentum row above, but the annuli are validated in
axial flight only), divided like the momentum row::

    r_e = v_e - T_e / (K_e F_e S_e),   K_e = 4 pi rho r_e dr_e / N_b

(``sum_e K_e = 2 rho pi R^2 / N_b``, the momentum row's K, when the annuli
fill the disc).  Prandtl's loss ``F_e = F_tip F_root`` in the balance (not
on the lift, Leishman 3.3.9; the section kernel's ``tip_loss`` factor is off
with ``bemt``)::

    F_tip = (2/pi) acos(exp(-f_t)),   f_t = (N_b / 2) (1 - x) / (x phi)          (Prandtl; Leishman 3.3.9)
    F_root = (2/pi) acos(exp(-f_r)),  f_r = (N_b / 2) (x - x_0) / (x phi)        (the same form from the root)
    phi = sqrt((V_z + v_e)^2 + eps^2) / sqrt((Omega r_e)^2 + eps^2),   x = r_e / R

(``phi = lambda / x`` of Leishman 3.3.9, the induced inflow angle at
small angles, regularised at rest; ``x_0`` the inner radius of the
innermost annulus over R: the root cut-out).  ``tip_loss: false`` gives
``F_tip = 1``, ``root_loss: false`` ``F_root = 1``.  A row's exact
Jacobian (``bemt_equations``): its element's (u, theta) and their rates
through ``T_e``, and ``v_e`` through ``T_e`` (``d F_z / d w_z``), ``S_e`` and
``F_e``; the element's rows depend on ``v_e`` alone.  Every annulus must lie
inside the rotor radius (``x < 1``, ``pack_aerodynamics``).

The air parameters (``AIR_N``,) name the model's air and the freestream of
the current evaluation (``set_freestream``); ``AeroPack`` holds them with
the per-element section data and outputs; ``pack_aerodynamics`` builds it,
``inflow_pattern`` declares where the inflow's Jacobian entries go,
``aero_state`` reports thrust, torque and inflow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from .aerodynamics import AERO_OUT_N, AERO_SECTION_N, Aerodynamics, element_aero_sections
from .controls import CONTROL_AZIMUTH
from . import element as el

__all__ = ["AIR_N", "INFLOW_MODELS", "PITT_PETERS_MASS", "INFLOW_VELOCITY_SCALE", "AeroPack", "AeroState",
           "inflow_unknowns", "pack_aerodynamics", "set_freestream", "inflow_pattern", "aero_state",
           "pitt_peters_loads", "pitt_peters_gain", "air_velocity", "inflow_equation", "pitt_peters_matrix",
           "pitt_peters_induced", "pitt_peters_equations", "INFLOW_CODES", "element_induced", "bemt_equations",
           "annulus_loss", "prandtl_factor", "prescribed_inflow", "AIR_PRESCRIBED", "AIR_PRESCRIBED_INFLOW"]

# the air parameters: written once per model (``pack_aerodynamics``), the hub velocity per evaluation
AIR_DENSITY = 0          # rho (kg/m^3)
AIR_HUB_VELOCITY = 1     # 1, 2, 3: the hub velocity v_O in the shaft frame (m/s); the freestream is -v_O
AIR_INFLOW_COLUMN = 4    # column of the (first) inflow unknown; -1: none
AIR_MOMENTUM_K = 5       # K = 2 rho A / N_b (kg/m)
AIR_EPSILON2 = 6         # eps^2 (m^2/s^2)
AIR_ON = 7               # 1 with aerodynamics (not read by the kernels)
AIR_INFLOW_STATES = 8    # the inflow unknowns: 0, 1 (momentum), 3 (Pitt-Peters) or one per aerodynamic element (bemt)
AIR_RADIUS = 9           # the rotor radius R (m)
AIR_MOMENT_GAIN = 10     # the hub-moment gain g: 1 single_blade, 0 none
AIR_BLADES = 11          # the number of blades N_b
AIR_INFLOW_MODEL = 12    # INFLOW_CODES of the inflow model
AIR_TIP_BLADES = 13      # bemt: N_b of the tip-loss factor in the momentum balance; 0: no tip loss
AIR_ROOT_RATIO = 14      # bemt: x_0 = r_0 / R of the root-loss factor; -1: no root loss
AIR_PRESCRIBED = 15      # 1: the inflow unknowns follow the prescribed values (a rotor-level inflow), 0: own rows
AIR_PRESCRIBED_INFLOW = 16   # 16, 17, 18: the prescribed inflow (v_i, or v_0, v_s, v_c; m/s)
AIR_N = 19
# the inflow models, their codes (AIR_INFLOW_MODEL) and their number of unknowns (bemt: one per
# aerodynamic element, ``inflow_unknowns``)
INFLOW_MODELS = {"none": 0, "momentum": 1, "pitt_peters": 3, "bemt": -1}
INFLOW_CODES = {"none": 0, "momentum": 1, "pitt_peters": 2, "bemt": 3}
# Pitt-Peters apparent mass (diagonal, non-dimensional; Pitt & Peters 1981)
PITT_PETERS_MASS = (8.0 / (3.0 * math.pi), 16.0 / (45.0 * math.pi), 16.0 / (45.0 * math.pi))
INFLOW_VELOCITY_SCALE = 10.0     # m/s: scale of the induced velocity and its row (Newton's scaled variables)


class AeroPack(NamedTuple):
    """The aerodynamics' arrays for the compiled assembly.

    sections : (n_elem, AERO_SECTION_N) per-element section data
        (``aerodynamics.element_aero_sections``; column 0 zero: no air loads)
    tables : (m, 4) the airfoil tables, one after the other
    air : (AIR_N,) the air parameters (module constants)
    out : (n_elem, AERO_OUT_N) the element kernel's air-load outputs,
        written per evaluation (``aerodynamics.AERO_OUT_N``)
    elements : (k,) the aerodynamic elements (global indices)
    inflow_rows : (1 or 3,) rows of the inflow unknowns; ``[-1]`` without
    """

    sections: np.ndarray
    tables: np.ndarray
    air: np.ndarray
    out: np.ndarray
    elements: np.ndarray
    inflow_rows: np.ndarray


def inflow_unknowns(aero: Aerodynamics | None, beams=()) -> int:
    """The number of inflow unknowns of ``aero`` on ``beams`` (0 without
    air; ``bemt``: one per aerodynamic element); ``ValueError`` for an
    unknown inflow model."""
    if aero is None:
        return 0
    if aero.inflow not in INFLOW_MODELS:
        raise ValueError(f"aerodynamics: inflow must be one of {', '.join(INFLOW_MODELS)}, got {aero.inflow!r}")
    if aero.inflow == "bemt":
        return int(np.count_nonzero(element_aero_sections(aero, beams)[0][:, 0] != 0.0))
    return INFLOW_MODELS[aero.inflow]


def pack_aerodynamics(aero: Aerodynamics | None, beams, indices) -> tuple[AeroPack, float]:
    """``(AeroPack, rotor radius m)`` of ``aero`` on ``beams`` laid out by
    ``indices`` (``indices.SystemIndices``; its inflow unknowns from
    ``inflow_unknowns``); without air a pack of zeros and radius 0.
    ``ValueError`` for inconsistent aerodynamics."""
    ne = indices.n_elements
    air = np.zeros(AIR_N)
    air[AIR_INFLOW_COLUMN] = -1.0
    out = np.zeros((ne, AERO_OUT_N))
    inflow_rows = indices.inflow_rows.copy() if indices.inflow_rows.size else np.array([-1], dtype=np.int64)
    if aero is None:
        return AeroPack(np.zeros((ne, AERO_SECTION_N)), np.zeros((1, 4)), air, out, np.zeros(0, dtype=np.int64),
                        inflow_rows), 0.0
    if not (np.isfinite(aero.air_density) and aero.air_density > 0):
        raise ValueError("aerodynamics: air density must be finite and > 0")
    if aero.inflow_moments not in ("single_blade", "none"):
        raise ValueError(f"aerodynamics: inflow_moments must be single_blade or none, got {aero.inflow_moments!r}")
    if aero.inflow_coupling not in ("blade", "rotor"):
        raise ValueError(f"aerodynamics: inflow_coupling must be blade or rotor, got {aero.inflow_coupling!r}")
    if aero.inflow_coupling == "rotor" and aero.inflow not in ("momentum", "pitt_peters"):
        raise ValueError(f"aerodynamics: inflow_coupling rotor needs inflow momentum or pitt_peters, got "
                         f"{aero.inflow!r}")
    if aero.root_loss and aero.inflow != "bemt":
        raise ValueError(f"aerodynamics: root_loss needs inflow bemt (the loss is in its annuli), got {aero.inflow!r}")
    sections, tables, radius = element_aero_sections(aero, beams)
    elements = np.flatnonzero(sections[:, 0] != 0.0).astype(np.int64)
    if elements.size == 0:
        raise ValueError("aerodynamics: no element of the aerodynamic beams lies within their stations")
    if not radius > 0:
        raise ValueError("aerodynamics: the rotor radius must be > 0 (give radius)")
    air[AIR_DENSITY] = aero.air_density
    air[AIR_INFLOW_COLUMN] = float(indices.inflow_cols[0]) if indices.inflow_cols.size else -1.0
    air[AIR_MOMENTUM_K] = 2.0 * aero.air_density * math.pi * radius ** 2 / int(aero.blades)
    air[AIR_EPSILON2] = float(aero.inflow_epsilon) ** 2
    air[AIR_ON] = 1.0
    air[AIR_INFLOW_STATES] = float(indices.inflow_cols.size)
    air[AIR_RADIUS] = radius
    air[AIR_MOMENT_GAIN] = 1.0 if aero.inflow_moments == "single_blade" else 0.0
    air[AIR_BLADES] = float(aero.blades)
    air[AIR_INFLOW_MODEL] = float(INFLOW_CODES[aero.inflow])
    air[AIR_ROOT_RATIO] = -1.0
    if aero.inflow == "bemt":
        outer = sections[elements, 15] + 0.5 * sections[elements, 16]
        if outer.max() > radius * (1 + 1e-9) or np.any(sections[elements, 16] <= 0):
            raise ValueError(f"aerodynamics: inflow bemt needs every aerodynamic element's annulus inside the rotor "
                             f"radius {radius:g} m (outer edge {outer.max():g} m) and of nonzero width")
        air[AIR_TIP_BLADES] = float(aero.blades) if aero.tip_loss else 0.0
        if aero.root_loss:
            air[AIR_ROOT_RATIO] = float((sections[elements, 15] - 0.5 * sections[elements, 16]).min() / radius)
    return AeroPack(sections, tables, air, out, elements, inflow_rows), radius


def set_freestream(air: np.ndarray, inputs) -> np.ndarray:
    """Write the hub velocity of ``inputs`` (``inputs.Inputs``; frame a,
    turned at ``inputs.azimuth`` into the shaft frame) into the air
    parameters ``air``; returns them."""
    c, s = math.cos(inputs.azimuth), math.sin(inputs.azimuth)
    vx, vy, vz = inputs.hub_velocity
    air[AIR_HUB_VELOCITY] = c * vx - s * vy
    air[AIR_HUB_VELOCITY + 1] = s * vx + c * vy
    air[AIR_HUB_VELOCITY + 2] = vz
    return air


def inflow_pattern(A: AeroPack, elem_rows: np.ndarray, elem_cols: np.ndarray, inflow_cols: np.ndarray,
                   inflow_rows: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the inflow's Jacobian entries in the order
    ``inflow_equation`` or ``pitt_peters_equations`` writes them (their
    docstrings, ``bemt_equations``); none without inflow unknowns."""
    out = []
    side = np.r_[el.ROW_FU_S:el.ROW_FPSI_S + 3, el.ROW_FU_E:el.ROW_FPSI_E + 3]
    if len(inflow_cols) and A.air[AIR_INFLOW_MODEL] == INFLOW_CODES["bemt"]:
        # per annulus m (element e): the element's 12 air-load rows x v_m, the row x its (u, theta), x v_m
        for m, e in enumerate(A.elements):
            out.append((elem_rows[e, side], np.full(12, inflow_cols[m])))
            out.append((np.full(6, inflow_rows[m]), elem_cols[e, el.U:el.THETA + 3]))
            out.append((np.array([inflow_rows[m]]), np.array([inflow_cols[m]])))
    elif len(inflow_cols) == 1:
        # air-load rows x v_i, the inflow row x (u, theta), x v_i
        for e in A.elements:
            out.append((elem_rows[e, side], np.full(12, inflow_cols[0])))
        for e in A.elements:
            out.append((np.full(6, inflow_rows[0]), elem_cols[e, el.U:el.THETA + 3]))
        out.append((np.array([inflow_rows[0]]), np.array([inflow_cols[0]])))
    elif len(inflow_cols) == 3:
        # air-load rows x (v_0, v_s, v_c), the three rows x each element's (u, theta), the 3 x 3 block
        for e in A.elements:
            for c in inflow_cols:
                out.append((elem_rows[e, side], np.full(12, c)))
        for e in A.elements:
            for rr in inflow_rows:
                out.append((np.full(6, rr), elem_cols[e, el.U:el.THETA + 3]))
        out.append((np.repeat(inflow_rows, 3), np.tile(inflow_cols, 3)))
    return out


@dataclass
class AeroState:
    """Built-in aerodynamics at one state (``StructuralSystem.aero_state``).

    thrust, torque, power : this blade's air-load thrust along hub z (N),
        the torque about hub z it takes to turn it against the air (N m)
        and that torque times the rotor speed (W)
    rotor_thrust, rotor_torque, rotor_power : the same for the rotor
        (``blades`` times the blade's)
    induced_velocity : v_i (m/s, down through the disc; 0 without an inflow
        model; the uniform state v_0 of Pitt-Peters; the annuli's mean with
        ``bemt``)
    inflow_ratio, advance_ratio : lambda = (v_i + V_z) / (Omega R), mu = V_xy / (Omega R)
    thrust_coefficient, torque_coefficient : C_T = T / (rho pi R^2 (Omega R)^2),
        C_Q = Q / (rho pi R^2 (Omega R)^2 R) of the rotor
    elements : global indices of the aerodynamic elements
    force, moment : (k, 3) air-load resultant of each (N, N m about its
        reference-line centre), hub-frame components
    hub_force, hub_moment : (3,) the blade's air-load resultant: the sum of
        the element forces (N) and their moment about the hub centre (the
        origin of frame a; N m), hub-frame components (thrust = hub_force z,
        torque = -hub_moment z)
    inflow_states : (3,) Pitt-Peters ``(v_0, v_s, v_c)`` (m/s; the induced
        velocity ``v_0 + v_s (r/R) sin psi + v_c (r/R) cos psi`` at shaft
        azimuth psi), ``(v_i, 0, 0)`` with momentum inflow (and the annuli's
        mean with ``bemt``), zeros without
    inflow_loads : (3,) the loads driving Pitt-Peters, ``c = (T, M_s / R,
        M_c / R) / (rho A)`` (m^2/s^2; aerodynamics.py); zeros otherwise
    annulus_radius, annulus_inflow : (k,) with ``bemt`` each aerodynamic
        element's annulus mid radius r_e (m) and induced velocity v_e (m/s;
        ``induced_velocity`` is their mean over the annuli' area, sum r_e
        dr_e v_e / sum r_e dr_e); None otherwise
    """

    thrust: float
    torque: float
    power: float
    rotor_thrust: float
    rotor_torque: float
    rotor_power: float
    induced_velocity: float
    inflow_ratio: float
    advance_ratio: float
    thrust_coefficient: float
    torque_coefficient: float
    elements: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    hub_force: np.ndarray = None
    hub_moment: np.ndarray = None
    inflow_states: np.ndarray = None
    inflow_loads: np.ndarray = None
    annulus_radius: np.ndarray = None
    annulus_inflow: np.ndarray = None

    def to_dict(self) -> dict:
        """The scalars (SI) as a plain dict."""
        return {k: float(getattr(self, k)) for k in (
            "thrust", "torque", "power", "rotor_thrust", "rotor_torque", "rotor_power", "induced_velocity",
            "inflow_ratio", "advance_ratio", "thrust_coefficient", "torque_coefficient")}


def aero_state(aero: Aerodynamics, A: AeroPack, rotor_radius: float, centres: np.ndarray, elem_cols: np.ndarray,
               inflow_cols: np.ndarray, x: np.ndarray, inputs) -> AeroState:
    """The ``AeroState`` at state ``x`` and ``inputs`` from the air loads of
    the last evaluation there (``A.out``); ``centres`` (n_elem, 3) the
    undeformed element centres (m, frame a), ``elem_cols`` (n_elem, 18)."""
    elems = A.elements
    force, moment = A.out[elems, 0:3].copy(), A.out[elems, 3:6].copy()
    pos = centres[elems] + x[elem_cols[elems, el.U:el.U + 3]]
    arm = np.empty_like(force)           # pos x force, row by row (np.cross costs ~10x more here)
    arm[:, 0] = pos[:, 1] * force[:, 2] - pos[:, 2] * force[:, 1]
    arm[:, 1] = pos[:, 2] * force[:, 0] - pos[:, 0] * force[:, 2]
    arm[:, 2] = pos[:, 0] * force[:, 1] - pos[:, 1] * force[:, 0]
    hub_moment = (arm + moment).sum(axis=0)
    torque = -float(hub_moment[2])
    vi = float(x[inflow_cols[0]]) if len(inflow_cols) else 0.0
    states = np.zeros(3)
    ann_r = ann_v = None
    if aero.inflow == "bemt":
        ann_r = A.sections[elems, 15].copy()
        ann_v = x[inflow_cols].copy()
        w = ann_r * A.sections[elems, 16]
        vi = float((w * ann_v).sum() / w.sum())
        states[0] = vi
    else:
        states[:len(inflow_cols)] = x[inflow_cols]
    loads = np.zeros(3)
    nb = int(aero.blades)
    if aero.inflow == "pitt_peters":
        loads = pitt_peters_loads(aero, rotor_radius, centres[elems], force[:, 2], inputs.azimuth)
    om = float(inputs.rotor_speed)
    R = rotor_radius
    tip = abs(om) * R
    area = math.pi * R ** 2
    rho = aero.air_density
    T = float(force[:, 2].sum())
    vxy = math.hypot(inputs.hub_velocity[0], inputs.hub_velocity[1])
    return AeroState(
        thrust=T, torque=torque, power=torque * om, rotor_thrust=nb * T, rotor_torque=nb * torque,
        rotor_power=nb * torque * om, induced_velocity=vi,
        inflow_ratio=(vi + inputs.hub_velocity[2]) / tip if tip > 0 else 0.0,
        advance_ratio=vxy / tip if tip > 0 else 0.0,
        thrust_coefficient=nb * T / (rho * area * tip ** 2) if tip > 0 else 0.0,
        torque_coefficient=nb * torque / (rho * area * tip ** 2 * R) if tip > 0 else 0.0,
        elements=elems.copy(), force=force, moment=moment, hub_force=force.sum(axis=0),
        hub_moment=hub_moment, inflow_states=states, inflow_loads=loads, annulus_radius=ann_r, annulus_inflow=ann_v)


def pitt_peters_loads(aero: Aerodynamics, rotor_radius: float, centres: np.ndarray, thrust_per_element,
                      azimuth: float) -> np.ndarray:
    """The Pitt-Peters loads ``c = (T, M_s / R, M_c / R) / (rho A)``
    (m^2/s^2, module docstring) from the aerodynamic elements' thrusts (N,
    hub z) at their undeformed centres ``centres`` (k, 3; m, frame a) at
    blade azimuth ``azimuth`` (rad): ``N_b`` times this blade's thrust and,
    with ``inflow_moments: single_blade``, times its first moments in the
    shaft frame."""
    R = rotor_radius
    c, s = math.cos(azimuth), math.sin(azimuth)
    X = centres
    xs = c * X[:, 0] - s * X[:, 1]
    ys = s * X[:, 0] + c * X[:, 1]
    fz = np.asarray(thrust_per_element, dtype=float)
    g = 1.0 if aero.inflow_moments == "single_blade" else 0.0
    cf = int(aero.blades) / (aero.air_density * math.pi * R ** 2)
    return cf * np.array([fz.sum(), g * (ys * fz).sum() / R, g * (xs * fz).sum() / R])


def pitt_peters_gain(air: np.ndarray, v0: float) -> np.ndarray:
    """The Pitt-Peters gain ``L`` (3, 3; s/m; steady states ``v = L c``,
    module docstring) at the hub velocity held in the air parameters ``air``
    (``set_freestream``) and uniform inflow ``v0`` (m/s)."""
    vx, vy = air[AIR_HUB_VELOCITY], air[AIR_HUB_VELOCITY + 1]
    vxy = math.hypot(vx, vy)
    cb, sb = (-vx / vxy, -vy / vxy) if vxy > 0 else (1.0, 0.0)
    G, dG = np.empty((3, 3)), np.empty((3, 3))
    pitt_peters_matrix(vxy, air[AIR_HUB_VELOCITY + 2], float(v0), air[AIR_EPSILON2], cb, sb, G, dG)
    return G


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy", inline="always")
def air_velocity(air, ctl, x, out):
    """Uniform air velocity ``w`` (3,) in frame a (m/s): the freestream
    ``-v_O`` (the hub velocity of ``air``, shaft frame, turned into frame a
    at the rotor azimuth of the control state ``ctl``) minus the induced
    velocity ``v_i`` (``x[air[AIR_INFLOW_COLUMN]]``) along hub z.  Returns
    ``v_i``."""
    c = math.cos(ctl[CONTROL_AZIMUTH])
    s = math.sin(ctl[CONTROL_AZIMUTH])
    vx = air[AIR_HUB_VELOCITY]
    vy = air[AIR_HUB_VELOCITY + 1]
    out[0] = -(c * vx + s * vy)
    out[1] = -(c * vy - s * vx)
    out[2] = -air[AIR_HUB_VELOCITY + 2]
    vi = 0.0
    col = int(air[AIR_INFLOW_COLUMN])
    if col >= 0:
        vi = x[col]
        if air[AIR_INFLOW_MODEL] == 1.0:     # momentum: uniform; Pitt-Peters, bemt: per element (element_induced)
            out[2] -= vi
    return vi


@njit(cache=True, error_model="numpy")
def inflow_equation(x, air, vi, aero_out, aero_elems, elem_cols, r, vx, vxd, k, want, row):
    """The momentum-inflow row ``row`` (docs/theory.md (T41)) into ``r`` and its
    Jacobian, and the induced velocity's column in the aerodynamic elements'
    force and moment rows.  Pattern order: per aerodynamic element its 12
    rows (f_u^s, f_psi^s, f_u^e, f_psi^e) x v_i; then the inflow row x each
    element's (u, theta) (and their rates); then the inflow row x v_i.
    ``aero_out`` holds the element kernel's outputs (``AERO_OUT_N``)."""
    K = air[AIR_MOMENTUM_K]
    eps2 = air[AIR_EPSILON2]
    hx = air[AIR_HUB_VELOCITY]
    hy = air[AIR_HUB_VELOCITY + 1]
    vxy2 = hx * hx + hy * hy
    vz = air[AIR_HUB_VELOCITY + 2] + vi
    S = math.sqrt(vxy2 + vz * vz + eps2)
    thrust = 0.0
    dT_dvi = 0.0
    ne = aero_elems.shape[0]
    for m in range(ne):
        e = aero_elems[m]
        thrust += aero_out[e, 2]
        dT_dvi -= aero_out[e, 18]
    inv = 1.0 / (K * S)
    r[row] += vi - thrust * inv
    if want:
        for m in range(ne):
            e = aero_elems[m]
            for side in range(2):
                for a in range(3):
                    vx[k] = -aero_out[e, 19 + a]
                    vxd[k] = 0.0
                    k += 1
                for a in range(3):
                    vx[k] = -aero_out[e, 22 + a]
                    vxd[k] = 0.0
                    k += 1
        for m in range(ne):
            e = aero_elems[m]
            for j in range(3):                  # u_j: d/du at 9 + j, d/du_dot at 12 + j
                vx[k] = -aero_out[e, 9 + j] * inv
                vxd[k] = -aero_out[e, 12 + j] * inv
                k += 1
            for j in range(3):                  # theta_j: d/dtheta at 6 + j, d/dtheta_dot at 15 + j
                vx[k] = -aero_out[e, 6 + j] * inv
                vxd[k] = -aero_out[e, 15 + j] * inv
                k += 1
        vx[k] = 1.0 + thrust * inv * vz / (S * S) - dT_dvi * inv
        vxd[k] = 0.0
        k += 1
    return k


@njit(cache=True, error_model="numpy")
def pitt_peters_matrix(vxy, vz, v0, eps2, cb, sb, G, dG):
    """The Pitt-Peters gain ``G = L = P^T Lw P S`` (docs/theory.md (T43); 3, 3; shaft-frame order
    0, s, c; module docstring) at in-plane hub speed ``vxy`` (m/s), axial
    hub velocity ``vz`` (m/s), uniform inflow ``v0`` (m/s), ``eps2`` (m^2/s^2)
    and the downstream direction ``(cos, sin) beta`` = ``cb, sb`` (shaft
    frame), into ``G`` (s/m) and its derivative by ``v0`` into ``dG``."""
    lam = vz + v0
    vt = math.sqrt(vxy * vxy + lam * lam + eps2)
    dvt = lam / vt
    nm = vxy * vxy + eps2 + lam * (lam + v0)
    vm = nm / vt
    dvm = (3.0 * lam + v0 - vm * dvt) / vt
    d = vt + lam
    dd = dvt + 1.0
    k = 15.0 * math.pi / 64.0
    b = k * vxy / d
    db = -b * dd / d
    d22 = 4.0 * vt / d
    dd22 = (4.0 * dvt - d22 * dd) / d
    d33 = 4.0 * lam / d
    dd33 = (4.0 - d33 * dd) / d
    # Lw and dLw (wind axes, order 0, s, c)
    Lw = np.zeros((3, 3))
    dLw = np.zeros((3, 3))
    Lw[0, 0] = 0.5
    Lw[0, 2] = -b
    Lw[2, 0] = b
    Lw[1, 1] = d22
    Lw[2, 2] = d33
    dLw[0, 2] = -db
    dLw[2, 0] = db
    dLw[1, 1] = dd22
    dLw[2, 2] = dd33
    P = np.zeros((3, 3))              # shaft (0, s, c) -> wind
    P[0, 0] = 1.0
    P[1, 1] = cb
    P[1, 2] = -sb
    P[2, 1] = sb
    P[2, 2] = cb
    sv = (1.0 / vt, 1.0 / vm, 1.0 / vm)
    dsv = (-dvt / (vt * vt), -dvm / (vm * vm), -dvm / (vm * vm))
    for i in range(3):
        for j in range(3):
            g = 0.0
            gd = 0.0
            for p in range(3):
                for q in range(3):
                    g += P[p, i] * Lw[p, q] * P[q, j]
                    gd += P[p, i] * dLw[p, q] * P[q, j]
            G[i, j] = g * sv[j]
            dG[i, j] = gd * sv[j] + g * dsv[j]


@njit(cache=True, error_model="numpy", inline="always")
def _shaft_weights(air, ctl, centre, out):
    """``(1, X_y / R, X_x / R)`` of an element centre ``centre`` (a) at the
    blade azimuth ``ctl[CONTROL_AZIMUTH]`` (X = Rz(psi) centre, shaft frame)."""
    c = math.cos(ctl[CONTROL_AZIMUTH])
    s = math.sin(ctl[CONTROL_AZIMUTH])
    R = air[AIR_RADIUS]
    out[0] = 1.0
    out[1] = (s * centre[0] + c * centre[1]) / R
    out[2] = (c * centre[0] - s * centre[1]) / R


@njit(cache=True, error_model="numpy")
def pitt_peters_induced(x, air, ctl, centres, aero_elems, dz):
    """Per element ``dz = -v_i`` (m/s) of the Pitt-Peters inflow (module
    docstring) at the aerodynamic elements' centres, 0 elsewhere (the
    element kernel's ``air_dz``)."""
    for e in range(dz.shape[0]):
        dz[e] = 0.0
    col = int(air[AIR_INFLOW_COLUMN])
    if col < 0 or air[AIR_INFLOW_MODEL] != 2.0:
        return
    wts = np.empty(3)
    for m in range(aero_elems.shape[0]):
        e = aero_elems[m]
        _shaft_weights(air, ctl, centres[e], wts)
        dz[e] = -(x[col] * wts[0] + x[col + 1] * wts[1] + x[col + 2] * wts[2])


@njit(cache=True, error_model="numpy")
def pitt_peters_equations(x, xdot, air, ctl, centres, aero_out, aero_elems, r, vx, vxd, k, want, rows):
    """The three Pitt-Peters rows ``rows`` (``r = v + L (R M v_dot - c)``, docs/theory.md (T42) – (T44),
    module docstring) into ``r`` and their Jacobian, and the inflow states'
    columns in the aerodynamic elements' force and moment rows.  Pattern
    order: per aerodynamic element, per state j, its 12 rows (f_u^s,
    f_psi^s, f_u^e, f_psi^e) x v_j; then per element, per inflow row i, its
    (u, theta) (and their rates); then the 3 x 3 block rows x states."""
    col = int(air[AIR_INFLOW_COLUMN])
    rho = air[AIR_DENSITY]
    eps2 = air[AIR_EPSILON2]
    R = air[AIR_RADIUS]
    gain = air[AIR_MOMENT_GAIN]
    nb = air[AIR_BLADES]
    cf = nb / (rho * math.pi * R * R)        # N_b / (rho A)
    hx = air[AIR_HUB_VELOCITY]
    hy = air[AIR_HUB_VELOCITY + 1]
    vxy = math.sqrt(hx * hx + hy * hy)
    cb = 1.0
    sb = 0.0
    if vxy > 0.0:
        cb = -hx / vxy
        sb = -hy / vxy
    v = np.empty(3)
    vd = np.empty(3)
    for i in range(3):
        v[i] = x[col + i]
        vd[i] = xdot[col + i]
    G = np.empty((3, 3))
    dG = np.empty((3, 3))
    pitt_peters_matrix(vxy, air[AIR_HUB_VELOCITY + 2], v[0], eps2, cb, sb, G, dG)
    ne = aero_elems.shape[0]
    wts = np.empty(3)
    c = np.zeros(3)
    dc = np.zeros((3, 3))                    # d c_k / d v_j
    for m in range(ne):
        e = aero_elems[m]
        _shaft_weights(air, ctl, centres[e], wts)
        fz = aero_out[e, 2]
        dfz = aero_out[e, 18]                # d F_z / d w_z;  d w_z / d v_j = -wts[j]
        for kk in range(3):
            wk = cf * (wts[kk] if kk == 0 else gain * wts[kk])
            c[kk] += wk * fz
            for j in range(3):
                dc[kk, j] -= wk * dfz * wts[j]
    q = np.empty(3)
    for i in range(3):
        q[i] = R * PITT_PETERS_MASS[i] * vd[i] - c[i]
    for i in range(3):
        acc = v[i]
        for j in range(3):
            acc += G[i, j] * q[j]
        r[rows[i]] += acc
    if want:
        for m in range(ne):
            e = aero_elems[m]
            _shaft_weights(air, ctl, centres[e], wts)
            for j in range(3):
                for side in range(2):
                    for a in range(3):
                        vx[k] = -wts[j] * aero_out[e, 19 + a]
                        vxd[k] = 0.0
                        k += 1
                    for a in range(3):
                        vx[k] = -wts[j] * aero_out[e, 22 + a]
                        vxd[k] = 0.0
                        k += 1
        for m in range(ne):
            e = aero_elems[m]
            _shaft_weights(air, ctl, centres[e], wts)
            for i in range(3):
                ce = 0.0                     # sum_k G_ik w_e,k
                for kk in range(3):
                    ce += G[i, kk] * cf * (wts[kk] if kk == 0 else gain * wts[kk])
                for j in range(3):           # u_j: d/du at 9 + j, d/du_dot at 12 + j
                    vx[k] = -ce * aero_out[e, 9 + j]
                    vxd[k] = -ce * aero_out[e, 12 + j]
                    k += 1
                for j in range(3):           # theta_j: d/dtheta at 6 + j, d/dtheta_dot at 15 + j
                    vx[k] = -ce * aero_out[e, 6 + j]
                    vxd[k] = -ce * aero_out[e, 15 + j]
                    k += 1
        for i in range(3):
            for j in range(3):
                val = 1.0 if i == j else 0.0
                if j == 0:
                    for kk in range(3):
                        val += dG[i, kk] * q[kk]
                for kk in range(3):
                    val -= G[i, kk] * dc[kk, j]
                vx[k] = val
                vxd[k] = G[i, j] * R * PITT_PETERS_MASS[j]
                k += 1
    return k



@njit(cache=True, error_model="numpy")
def element_induced(x, air, ctl, centres, aero_elems, dz):
    """Per element ``dz = -v_i`` (m/s), the element kernel's ``air_dz``:
    the Pitt-Peters inflow at the element centres (``pitt_peters_induced``)
    or each annulus' own ``v_e`` (``bemt``, module docstring); 0 elsewhere
    and for the uniform momentum inflow (``air_velocity``)."""
    if air[AIR_INFLOW_MODEL] == 3.0 and air[AIR_INFLOW_COLUMN] >= 0:
        for e in range(dz.shape[0]):
            dz[e] = 0.0
        col = int(air[AIR_INFLOW_COLUMN])
        for m in range(aero_elems.shape[0]):
            dz[aero_elems[m]] = -x[col + m]
        return
    pitt_peters_induced(x, air, ctl, centres, aero_elems, dz)


@njit(cache=True, error_model="numpy", inline="always")
def prandtl_factor(f):
    """``(F, dF/df)`` of Prandtl's ``F = (2/pi) acos(exp(-f))``, ``f >= 0``
    (Prandtl; Leishman Sec. 3.3.9); 1 and 0 beyond ``f = 700``."""
    if f > 700.0:
        return 1.0, 0.0
    e = math.exp(-f)
    return 2.0 / math.pi * math.acos(e), 2.0 / math.pi * e / math.sqrt(1.0 - e * e)


@njit(cache=True, error_model="numpy", inline="always")
def annulus_loss(air, sec, omega, v):
    """``(F, dF/dv)`` of the Prandtl tip and root loss ``F = F_tip F_root`` (docs/theory.md (T46))
    in the momentum balance of the annulus of section data ``sec``
    (``AERO_SECTION_N``: mid radius ``sec[15]``) at induced velocity ``v``
    (m/s) and rotor speed ``omega`` (rad/s) (module docstring, Leishman
    Sec. 3.3.9)."""
    nb = air[AIR_TIP_BLADES]
    x0 = air[AIR_ROOT_RATIO]
    if nb == 0.0 and x0 < 0.0:
        return 1.0, 0.0
    eps2 = air[AIR_EPSILON2]
    rm = sec[15]
    xr = rm / air[AIR_RADIUS]
    lam = air[AIR_HUB_VELOCITY + 2] + v
    a = math.sqrt(lam * lam + eps2)
    wt = math.sqrt(omega * omega * rm * rm + eps2)
    phi = a / wt
    dphi = lam / (a * wt)
    nbl = air[AIR_BLADES]
    Ft, dFt = 1.0, 0.0
    if nb != 0.0:
        ft = 0.5 * nb * (1.0 - xr) / (xr * phi)
        g, dg = prandtl_factor(ft)
        Ft, dFt = g, -dg * ft / phi * dphi
    Fr, dFr = 1.0, 0.0
    if x0 >= 0.0:
        fr = 0.5 * nbl * (xr - x0) / (xr * phi)
        g, dg = prandtl_factor(fr)
        Fr, dFr = g, -dg * fr / phi * dphi
    return Ft * Fr, dFt * Fr + Ft * dFr


@njit(cache=True, error_model="numpy")
def bemt_equations(x, air, sections, aero_out, aero_elems, omega, r, vx, vxd, k, want, rows):
    """The blade-element momentum rows ``rows`` (docs/theory.md (T45); one per aerodynamic element,
    ``r_e = v_e - T_e / (K_e F_e S_e)``, module docstring; Leishman Secs.
    3.3, 3.3.9) into ``r`` and their Jacobian, and each induced velocity's
    column in its element's force and moment rows.  Pattern order per
    annulus (element e): its 12 rows (f_u^s, f_psi^s, f_u^e, f_psi^e) x
    v_e; the row x the element's (u, theta) (and their rates); the row x
    v_e.  ``omega`` the rotor speed (rad/s)."""
    col = int(air[AIR_INFLOW_COLUMN])
    rho = air[AIR_DENSITY]
    eps2 = air[AIR_EPSILON2]
    nb = air[AIR_BLADES]
    hx = air[AIR_HUB_VELOCITY]
    hy = air[AIR_HUB_VELOCITY + 1]
    vxy2 = hx * hx + hy * hy
    for m in range(aero_elems.shape[0]):
        e = aero_elems[m]
        v = x[col + m]
        vz = air[AIR_HUB_VELOCITY + 2] + v
        S = math.sqrt(vxy2 + vz * vz + eps2)
        K = 4.0 * math.pi * rho * sections[e, 15] * sections[e, 16] / nb
        F, dF = annulus_loss(air, sections[e], omega, v)
        thrust = aero_out[e, 2]
        inv = 1.0 / (K * F * S)
        r[rows[m]] += v - thrust * inv
        if want:
            for side in range(2):
                for a in range(3):
                    vx[k] = -aero_out[e, 19 + a]
                    vxd[k] = 0.0
                    k += 1
                for a in range(3):
                    vx[k] = -aero_out[e, 22 + a]
                    vxd[k] = 0.0
                    k += 1
            for j in range(3):                  # u_j: d/du at 9 + j, d/du_dot at 12 + j
                vx[k] = -aero_out[e, 9 + j] * inv
                vxd[k] = -aero_out[e, 12 + j] * inv
                k += 1
            for j in range(3):                  # theta_j: d/dtheta at 6 + j, d/dtheta_dot at 15 + j
                vx[k] = -aero_out[e, 6 + j] * inv
                vxd[k] = -aero_out[e, 15 + j] * inv
                k += 1
            # d T_e / d v_e = -d F_z / d w_z (w_z = -v_e)
            vx[k] = 1.0 + aero_out[e, 18] * inv + thrust * inv * (vz / (S * S) + dF / F)
            vxd[k] = 0.0
            k += 1
    return k


@njit(cache=True, error_model="numpy")
def prescribed_inflow(x, xdot, A, ctl, vi, centres, elem_cols, r, vx, vxd, k, want):
    """The momentum or Pitt-Peters rows pinned to a prescribed inflow ``p``
    (``air[AIR_PRESCRIBED_INFLOW:]``, a rotor-level inflow handed to the
    blade, ``rotor.inflow``): ``r_i = v_i - p_i``, in the pattern of the
    model's own rows (``inflow_pattern``): the air-load rows x the inflow
    columns keep their values (the sections still see ``v``), the rows x
    the elements become 0 and the rows x the inflow columns the identity."""
    rows = A.inflow_rows
    n = rows.shape[0]
    col = int(A.air[AIR_INFLOW_COLUMN])
    keep = np.empty(n)
    for i in range(n):
        keep[i] = r[rows[i]]
    k0 = k
    if n == 3:
        k = pitt_peters_equations(x, xdot, A.air, ctl, centres, A.out, A.elements, r, vx, vxd, k, want, rows)
    else:
        k = inflow_equation(x, A.air, vi, A.out, A.elements, elem_cols, r, vx, vxd, k, want, rows[0])
    for i in range(n):
        r[rows[i]] = keep[i] + x[col + i] - A.air[AIR_PRESCRIBED_INFLOW + i]
    if want:
        ne = A.elements.shape[0]
        start = k0 + 12 * n * ne                 # after the air-load rows x the inflow columns
        for j in range(start, k):
            vx[j] = 0.0
            vxd[j] = 0.0
        tail = k - n * n                         # the n x n block, row by row
        for i in range(n):
            vx[tail + i * n + i] = 1.0
    return k


@njit(cache=True, error_model="numpy")
def assemble_inflow(x, xdot, A, ctl, vi, centres, elem_cols, omega, r, vx, vxd, k, want):
    """The inflow model's rows of ``A`` (``AeroPack``) into ``r`` and their
    Jacobian (``inflow_pattern``): the momentum row (``inflow_equation``,
    ``vi`` the induced velocity ``air_velocity`` read), the three
    Pitt-Peters rows (``pitt_peters_equations``) or the blade-element
    momentum rows (``bemt_equations``, ``omega`` the rotor speed, rad/s),
    or, with ``air[AIR_PRESCRIBED]``, the momentum or Pitt-Peters rows
    pinned to a prescribed inflow (``prescribed_inflow``); nothing without
    inflow unknowns.  ``centres`` (n_elem, 3),
    ``elem_cols`` (n_elem, 18)."""
    rows = A.inflow_rows
    if rows[0] < 0:
        return k
    model = A.air[AIR_INFLOW_MODEL]
    if A.air[AIR_PRESCRIBED] == 1.0 and model != 3.0:
        return prescribed_inflow(x, xdot, A, ctl, vi, centres, elem_cols, r, vx, vxd, k, want)
    if model == 3.0:
        return bemt_equations(x, A.air, A.sections, A.out, A.elements, omega, r, vx, vxd, k, want, rows)
    if model == 2.0:
        return pitt_peters_equations(x, xdot, A.air, ctl, centres, A.out, A.elements, r, vx, vxd, k, want, rows)
    return inflow_equation(x, A.air, vi, A.out, A.elements, elem_cols, r, vx, vxd, k, want, rows[0])
