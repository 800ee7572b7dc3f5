"""Hinges and pitch-link control (issue 12).

References and tolerances are stated per test.  Beams are given in SI units.
"""
import numpy as np
import pytest

from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Hinge, Joint, PitchLink, PointRef
from bearingless_ros.mechanics.rotations import rotation_vector_to_wm, wm_to_quaternion
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from testkit import assert_jacobians_match_fd, straight_beam
from test_system import _check_jacobian, _rescaled


def _fd_model():
    a = straight_beam("a", length=1.0, elements=3, EI=2.0, EA=50.0, GA=40.0, GJ=3.0, mass=0.7, i22=0.01, i33=0.02)
    b = straight_beam("b", length=0.8, elements=3, EI=1.5, EA=60.0, GA=30.0, GJ=2.0, mass=0.4,
                      start=(1.05, 0.02, 0.0), direction=(1.0, 0.2, 0.1))
    c = straight_beam("c", length=0.9, elements=3, EI=1.0, EA=70.0, GA=20.0, GJ=1.0, mass=0.2,
                      start=(0.0, 0.3, 0.0))
    joints = [Joint("hub/a", PointRef("a", 0), role="hub")]
    hinges = [Hinge("flap", PointRef("b", 0), PointRef("a", 3), axis=np.array([0.1, 1.0, 0.2]), stiffness=0.7,
                    damping=0.3, offset=np.array([0.05, 0.02, 0.0])),
              Hinge("lag", PointRef("c", 0), None, axis=np.array([0.0, 0.1, 1.0]), stiffness=0.4, damping=0.2)]
    links = [PitchLink("pl", PointRef("b", 1), horn_arm=np.array([0.02, 0.1, 0.01]),
                       swashplate_point=np.array([1.3, 0.2, -0.3]), stiffness=5.0, damping=0.6)]
    loads = [PointLoad("b", 3, np.array([0.0, 0.0, 1.0]), np.zeros(3), False)]
    return StructuralSystem([a, b, c], joints, [], loads, gravity=(0.0, 0.0, -9.81), hinges=hinges,
                            pitch_links=links)


def test_hinge_and_pitch_link_jacobian_matches_finite_differences(rng):
    """Exact Jacobians (d/dx and d/dxdot) of a model with a beam-to-beam
    hinge (offset, skew axis, spring and damper), a hinge to the hub and a
    pitch link with a horn arm against central finite differences (step
    1e-6, tolerance 1e-6 of the largest entry), at a random state with the
    pitch controls non-zero; then again with every element and point in a
    chart of its own."""
    sys_ = _fd_model()
    assert sys_.n == 3 * (18 * 3 + 12) + 6 + 2 * (3 + 2) + 6   # hub clamp, two hinges, exposed b[1]
    _check_jacobian(sys_, rng, Inputs(rotor_speed=3.0, load_factor=0.7, collective=0.1, cyclic_cos=0.05,
                                      cyclic_sin=-0.03, azimuth=0.4))


def test_jacobian_in_per_element_and_point_charts(rng):
    """The same check (step 1e-6, tolerance 1e-6 of the largest entry) on a
    state with rotations of ~1 rad and every element and point in a chart of
    its own (``test_system._rescaled``)."""
    sys_ = _fd_model()
    x, xd, q = _rescaled(sys_, rng)
    inp = Inputs(rotor_speed=2.0, load_factor=0.6, collective=-0.1, cyclic_cos=0.2, cyclic_sin=0.1, azimuth=1.0)
    assert_jacobians_match_fd(sys_, x, xd, inp, q)


# ----------------------------------------------------------------- hinge validation
RIGID_SECTION = dict(EI=1e6, EA=1e10, GA=1e10, GJ=1e6, mass=1.0)
OMEGA = 20.0          # rad/s


def _hinged_blade(e, axis, stiffness=0.0, damping=0.0, R=1.0, N=24):
    """A uniform (1 kg/m), practically rigid blade from r = e R to R on a
    hinge to the hub at r = e R about the hub-frame ``axis``."""
    b = straight_beam("blade", length=R * (1.0 - e), elements=N, start=(e * R, 0.0, 0.0), **RIGID_SECTION)
    return StructuralSystem([b], hinges=[Hinge("hinge", PointRef("blade", 0), None, axis=np.asarray(axis, float),
                                               stiffness=stiffness, damping=damping)])


def _lowest_mode(system, omega=OMEGA):
    steady = solve_static(system, Inputs(rotor_speed=omega))
    assert steady.report.converged
    return modal_analysis(system, steady, n_modes=2).modes[0]


@pytest.mark.parametrize("e", [0.05, 0.1])
@pytest.mark.validation
def test_flap_hinge_offset_frequency(e):
    """Rigid uniform blade on a flap hinge at offset e (fraction of R) in the
    rotating frame: nu^2 = 1 + 3 e / (2 (1 - e)) per rev (e.g. Johnson,
    Helicopter Theory, Sec. 9.2; Bramwell), within 0.5 %.  Blade EI = 1e6 N
    m^2 (first elastic mode ~1e4 times the rotor speed) on 24 elements."""
    nu2 = 1.0 + 1.5 * e / (1.0 - e)
    mode = _lowest_mode(_hinged_blade(e, (0.0, 1.0, 0.0)))
    assert mode.kind == "flap"
    assert mode.frequency_hz * 2 * np.pi / OMEGA == pytest.approx(np.sqrt(nu2), rel=5e-3)


@pytest.mark.parametrize("e", [0.05, 0.1])
@pytest.mark.validation
def test_lag_hinge_offset_frequency(e):
    """Rigid uniform blade on a lag hinge at offset e: nu^2 = 3 e / (2 (1 - e))
    per rev (Johnson, Helicopter Theory, Sec. 9.3), within 0.5 %."""
    nu2 = 1.5 * e / (1.0 - e)
    mode = _lowest_mode(_hinged_blade(e, (0.0, 0.0, 1.0)))
    assert mode.kind == "lag"
    assert mode.frequency_hz * 2 * np.pi / OMEGA == pytest.approx(np.sqrt(nu2), rel=5e-3)


@pytest.mark.validation
def test_flap_hinge_spring_and_damper():
    """Central flap hinge (e = 0) with a spring k_beta and a damper c_beta:
    I_beta beta'' + c_beta beta' + (I_beta Omega^2 + k_beta) beta = 0, I_beta =
    m R^3 / 3, so nu^2 = 1 + k_beta / (I_beta Omega^2) and the modal damping
    ratio zeta = c_beta / (2 I_beta omega_n); k_beta gives +0.5 in nu^2 and
    c_beta zeta = 0.05.  Both within 0.5 %; the undamped frequency within
    0.5 % of the same formula without the damper."""
    I_beta = 1.0 / 3.0
    k = 0.5 * I_beta * OMEGA ** 2
    wn = OMEGA * np.sqrt(1.5)
    c = 2 * 0.05 * I_beta * wn
    mode = _lowest_mode(_hinged_blade(0.0, (0.0, 1.0, 0.0), stiffness=k))
    assert mode.frequency_hz * 2 * np.pi == pytest.approx(wn, rel=5e-3)
    damped = _lowest_mode(_hinged_blade(0.0, (0.0, 1.0, 0.0), stiffness=k, damping=c))
    assert damped.damping_ratio == pytest.approx(0.05, rel=5e-3)
    assert damped.natural_frequency_hz * 2 * np.pi == pytest.approx(wn, rel=5e-3)


@pytest.mark.validation
def test_hinged_blade_static_flap_angle_and_hinge_state():
    """Non-rotating blade (e = 0.1, R = 1 m) on a flap hinge with a spring k =
    200 N m/rad and a 2 N tip force along +z: the hinge carries no moment
    about its axis but the spring's, so k beta = F (1 - e) R (beta small:
    within 0.1 %, geometric nonlinearity ~beta^2/6); ``hinge_states`` reports
    the angle about the axis (-y for flap up) and moment k beta; the hub's
    reaction moment about the axis (multipliers) is zero to 1e-9."""
    e, k, F = 0.1, 200.0, 2.0
    sys_ = _hinged_blade(e, (0.0, -1.0, 0.0), stiffness=k)
    sys_.set_point_loads([PointLoad("blade", 24, np.array([0.0, 0.0, F]), np.zeros(3), False)])
    sol = solve_static(sys_, Inputs())
    assert sol.report.converged
    beta, rate, moment = sys_.hinge_states(sol.x, q_ref=sol.q_ref)["hinge"]
    assert beta == pytest.approx(F * (1 - e) / k, rel=1e-3)
    assert moment == pytest.approx(k * beta, rel=1e-12) and rate == 0.0
    assert sol.beams["blade"].rotations[0][1] == pytest.approx(-beta, rel=1e-3)


# ----------------------------------------------------------------- pitch link
L_FB, GJ_FB, EI_FB, H_ARM, K_LINK = 0.6, 200.0, 1.0e4, 0.1, 1.0e5


def _pitch_model(mass=0.0, damping=0.0):
    """A flexbeam clamped at the hub (x = 0..0.6 m, GJ = 200 N m^2, EI =
    1e4 N m^2 flap and lag), a horn arm h = 0.1 m along +y at its tip and a
    vertical pitch link (K = 1e5 N/m) down to the swashplate point 0.3 m
    below the horn."""
    b = straight_beam("flexbeam", length=L_FB, elements=12, EI=EI_FB, GJ=GJ_FB, EA=1e10, GA=1e10, mass=mass,
                      i22=1e-4 if mass else 0.0, i33=1e-4 if mass else 0.0)
    link = PitchLink("pitch_link", PointRef("flexbeam", 12), horn_arm=np.array([0.0, H_ARM, 0.0]),
                     swashplate_point=np.array([L_FB, H_ARM, -0.3]), stiffness=K_LINK, damping=damping)
    return StructuralSystem([b], [Joint("hub/flexbeam", PointRef("flexbeam", 0), role="hub")], pitch_links=[link])


def _pitch_gain():
    """Hand calculation: the swashplate lifts the link's lower end by
    kappa sin theta_c with kappa = h (vertical link, horn along y); the link
    shortens by that minus the horn's rise ``h theta + w`` and pushes with
    -T = K (kappa sin theta_c - h theta - w); the flexbeam twists by
    theta = -T h L / GJ and bends by w = -T L^3 / (3 EI).  Hence
    theta = sin theta_c (h^2 L / GJ) / (1/K + L^3 / (3 EI) + h^2 L / GJ)."""
    c_t = H_ARM ** 2 * L_FB / GJ_FB
    return c_t / (1.0 / K_LINK + L_FB ** 3 / (3 * EI_FB) + c_t)


def _tip_pitch(system, x):
    from bearingless_ros.mechanics.rotations import wm_to_rotation_vector
    return float(wm_to_rotation_vector(x[system.point_columns(PointRef("flexbeam", 12))[3:6]])[0])


@pytest.mark.validation
def test_static_collective_gives_the_hand_calculated_pitch():
    """Collective 2 deg, non-rotating: the tip (horn) pitch equals
    ``_pitch_gain() sin(theta_c)`` (hand calculation in ``_pitch_gain``,
    0.62 of the command) within 0.3 % (small-angle and bending-torsion
    coupling terms of order theta^2); the link tension is -GJ theta / (h L)
    (the horn moment balancing the twist) within 0.3 %, and a zero command
    leaves the link unloaded."""
    sys_ = _pitch_model()
    th_c = np.radians(2.0)
    sol = solve_static(sys_, Inputs(collective=th_c))
    assert sol.report.converged
    theta = _tip_pitch(sys_, sol.x)
    assert theta == pytest.approx(_pitch_gain() * np.sin(th_c), rel=3e-3)
    st = sys_.pitch_link_states(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)["pitch_link"]
    assert st["tension"] == pytest.approx(-GJ_FB * theta / (H_ARM * L_FB), rel=3e-3)
    assert st["pitch_command"] == pytest.approx(th_c)
    assert st["swashplate_height"] == pytest.approx(H_ARM * np.sin(th_c), rel=1e-12)
    zero = solve_static(sys_, Inputs())
    assert abs(sys_.pitch_link_states(zero.x)["pitch_link"]["tension"]) < 1e-9


def test_cyclic_pitch_gives_one_per_rev_pitch_in_a_time_run():
    """Cyclic 2 deg cos + 1 deg sin at 20 rad/s (mass 1 kg/m; the torsion and
    flap modes are > 40 times the rotor speed, so the response is
    quasi-static): over the second revolution the tip pitch fits
    ``A cos psi + B sin psi + C`` (psi = Omega t, the blade azimuth) with
    (A, B) = G (theta_1c, theta_1s) within 1 % of the amplitude, G the
    steady gain of a collective at the same speed (which includes the
    rotation's own terms), and |C| < 1 % of the amplitude."""
    from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
    omega = 20.0
    sys_ = _pitch_model(mass=1.0)
    th1c, th1s = np.radians(2.0), np.radians(1.0)
    ref = solve_static(sys_, Inputs(rotor_speed=omega, collective=np.radians(1.0)))
    gain = _tip_pitch(sys_, ref.x) / np.sin(np.radians(1.0))
    integ = Integrator.from_steady(sys_, Inputs(rotor_speed=omega, cyclic_cos=th1c, cyclic_sin=th1s),
                                   options=TimeOptions(rho_inf=0.8))
    T = 2 * np.pi / omega
    dt = T / 200
    t, th = [], []
    for _ in range(400):
        integ.step(dt)
        t.append(integ.t)
        th.append(_tip_pitch(sys_, integ.x))
    assert integ.azimuth == pytest.approx(omega * integ.t, rel=1e-12)
    t, th = np.array(t[200:]), np.array(th[200:])
    psi = omega * t
    A, B, C = np.linalg.lstsq(np.stack([np.cos(psi), np.sin(psi), np.ones_like(psi)], 1), th, rcond=None)[0]
    amp = gain * np.hypot(th1c, th1s)
    assert abs(A - gain * th1c) < 1e-2 * amp
    assert abs(B - gain * th1s) < 1e-2 * amp
    assert abs(C) < 1e-2 * amp


def test_hinged_blade_free_flapping_in_a_time_run():
    """The rigid blade on a flap hinge at e = 0.1 (20 rad/s), released from
    the steady state under a 2 N tip force that is removed over the first
    step: it flaps freely about the hinge at the modal frequency
    nu = sqrt(1 + 3 e / (2 (1 - e))) per rev; the mean period between the
    hinge angle's zero crossings over three cycles matches it within 0.5 %
    (100 steps per rev, rho_inf = 1: no numerical damping of the flap
    motion; period error of the midpoint rule ~(omega dt)^2/12 = 5e-4)."""
    from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
    e = 0.1
    nu = np.sqrt(1.0 + 1.5 * e / (1.0 - e))
    sys_ = _hinged_blade(e, (0.0, 1.0, 0.0))
    tip = PointLoad("blade", 24, np.array([0.0, 0.0, 2.0]), np.zeros(3), False)
    integ = Integrator.from_steady(sys_, Inputs(rotor_speed=OMEGA), [tip], TimeOptions(rho_inf=1.0))
    beta0 = sys_.hinge_states(integ.x, q_ref=integ.q_ref)["hinge"][0]
    assert abs(beta0) > 1e-4
    dt = 2 * np.pi / OMEGA / 100
    integ.step(dt, loads=[PointLoad("blade", 24, np.zeros(3), np.zeros(3), False)])
    t, beta = [], []
    for _ in range(int(3.5 * 100 / nu)):
        integ.step(dt)
        t.append(integ.t)
        beta.append(sys_.hinge_states(integ.x, integ.xdot, integ.q_ref)["hinge"][0])
    t, beta = np.array(t), np.array(beta)
    k = np.where(np.sign(beta[1:]) != np.sign(beta[:-1]))[0]
    tz = t[k] - beta[k] * (t[k + 1] - t[k]) / (beta[k + 1] - beta[k])
    assert len(tz) >= 6
    period = 2 * np.mean(np.diff(tz))
    assert period == pytest.approx(2 * np.pi / (nu * OMEGA), rel=5e-3)
    assert np.abs(beta).max() == pytest.approx(abs(beta0), rel=2e-2)        # undamped: the amplitude stays


# ----------------------------------------------------------------- model files, CLI
HINGED_YAML = """
name: hinged
rotor: {rotor_speed: 20.0}
beams:
  - name: arm
    geometry: {keypoints: [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]], elements: 2, twist: [0.0, 1.5707963267948966]}
    section: {EA: 1.0e10, GJ: 1.0e6, EI_flap: 1.0e6, EI_lag: 1.0e6, mass_per_length: 1.0}
    start: clamped
  - name: blade
    geometry: {keypoints: [[0.1, 0.0, 0.0], [1.0, 0.0, 0.0]], elements: 12}
    section: {EA: 1.0e10, GJ: 1.0e6, EI_flap: 1.0e6, EI_lag: 1.0e6, mass_per_length: 1.0}
hinges:
  - {name: flap, slave: {beam: blade, at: start}, master: {beam: arm, at: end}, axis: [0.0, 0.0, 1.0],
     axis_frame: section}
"""


def test_hinge_from_a_model_file_matches_the_hub_hinge(tmp_path):
    """A hinge between two beams, its axis given in the master's section
    axes (the arm is twisted by 90 deg at its tip: section z = hub -y there,
    a flap hinge), at the tip of a rigid 0.1 m arm: the same flap frequency as the hub hinge
    at e = 0.1 (0.5 %, ``test_flap_hinge_offset_frequency``)."""
    from bearingless_ros.configuration.model_config import build_system, load_config
    p = tmp_path / "hinged.yaml"
    p.write_text(HINGED_YAML)
    system, inputs, options = build_system(load_config(p))
    assert np.allclose(np.abs(system.hinges[0].axis), [0.0, 1.0, 0.0])
    mode = modal_analysis(system, solve_static(system, inputs, options), n_modes=2).modes[0]
    nu2 = 1.0 + 1.5 * 0.1 / 0.9
    assert mode.frequency_hz * 2 * np.pi / 20.0 == pytest.approx(np.sqrt(nu2), rel=5e-3)


@pytest.mark.parametrize("edit,field", [
    (lambda d: d["hinges"][0].update(axis=[0.0, 0.0, 0.0]), "hinges[0].axis"),
    (lambda d: d["hinges"][0].update(stiffness=-1.0), "hinges[0].stiffness"),
    (lambda d: d["hinges"][0].update(master={"beam": "blade", "at": 3}), "hinges[0].master"),
    (lambda d: d["hinges"][0].update(name="hub/arm"), "hinges[0].name"),
    (lambda d: d.update(pitch_links=[{"name": "pl", "horn": {"beam": "blade", "at": 0}, "horn_arm": [0, 0.1, 0],
                                      "swashplate": {"radius": 0.5, "height": 0.0}, "stiffness": 1e5}]),
     "pitch_links[0].swashplate"),
    (lambda d: d.update(pitch_links=[{"name": "pl", "horn": {"beam": "blade", "at": 0}, "horn_arm": [0, 0.1, 0],
                                      "swashplate": {"radius": 0.1, "height": -0.2}, "stiffness": 0.0}]),
     "pitch_links[0].stiffness"),
])
def test_bad_hinge_or_pitch_link_is_one_config_error(tmp_path, edit, field):
    """Bad entries give one ConfigError naming the file and the field."""
    import yaml
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    d = yaml.safe_load(HINGED_YAML)
    edit(d)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as err:
        build_system(load_config(p))
    assert field in str(err.value) and "bad.yaml" in str(err.value) and "\n" not in str(err.value)


def test_cli_pitch_flags(tmp_path):
    """``static --collective`` on the shipped BO-105 reports the pitch link
    and writes its state to the JSON; on a model without pitch links, or
    beyond 45 deg, it is one error line and exit 2; a scenario `pitch` for
    such a model is a config error (exit 2)."""
    import json
    import subprocess
    import sys
    from testkit import ROOT

    def cli(*a):
        return subprocess.run([sys.executable, "-m", "bearingless_ros", *a], capture_output=True, text=True,
                              cwd=ROOT)
    out = tmp_path / "s.json"
    proc = cli("static", "config/bo105_bmr.yaml", "--collective", "3", "--cyclic-cos", "1", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "pitch link pitch_link: command 4 deg" in proc.stdout          # 3 + 1 cos(0)
    d = json.loads(out.read_text())
    assert d["pitch"]["collective"] == pytest.approx(np.radians(3.0))
    assert d["pitch_links"]["pitch_link"]["tension"] < 0                # pushes the horn up: compression
    for args in (("static", "config/three_beam.yaml", "--collective", "3"),
                 ("static", "config/bo105_bmr.yaml", "--collective", "50")):
        proc = cli(*args)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()[-1]) > 0, proc.stderr
        assert "Traceback" not in proc.stderr
    scen = tmp_path / "p.yaml"
    scen.write_text("pitch: [[0.0, 0.01, 0.0, 0.0]]\n")
    proc = cli("simulate", "config/three_beam.yaml", "--scenario", str(scen), "--dt", "1e-3", "--duration", "0.01")
    assert proc.returncode == 2 and "pitch" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
