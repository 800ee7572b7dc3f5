"""The validation cases: each a small model, the quantity it computes, an independent reference
(analytic, textbook or another code's published result) and the tolerance it must meet.

``CASES`` is the registry, in the order of docs/validation.md.  A case's ``compute()`` returns
``(result, reference)``; its error is ``|result - reference| / |reference|`` (or over ``scale`` when
the reference is zero or a length sets the scale).  The tests assert these same tolerances, so they
are stated once, here.  ``slow`` cases (a time run or a periodic solve, seconds each) are left out of
``validate --fast`` and of the test that recomputes the page.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..analyses.modal import modal_analysis
from ..analyses.static import StaticOptions, solve_static
from ..mechanics.beam import Beam
from ..mechanics.geometry import Arc
from ..mechanics.section import diagonal_section
from ..mechanics.system import Inputs
from .models import AIR, cantilever, clamped_blade, hinged_blade, lock_number, rotor_air, straight_beam

__all__ = ["Case", "CASES", "case"]


@dataclass(frozen=True)
class Case:
    """One validation case.  ``tolerance`` bounds ``error`` (dimensionless); ``equations`` the
    numbers of docs/theory.md it exercises."""

    key: str
    analysis: str
    quantity: str
    reference: str
    source: str
    tolerance: float
    compute: Callable[[], tuple[float, float]]
    unit: str = ""
    equations: str = ""
    scale: float | None = None
    slow: bool = False

    def error(self, result: float, reference: float) -> float:
        return abs(result - reference) / (abs(reference) if self.scale is None else self.scale)


def _tip(sol, beam="beam"):
    return sol.beams[beam].tip_displacement


# ----------------------------------------------------------------------------- statics
def _tip_force():
    L, EI, P = 2.0, 3.0e4, 1e-3
    sol = solve_static(cantilever(straight_beam(length=L, elements=20, EI=EI), tip_force=(0, 0, P)))
    return _tip(sol)[2], P * L ** 3 / (3 * EI)


def _tip_force_shear():
    L, EI, GA, P = 2.0, 3.0e4, 5.0e4, 1e-3
    sol = solve_static(cantilever(straight_beam(length=L, elements=20, EI=EI, GA=GA), tip_force=(0, P, 0)))
    return _tip(sol)[1], P * L ** 3 / (3 * EI) + P * L / GA


def _mattiasson():
    sol = solve_static(cantilever(straight_beam(elements=40, EI=1.0), tip_force=(0, 0, 10.0)))
    return _tip(sol)[2], 0.81061


def _roll_up():
    t = math.pi                                     # M = pi EI / L: a half circle
    sol = solve_static(cantilever(straight_beam(elements=40, EI=1.0), tip_moment=(0, 0, t)))
    exact = np.array([math.sin(t) / t - 1.0, (1.0 - math.cos(t)) / t, 0.0])
    return float(np.linalg.norm(_tip(sol) - exact)), 0.0


def _bathe_bolourchi():
    sec = diagonal_section(EA=1.0e7, GA2=4.16667e6, GA3=4.16667e6, GJ=8.333e5, EI_flap=8.333e5, EI_lag=8.333e5)
    line = Arc(start=np.zeros(3), tangent=np.array([1.0, 0, 0]), axis=np.array([0, 0, 1.0]), radius=100.0,
               angle=math.pi / 4)
    sol = solve_static(cantilever(Beam("beam", line, 32, sec), tip_force=(0, 0, 600.0)), options=StaticOptions(load_steps=2))
    return _tip(sol)[2], 53.58


def _hub_acceleration():
    L, EI, mu, acc = 1.0, 10.0, 2e-3, 0.05
    sol = solve_static(cantilever(straight_beam(length=L, elements=40, EI=EI, mass=mu)),
                       Inputs(hub_acceleration=(0.0, 0.0, acc)))
    return _tip(sol)[2], -mu * acc * L ** 4 / (8 * EI)


def _gyroscopic():
    """The 1/rev sine part of the root flap moment over 8 quasi-steady azimuths of a stiff blade
    spinning at Omega in a hub pitching at q about the shaft's y axis."""
    R, mu, om, q = 5.0, 10.0, 40.0, 0.2
    system = cantilever(straight_beam("blade", length=R, elements=20, EI=1e9, EI_lag=1e9, GJ=1e8, mass=mu))
    psi = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    my = [solve_static(system, Inputs.from_shaft(om, p, angular_velocity=(0.0, q, 0.0))).joints["hub/blade"].moment[1]
          for p in psi]
    fit = np.linalg.lstsq(np.column_stack([np.ones_like(psi), np.cos(psi), np.sin(psi)]), np.array(my), rcond=None)[0]
    return -fit[2], 2 * om * q * mu * R ** 3 / 3


# ----------------------------------------------------------------------------- steady rotation, modes
def _axial_stretch():
    EA, mu, L, beta_l = 1.0e4, 1.0, 1.0, 1.0
    omega = beta_l * math.sqrt(EA / mu) / L
    system = cantilever(straight_beam(elements=60, EA=EA, GA=1e6, EI=10.0, GJ=10.0, mass=mu))
    sol = solve_static(system, Inputs(rotor_speed=omega))
    return sol.beams["beam"].displacements[-1, 0], math.sin(beta_l) / (beta_l * math.cos(beta_l)) - L


def _flap_frequencies(which: int):
    system = cantilever(straight_beam(elements=40, EA=1e10, GA=1e10, EI=1.0, EI_lag=3.0, GJ=1.0, mass=1.0))
    res = modal_analysis(system, solve_static(system, Inputs(rotor_speed=12.0)), n_modes=8)
    flap = [2 * math.pi * m.frequency_hz for m in res.modes if m.kind == "flap"]
    return flap[which], (13.1702, 37.6031)[which]


def _hinge_frequency(axis, nu2):
    def compute():
        e, omega = 0.1, 20.0
        system = hinged_blade(e=e, axis=axis, length=1.0, elements=24, mass=1.0,
                              section=dict(EI=1e6, EA=1e10, GA=1e10, GJ=1e6))
        mode = modal_analysis(system, solve_static(system, Inputs(rotor_speed=omega)), n_modes=2).modes[0]
        return mode.frequency_hz * 2 * math.pi / omega, math.sqrt(nu2(e))
    return compute


def _kelvin_voigt():
    mu = 2e-3
    beam = straight_beam(elements=20, EI=1.0, EI_lag=3.0, mass=1.0)
    beam.damping = mu
    system = cantilever(beam)
    mode = modal_analysis(system, solve_static(system, Inputs()), n_modes=1).modes[0]
    return mode.damping_ratio, mu * 2 * math.pi * mode.natural_frequency_hz / 2


# ----------------------------------------------------------------------------- aerodynamics
def _sigma() -> float:
    return AIR["blades"] * AIR["chord"] / (math.pi * AIR["R"])


def _hover(inflow="momentum"):
    system = clamped_blade(rotor_air(math.radians(8.0), inflow=inflow))
    sol = solve_static(system, Inputs(rotor_speed=AIR["omega"]))
    return system.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)


def _hover_thrust():
    st = _hover()
    return st.thrust_coefficient, _sigma() * AIR["slope"] / 2 * (math.radians(8.0) / 3 - st.inflow_ratio / 2)


def _hover_torque():
    st = _hover()
    return st.torque_coefficient, _sigma() * AIR["cd0"] / 8 + st.inflow_ratio * st.thrust_coefficient


def _pitt_peters_hover():
    return _hover("pitt_peters").inflow_states[0], _hover().induced_velocity


def _coning():
    theta0 = math.radians(8.0)
    system = hinged_blade(rotor_air(theta0, cd0=0.0, ac_offset=AIR["chord"] / 2))
    sol = solve_static(system, Inputs(rotor_speed=AIR["omega"]))
    st = system.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
    return math.asin(sol.beams["blade"].points[-1, 2] / AIR["R"]), lock_number() * (theta0 / 8 - st.inflow_ratio / 6)


def _flap_damping():
    system = hinged_blade(rotor_air(0.0, cd0=0.0, inflow="none"))
    mode = modal_analysis(system, solve_static(system, Inputs(rotor_speed=AIR["omega"])), n_modes=2).modes[0]
    return mode.damping_ratio, lock_number() / 16


def _forward_flapping():
    from ..analyses.periodic import FlightCondition, PeriodicOptions, solve_periodic
    theta0, lam, mu = math.radians(3.0), 0.01, 0.1
    system = hinged_blade(rotor_air(theta0, cd0=0.0, inflow="none", ac_offset=AIR["chord"] / 2), elements=10)
    cond = FlightCondition.from_advance_ratio(AIR["omega"], mu, AIR["R"], climb_ratio=lam)
    sol = solve_periodic(system, cond, PeriodicOptions(steps_per_revolution=180))
    return sol.outputs.flapping[1], -(8 / 3) * mu * (theta0 - 0.75 * lam) / (1 - mu ** 2 / 2)


def _flap_decay():
    """zeta from the logarithmic decrement of the flap maxima of a free decay (200 steps per
    revolution, rho_inf = 1), the maxima refined by a parabola through three samples."""
    from ..analyses.dynamics import Integrator, TimeOptions
    from ..mechanics.beam import PointLoad
    omega, n = AIR["omega"], 20
    system = hinged_blade(rotor_air(0.0, cd0=0.0, inflow="none"), elements=n)
    tip = PointLoad("blade", n, np.array([0.0, 0.0, 200.0]), np.zeros(3), False)
    integ = Integrator.from_steady(system, Inputs(rotor_speed=omega), [tip], TimeOptions(rho_inf=1.0))
    dt = 2 * math.pi / omega / 200
    integ.step(dt, loads=[PointLoad("blade", n, np.zeros(3), np.zeros(3), False)])
    beta = []
    for _ in range(3 * 200):
        integ.step(dt)
        beta.append(system.hinge_states(integ.x, integ.xdot, integ.q_ref)["hinge"][0])
    beta = np.array(beta)
    zeros = np.where(np.sign(beta[1:]) != np.sign(beta[:-1]))[0]
    peaks = []
    for k0, k1 in zip(zeros[:-1], zeros[1:]):
        j = k0 + 1 + int(np.argmax(np.abs(beta[k0 + 1:k1 + 1])))
        a, b, c = np.abs(beta[j - 1:j + 2])
        peaks.append(b + 0.125 * (a - c) ** 2 / (2 * b - a - c))
    delta = 2 * np.mean(np.log(np.array(peaks[:-1]) / np.array(peaks[1:])))    # maxima half a period apart
    return delta / math.sqrt(4 * math.pi ** 2 + delta ** 2), lock_number() / 16


def _nu2_flap(e):
    return 1.0 + 1.5 * e / (1.0 - e)


def _nu2_lag(e):
    return 1.5 * e / (1.0 - e)


CASES: tuple[Case, ...] = (
    Case("static.tip_force", "static", "tip deflection, small tip force", "w = P L³ / 3 EI",
         "Euler–Bernoulli cantilever", 1e-3, _tip_force, "m", "(T10) – (T13)"),
    Case("static.tip_force_shear", "static", "tip deflection with shear", "w = P L³ / 3 EI + P L / GA",
         "Timoshenko cantilever", 1e-3, _tip_force_shear, "m", "(T5), (T12)"),
    Case("static.elastica", "static", "tip deflection w/L, P L²/EI = 10", "0.81061",
         "Mattiasson (1981), inextensible elastica", 5e-3, _mattiasson, "", "(T1) – (T13)"),
    Case("static.roll_up", "static", "tip position error / L, tip moment π EI / L", "half circle, exact",
         "elastica under a tip moment (exact arc)", 1e-3, _roll_up, "", "(T1) – (T4), (T13)", scale=1.0),
    Case("static.curved_cantilever", "static", "out-of-plane tip deflection, 45° bend", "53.58",
         "Bathe & Bolourchi (1979), converged value (BeamDyn tests)", 1e-2, _bathe_bolourchi, "in", "(T7), (T16)"),
    Case("static.hub_acceleration", "static", "tip deflection under hub acceleration", "w = −μ a L⁴ / 8 EI",
         "d'Alembert load on an Euler–Bernoulli cantilever", 1e-3, _hub_acceleration, "m", "(T35)"),
    Case("steady.gyroscopic_moment", "steady", "sin ψ part of the root flap reaction −M_y, pitch rate 0.2 rad/s",
         "2 Ω q I_β, I_β = μ R³ / 3", "gyroscopic flap moment (Johnson, Rotorcraft Aeromechanics)", 1e-2, _gyroscopic,
         "N m", "(T34), (T36)"),
    Case("steady.axial_stretch", "steady", "tip stretch of a spinning rod, βL = 1",
         "u = sin βx / (β cos βL) − x", "linear elastic rod, exact", 1e-3, _axial_stretch, "m", "(T8), (T14)"),
    Case("modes.rotating_flap_1", "modes", "1st flap frequency, λ = 12", "13.1702",
         "Wright et al. (1982), rotating uniform cantilever", 1e-2, lambda: _flap_frequencies(0), "rad/s", "(T50)"),
    Case("modes.rotating_flap_2", "modes", "2nd flap frequency, λ = 12", "37.6031",
         "Wright et al. (1982), rotating uniform cantilever", 1e-2, lambda: _flap_frequencies(1), "rad/s", "(T50)"),
    Case("modes.flap_hinge", "modes", "flap frequency, hinge offset e = 0.1", "ν² = 1 + 3e / 2(1 − e)",
         "Johnson, Helicopter Theory, Sec. 9.2", 5e-3, _hinge_frequency((0.0, 1.0, 0.0), _nu2_flap), "/rev", "(T23)"),
    Case("modes.lag_hinge", "modes", "lag frequency, hinge offset e = 0.1", "ν² = 3e / 2(1 − e)",
         "Johnson, Helicopter Theory, Sec. 9.3", 5e-3, _hinge_frequency((0.0, 0.0, 1.0), _nu2_lag), "/rev", "(T23)"),
    Case("modes.structural_damping", "modes", "1st mode damping ratio, μ = 2e-3 s", "ζ = μ ω / 2",
         "Kelvin–Voigt beam (Clough & Penzien, Sec. 12-5)", 2e-2, _kelvin_voigt, "", "(T32), (T33)"),
    Case("aero.hover_thrust", "steady", "hover C_T, 8° collective", "C_T = (σa/2)(θ0/3 − λ/2)",
         "blade-element momentum theory (Johnson 2.5)", 1e-2, _hover_thrust, "", "(T37) – (T41)"),
    Case("aero.hover_torque", "steady", "hover C_Q, 8° collective", "C_Q = σ c_d0 / 8 + λ C_T",
         "profile plus induced power (Johnson 2.6)", 2e-2, _hover_torque, "", "(T39), (T41)"),
    Case("aero.pitt_peters_hover", "steady", "Pitt–Peters v_0 in hover", "momentum inflow v_i",
         "Pitt & Peters (1981): L_00 = 1 / 2V_T", 1e-9, _pitt_peters_hover, "m/s", "(T42) – (T44)"),
    Case("aero.coning", "steady", "coning of a hinged rigid blade, 8°", "β0 = γ (θ0/8 − λ/6)",
         "Johnson, Helicopter Theory, Sec. 5.2", 2e-2, _coning, "rad", "(T23), (T39)"),
    Case("aero.flap_damping", "modes", "flap damping ratio of a hinged blade", "ζ = γ / 16",
         "Johnson, Helicopter Theory, Sec. 5.1", 3e-2, _flap_damping, "", "(T39), (T50)"),
    Case("time.flap_decay", "time", "flap damping ratio from a free decay", "ζ = γ / 16",
         "Johnson, Helicopter Theory, Sec. 5.1", 3e-2, _flap_decay, "", "(T39), (T51), (T52)", slow=True),
    Case("periodic.flapping_1c", "periodic", "β1c of a hinged rigid blade, μ = 0.1",
         "β1c = −(8/3) μ (θ0 − 3λ/4) / (1 − μ²/2)", "Johnson, Helicopter Theory, Sec. 5.4", 2e-2,
         _forward_flapping, "rad", "(T53), (T54)", slow=True),
)


def case(key: str) -> Case:
    """The case named ``key``."""
    for c in CASES:
        if c.key == key:
            return c
    raise KeyError(key)
