"""Built-in aerodynamics (issue 13, formulation F5): blade-element air loads
and uniform momentum inflow inside the solve, validated against blade-element
momentum theory and hinged-blade flap dynamics.

References: W. Johnson, *Helicopter Theory* (Dover 1994) Secs. 2.4-2.6
(hover thrust and power of an untwisted blade, uniform inflow), 4.1 (forward
flight thrust of a non-flapping rotor), 5.1-5.2 (flap equation of a hinged
rigid blade: damping gamma/8 Omega, coning); J. G. Leishman, *Principles of
Helicopter Aerodynamics* (2006) Secs. 3.3, 4.4.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from testkit import assert_jacobians_match_fd, straight_beam

from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.aerodynamics import AeroBeam, Aerodynamics, Airfoil
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Hinge, Joint, PointRef
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

RHO = 1.225          # kg/m^3
R = 5.0              # m
CHORD = 0.3          # m
SLOPE = 5.73         # 1/rad
CD0 = 0.01
OMEGA = 40.0         # rad/s
MASS = 10.0          # kg/m
STIFF = dict(EI=1e9, EA=1e12, GA=1e12, GJ=1e9)     # practically rigid (first bending mode ~500/rev)


def _aero(theta, cd0=CD0, inflow="momentum", blades=4, elements=20, ac_offset=0.0, cm0=0.0, twist_tip=None,
          stall=1.5):
    """Air on the whole blade at pitch ``theta`` (rad).  Linear lift: the
    stall angle 1.5 rad keeps c_l = a alpha at every angle the blade sees
    (the small-angle theory of the references has no stall; with the
    default 0.25 rad the stalled root, r < 0.6 m, adds 0.6 % thrust)."""
    tw_tip = theta if twist_tip is None else twist_tip
    return Aerodynamics(RHO, (AeroBeam("blade", (0.0, R), (CHORD, CHORD), (theta, tw_tip), (ac_offset, ac_offset),
                                       Airfoil(SLOPE, 0.0, cd0, cm0, stall)),), inflow=inflow, blades=blades)


def _clamped_blade(aero, elements=20, **section):
    sec = dict(STIFF, mass=MASS)
    sec.update(section)
    b = straight_beam("blade", length=R, elements=elements, **sec)
    return StructuralSystem([b], [Joint("hub/blade", PointRef("blade", 0), role="hub")], aerodynamics=aero)


def _hinged_blade(aero, elements=20):
    """Rigid uniform blade (MASS kg/m, no rotary inertia) from the hub axis
    (e = 0) to R on a flap hinge about hub y."""
    b = straight_beam("blade", length=R, elements=elements, mass=MASS, **STIFF)
    return StructuralSystem([b], hinges=[Hinge("flap", PointRef("blade", 0), None, axis=np.array([0.0, 1.0, 0.0]))],
                            aerodynamics=aero)


def _lock_number():
    """gamma = rho a c R^4 / I_beta, I_beta = m R^3 / 3 (uniform blade, e = 0)."""
    return RHO * SLOPE * CHORD * R ** 4 / (MASS * R ** 3 / 3.0)


# ----------------------------------------------------------------- Jacobian
def _assert_random_state_fd(aero, rng):
    """The system Jacobian of a 4-element clamped blade with ``aero`` equals
    central differences (``assert_jacobians_match_fd``) at a random state in
    forward flight with a live inflow row."""
    sys_ = _clamped_blade(aero, elements=4, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1, i33=0.2)
    x = rng.normal(scale=0.02, size=sys_.n)
    x[sys_.inflow_col] = 8.0
    xd = rng.normal(scale=0.5, size=sys_.n)
    inp = Inputs(rotor_speed=OMEGA, hub_velocity=(20.0, -5.0, 2.0), azimuth=0.4, collective=0.1)
    r, _, _ = sys_.residual(x, xd, inp, np.array([1.0, 0, 0, 0]))
    assert abs(r[sys_.inflow_row]) > 1.0
    assert_jacobians_match_fd(sys_, x, xd, inp, np.array([1.0, 0, 0, 0]))


def test_air_load_and_inflow_jacobian_matches_finite_differences(rng):
    """The system Jacobians d r/d x and d r/d xdot (air loads with twist,
    aerodynamic-centre offset, c_m0, c_d0, forward and climbing hub velocity,
    the momentum-inflow row and column) equal central differences (step
    1e-6) to 1e-6 of the largest entry, at a random state and rates."""
    aero = _aero(0.1, ac_offset=0.03, cm0=-0.02, twist_tip=-0.05)
    _assert_random_state_fd(aero, rng)


# ----------------------------------------------------------------- hover
@pytest.fixture(scope="module")
def hover():
    theta0 = math.radians(8.0)
    sys_ = _clamped_blade(_aero(theta0))
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    assert sol.report.converged
    return theta0, sys_, sol, sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)


@pytest.mark.validation
def test_hover_thrust_and_inflow_match_blade_element_momentum_theory(hover):
    """Hover, stiff untwisted blade at collective 8 deg (the aerodynamic
    pitch of every station), uniform momentum inflow, linear lift, 4 blades:
    C_T = (sigma a / 2)(theta0 / 3 - lambda / 2) and lambda = sqrt(C_T / 2)
    (Johnson 2.5, Leishman 3.3), sigma = N c / (pi R); within 1 %.  The
    reference is evaluated at the solved lambda and, independently, solved
    for C_T by fixed-point iteration."""
    theta0, sys_, sol, st = hover
    sigma = 4 * CHORD / (math.pi * R)
    assert st.thrust_coefficient == pytest.approx(sigma * SLOPE / 2 * (theta0 / 3 - st.inflow_ratio / 2), rel=1e-2)
    assert st.inflow_ratio == pytest.approx(math.sqrt(st.thrust_coefficient / 2), rel=1e-2)
    ct = 0.005
    for _ in range(100):
        ct = sigma * SLOPE / 2 * (theta0 / 3 - math.sqrt(ct / 2) / 2)
    assert st.thrust_coefficient == pytest.approx(ct, rel=1e-2)
    assert st.rotor_thrust == pytest.approx(4 * st.thrust, rel=1e-12)


@pytest.mark.validation
def test_hover_torque_matches_blade_element_momentum_theory(hover):
    """Hover torque: C_Q = sigma c_d0 / 8 + lambda C_T (profile plus induced
    power, Johnson 2.6), within 2 %; the power is the torque times Omega and
    the hub reaction carries the air load (steady: the hub's moment about z
    is the aerodynamic torque, 1e-6)."""
    theta0, sys_, sol, st = hover
    sigma = 4 * CHORD / (math.pi * R)
    assert st.torque_coefficient == pytest.approx(sigma * CD0 / 8 + st.inflow_ratio * st.thrust_coefficient, rel=2e-2)
    assert st.power == pytest.approx(st.torque * OMEGA, rel=1e-12)
    hub = sol.hub_reactions["blade"]
    assert hub.moment[2] == pytest.approx(st.torque, rel=1e-6)
    assert -hub.force[2] == pytest.approx(st.thrust, rel=1e-6)


@pytest.mark.validation
def test_forward_flight_thrust_matches_the_non_flapping_rotor(hover):
    """Forward flight at mu = 0.1 with a prescribed uniform inflow lambda =
    0.04 (inflow `none`, the hub climbing at lambda Omega R), stiff
    untwisted blade at 8 deg: the thrust averaged over 8 azimuths of steady
    solves equals C_T = (sigma a / 2)(theta0 / 3 (1 + 3 mu^2 / 2) - lambda / 2)
    (Johnson 4.1, no flapping, no reverse-flow correction) within 1 %."""
    theta0 = math.radians(8.0)
    sys_ = _clamped_blade(_aero(theta0, inflow="none"))
    mu, lam = 0.1, 0.04
    tip = OMEGA * R
    cts = []
    x = None
    for psi in np.arange(8) * math.pi / 4:
        inp = Inputs.from_shaft(OMEGA, psi, velocity=(-mu * tip, 0.0, lam * tip))
        sol = solve_static(sys_, inp)
        assert sol.report.converged
        st = sys_.aero_state(sol.x, inputs=inp, q_ref=sol.q_ref)
        assert st.advance_ratio == pytest.approx(mu, rel=1e-12)
        cts.append(st.thrust_coefficient)
    sigma = 4 * CHORD / (math.pi * R)
    ref = sigma * SLOPE / 2 * (theta0 / 3 * (1 + 1.5 * mu ** 2) - lam / 2)
    assert np.mean(cts) == pytest.approx(ref, rel=1e-2)
    assert np.ptp(cts) > 0.1 * ref              # the 1P (advancing/retreating) variation is there


# ----------------------------------------------------------------- hinged blade
@pytest.mark.validation
def test_hinged_blade_steady_coning(hover):
    """Hinged rigid blade (e = 0), hover, collective 8 deg, uniform momentum
    inflow, no drag: steady coning beta0 = gamma (theta0 / 8 - lambda / 6)
    (Johnson 5.2; lambda the solved inflow), within 2 %.  The aerodynamic
    centre sits c/2 ahead of the reference line, i.e. the three-quarter chord
    on it: the coned blade turns about its own span at Omega sin beta0, which
    moves an off-axis 3/4-chord point (+1.6 % coning here) and which the
    classical formula leaves out."""
    theta0 = math.radians(8.0)
    sys_ = _hinged_blade(_aero(theta0, cd0=0.0, ac_offset=CHORD / 2))
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    assert sol.report.converged
    st = sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
    tip_z = sol.beams["blade"].points[-1, 2]
    beta0 = math.asin(tip_z / R)
    assert beta0 == pytest.approx(_lock_number() * (theta0 / 8 - st.inflow_ratio / 6), rel=2e-2)


@pytest.mark.validation
def test_hinged_blade_flap_damping_from_the_modal_analysis():
    """Hinged rigid blade (e = 0), hover at zero collective, frozen inflow
    (`none`: the classical assumption), no drag: the flap mode's damping
    ratio is gamma / 16 (flap equation beta'' + gamma/8 Omega beta' + Omega^2
    beta = 0, Johnson 5.1) within 3 %, at the rotating natural frequency
    Omega (nu = 1), 1 %."""
    sys_ = _hinged_blade(_aero(0.0, cd0=0.0, inflow="none"))
    steady = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    mode = modal_analysis(sys_, steady, n_modes=2).modes[0]
    assert mode.kind == "flap"
    assert mode.damping_ratio == pytest.approx(_lock_number() / 16, rel=3e-2)
    assert mode.natural_frequency_hz * 2 * math.pi == pytest.approx(OMEGA, rel=1e-2)


@pytest.mark.validation
def test_hinged_blade_flap_damping_from_a_free_decay():
    """The same blade released from a flap deflection (a 200 N tip force
    removed over the first step) in a time run (200 steps per rev, rho_inf
    = 1): the logarithmic decrement of successive flap maxima gives zeta =
    gamma / 16 within 3 %."""
    from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
    sys_ = _hinged_blade(_aero(0.0, cd0=0.0, inflow="none"))
    tip = PointLoad("blade", 20, np.array([0.0, 0.0, 200.0]), np.zeros(3), False)
    integ = Integrator.from_steady(sys_, Inputs(rotor_speed=OMEGA), [tip], TimeOptions(rho_inf=1.0))
    dt = 2 * math.pi / OMEGA / 200
    integ.step(dt, loads=[PointLoad("blade", 20, np.zeros(3), np.zeros(3), False)])
    beta = []
    for _ in range(3 * 200):
        integ.step(dt)
        beta.append(sys_.hinge_states(integ.x, integ.xdot, integ.q_ref)["flap"][0])
    beta = np.array(beta)
    zeros = np.where(np.sign(beta[1:]) != np.sign(beta[:-1]))[0]
    peaks = []
    for k0, k1 in zip(zeros[:-1], zeros[1:]):       # the extreme between two zero crossings, by a parabola
        j = k0 + 1 + int(np.argmax(np.abs(beta[k0 + 1:k1 + 1])))
        a, b, c = np.abs(beta[j - 1:j + 2])
        peaks.append(b + 0.125 * (a - c) ** 2 / (2 * b - a - c))
    assert len(peaks) >= 4
    # |beta| maxima are half a damped period apart: ratio exp(-zeta omega T_d / 2)
    delta = 2 * np.mean(np.log(np.array(peaks[:-1]) / np.array(peaks[1:])))
    zeta = delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)
    assert zeta == pytest.approx(_lock_number() / 16, rel=3e-2)


# ----------------------------------------------------------------- model files, CLI
HOVER_YAML = f"""
name: hover_blade
rotor: {{rotor_speed: {OMEGA}, blades: 4}}
beams:
  - name: blade
    geometry: {{keypoints: [[0.0, 0.0, 0.0], [{R}, 0.0, 0.0]], elements: 20}}
    section: {{EA: 1.0e12, GJ: 1.0e9, EI_flap: 1.0e9, EI_lag: 1.0e9, mass_per_length: {MASS}}}
    start: clamped
aerodynamics:
  air_density: {RHO}
  beams:
    - beam: blade
      stations: [{{s: 0.0, chord: {CHORD}, twist: 0.13962634015954636}}, {{s: {R}, chord: {CHORD},
                  twist: 0.13962634015954636}}]
      airfoil: {{lift_slope: {SLOPE}, drag_coefficient: {CD0}, stall_angle: 1.5}}
"""


def test_model_file_aerodynamics_match_the_api(tmp_path, hover):
    """The `aerodynamics:` block of a model file builds the same model as
    the Python API (`blades` defaults to `rotor.blades`): the same thrust,
    torque and inflow to 1e-10."""
    from bearingless_ros.configuration.model_config import build_system, load_config
    p = tmp_path / "hover.yaml"
    p.write_text(HOVER_YAML)
    system, inputs, options = build_system(load_config(p))
    assert system.aerodynamics.blades == 4 and system.inflow_col >= 0
    sol = solve_static(system, inputs, options)
    ref = hover[3]
    got = sol.aero
    for k in ("thrust", "torque", "induced_velocity"):
        assert getattr(got, k) == pytest.approx(getattr(ref, k), rel=1e-10)


@pytest.mark.parametrize("edit,field", [
    (lambda a: a.update(air_density=0.0), "aerodynamics.air_density"),
    (lambda a: a.update(inflow="vortex"), "aerodynamics.inflow"),
    (lambda a: a.update(inflow="pitt_peters", inflow_moments="all"), "aerodynamics.inflow_moments"),
    (lambda a: a.update(tip_loss="yes"), "aerodynamics.tip_loss"),
    (lambda a: a["beams"][0].update(beam="rotor"), "aerodynamics.beams[0].beam"),
    (lambda a: a["beams"][0]["stations"][1].update(s=4.0 * R), "aerodynamics.beams[0].stations[1].s"),
    (lambda a: a["beams"][0]["stations"][1].update(s=0.0), "aerodynamics.beams[0].stations[1].s"),
    (lambda a: a["beams"][0]["stations"][0].update(chord=-0.1), "aerodynamics.beams[0].stations[0].chord"),
    (lambda a: a["beams"][0]["stations"][0].update(twist=2.0), "aerodynamics.beams[0].stations[0].twist"),
    (lambda a: a["beams"][0]["airfoil"].update(lift_slope=-5.0), "aerodynamics.beams[0].airfoil.lift_slope"),
    (lambda a: a["beams"][0].update(chord=0.3), "aerodynamics.beams[0].chord"),
])
def test_bad_aerodynamics_is_one_config_error(tmp_path, edit, field):
    """Bad `aerodynamics:` entries give one ConfigError line naming the file
    and the field."""
    import yaml
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    d = yaml.safe_load(HOVER_YAML)
    edit(d["aerodynamics"])
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as err:
        build_system(load_config(p))
    assert field in str(err.value) and "bad.yaml" in str(err.value) and "\n" not in str(err.value)


def test_cli_static_reports_the_aerodynamics(tmp_path):
    """`static` on the shipped BO-105 (representative air block, 425 RPM)
    prints thrust, torque, power and inflow and writes them to the JSON: a
    positive thrust and power, the rotor's four times the blade's, and the
    momentum balance T = 2 rho A v_i^2 of hover (1e-6)."""
    import json
    import subprocess
    import sys
    from testkit import ROOT
    out = tmp_path / "s.json"
    proc = subprocess.run([sys.executable, "-m", "bearingless_ros", "static", "config/bo105_bmr.yaml",
                           "--rotor-speed", "44.506", "--json", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "aerodynamics (one blade): thrust" in proc.stdout
    a = json.loads(out.read_text())["aerodynamics"]
    assert a["thrust"] > 1e3 and a["power"] > 0 and a["rotor_thrust"] == pytest.approx(4 * a["thrust"])
    area = math.pi * 4.912 ** 2
    vi = a["induced_velocity"]
    assert a["rotor_thrust"] == pytest.approx(2 * 1.225 * area * vi * math.sqrt(vi ** 2 + 1e-4), rel=1e-6)


def test_lift_curve_is_linear_to_stall_and_continuous_all_round():
    """The default lift curve: c_l = a (alpha - alpha_0) up to the stall
    angle (exact), zero at +-90 deg, the reversed airfoil's slope a near 180
    deg, and continuous all round (largest jump between samples 1e-4 rad
    apart below 1e-3), its derivative the slope of each piece (central
    differences, 1e-6)."""
    from bearingless_ros.mechanics.aerodynamics import lift_coefficient
    a, stall = 5.73, 0.25
    for b in (-0.2, 0.0, 0.1, 0.25):
        assert lift_coefficient(b, a, stall)[0] == pytest.approx(a * b, abs=1e-15)
    assert abs(lift_coefficient(math.pi / 2, a, stall)[0]) < 1e-12
    assert lift_coefficient(math.pi - 0.1, a, stall)[0] == pytest.approx(-0.1 * a, rel=1e-12)
    beta = np.arange(-2 * math.pi, 2 * math.pi, 1e-4)
    cl = np.array([lift_coefficient(b, a, stall)[0] for b in beta])
    assert np.abs(np.diff(cl)).max() < 1e-3
    for b in (0.1, 0.5, 1.2, 2.0, 3.0, -0.7, -2.5):
        fd = (lift_coefficient(b + 1e-6, a, stall)[0] - lift_coefficient(b - 1e-6, a, stall)[0]) / 2e-6
        assert lift_coefficient(b, a, stall)[1] == pytest.approx(fd, rel=1e-6)


def test_extending_file_can_switch_the_air_off(tmp_path):
    """`aerodynamics: {enabled: false}` in a file that extends one with air
    builds the model without it (no inflow unknown)."""
    from bearingless_ros.configuration.model_config import build_system, load_config
    (tmp_path / "hover.yaml").write_text(HOVER_YAML)
    p = tmp_path / "off.yaml"
    p.write_text("extends: hover.yaml\naerodynamics: {enabled: false}\n")
    system, _, _ = build_system(load_config(p))
    assert system.aerodynamics is None and system.inflow_col == -1


def test_bo105_one_per_rev_flap_response_matches_the_linearised_prediction():
    """The shipped BO-105 with air at 425 RPM under a 1/rev tip force
    F_z = 100 + 50 sin(Omega t) N: the tip's 1/rev flap amplitude of a time
    run (8 revolutions, 360 steps per rev, checked convergence 1e-8,
    least-squares fit of each revolution from the third on) equals the damped
    forced response of the system linearised at the steady state (the modal
    analysis' matrices: (J_x + i Omega J_xdot) X = -b, all modes, aerodynamic
    damping and stiffness and the inflow included) within 5 %.  The run
    starts on that linear response (x = x_s + F Im X, x_dot = F Omega Re X),
    so no start transient (the lag mode is barely damped) blurs the fit.
    Without air the same prediction is over twice as large (the flap mode
    near 1/rev is undamped)."""
    import scipy.sparse.linalg as spla
    from testkit import ROOT, without_air
    from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
    from bearingless_ros.configuration.model_config import build_system, load_config
    om, f1 = 44.506, 50.0

    def linear_response(system, options):
        lay = system.layout("blade")
        n = lay.beam.n_elements
        sol = solve_static(system, Inputs(rotor_speed=om), options)
        _, vx, vxd = system.residual(sol.x, np.zeros(system.n), sol.inputs, sol.q_ref, True)
        A = system.csc(vx.copy(), scaled=False)
        B = system.csc(vxd.copy(), scaled=False)
        b = np.zeros(system.n, dtype=complex)
        b[lay.eq_rows[n][2]] = 1.0                     # d r / d F_z of the dead tip load
        return sol, spla.spsolve((A + 1j * om * B).tocsc(), -b), lay.point_cols[n][2], n

    system, _, options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    sol, X, col, n = linear_response(system, options)
    pred = f1 * abs(X[col])
    integ = Integrator(system, sol.x + f1 * X.imag, f1 * om * X.real, sol.q_ref, sol.inputs, system.point_loads,
                       options=TimeOptions(tolerance=1e-8))
    dt = 2 * math.pi / om / 360
    t, z = [], []
    for _ in range(8 * 360):
        integ.step(dt, loads=[PointLoad("blade", n, np.array([0.0, 0.0, 100.0 + f1 * math.sin(om * (integ.t + dt))]))])
        t.append(integ.t)
        z.append(integ.x[col])
    t, z = np.array(t), np.array(z)
    period = 2 * math.pi / om
    for rev in range(2, 8):
        sel = (t > rev * period) & (t <= (rev + 1) * period)
        M = np.column_stack([np.ones(sel.sum()), np.sin(om * t[sel]), np.cos(om * t[sel])])
        c = np.linalg.lstsq(M, z[sel], rcond=None)[0]
        assert math.hypot(c[1], c[2]) == pytest.approx(pred, rel=5e-2)
    noair, _, options = build_system(without_air(load_config(ROOT / "config" / "bo105_bmr.yaml")))
    _, Xn, coln, _ = linear_response(noair, options)
    assert f1 * abs(Xn[coln]) > 2 * pred


def test_bo105_spin_up_rides_the_quasi_steady_state_of_the_accelerating_rotor():
    """The main job's spin-up (shipped BO-105 with air, cosine ramp to
    44.506 rad/s in 6 s, 100 N tip load; the node's dt 3.92e-4 s, rho_inf
    0.5, predicted convergence 1e-6) around t = 3 s (22.25 rad/s, spin
    acceleration 11.65 rad/s^2, its peak) against steady solves that take
    the ramp's acceleration as the frame's angular acceleration
    (``body_acceleration`` along hub z; a separate path: the integrator
    differentiates the momenta).  The run's mean over 2.8 - 3.2 s (it rings
    about the state, +-0.1 m at the tip) equals the Simpson mean of the
    quasi-steady solves at 2.8, 3.0 and 3.2 s within 7 % (measured: tip z
    0.618 m against 0.644 m, -4 %; rotor thrust 17.1 kN against 17.6 kN,
    -3 %), while the steady solve at constant speed has a third of it
    (0.194 m, 5.4 kN).  And that state is a second branch of equilibria of
    the accelerating rotor: at 22.25 rad/s and 9.6 rad/s^2 the steady solve
    continued up from constant speed (attached flow, z 0.424 m) and the one
    continued down from 11.65 rad/s^2 (the clevis pitched up 14 deg, the
    outer half of the blade at the stall angle, z 0.648 m) both converge,
    0.22 m apart (more than 0.15 m asserted)."""
    from testkit import ROOT
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.analyses.simulation import simulate
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.configuration.scenario import default_scenario
    system, _, options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    nominal, ramp = 44.506, 6.0
    blades = system.aerodynamics.blades

    def speed(t):
        return 0.5 * nominal * (1.0 - math.cos(math.pi * t / ramp))

    def accelerating(t):         # the ramp's d Omega / dt as the frame's angular acceleration
        omega_dot = 0.5 * nominal * math.pi / ramp * math.sin(math.pi * t / ramp)
        return Inputs(speed(t), body_acceleration=(0.0, 0.0, omega_dot))
    qs = [solve_static(system, accelerating(t), options) for t in (2.8, 3.0, 3.2)]
    assert all(s.report.converged for s in qs)
    z_qs = sum(w * s.beams["blade"].tip_displacement[2] for w, s in zip((1, 4, 1), qs)) / 6
    thrust_qs = sum(w * s.aero.rotor_thrust for w, s in zip((1, 4, 1), qs)) / 6
    hist = simulate(system, default_scenario(system, nominal, ramp), 3.2, 3.92e-4,
                    TimeOptions(rho_inf=0.5, tolerance=1e-6, convergence="predicted"), options)
    win = (hist.time >= 2.8 - 1e-9) & (hist.time <= 3.2 + 1e-9)
    assert hist.series("tip/blade/z")[win].mean() == pytest.approx(z_qs, rel=7e-2)
    assert blades * hist.series("aero/thrust")[win].mean() == pytest.approx(thrust_qs, rel=7e-2)
    steady = solve_static(system, Inputs(speed(3.0)), options)
    assert steady.report.converged
    assert thrust_qs > 3 * steady.aero.rotor_thrust and z_qs > 3 * steady.beams["blade"].tip_displacement[2]
    # two branches at 22.25 rad/s, 9.6 rad/s^2
    still = solve_static(system, Inputs(22.25), options)
    low = solve_static(system, Inputs(22.25, body_acceleration=(0.0, 0.0, 9.6)), options, x0=still.x,
                       q_ref=still.q_ref, start=still.inputs)
    up = solve_static(system, Inputs(22.25, body_acceleration=(0.0, 0.0, 11.65)), options)
    high = solve_static(system, Inputs(22.25, body_acceleration=(0.0, 0.0, 9.6)), options, x0=up.x,
                        q_ref=up.q_ref, start=up.inputs)
    assert low.report.converged and high.report.converged
    assert high.beams["blade"].tip_displacement[2] - low.beams["blade"].tip_displacement[2] > 0.15


def test_runtime_takes_the_hub_velocity_as_the_freestream():
    """`RotorRuntime` (the node's engine) on the stiff hover blade at 40
    rad/s: its snapshot reports the air (`Snapshot.aero`: the steady thrust
    of the static solve, 1e-6 after ten steps at constant speed), and a hub
    velocity set with `set_hub_twist` (20 m/s along shaft x) becomes the
    freestream: advance ratio 20 / (Omega R) (1e-9) and a thrust that changes."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.rotor import RotorRuntime
    sys_ = _clamped_blade(_aero(math.radians(8.0)))
    dt = 2 * math.pi / OMEGA / 360
    rt = RotorRuntime(sys_, dt, initial_speed=OMEGA, options=TimeOptions(tolerance=1e-10))
    rt.command_rotor_speed(OMEGA)
    rt.advance(10 * dt)
    hover = solve_static(_clamped_blade(_aero(math.radians(8.0))), Inputs(rotor_speed=OMEGA)).aero
    a0 = rt.snapshot().aero
    assert a0.thrust == pytest.approx(hover.thrust, rel=1e-6) and a0.advance_ratio == 0.0
    rt.set_hub_twist((20.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    rt.advance(rt.time + 30 * dt)
    a1 = rt.snapshot().aero
    assert a1.advance_ratio == pytest.approx(20.0 / (OMEGA * R), rel=1e-9)
    assert abs(a1.thrust - a0.thrust) > 1e-3 * a0.thrust


def test_the_inflow_row_and_column_are_factored_last():
    """The time integrator's sparse factors eliminate the momentum inflow's
    dense row and column last (`SparseLU(last=system.last_pairs)`): on the
    BO-105's Newton matrix at 425 RPM the factors solve it to round-off
    (relative residual 1e-10) and are sparser than the sparsest ordering
    without (which spreads the dense row's fill: 32.5 k against 24.8 k
    entries; 24.4 k without air)."""
    from testkit import ROOT
    from bearingless_ros.analyses.dynamics import generalized_alpha
    from bearingless_ros.analyses.sparse_lu import SparseLU
    from bearingless_ros.configuration.model_config import build_system, load_config
    system, _, options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    sol = solve_static(system, Inputs(rotor_speed=44.506), options)
    _, vx, vxd = system.residual(sol.x, np.zeros(system.n), sol.inputs, sol.q_ref, True)
    am, af, g = generalized_alpha(0.5)
    M = system.csc(af * vx + am / (g * 3.92e-4) * vxd)
    keep = system.jacobian_support(False)
    last = SparseLU.sparsest(M, first=system.momentum_pairs, keep=keep, last=system.last_pairs)
    plain = SparseLU.sparsest(M, first=system.momentum_pairs, keep=keep)
    assert last.ordering[2:] == ("last",) and last.nnz < 0.9 * plain.nnz
    b = np.random.default_rng(3).normal(size=system.n)
    for lu in (last, plain):
        assert np.linalg.norm(M @ lu.solve(b) - b) < 1e-10 * np.linalg.norm(b)


# ----------------------------------------------------------------- airfoil tables
def _law_table(alpha_0, stall, cd0, cm0, slope=SLOPE):
    """The linear law (``lift_coefficient``) sampled as an airfoil table at
    its breakpoints (alpha_0 +- stall, alpha_0 +- (pi - stall), wrapped into
    [-pi, pi]) and at +-pi: piecewise linear between them, so the table's
    interpolation is the law itself."""
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable, lift_coefficient
    kinks = [alpha_0 + d for d in (stall, -stall, math.pi - stall, -(math.pi - stall))]
    kinks = [math.atan2(math.sin(k), math.cos(k)) for k in kinks]
    alpha = sorted(set([-math.pi, math.pi] + kinks))
    cl = [lift_coefficient(a - alpha_0, slope, stall)[0] for a in alpha]
    return AirfoilTable(tuple(alpha), tuple(cl), (cd0,) * len(alpha), (cm0,) * len(alpha))


def _smooth_table(n=73):
    """A table with c_l, c_d and c_m all varying with alpha (continuous at +-pi)."""
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    a = np.linspace(-math.pi, math.pi, n)
    return AirfoilTable(tuple(a), tuple(1.1 * np.sin(2 * a) + 0.2 * np.sin(a)), tuple(0.01 + 1.2 * np.sin(a) ** 2),
                        tuple(-0.05 * np.sin(a) - 0.02 * np.sin(2 * a)))


def _with_airfoil(aero, airfoil):
    from dataclasses import replace
    return replace(aero, beams=tuple(replace(b, airfoil=airfoil) for b in aero.beams))


def test_airfoil_table_jacobian_matches_finite_differences(rng):
    """With an airfoil table (c_l, c_d, c_m all varying with alpha, 73
    points) the system Jacobians d r/d x and d r/d xdot (twist, offset,
    forward and climbing flight, momentum inflow) equal central differences
    (step 1e-6) to 1e-6 of the largest entry, at a random state."""
    aero = _with_airfoil(_aero(0.1, ac_offset=0.03, twist_tip=-0.05), Airfoil(table=_smooth_table()))
    _assert_random_state_fd(aero, rng)


def test_airfoil_table_interpolates_linearly_with_its_slope():
    """`table_coefficients`: at the table's angles its values (exact), in
    between the linear interpolation of np.interp (1e-14), the derivative
    each segment's slope (central differences, 1e-7), the end values at the
    ends."""
    from bearingless_ros.mechanics.aerodynamics import table_coefficients
    t = _smooth_table(37)
    tab = t.rows()
    for j in (0, 5, 36):
        got = table_coefficients(tab, 0, 37, tab[j, 0])
        assert (got[0], got[2], got[4]) == (tab[j, 1], tab[j, 2], tab[j, 3])
    for a in np.random.default_rng(5).uniform(-math.pi, math.pi, 50):
        got = table_coefficients(tab, 0, 37, a)
        for c in range(3):
            assert got[2 * c] == pytest.approx(np.interp(a, tab[:, 0], tab[:, 1 + c]), abs=1e-14)
            fd = (np.interp(a + 1e-7, tab[:, 0], tab[:, 1 + c]) - np.interp(a - 1e-7, tab[:, 0], tab[:, 1 + c])) / 2e-7
            assert got[2 * c + 1] == pytest.approx(fd, rel=1e-6, abs=1e-9)
    assert table_coefficients(tab, 0, 37, -4.0)[:1] == (tab[0, 1],)


@pytest.mark.parametrize("case", ["hover", "reverse_flow"])
def test_airfoil_table_sampled_from_the_linear_law_reproduces_it(case):
    """A table sampled from the linear law (alpha_0 = 0.03 rad, stall 0.25
    rad so that the root stalls, c_d0, c_m0, a.c. offset) at its breakpoints
    gives the linear law's steady solution to round-off (thrust, torque,
    inflow, 1e-10): hover with momentum inflow at 8 deg collective, and mu
    = 0.4 on the retreating side (azimuth 270 deg, prescribed inflow), where
    the inboard 40 % of the blade is in reverse flow."""
    theta0 = math.radians(8.0)
    law = Airfoil(SLOPE, 0.03, CD0, -0.01, 0.25)
    table = Airfoil(table=_law_table(0.03, 0.25, CD0, -0.01))
    out = []
    for af in (law, table):
        if case == "hover":
            sys_ = _clamped_blade(_with_airfoil(_aero(theta0, ac_offset=0.05), af))
            inp = Inputs(rotor_speed=OMEGA)
        else:
            sys_ = _clamped_blade(_with_airfoil(_aero(theta0, inflow="none", ac_offset=0.05), af))
            inp = Inputs.from_shaft(OMEGA, 1.5 * math.pi, velocity=(-0.4 * OMEGA * R, 0.0, 0.04 * OMEGA * R))
        sol = solve_static(sys_, inp)
        assert sol.report.converged
        out.append(sys_.aero_state(sol.x, inputs=inp, q_ref=sol.q_ref))
    for k in ("thrust", "torque", "induced_velocity"):
        assert getattr(out[1], k) == pytest.approx(getattr(out[0], k), rel=1e-10, abs=1e-12)
    assert out[0].thrust > 0 if case == "hover" else abs(out[0].torque) > 0


TABLE_YAML = HOVER_YAML.replace(
    f"airfoil: {{lift_slope: {SLOPE}, drag_coefficient: {CD0}, stall_angle: 1.5}}",
    "airfoil: {table: {alpha: [-3.141592653589793, -0.2, 0.2, 3.141592653589793], c_l: [0.0, -1.1, 1.1, 0.0], "
    "c_d: [0.02, 0.01, 0.01, 0.02], c_m: [0.0, 0.01, -0.01, 0.0]}}")


def test_model_file_airfoil_table_matches_the_api(tmp_path):
    """An airfoil `table` in the model file builds the same model as the
    API's `AirfoilTable` (thrust, torque, inflow to 1e-10), and `c_m`
    defaults to zeros."""
    import yaml
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    p = tmp_path / "t.yaml"
    p.write_text(TABLE_YAML)
    system, inputs, options = build_system(load_config(p))
    got = solve_static(system, inputs, options).aero
    tab = AirfoilTable((-math.pi, -0.2, 0.2, math.pi), (0.0, -1.1, 1.1, 0.0), (0.02, 0.01, 0.01, 0.02),
                       (0.0, 0.01, -0.01, 0.0))
    api = _clamped_blade(_with_airfoil(_aero(math.radians(8.0)), Airfoil(table=tab)))
    ref = solve_static(api, Inputs(rotor_speed=OMEGA)).aero
    for k in ("thrust", "torque", "induced_velocity"):
        assert getattr(got, k) == pytest.approx(getattr(ref, k), rel=1e-10)
    d = yaml.safe_load(TABLE_YAML)
    del d["aerodynamics"]["beams"][0]["airfoil"]["table"]["c_m"]
    p.write_text(yaml.safe_dump(d))
    system, _, _ = build_system(load_config(p))
    assert system.aerodynamics.beams[0].airfoil.table.c_m == (0.0,) * 4


@pytest.mark.parametrize("edit,field,words", [
    (lambda t: t.update(alpha=[-3.2, 0.3, 0.2, 3.2]), "table.alpha[2]", "increase"),
    (lambda t: t.update(alpha=[-3.0, -0.2, 0.2, 3.2]), "table.alpha", "span -pi..pi"),
    (lambda t: t.update(c_d=[0.02, 0.01, 0.02]), "table.c_d", "one value per angle"),
    (lambda t: t.update(c_l=[0.0, -1.1, float("nan"), 0.0]), "table.c_l[2]", "finite"),
    (lambda t: t.update(c_d=[0.02, 0.01, 0.01, 0.03]), "table.c_d", "-pi and pi"),
    (lambda t: t.update(alpha=[-3.2, 3.2], c_l=[0, 0], c_d=[0, 0], c_m=[0, 0, 0]), "table.c_m", "per angle"),
])
def test_bad_airfoil_table_is_one_config_error(tmp_path, edit, field, words):
    """A bad airfoil table (angles not increasing, not spanning -pi..pi,
    lengths that differ, a non-finite value, different values at -pi and pi)
    and a table given with the linear law's fields give one ConfigError line
    naming the file and the field."""
    import yaml
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    d = yaml.safe_load(TABLE_YAML)
    edit(d["aerodynamics"]["beams"][0]["airfoil"]["table"])
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as err:
        build_system(load_config(p))
    msg = str(err.value)
    assert f"aerodynamics.beams[0].airfoil.{field}" in msg and "bad.yaml" in msg and "\n" not in msg
    assert words in msg


def test_airfoil_table_with_the_linear_law_is_one_config_error(tmp_path):
    """`table` replaces the linear law: giving `lift_slope` beside it is one
    ConfigError naming the field."""
    import yaml
    from bearingless_ros.configuration.model_config import ConfigError, load_config
    d = yaml.safe_load(TABLE_YAML)
    d["aerodynamics"]["beams"][0]["airfoil"]["lift_slope"] = 6.0
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert "aerodynamics.beams[0].airfoil.lift_slope" in str(err.value) and "table" in str(err.value)


def test_api_airfoil_table_is_validated():
    """The API checks a table too (the model file's check): one ValueError
    naming the beam and the field."""
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    bad = AirfoilTable((-math.pi, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0,) * 3, (0.0,) * 3)
    with pytest.raises(ValueError, match="blade.*table alpha.*span"):
        _clamped_blade(_with_airfoil(_aero(0.1), Airfoil(table=bad)))


# ----------------------------------------------------------------- Prandtl tip loss
def _prandtl(r, phi, blades=4):
    """F = (2/pi) acos(exp(-N (1 - r) / (2 r phi))), r = r/R (Prandtl; Leishman 3.3.9)."""
    return 2.0 / math.pi * np.arccos(np.exp(-blades * (1.0 - r) / (2.0 * r * phi)))


def test_tip_loss_jacobian_matches_finite_differences(rng):
    """With Prandtl's tip loss (`tip_loss: true`) the system Jacobians (the
    factor's dependence on the air velocity, hence on the state, its rates,
    the inflow and the section rotation) equal central differences (step
    1e-6) to 1e-6 of the largest entry, at a random state in climbing
    forward flight with a large inflow (F ~ 0.9 on the outer element, so
    the factor matters: the residual differs from the one without by > 1 N)."""
    from dataclasses import replace
    aero = replace(_aero(0.1, ac_offset=0.03, cm0=-0.02, twist_tip=-0.05), tip_loss=True)
    sys_ = _clamped_blade(aero, elements=4, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1, i33=0.2)
    off = _clamped_blade(replace(aero, tip_loss=False), elements=4, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1,
                         i33=0.2)
    x = rng.normal(scale=0.02, size=sys_.n)
    x[sys_.inflow_col] = 25.0
    xd = rng.normal(scale=0.5, size=sys_.n)
    inp = Inputs(rotor_speed=OMEGA, hub_velocity=(20.0, -5.0, 2.0), azimuth=0.4, collective=0.1)
    q = np.array([1.0, 0, 0, 0])
    assert np.abs(sys_.residual(x, xd, inp, q)[0] - off.residual(x, xd, inp, q)[0]).max() > 1.0
    assert_jacobians_match_fd(sys_, x, xd, inp, q)


@pytest.mark.validation
def test_tip_loss_factor_is_prandtls():
    """`tip_loss_factor` against the formula evaluated here (1e-12), its
    gradient against central differences (1e-6), F = 1 without inflow
    angle and 0 at the tip."""
    from bearingless_ros.mechanics.aerodynamics import tip_loss_factor
    g = np.empty(3)
    centre = np.array([3.0, 0.0, 0.0])
    Wa = np.array([0.5, -120.0, -15.0])         # air from ahead (blade moving +y) and from above
    F = tip_loss_factor(Wa, centre, 4.0, 0.95, g)
    assert F == pytest.approx(_prandtl(0.95, math.atan2(15.0, 120.0)), rel=1e-12) and F < 0.8
    for j in range(3):
        d = np.zeros(3)
        d[j] = 1e-6
        fd = (tip_loss_factor(Wa + d, centre, 4.0, 0.95, np.empty(3))
              - tip_loss_factor(Wa - d, centre, 4.0, 0.95, np.empty(3))) / 2e-6
        assert g[j] == pytest.approx(fd, rel=1e-6, abs=1e-9)
    assert tip_loss_factor(np.array([0.0, -120.0, 0.0]), centre, 4.0, 0.6, g) == 1.0
    assert tip_loss_factor(Wa, centre, 4.0, 1.0, g) == 0.0


@pytest.mark.validation
def test_hover_thrust_with_tip_loss_matches_the_strip_theory_and_bemt():
    """Hover, stiff untwisted blade at 8 deg collective, 4 blades, uniform
    momentum inflow, 40 elements, Prandtl tip loss on the lift.  (1) The
    thrust equals the blade-element integral at the solved v_i evaluated
    here (fine quadrature: dT = F (rho c / 2) U^2 (c_l cos phi - c_d0 sin
    phi) dr, U^2 = (Omega r)^2 + v_i^2, phi = atan(v_i / (Omega r)), c_l = a
    (theta0 - phi), F from `_prandtl`) within 1 % (the elements' one-point
    quadrature of the steep F near the tip is 0.6 % high: the same sum at
    the element centres agrees to 0.004 %, 0.1 % allowed), and the rotor
    thrust is the momentum balance 2 rho A v_i^2 (1e-6).  (2) The thrust
    reduction by the tip loss, T_F / T, equals that of blade-element
    momentum theory with the tip loss in each annulus (Leishman 3.3.9:
    lambda(r) = sigma a / (16 F) (sqrt(1 + 32 F theta r / (sigma a)) - 1),
    F at phi = lambda / r, iterated; computed here) within 1.5 % (uniform
    inflow against annular: 3.8 % against 3.3 % reduction here, the ratios
    0.6 % apart)."""
    from dataclasses import replace
    theta0 = math.radians(8.0)
    out = {}
    for tl in (False, True):
        sys_ = _clamped_blade(replace(_aero(theta0), tip_loss=tl), elements=40)
        sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
        assert sol.report.converged
        out[tl] = sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
    st = out[True]
    vi = st.induced_velocity

    def strip(r):
        phi = np.arctan2(vi, OMEGA * r)
        return _prandtl(r / R, phi) * 0.5 * RHO * CHORD * ((OMEGA * r) ** 2 + vi ** 2) * (
            SLOPE * (theta0 - phi) * np.cos(phi) - CD0 * np.sin(phi))
    r = np.linspace(0.0, R, 200001)[1:]
    assert st.thrust == pytest.approx(np.trapezoid(strip(r), r), rel=1e-2)
    centres = (np.arange(40) + 0.5) * R / 40
    assert st.thrust == pytest.approx(strip(centres).sum() * R / 40, rel=1e-3)
    assert st.rotor_thrust == pytest.approx(2 * RHO * math.pi * R ** 2 * vi * math.sqrt(vi ** 2 + 1e-4), rel=1e-6)
    assert st.thrust < 0.97 * out[False].thrust

    sigma = 4 * CHORD / (math.pi * R)
    x = np.linspace(1e-4, 1.0 - 1e-6, 20001)

    def bemt(tip):
        F = np.ones_like(x)
        for _ in range(200):
            lam = sigma * SLOPE / (16 * F) * (np.sqrt(1 + 32 * F * theta0 * x / (sigma * SLOPE)) - 1)
            if tip:
                F = _prandtl(x, lam / x)
        return np.trapezoid(sigma * SLOPE / 2 * (theta0 * x ** 2 - lam * x), x)
    assert st.thrust / out[False].thrust == pytest.approx(bemt(True) / bemt(False), rel=1.5e-2)


# ----------------------------------------------------------------- airfoil tables vs Mach
SPEED_OF_SOUND = 340.3      # m/s


def _mach_table(base, mach, scale=None):
    """The alpha table ``base`` (``AirfoilTable``) with one row per Mach
    number in ``mach``: c_l times ``scale(M)`` (1 if None), c_d and c_m as
    in ``base``."""
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    f = (lambda m: 1.0) if scale is None else scale
    return AirfoilTable(base.alpha, tuple(tuple(np.asarray(base.c_l) * f(m)) for m in mach),
                        tuple(tuple(base.c_d) for _ in mach), tuple(tuple(base.c_m) for _ in mach), tuple(mach))


def _prandtl_glauert(m):
    """1 / sqrt(1 - M^2) (Prandtl-Glauert compressibility factor on the lift; Leishman 2006, Sec. 7.3)."""
    return 1.0 / math.sqrt(1.0 - m * m)


PG_MACH = (0.0, 0.2, 0.4, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8)


def test_mach_table_with_equal_rows_gives_the_alpha_table():
    """A Mach table (M = 0, 0.3, 0.45, 0.9) whose every row is the alpha table
    (c_l, c_d, c_m all varying with alpha) gives the alpha table's steady
    hover solution (thrust, torque, inflow, every element's air force and
    moment) to 1e-12, with the elements' Mach numbers (tip 0.59) inside the
    table's range, so that the Mach interpolation is exercised."""
    theta0 = math.radians(8.0)
    base = _smooth_table()
    out = []
    for table in (base, _mach_table(base, (0.0, 0.3, 0.45, 0.9))):
        sys_ = _clamped_blade(_with_airfoil(_aero(theta0, ac_offset=0.03), Airfoil(table=table)))
        sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
        assert sol.report.converged
        out.append(sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref))
    for k in ("thrust", "torque", "induced_velocity"):
        assert getattr(out[1], k) == pytest.approx(getattr(out[0], k), rel=1e-12)
    for k in ("force", "moment"):
        ref = getattr(out[0], k)
        assert np.abs(getattr(out[1], k) - ref).max() <= 1e-12 * np.abs(ref).max()
    assert OMEGA * R / SPEED_OF_SOUND > 0.45


def _element_air(sys_, sol, st, i, v_i):
    """Hand calculation of the air at aerodynamic element ``st.elements[i]``
    of a steady hover solution (no rates): the deformed section frame A =
    R0 R(theta) C^ab from the element's unknowns, the 3/4-chord point p =
    r + u + A r_34 (r_34 = (x_ac - c/2) d), the air velocity relative to it
    W = A^T (w - omega x p) with w = (0, 0, -v_i), Omega the rotor speed
    about hub z; returns (U, alpha, f_B) with U^2 = W_t^2 + W_n^2 (section
    plane), alpha = atan2(W_n, -W_t) and f_B the kernel's air force per
    length in B (the element's resultant over its length)."""
    from bearingless_ros.mechanics import element as el
    from bearingless_ros.mechanics.rotations import rotation_matrix
    e = int(st.elements[i])
    c = sys_.elem_cols[e]
    A = sys_.chart_matrix(sol.q_ref)[e] @ rotation_matrix(sol.x[c[el.THETA:el.THETA + 3]]) @ sys_.frames[e]
    sec = sys_.pack.aero.sections[e]
    chord, twist, xac = sec[1], sec[2], sec[3]
    d = np.array([0.0, math.cos(twist), math.sin(twist)])
    n = np.array([0.0, -math.sin(twist), math.cos(twist)])
    p = sys_.centres[e] + sol.x[c[el.U:el.U + 3]] + A @ ((xac - 0.5 * chord) * d)
    W = A.T @ (np.array([0.0, 0.0, -v_i]) - np.cross([0.0, 0.0, OMEGA], p))
    wt, wn = W @ d, W @ n
    f_B = A.T @ st.force[i] / (2.0 * sys_.half_lengths[e])
    return math.hypot(wt, wn), math.atan2(wn, -wt), f_B, (wt, wn, d, n)


@pytest.mark.validation
def test_prandtl_glauert_mach_table_lift_matches_the_hand_calculation():
    """Hover at 8 deg collective, 40 rad/s on R = 5 m (tip Mach Omega R / a =
    0.588 at a = 340.3 m/s), momentum inflow, an airfoil table with
    Prandtl-Glauert rows c_l(alpha, M) = c_l0(alpha) / sqrt(1 - M^2) at M =
    0 ... 0.8 (c_l0 the linear law 5.73 alpha to 1.5 rad, sampled).  At an
    inboard, a mid-span and the tip element: the lift per length (the air
    force normal to W in the section plane) equals q c c_l(alpha, M), q =
    rho U^2 / 2, with U, alpha from the solved state (``_element_air``), M
    = U / a and c_l bilinear in the table (np.interp in alpha on the two
    bracketing rows, then linear in M; computed here) to 1e-9, and the drag
    (along W) q c c_d0 to 1e-9.  U equals the rigid-blade value
    sqrt((Omega r)^2 + v_i^2) to 1e-4 (the stiff blade's deformation), the
    tip element's M (0.574) is the tip Mach times r / R of its centre
    within 0.2 % (the inflow's part of U), and c_l is the
    Prandtl-Glauert value c_l0 / sqrt(1 - M^2) within the table's linear
    interpolation in M (1 %; 0.5 % at the inboard element, M = 0.07 between
    the rows at 0 and 0.2).  The thrust is > 5 % above that of the M = 0
    row alone (9.8 % here: the lift gain less the larger inflow's)."""
    from dataclasses import replace
    theta0 = math.radians(8.0)
    base = _law_table(0.0, 1.5, CD0, 0.0)
    table = _mach_table(base, PG_MACH, _prandtl_glauert)
    aero = replace(_with_airfoil(_aero(theta0), Airfoil(table=table)), speed_of_sound=SPEED_OF_SOUND)
    sys_ = _clamped_blade(aero)
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    assert sol.report.converged
    st = sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
    v_i = st.induced_velocity
    mach_rows = np.array(PG_MACH)
    tip_mach = OMEGA * R / SPEED_OF_SOUND
    assert 0.58 < tip_mach < 0.6
    for i in (2, 10, len(st.elements) - 1):
        U, alpha, f_B, (wt, wn, d, n) = _element_air(sys_, sol, st, i, v_i)
        M = U / SPEED_OF_SOUND
        j = int(np.searchsorted(mach_rows, M, side="right")) - 1
        s = (M - mach_rows[j]) / (mach_rows[j + 1] - mach_rows[j])
        rows = [np.interp(alpha, table.alpha, table.c_l[k]) for k in (j, j + 1)]
        cl = (1 - s) * rows[0] + s * rows[1]
        q = 0.5 * RHO * U ** 2
        lift = f_B @ ((wn * d - wt * n) / U)
        drag = f_B @ ((wt * d + wn * n) / U)
        assert lift == pytest.approx(q * CHORD * cl, rel=1e-9)
        assert drag == pytest.approx(q * CHORD * CD0, rel=1e-9)
        r = np.hypot(*sys_.centres[st.elements[i]][:2])
        assert U == pytest.approx(math.hypot(OMEGA * r, v_i), rel=1e-4)
        cl0 = np.interp(alpha, base.alpha, base.c_l)
        assert cl == pytest.approx(cl0 * _prandtl_glauert(M), rel=1e-2)
    assert M == pytest.approx(tip_mach * r / R, rel=2e-3) and M > 0.55
    plain = _clamped_blade(_with_airfoil(_aero(theta0), Airfoil(table=base)))
    ref = solve_static(plain, Inputs(rotor_speed=OMEGA))
    assert st.thrust > 1.05 * plain.aero_state(ref.x, inputs=ref.inputs, q_ref=ref.q_ref).thrust


def test_mach_table_jacobian_matches_finite_differences(rng):
    """With an airfoil table varying with alpha and Mach (c_l, c_d, c_m of
    the 73-point table scaled by different functions of M at M = 0, 0.1,
    0.2, 0.3, 0.45, 0.7: the four elements' sections see M ~ 0.08, 0.23,
    0.37, 0.52, each between two rows) and Prandtl tip loss, the system
    Jacobians d r/d x and d r/d xdot (twist, offset, forward and climbing
    flight, momentum inflow) equal central differences (step 1e-6) to 1e-6
    of the largest entry."""
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    from dataclasses import replace
    base = _smooth_table()
    mach = (0.0, 0.1, 0.2, 0.3, 0.45, 0.7)
    table = AirfoilTable(base.alpha, tuple(tuple(np.asarray(base.c_l) * (1 + 3 * m)) for m in mach),
                         tuple(tuple(np.asarray(base.c_d) * (1 + 8 * m * m)) for m in mach),
                         tuple(tuple(np.asarray(base.c_m) * (1 - 2 * m)) for m in mach), mach)
    aero = replace(_with_airfoil(_aero(0.1, ac_offset=0.03, twist_tip=-0.05), Airfoil(table=table)), tip_loss=True)
    _assert_random_state_fd(aero, rng)


def test_mach_table_coefficients_are_bilinear_with_their_slopes():
    """`mach_table_coefficients`: at a table's (alpha, M) nodes its values;
    in between bilinear (np.interp in alpha on the two Mach rows, linear in
    M; 1e-14); d/d alpha and d/d M against central differences (1e-6);
    below the first and above the last Mach number those rows hold, d/d M
    = 0."""
    from bearingless_ros.mechanics.aerodynamics import mach_table_coefficients
    base = _smooth_table(37)
    mach = (0.1, 0.4, 0.7)
    t = _mach_table(base, mach, lambda m: 1.0 + m * m)
    tab = t.rows()
    na, nm = len(t.alpha), len(mach)
    assert mach_table_coefficients(tab, 0, na, nm, t.alpha[5], 0.4)[0] == t.c_l[1][5]
    rng = np.random.default_rng(3)
    for a, m in zip(rng.uniform(-math.pi, math.pi, 30), rng.uniform(0.11, 0.69, 30)):
        got = mach_table_coefficients(tab, 0, na, nm, a, m)
        j = 0 if m < 0.4 else 1
        s = (m - mach[j]) / (mach[j + 1] - mach[j])
        for c, name in enumerate(("c_l", "c_d", "c_m")):
            rows = [np.interp(a, t.alpha, getattr(t, name)[k]) for k in (j, j + 1)]
            assert got[3 * c] == pytest.approx((1 - s) * rows[0] + s * rows[1], abs=1e-14)
            for arg, h in ((0, 1e-7), (1, 1e-7)):
                lo = mach_table_coefficients(tab, 0, na, nm, a - h * (arg == 0), m - h * (arg == 1))
                hi = mach_table_coefficients(tab, 0, na, nm, a + h * (arg == 0), m + h * (arg == 1))
                assert got[3 * c + 1 + arg] == pytest.approx((hi[3 * c] - lo[3 * c]) / (2 * h), rel=1e-6, abs=1e-8)
    for m, row in ((0.0, 0), (1.2, 2)):
        got = mach_table_coefficients(tab, 0, na, nm, 0.3, m)
        assert got[0] == pytest.approx(np.interp(0.3, t.alpha, t.c_l[row]), abs=1e-14) and got[2] == 0.0


MACH_YAML = HOVER_YAML.replace(
    f"airfoil: {{lift_slope: {SLOPE}, drag_coefficient: {CD0}, stall_angle: 1.5}}",
    "airfoil: {table: {alpha: [-3.141592653589793, -0.2, 0.2, 3.141592653589793], mach: [0.0, 0.5, 0.8], "
    "c_l: [[0.0, -1.1, 1.1, 0.0], [0.0, -1.27, 1.27, 0.0], [0.0, -1.83, 1.83, 0.0]], "
    "c_d: [[0.02, 0.01, 0.01, 0.02], [0.02, 0.011, 0.011, 0.02], [0.02, 0.02, 0.02, 0.02]]}}").replace(
    "  air_density:", "  speed_of_sound: 330.0\n  air_density:")


def test_model_file_mach_table_matches_the_api(tmp_path):
    """An airfoil `table` with `mach` and `aerodynamics.speed_of_sound` in the
    model file builds the same model as the API's `AirfoilTable(...,
    mach=...)` (thrust, torque, inflow to 1e-10; c_m defaults to rows of
    zeros), and differs from the same rows at a = 340.3 m/s (the default)."""
    import yaml
    from dataclasses import replace
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.mechanics.aerodynamics import AirfoilTable
    p = tmp_path / "m.yaml"
    p.write_text(MACH_YAML)
    system, inputs, options = build_system(load_config(p))
    assert system.aerodynamics.speed_of_sound == 330.0
    assert system.aerodynamics.beams[0].airfoil.table.c_m == ((0.0,) * 4,) * 3
    got = solve_static(system, inputs, options).aero
    tab = AirfoilTable((-math.pi, -0.2, 0.2, math.pi),
                       ((0.0, -1.1, 1.1, 0.0), (0.0, -1.27, 1.27, 0.0), (0.0, -1.83, 1.83, 0.0)),
                       ((0.02, 0.01, 0.01, 0.02), (0.02, 0.011, 0.011, 0.02), (0.02, 0.02, 0.02, 0.02)),
                       ((0.0,) * 4,) * 3, (0.0, 0.5, 0.8))
    aero = _with_airfoil(_aero(math.radians(8.0)), Airfoil(table=tab))
    ref = solve_static(_clamped_blade(replace(aero, speed_of_sound=330.0)), Inputs(rotor_speed=OMEGA)).aero
    for k in ("thrust", "torque", "induced_velocity"):
        assert getattr(got, k) == pytest.approx(getattr(ref, k), rel=1e-10)
    d = yaml.safe_load(MACH_YAML)
    del d["aerodynamics"]["speed_of_sound"]
    p.write_text(yaml.safe_dump(d))
    system, inputs, options = build_system(load_config(p))
    assert system.aerodynamics.speed_of_sound == 340.3
    assert solve_static(system, inputs, options).aero.thrust < got.thrust * (1 - 1e-3)


@pytest.mark.parametrize("edit,field,words", [
    (lambda a, t: t["c_l"][1].pop(), "table.c_l[1]", "one value per angle (4), got 3"),
    (lambda a, t: t["c_d"].pop(), "table.c_d", "one row per Mach number (3), got 2"),
    (lambda a, t: t.update(mach=[0.0, 0.5, 0.5]), "table.mach[2]", "increase strictly"),
    (lambda a, t: t.update(mach=[0.0, 0.5, 1.6]), "table.mach[2]", "< 1.5"),
    (lambda a, t: t.update(mach=[-0.1, 0.5, 0.8]), "table.mach[0]", ">= 0"),
    (lambda a, t: t.update(c_l=[0.0, -1.1, 1.1, 0.0]), "table.c_l", "one row of values per Mach number"),
    (lambda a, t: t.pop("mach"), "table.c_l", "need `mach`"),
    (lambda a, t: t["c_l"][2].__setitem__(3, 0.5), "table.c_l[2]", "-pi and pi"),
    (lambda a, t: t["c_d"][0].__setitem__(1, 20.0), "table.c_d[0][1]", "<= 10"),
    (lambda a, t: a.update(speed_of_sound=0.0), "aerodynamics.speed_of_sound", ">= 100"),
])
def test_bad_mach_table_is_one_config_error(tmp_path, edit, field, words):
    """A bad Mach table (a row of the wrong length, a row missing, Mach
    numbers not increasing, out of [0, 1.5), single values with `mach`,
    rows without it, a row whose -pi and pi values differ, a coefficient out
    of range) and a bad speed of sound give one ConfigError line naming the
    file, the field and what is allowed."""
    import yaml
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    d = yaml.safe_load(MACH_YAML)
    edit(d["aerodynamics"], d["aerodynamics"]["beams"][0]["airfoil"]["table"])
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as err:
        build_system(load_config(p))
    msg = str(err.value)
    assert field in msg and "bad.yaml" in msg and "\n" not in msg
    assert words in msg, msg


def test_api_mach_table_is_validated():
    """The API checks a Mach table too: one ValueError naming the beam and
    the field (a Mach number out of order), and a speed of sound <= 0."""
    from dataclasses import replace
    t = _mach_table(_smooth_table(), (0.0, 0.4, 0.3))
    with pytest.raises(ValueError, match="blade.*table mach\\[2\\].*increase"):
        _clamped_blade(_with_airfoil(_aero(0.1), Airfoil(table=t)))
    good = _mach_table(_smooth_table(), (0.0, 0.4))
    with pytest.raises(ValueError, match="speed of sound"):
        _clamped_blade(replace(_with_airfoil(_aero(0.1), Airfoil(table=good)), speed_of_sound=0.0))


def test_mach_table_section_loads_and_derivatives_vanish_smoothly_at_rest():
    """`section_airloads` with a Mach table whose lowest segment (M = 0 to
    0.05) has a steep Mach slope: at air speeds |W| from 300 m/s down to
    1e-6 m/s (random directions, a = 340.3 m/s) the derivatives d f / d W,
    d m / d W equal central differences (step 1e-7 |W|, 1e-6 of the largest
    entry), and they vanish with |W| like the loads' U^2 law says: |d f / d
    W| / |W| stays bounded (within a factor 2 of its value at 1 m/s) as |W|
    -> 0, where the Mach number's own direction dU/dW = W / U has no limit
    (it is multiplied by U); at W = 0 loads and derivatives are zero."""
    from bearingless_ros.mechanics.aerodynamics import AERO_SECTION_N, section_airloads
    mach = (0.0, 0.05, 0.6)
    base = _smooth_table()
    t = _mach_table(base, mach, lambda m: 1.0 + 20.0 * m)
    tab = t.rows()
    sec = np.zeros(AERO_SECTION_N)
    sec[0:4] = (1.0, CHORD, 0.1, 0.03)
    sec[10], sec[13], sec[14] = len(t.alpha), len(mach), 1.0 / SPEED_OF_SOUND
    out = [np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3)]

    def loads(W):
        section_airloads(W, sec, tab, RHO, 1.0, *out)
        return out[0].copy(), out[1].copy(), out[2].copy(), out[3].copy()
    rng = np.random.default_rng(11)
    ratio = {}
    for speed in (300.0, 30.0, 1.0, 1e-2, 1e-4, 1e-6):
        for _ in range(3):
            d = rng.normal(size=3)
            W = speed * d / np.linalg.norm(d)
            f, m, dfW, dmW = loads(W)
            fd_f, fd_m = np.zeros((3, 3)), np.zeros((3, 3))
            for j in range(3):
                e = np.zeros(3)
                e[j] = 1e-7 * speed
                fp, mp, _, _ = loads(W + e)
                fm, mm, _, _ = loads(W - e)
                fd_f[:, j], fd_m[:, j] = (fp - fm) / (2 * e[j]), (mp - mm) / (2 * e[j])
            for got, fd in ((dfW, fd_f), (dmW, fd_m)):
                assert np.abs(got - fd).max() <= 1e-6 * np.abs(fd).max() + 1e-300, speed
            ratio.setdefault(speed, []).append(np.abs(dfW).max() / speed)
    ref = max(ratio[1.0])
    for speed in (1e-2, 1e-4, 1e-6):
        assert max(ratio[speed]) < 2.0 * ref and np.isfinite(ratio[speed]).all()
    f, m, dfW, dmW = loads(np.zeros(3))
    assert not (f.any() or m.any() or dfW.any() or dmW.any())
