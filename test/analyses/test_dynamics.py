"""Rotating dynamics (issue 4): steady rotation, modes, time integration.

References and tolerances are stated per test.  Beams are unit-free unless
stated (L = 1 m, EI = 1 N m^2, mu = 1 kg/m), so frequencies are the
nondimensional ones of the literature.
"""
import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import IntegrationError, Integrator, TimeOptions
from bearingless_ros.analyses.energy import mechanical_energy, snubber_dissipation
from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Hinge, Joint, PointRef, Snubber
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from testkit import ROOT, straight_beam


def _cantilever(N=20, **kw):
    b = straight_beam(elements=N, **kw)
    return StructuralSystem([b], [Joint("hub/beam", PointRef("beam", 0), role="hub")])


# ---------------------------------------------------------------- steady rotation
@pytest.mark.parametrize("beta_L", [0.5, 1.0])
@pytest.mark.validation
def test_rotating_axial_stretch(beta_L):
    """Rod spinning about an axis through its root, no bending:
    u(x) = sin(beta x) / (beta cos(beta L)) - x with beta^2 = rho Omega^2 / E
    (linear elastic, exact for any stretch).  Within 0.1 % of the tip value,
    60 elements."""
    EA, mu, L = 1.0e4, 1.0, 1.0
    omega = beta_L * np.sqrt(EA / mu) / L
    system = _cantilever(N=60, EA=EA, GA=1e6, EI=10.0, GJ=10.0, mass=mu)
    sol = solve_static(system, Inputs(rotor_speed=omega))
    assert sol.report.converged, sol.report.summary()
    b = sol.beams["beam"]
    beta = beta_L / L
    exact = np.sin(beta * b.s) / (beta * np.cos(beta * L)) - b.s
    assert np.abs(b.displacements[:, 0] - exact).max() < 1e-3 * exact[-1]
    assert np.abs(b.displacements[:, 1:]).max() < 1e-12


# Rotating uniform cantilever, root on the axis, flap (out of plane) modes:
# lambda = Omega sqrt(rho A L^4 / EI) -> mu = omega sqrt(rho A L^4 / EI)
# (Wright et al. 1982; Hodges & Rutkowski 1981).
ROTATING_FLAP = {0.0: (3.5160, 22.0345), 6.0: (7.3604, 26.8091), 12.0: (13.1702, 37.6031)}


@pytest.mark.parametrize("lam", sorted(ROTATING_FLAP))
@pytest.mark.validation
def test_rotating_cantilever_flap_frequencies(lam):
    """First two flap frequencies within 1 % (40 elements, inextensible,
    no rotary inertia)."""
    system = _cantilever(N=40, EA=1e10, GA=1e10, EI=1.0, EI_lag=3.0, GJ=1.0, mass=1.0)
    sol = solve_static(system, Inputs(rotor_speed=lam))
    res = modal_analysis(system, sol, n_modes=8)
    flap = [2 * np.pi * m.frequency_hz for m in res.modes if m.kind == "flap"]
    assert len(flap) >= 2
    assert flap[0] == pytest.approx(ROTATING_FLAP[lam][0], rel=1e-2)
    assert flap[1] == pytest.approx(ROTATING_FLAP[lam][1], rel=1e-2)
    assert all(abs(m.damping_ratio) < 1e-8 for m in res.modes)   # no damping: pure imaginary


@pytest.mark.validation
def test_rotating_lag_frequency_follows_southwell():
    """Lag of a uniform rotating cantilever with EI_lag = EI_flap: omega_lag^2
    = omega_flap^2 - Omega^2 exactly for the rotating string-beam (the lag
    plane sees the centrifugal softening Omega^2); within 0.5 %."""
    system = _cantilever(N=40, EA=1e10, GA=1e10, EI=1.0, GJ=1.0, mass=1.0)
    Om = 6.0
    res = modal_analysis(system, solve_static(system, Inputs(rotor_speed=Om)), n_modes=4)
    lag = [2 * np.pi * m.frequency_hz for m in res.modes if m.kind == "lag"][0]
    flap = [2 * np.pi * m.frequency_hz for m in res.modes if m.kind == "flap"][0]
    assert lag == pytest.approx(np.sqrt(flap**2 - Om**2), rel=5e-3)


# ---------------------------------------------------------------- time domain
def _zero_crossing_frequency(t, y):
    z = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tz = t[z] - y[z] * (t[z + 1] - t[z]) / (y[z + 1] - y[z])
    return (len(tz) - 1) / (tz[-1] - tz[0])


@pytest.mark.parametrize("omega,rho", [(0.0, 1.0), (0.0, 0.8), (6.0, 0.8)])
def test_free_vibration_frequency_matches_modal(omega, rho):
    """Start on the first flap mode (amplitude 1e-5 L: linear); the frequency
    read from 20 periods of tip motion (zero crossings) equals the modal one
    within 0.5 % (the scheme's period error at 100 steps/period is ~3e-4)."""
    system = _cantilever(N=20, EA=1e6, GA=1e6, EI=1.0, EI_lag=3.0, GJ=1.0, mass=1.0, i22=1e-4, i33=1e-4)
    sol = solve_static(system, Inputs(rotor_speed=omega))
    mode = [m for m in modal_analysis(system, sol, n_modes=4).modes if m.kind == "flap"][0]
    eps = 1e-5
    integ = Integrator(system, sol.x + eps * mode.vector.real, eps * (mode.eigenvalue * mode.vector).real,
                       sol.q_ref, sol.inputs, options=TimeOptions(rho_inf=rho))
    dt = 1.0 / mode.frequency_hz / 100
    col = system.layout("beam").point_cols[20][2]
    t, w = [], []
    for _ in range(2000):
        integ.step(dt)
        t.append(integ.t)
        w.append(integ.x[col] - sol.x[col])
    f = _zero_crossing_frequency(np.array(t), np.array(w))
    assert f == pytest.approx(mode.frequency_hz, rel=5e-3)


def _release(system, P, N, dt, steps, rho, tau):
    """Static deflection under a tip force P, released by a cosine ramp over
    tau (a consistent start: nothing moves at t = 0 and the load rate is 0)."""
    system.set_point_loads([PointLoad("beam", N, P)])
    sol = solve_static(system)
    integ = Integrator(system, sol.x, np.zeros(system.n), sol.q_ref, loads=[PointLoad("beam", N, P)],
                       options=TimeOptions(rho_inf=rho, tolerance=1e-11))
    for k in range(steps):
        t = (k + 1) * dt
        w = 0.5 * (1.0 + np.cos(np.pi * min(t, tau) / tau))
        integ.step(dt, loads=[PointLoad("beam", N, w * P)])
        yield k, integ


@pytest.mark.validation
def test_energy_is_conserved_without_dissipation():
    """rho_inf = 1 (implicit midpoint), no damping, non-rotating: after the
    release the mechanical energy (strain + kinetic, formulation F1) drifts by
    less than 0.1 % over 20 periods.  Tip amplitude 2 % of L, slenderness
    L/r = 100.  (The midpoint rule conserves energy exactly only for linear
    systems; its nonlinear drift grows with amplitude and axial stiffness,
    which is why the default rho_inf is 0.8.)"""
    system = _cantilever(N=20, EA=1e4, GA=1e4, EI=1.0, EI_lag=2.0, GJ=1.0, mass=1.0, i22=1e-3, i33=1e-3)
    f1 = modal_analysis(system, solve_static(system), n_modes=1).modes[0].frequency_hz
    T = 1.0 / f1
    spp = 50
    energies = []
    for k, integ in _release(system, np.array([0.0, 0.0, 0.06]), 20, T / spp, 21 * spp, 1.0, T / 2):
        if (k + 1) * T / spp >= T / 2:
            energies.append(mechanical_energy(system, integ.x))
    e = np.array(energies)
    assert np.abs(e - e[0]).max() < 1e-3 * e[0]


def test_time_integration_is_second_order():
    """Halving dt divides the error of the tip displacement at t = 2 T by ~4
    (observed ratios within [3.5, 4.5]); reference: dt / 32.  Default
    rho_inf = 0.8."""
    system = _cantilever(N=10, EA=1e4, GA=1e4, EI=1.0, EI_lag=2.0, GJ=1.0, mass=1.0, i22=1e-3, i33=1e-3)
    T = 1.0 / modal_analysis(system, solve_static(system), n_modes=1).modes[0].frequency_hz
    col = system.layout("beam").point_cols[10][2]
    tips = {}
    for div in (20, 40, 80, 640):
        dt = T / div
        for _, integ in _release(system, np.array([0.0, 0.0, 0.2]), 10, dt, 2 * div, 0.8, T / 2):
            pass
        tips[div] = integ.x[col]
    err = [abs(tips[d] - tips[640]) for d in (20, 40, 80)]
    ratios = [err[0] / err[1], err[1] / err[2]]
    assert all(3.5 < r < 4.5 for r in ratios), (err, ratios)


@pytest.mark.validation
def test_snubber_damper_dissipates_at_its_rate():
    """Two cantilevers joined at their tips by a snubber whose points are 0.1 m
    apart (offset arm): the mechanical energy lost after release equals the
    time integral of the damper power du_obj . C du_obj (Eq. 14) within 0.1 %
    at 200 steps per period."""
    kw = dict(elements=10, EA=1e4, GA=1e4, GJ=1.0, mass=1.0, i22=1e-3, i33=1e-3)
    a = straight_beam("beam", EI=1.0, **kw)
    c = straight_beam("c", EI=2.0, start=(0, 0.1, 0), **kw)
    sn = Snubber("s", PointRef("beam", 10), PointRef("c", 10), k_u=np.array([1.0, 2.0, 5.0]),
                 c_u=np.array([0.3, 0.4, 0.5]), k_theta=np.array([0.1, 0.1, 0.1]),
                 c_theta=np.array([0.001, 0.001, 0.001]))
    system = StructuralSystem([a, c], [Joint("hub/beam", PointRef("beam", 0), role="hub"),
                                       Joint("hub/c", PointRef("c", 0), role="hub")], [sn])
    T = 1.0 / modal_analysis(system, solve_static(system), n_modes=1).modes[0].frequency_hz
    spp = 200
    dt = T / spp
    E, Pd = [], []
    for k, integ in _release(system, np.array([0.0, 0.005, 0.02]), 10, dt, 4 * spp, 0.8, T / 2):
        if (k + 1) * dt >= T / 2:
            E.append(mechanical_energy(system, integ.x))
            Pd.append(snubber_dissipation(system, integ.x, integ.xdot))
    lost = E[0] - E[-1]
    dissipated = np.trapezoid(Pd, dx=dt)
    assert lost > 0.2 * E[0]           # the damper does take out energy
    assert lost == pytest.approx(dissipated, rel=1e-3)


def test_steady_state_stays_steady():
    """Time stepping from the steady state at constant speed changes nothing
    (frame-a rates vanish): 50 steps, state unchanged to 1e-9 (scaled)."""
    system, _, options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    integ = Integrator.from_steady(system, Inputs(rotor_speed=44.506), loads=system.point_loads,
                                   static_options=options)
    x0 = integ.x.copy()
    for _ in range(50):
        integ.step(3.92e-4)
    assert np.abs((integ.x - x0) / system.col_scale).max() < 1e-9


@pytest.mark.validation
def test_spin_up_torque_equals_inertia_times_acceleration():
    """A stiff blade spun up with angular acceleration alpha, which rises
    smoothly (over 12 lag periods) to a constant value: the hub reaction
    moment about z equals the inertial torque alpha int mu r^2 dr =
    alpha mu L^3 / 3 (root on the axis) within 1 %.  Checks the Euler
    (angular acceleration) terms of a time-varying rotor speed."""
    mu, L = 2.0, 1.0
    system = _cantilever(N=10, EA=1e8, GA=1e8, EI=1e5, GJ=1e5, mass=mu)
    integ = Integrator.from_steady(system, Inputs(rotor_speed=0.0), options=TimeOptions(rho_inf=0.8))
    alpha, tau, dt = 2.0, 0.1, 5e-4

    def speed(t):     # alpha(t) = alpha (1 - cos(pi t / tau)) / 2 up to tau, then alpha
        if t <= tau:
            return alpha * (t / 2 - tau / (2 * np.pi) * np.sin(np.pi * t / tau))
        return alpha * (tau / 2 + (t - tau))
    for k in range(600):
        integ.step(dt, inputs=Inputs(rotor_speed=speed((k + 1) * dt)))
    lam = integ.x[system.joint_cols[0]]
    assert lam[5] == pytest.approx(alpha * mu * L**3 / 3, rel=1e-2)   # reaction moment on the blade


# A practically rigid blade (1 kg/m, L = 1 m) from the hub centre, coned up by BETA and lagged back by
# ZETA (built into its geometry), on a feathering hinge about hub x with a spring K: the coupling of
# spin acceleration and centrifugal force into pitch that a spin-up sets off on a coned blade.
FEATHER_BETA, FEATHER_ZETA, FEATHER_K = 0.15, -0.05, 10.0      # rad, rad, N m/rad


def _feathering_blade(damping=0.0, elements=40):
    e = np.array([np.cos(FEATHER_BETA) * np.cos(FEATHER_ZETA), np.cos(FEATHER_BETA) * np.sin(FEATHER_ZETA),
                  np.sin(FEATHER_BETA)])
    b = straight_beam("blade", length=1.0, elements=elements, direction=e, EI=1e6, EA=1e10, GA=1e10, GJ=1e6,
                      mass=1.0)
    return StructuralSystem([b], hinges=[Hinge("feather", PointRef("blade", 0), None,
                                               axis=np.array([1.0, 0.0, 0.0]), stiffness=FEATHER_K,
                                               damping=damping)])


def _feathering_moment(theta, omega, omega_dot):
    """Hand reference: moment about the feathering axis (hub x) of the
    centrifugal and spin-acceleration (Euler) loads ``mu Omega^2 (x, y, 0)``
    and ``mu Omega_dot (y, -x, 0)`` on the straight blade ``p = s e'``, ``e' =
    Rx(theta) e``: ``M_x = -int p_z f_y ds = -(mu L^3 / 3) e'_z (Omega^2 e'_y -
    Omega_dot e'_x)``.  A blade coned up (e'_z > 0) and lagged back (e'_y < 0)
    is pitched nose up by both; a spin-up's backward inertial load acts above
    the axis."""
    e = np.array([np.cos(FEATHER_BETA) * np.cos(FEATHER_ZETA), np.cos(FEATHER_BETA) * np.sin(FEATHER_ZETA),
                  np.sin(FEATHER_BETA)])
    c, s = np.cos(theta), np.sin(theta)
    ex, ey, ez = e[0], e[1] * c - e[2] * s, e[1] * s + e[2] * c
    return -ez * (omega ** 2 * ey - omega_dot * ex) / 3.0


def _feathering_angle(omega, omega_dot):
    """Hand reference: the equilibrium ``K theta = M_x(theta)``."""
    from scipy.optimize import brentq
    return brentq(lambda th: FEATHER_K * th - _feathering_moment(th, omega, omega_dot), -1.0, 1.0, xtol=1e-14)


@pytest.mark.parametrize("omega_dot", [0.0, 30.0, -30.0])
@pytest.mark.validation
def test_spin_acceleration_pitches_a_coned_blade_about_its_feathering_axis(omega_dot):
    """Coned (0.15 rad up), lagged-back (0.05 rad) rigid blade on a
    feathering hinge (K = 10 N m/rad) at 20 rad/s, steady with the spin
    acceleration as the frame's angular acceleration (``body_acceleration``
    along hub z): the hinge angle equals the hand equilibrium
    ``K theta = M_x(theta)`` (``_feathering_moment``) within 5e-4 relative
    (the one-point rule's int s^2 ds on 40 elements is 1.6e-4 low): nose up
    0.129 rad from the centrifugal load of the lagged-back blade alone,
    0.282 rad spinning up at 30 rad/s^2, -0.072 rad spinning down."""
    system = _feathering_blade()
    sol = solve_static(system, Inputs(rotor_speed=20.0, body_acceleration=(0.0, 0.0, omega_dot)))
    assert sol.report.converged, sol.report.summary()
    theta = system.hinge_states(sol.x, q_ref=sol.q_ref)["feather"][0]
    assert theta == pytest.approx(_feathering_angle(20.0, omega_dot), rel=5e-4)


@pytest.mark.validation
def test_spin_up_pitches_a_coned_blade_as_the_hand_equation_of_motion():
    """The same blade with a hinge damper (0.3 N m s/rad) spun up in time
    from 20 rad/s, its acceleration rising smoothly over 0.1 s to 30 rad/s^2
    and held (30.5 rad/s at 0.4 s): the integrator gets only the speeds and
    differentiates the momenta.  Reference: the hinge's equation of motion
    ``I theta'' + c theta' + K theta = M_x(theta, Omega(t), Omega_dot(t))``,
    ``I = (mu L^3 / 3)(e_y^2 + e_z^2)`` (the Coriolis load is along the axis
    and has no moment about it), integrated with scipy (rtol 1e-11).  The
    hinge angle follows it from 0.129 to 0.473 rad within 3e-4 rad at every
    step (9e-5 measured: the one-point rule's inertia)."""
    from scipy.integrate import solve_ivp
    alpha, tau, om0, c, dt, t_end = 30.0, 0.1, 20.0, 0.3, 5e-4, 0.4
    e = np.array([np.cos(FEATHER_BETA) * np.sin(FEATHER_ZETA), np.sin(FEATHER_BETA)])
    inertia = (e ** 2).sum() / 3.0

    def acceleration(t):
        return alpha * 0.5 * (1.0 - np.cos(np.pi * t / tau)) if t <= tau else alpha

    def speed(t):
        if t <= tau:
            return om0 + alpha * (t / 2 - tau / (2 * np.pi) * np.sin(np.pi * t / tau))
        return om0 + alpha * (tau / 2 + (t - tau))

    def rhs(t, y):
        return [y[1], (_feathering_moment(y[0], speed(t), acceleration(t)) - FEATHER_K * y[0] - c * y[1]) / inertia]
    ref = solve_ivp(rhs, (0.0, t_end), [_feathering_angle(om0, 0.0), 0.0], method="DOP853", rtol=1e-11,
                    atol=1e-13, dense_output=True)
    system = _feathering_blade(damping=c)
    integ = Integrator.from_steady(system, Inputs(rotor_speed=om0), options=TimeOptions(rho_inf=0.8))
    err = 0.0
    for k in range(1, int(round(t_end / dt)) + 1):
        integ.step(dt, inputs=Inputs(rotor_speed=speed(k * dt)))
        theta = system.hinge_states(integ.x, q_ref=integ.q_ref)["feather"][0]
        err = max(err, abs(theta - ref.sol(k * dt)[0]))
    assert ref.sol(t_end)[0] == pytest.approx(0.473, abs=1e-3)
    assert err < 3e-4


@pytest.mark.validation
def test_bo105_centrifugal_stiffening_and_root_force():
    """BO-105/BMR model, same 100 N tip force: at 425 RPM the tip deflects
    less than at rest (Figs. 8-9), and the steady radial hub reaction equals
    -sum int m Omega^2 r dr over all beams within 0.5 %."""
    system, inputs, options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    rest = solve_static(system, Inputs(0.0), options)
    Om = 44.506
    spin = solve_static(system, Inputs(Om), options)
    assert spin.report.converged
    w0 = rest.beams["blade"].tip_displacement[2]
    w1 = spin.beams["blade"].tip_displacement[2]
    assert 0 < w1 < 0.5 * w0
    # analytic centrifugal force: beams are radial lines, mass linear in s
    total = 0.0
    from bearingless_ros.configuration.model_config import read_yaml
    raw = read_yaml(ROOT / "config" / "bo105_bmr.yaml")
    for b in raw["beams"]:
        (x0, _, _), (x1, _, _) = b["geometry"]["keypoints"]
        if "section" in b:
            m0 = m1 = b["section"]["mass_per_length"]
        else:
            m0, m1 = b["sections"][0]["mass_per_length"], b["sections"][-1]["mass_per_length"]
        # int_{x0}^{x1} m(x) x dx with m linear from m0 to m1
        Lb = x1 - x0
        total += Om**2 * (m0 * (x0 * Lb + Lb**2 / 3) + m1 * (x0 * Lb + 2 * Lb**2 / 3)) / 2
    radial = sum(r.force[0] for r in spin.hub_reactions.values())
    assert -radial == pytest.approx(total, rel=5e-3)


def test_failed_step_raises_with_time_and_keeps_state():
    """A step that cannot converge (load jump far beyond what 1 Newton
    iteration and no cut-backs can follow) raises IntegrationError naming the
    time and residual; the integrator keeps its last good state."""
    system = _cantilever(N=10, EA=1e4, GA=1e4, EI=1.0, GJ=1.0, mass=1.0, i22=1e-3, i33=1e-3)
    integ = Integrator.from_steady(system, options=TimeOptions(max_iterations=1, max_cutbacks=1))
    integ.step(1e-3)
    x_good, t_good = integ.x.copy(), integ.t
    with pytest.raises(IntegrationError) as exc:
        integ.step(1e-3, loads=[PointLoad("beam", 10, np.array([0.0, 0.0, 50.0]))])
    assert f"t = {t_good:.6g} s" in str(exc.value) and "residual" in str(exc.value)
    assert integ.t == t_good and np.array_equal(integ.x, x_good)
    integ.step(1e-3)            # and it carries on from there


@pytest.mark.parametrize("rho_inf", [-0.1, 1.5, float("nan")])
def test_rho_inf_outside_unit_interval_is_rejected(rho_inf):
    """The generalized-alpha spectral radius at infinity must be in [0, 1]
    (second order and unconditionally stable only there): an integrator
    with any other value refuses to start, naming rho_inf; 0 and 1 work."""
    system = _cantilever(N=4, mass=1.0)
    with pytest.raises(ValueError, match="rho_inf"):
        Integrator.from_steady(system, Inputs(), options=TimeOptions(rho_inf=rho_inf))
    for ok in (0.0, 1.0):
        integ = Integrator.from_steady(system, Inputs(), options=TimeOptions(rho_inf=ok))
        integ.step(1e-3)
