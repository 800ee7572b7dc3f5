"""Periodic steady state in steady flight (issue 28 item 3): shooting with
Newton on the one-revolution map of the time integrator.

References: W. Johnson, *Helicopter Theory* (Dover 1994) Secs. 5.1-5.4 and
*Rotorcraft Aeromechanics* (2013) Sec. 6 (flap equation of a rigid blade
hinged on the axis in forward flight, its harmonic solution); the
integrator itself (a long time run) for the periodic state; Floquet theory
for the monodromy's eigenvalues.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from testkit import straight_beam

from bearingless_ros.analyses.dynamics import Integrator
from bearingless_ros.analyses.periodic import (FlightCondition, PeriodicError, PeriodicOptions, Revolution,
                                               solve_periodic)
from bearingless_ros.analyses.rotor_outputs import fourier
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.aerodynamics import AeroBeam, Aerodynamics, Airfoil
from bearingless_ros.mechanics.connections import Hinge, PitchLink, PointRef
from bearingless_ros.mechanics.system import StructuralSystem

RHO = 1.225          # kg/m^3
R = 5.0              # m
CHORD = 0.3          # m
SLOPE = 5.73         # 1/rad
OMEGA = 40.0         # rad/s
MASS = 10.0          # kg/m
RIGID = dict(EI=1e9, EA=1e12, GA=1e12, GJ=1e9)     # practically rigid (first bending mode ~500/rev)
HORN = 0.2           # m


def hinged_blade(theta0: float, elements: int = 10, spring: float = 0.0, inflow: str = "none") -> StructuralSystem:
    """A rigid uniform blade (MASS kg/m, no rotary inertia) from the shaft
    (e = 0) to R on a flap hinge about hub y (optionally a spring), fixed
    pitch ``theta0`` (the aerodynamic twist of every station), linear lift
    (stall at 1.5 rad: never reached), no drag, the three-quarter chord on
    the reference line (``ac_offset = c/2``: the coned blade's spin about its
    own span, Omega sin beta, then moves no point the angle of attack is
    taken at, as in the classical theory)."""
    aero = Aerodynamics(RHO, (AeroBeam("blade", (0.0, R), (CHORD, CHORD), (theta0, theta0), (CHORD / 2, CHORD / 2),
                                       Airfoil(SLOPE, 0.0, 0.0, 0.0, 1.5)),), inflow=inflow, blades=4)
    b = straight_beam("blade", length=R, elements=elements, mass=MASS, **RIGID)
    return StructuralSystem([b], hinges=[Hinge("flap", PointRef("blade", 0), None, axis=np.array([0.0, 1.0, 0.0]),
                                               stiffness=spring)], aerodynamics=aero)


def lock_number() -> float:
    """gamma = rho a c R^4 / I_beta, I_beta = m R^3 / 3."""
    return RHO * SLOPE * CHORD * R ** 4 / (MASS * R ** 3 / 3.0)


def elastic_blade(damping: float = 0.006, elements: int = 6) -> StructuralSystem:
    """A soft blade (flap ~1.1/rev, lag ~1.5/rev) on a feathering hinge at
    the shaft, its pitch held by a pitch link (horn 0.2 m along +y,
    1e6 N/m, 2e3 N s/m) to the swashplate, stiffness-proportional damping
    ``damping`` (s), momentum inflow of 4 blades, stall at 0.3 rad, drag:
    every kind of unknown (beam, hinge, link, inflow) in a small model."""
    aero = Aerodynamics(RHO, (AeroBeam("blade", (0.0, R), (CHORD, CHORD), (0.1, 0.1), (0.0, 0.0),
                                       Airfoil(SLOPE, 0.0, 0.01, 0.0, 0.3)),), inflow="momentum", blades=4)
    b = straight_beam("blade", length=R, elements=elements, mass=MASS, EI=2e4, EI_lag=2e5, EA=1e8, GA=1e8, GJ=2e3,
                      i22=0.002, i33=0.02)
    b.damping = damping
    link = PitchLink("pitch_link", PointRef("blade", 0), horn_arm=np.array([0.0, HORN, 0.0]),
                     swashplate_point=np.array([0.0, HORN, -0.3]), stiffness=1e6, damping=2e3)
    return StructuralSystem([b], hinges=[Hinge("feather", PointRef("blade", 0), None, axis=np.array([1.0, 0.0, 0.0]))],
                            pitch_links=[link], aerodynamics=aero)


FORWARD = FlightCondition.from_advance_ratio(OMEGA, 0.25, R, collective=0.03, cyclic_cos=0.01, cyclic_sin=-0.04)


def _scaled(system, x, xdot):
    return np.concatenate([x / system.col_scale, xdot / (system.col_scale * OMEGA)])


# ----------------------------------------------------------------------------- the linearisation
def test_revolution_tangent_matches_finite_differences_of_the_map():
    """``Revolution.tangent`` (the product of the steps' exact
    linearisations, the monodromy times a vector) equals central
    differences of the one-revolution map (36 steps, the elastic blade in
    forward flight with cyclic pitch, a random direction of size 1e-5 of
    the state) within 2e-5 of its size.  Leaving out the step's direct
    dependence on x_n, -((1 - a_f)/a_f) dx_n, gives errors of order 1."""
    sys_ = elastic_blade()
    opts = PeriodicOptions(steps_per_revolution=36)
    st = solve_static(sys_, FORWARD.inputs_at(0.0))
    q = sys_.full_chart(st.q_ref).copy()
    base = Revolution(sys_, FORWARD, st.x, np.zeros(sys_.n), q, [], opts)
    x0, xd0 = base.end                              # a start on the way to the periodic state
    rev = Revolution(sys_, FORWARD, x0, xd0, q, [], opts)
    z = _scaled(sys_, x0, xd0)
    v = np.random.default_rng(3).normal(size=z.size)
    v *= 1e-5 * np.linalg.norm(z) / np.linalg.norm(v)
    s, n = np.concatenate([sys_.col_scale, sys_.col_scale * OMEGA]), sys_.n
    ends = []
    for sign in (1.0, -1.0):
        zz = (z + sign * v) * s
        r = Revolution(sys_, FORWARD, zz[:n], zz[n:], q, [], opts)
        ends.append(_scaled(sys_, *r.end))
    fd = (ends[0] - ends[1]) / 2.0
    tangent = rev.tangent(v)
    assert np.linalg.norm(tangent - fd) <= 2e-5 * np.linalg.norm(fd)


@pytest.mark.validation
def test_hinged_blade_floquet_multipliers_are_the_flap_damping():
    """Hover, rigid blade hinged on the axis, zero pitch, frozen inflow: the
    flap equation beta'' + (gamma/8) beta' + beta = 0 (Johnson 5.1) has the
    Floquet multipliers exp(2 pi (-zeta +- i sqrt(1 - zeta^2))), zeta =
    gamma/16; the leading pair of the monodromy (``floquet``, 144 steps per
    revolution) matches them within 1 % in modulus and 0.01 rad in phase."""
    sys_ = hinged_blade(0.0)
    sol = solve_periodic(sys_, FlightCondition(OMEGA), PeriodicOptions(steps_per_revolution=144, floquet=4))
    assert sol.report.converged
    zeta = lock_number() / 16
    ref = np.exp(2 * math.pi * complex(-zeta, math.sqrt(1 - zeta ** 2)))
    lead = sol.report.floquet_multipliers
    flap = lead[np.argmin(np.abs(lead - ref))]
    assert abs(flap) == pytest.approx(abs(ref), rel=1e-2)
    assert abs(np.angle(flap) - np.angle(ref)) < 1e-2
    assert sol.report.largest_floquet_multiplier < 1.0


# ----------------------------------------------------------------------------- the periodic state
def test_periodic_state_is_the_end_of_a_long_time_run():
    """The elastic blade at mu = 0.25 with collective and cyclic pitch (72
    steps per revolution): the periodic state equals the state a time run
    from the steady state at azimuth 0 reaches after 60 revolutions with the
    same step (the slowest Floquet multiplier, ~0.74, leaves ~1e-8 of the
    start's error) within 1e-6 of the state (scaled unknowns and rates), and
    the tip's harmonics 0..4P and the pitch-link tension's over that 60th
    revolution equal the periodic solution's within 1e-6 of their largest."""
    sys_ = elastic_blade()
    N = 72
    opts = PeriodicOptions(steps_per_revolution=N)
    sol = solve_periodic(sys_, FORWARD, opts)
    assert sol.report.converged and sol.report.periodicity_error < 1e-8
    st = solve_static(sys_, FORWARD.inputs_at(0.0))
    integ = Integrator(sys_, st.x, np.zeros(sys_.n), st.q_ref, FORWARD.inputs_at(0.0), [], 0.0, opts.time)
    dt = FORWARD.period / N
    integ.run(dt, 59 * N)
    xs, xds = [integ.x.copy()], [integ.xdot.copy()]
    for _ in range(N):
        integ.run(dt, 1)
        xs.append(integ.x.copy())
        xds.append(integ.xdot.copy())
    z_long, z_per = _scaled(sys_, xs[-1], xds[-1]), _scaled(sys_, sol.x0, sol.xdot0)
    assert np.linalg.norm(z_long - z_per) <= 1e-6 * np.linalg.norm(z_per)
    tip = sys_.layout("blade").point_cols[6][0:3]
    c_long, s_long = fourier(np.array(xs)[:N, tip], 4)
    out = sol.outputs
    for k, comp in enumerate("xyz"):
        i = out.index(f"tip/blade/{comp}")
        scale = np.abs(np.concatenate([out.cos[i], out.sin[i]])).max()
        assert np.abs(c_long[k] - out.cos[i, :5]).max() <= 1e-6 * scale
        assert np.abs(s_long[k] - out.sin[i, :5]).max() <= 1e-6 * scale
    tension = [sys_.pitch_link_states(x, xd, FORWARD.inputs_at(2 * math.pi * j / N), integ.q_ref)["pitch_link"]
               ["tension"] for j, (x, xd) in enumerate(zip(xs[:N], xds[:N]))]
    c_t, s_t = fourier(np.array(tension)[:, None], 4)
    i = out.index("pitch_link/pitch_link/tension")
    scale = np.abs(np.concatenate([out.cos[i], out.sin[i]])).max()
    assert np.abs(c_t[0] - out.cos[i, :5]).max() <= 1e-6 * scale
    assert np.abs(s_t[0] - out.sin[i, :5]).max() <= 1e-6 * scale


def test_hover_periodic_state_is_the_steady_state():
    """Hover with momentum inflow and collective pitch: nothing depends on
    azimuth, so the periodic state is the steady solve's (1e-8 of the state)
    at rest in the rotating frame (rates 1e-8 of Omega times the state), and
    the tip's harmonics 1P..4P vanish (1e-9 m)."""
    sys_ = elastic_blade()
    cond = FlightCondition(OMEGA, collective=0.05)
    sol = solve_periodic(sys_, cond, PeriodicOptions(steps_per_revolution=36))
    steady = solve_static(sys_, cond.inputs_at(0.0))
    a, b = sol.x0 / sys_.col_scale, steady.x / sys_.col_scale
    assert np.linalg.norm(a - b) <= 1e-8 * np.linalg.norm(b)
    assert np.linalg.norm(sol.xdot0 / sys_.col_scale) <= 1e-8 * OMEGA * np.linalg.norm(b)
    i = sol.outputs.index("tip/blade/z")
    assert np.abs(sol.outputs.cos[i, 1:]).max() < 1e-9 and np.abs(sol.outputs.sin[i, 1:]).max() < 1e-9


# ----------------------------------------------------------------------------- validation: rigid flapping
THETA0, LAMBDA = math.radians(3.0), 0.01


def flap_closed_form(mu: float) -> tuple[float, float, float]:
    """Rigid blade hinged on the axis (nu = 1), untwisted, uniform inflow
    lambda, no cyclic, harmonic balance to the first harmonic (Johnson
    5.4)::

        beta_0  = gamma (theta0 (1 + mu^2) / 8 - lambda / 6)
        beta_1c = -(8/3) mu (theta0 - (3/4) lambda) / (1 - mu^2 / 2)
        beta_1s = -(4/3) mu beta_0 / (1 + mu^2 / 2)

    (air from azimuth 180 deg, blade advancing at 90 deg, flap up
    positive: the disc tilts back and towards the advancing side)."""
    b0 = lock_number() * (THETA0 * (1 + mu ** 2) / 8 - LAMBDA / 6)
    return b0, -(8 / 3) * mu * (THETA0 - 0.75 * LAMBDA) / (1 - mu ** 2 / 2), -(4 / 3) * mu * b0 / (1 + mu ** 2 / 2)


def flap_harmonic_balance(mu: float, harmonics: int = 6) -> tuple[float, float, float]:
    """The same flap equation (Johnson 5.1, no reverse-flow correction)::

        beta'' + beta = (gamma/2) [theta0 A - lambda B - beta' C - mu beta cos(psi) B]
        A = 1/4 + (2/3) mu sin + (1/2) mu^2 sin^2,  B = 1/3 + (1/2) mu sin,  C = 1/4 + (1/3) mu sin

    (the span integrals of r u_T^2, r u_T and r^2 u_T, u_T = r + mu sin psi)
    solved with harmonics 0..6P by collocation at 64 azimuths; the closed
    form is its truncation to 1P, whose beta_1s leaves out the 2P flapping
    that the mu terms feed back (1.7 % at mu = 0.2, 3.7 % at 0.3)."""
    M, n = 64, np.arange(1, harmonics + 1)
    psi = 2 * np.pi * np.arange(M) / M
    s, c = np.sin(psi), np.cos(psi)
    A, B, C = 0.25 + 2 * mu * s / 3 + 0.5 * mu ** 2 * s ** 2, 1 / 3 + 0.5 * mu * s, 0.25 + mu * s / 3
    f = np.column_stack([np.ones(M)] + [np.cos(k * psi) for k in n] + [np.sin(k * psi) for k in n])
    fd = np.column_stack([np.zeros(M)] + [-k * np.sin(k * psi) for k in n] + [k * np.cos(k * psi) for k in n])
    fdd = np.column_stack([np.zeros(M)] + [-k * k * np.cos(k * psi) for k in n] + [-k * k * np.sin(k * psi) for k in n])
    g = lock_number()
    lhs = fdd + f + 0.5 * g * (C[:, None] * fd + mu * (c * B)[:, None] * f)
    coef = np.linalg.lstsq(lhs, 0.5 * g * (THETA0 * A - LAMBDA * B), rcond=None)[0]
    return coef[0], coef[1], coef[1 + harmonics]


@pytest.mark.parametrize("mu", [0.1, 0.2, 0.3])
@pytest.mark.validation
def test_rigid_hinged_blade_flapping_in_forward_flight_matches_the_flap_equation(mu):
    """Rigid blade hinged on the axis (10 elements), 3 deg pitch, uniform
    inflow lambda = 0.01 (inflow `none`, the hub climbing at lambda Omega R),
    advance ratio mu, 180 steps per revolution: the tip flap angle's beta_0,
    beta_1c and beta_1s match the closed form (``flap_closed_form``) within
    2 % (measured: beta_0 -0.3 %, beta_1c +0.4..+0.7 %; beta_1s +0.8 % at
    mu = 0.1), beta_1s at mu = 0.2 and 0.3 the harmonic solution of the same
    equation (``flap_harmonic_balance``; measured +0.7 %, +1.4 %; the
    closed form's own truncation is 1.7 % and 3.7 % there) within 2 %.  The
    remaining differences are what the model has and the equation leaves
    out (angles not small: arctangent angle of attack, cos beta, sin beta;
    the reverse-flow region; the 10-strip quadrature)."""
    sys_ = hinged_blade(THETA0)
    sol = solve_periodic(sys_, FlightCondition.from_advance_ratio(OMEGA, mu, R, climb_ratio=LAMBDA),
                         PeriodicOptions(steps_per_revolution=180))
    assert sol.report.converged
    b0, b1c, b1s = sol.outputs.flapping
    r0, r1c, r1s = flap_closed_form(mu)
    assert b0 == pytest.approx(r0, rel=2e-2)
    assert b1c == pytest.approx(r1c, rel=2e-2)
    assert b1c < 0 and b1s < 0              # back and towards the advancing side
    if mu <= 0.1:
        assert b1s == pytest.approx(r1s, rel=2e-2)
    assert b1s == pytest.approx(flap_harmonic_balance(mu)[2], rel=2e-2)
    # the tip's flap angle is the hinge angle (about +y: flap up is negative) but for the blade's
    # bending (~3e-6 of it)
    i = sol.outputs.index("hinge/flap/angle")
    assert sol.outputs.cos[i, 1] == pytest.approx(-b1c, rel=1e-4)


# ----------------------------------------------------------------------------- outputs
def test_rotor_hub_loads_are_the_sum_of_the_blades():
    """The rotor's shaft-frame hub loads (``rotor/...``) at each azimuth equal
    the sum over 4 blades, 90 deg apart, of one blade's hub load turned into
    the shaft frame at its own azimuth (72 samples: blade k is the sample 18 k
    further on), to 1e-9 of the largest; a blade on a flap spring (1e4 N m/rad)
    puts on the hub, about its hinge axis, the spring moment k phi
    (``hub_load/my``, phi the hinge angle) to 1e-6 (the solver holds the
    hinge point on the axis to ~1e-9 m, against 200 kN of centrifugal force).
    """
    k = 1e4
    sys_ = hinged_blade(THETA0, spring=k)
    N = 72
    sol = solve_periodic(sys_, FlightCondition.from_advance_ratio(OMEGA, 0.2, R, climb_ratio=LAMBDA),
                         PeriodicOptions(steps_per_revolution=N))
    out = sol.outputs
    h = np.column_stack([out.series(f"hub_load/{c}") for c in ("fx", "fy", "fz", "mx", "my", "mz")])[:N]
    psi = out.azimuth[:N]
    total = np.zeros((N, 6))
    for b in range(4):
        j = (np.arange(N) + 18 * b) % N
        c, s = np.cos(psi[j]), np.sin(psi[j])
        for off in (0, 3):
            total[:, off] += c * h[j, off] - s * h[j, off + 1]
            total[:, off + 1] += s * h[j, off] + c * h[j, off + 1]
            total[:, off + 2] += h[j, off + 2]
    rotor = np.column_stack([out.series(f"rotor/{c}") for c in ("fx", "fy", "fz", "mx", "my", "mz")])[:N]
    assert np.abs(rotor - total).max() <= 1e-9 * np.abs(total).max()
    phi = out.series("hinge/flap/angle")
    assert np.abs(out.series("hub_load/my") - k * phi).max() <= 1e-6 * np.abs(k * phi).max()


def test_fourier_coefficients_of_a_trigonometric_polynomial_are_exact():
    """``fourier`` of 3 - 2 cos psi + 0.5 sin 2 psi + 0.1 cos 5 psi sampled at
    24 azimuths returns exactly those coefficients (1e-14)."""
    psi = 2 * np.pi * np.arange(24) / 24
    f = 3 - 2 * np.cos(psi) + 0.5 * np.sin(2 * psi) + 0.1 * np.cos(5 * psi)
    cos, sin = fourier(f[:, None], 6)
    assert np.allclose(cos[0], [3, -2, 0, 0, 0, 0.1, 0], atol=1e-14)
    assert np.allclose(sin[0], [0, 0, 0.5, 0, 0, 0, 0], atol=1e-14)


def test_controls_need_pitch_links():
    """Pitch controls on a model without pitch links are one error line."""
    with pytest.raises(PeriodicError, match="pitch_links"):
        solve_periodic(hinged_blade(THETA0), FlightCondition(OMEGA, collective=0.1))
