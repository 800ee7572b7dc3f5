"""Hub (fuselage) motion (issue 12, formulation note F4): validation.

Each test states its reference and tolerance.  The hub frame may translate
and rotate beyond the spin: origin acceleration (acts as gravity ``-a``),
body angular velocity and angular acceleration (``Inputs``; element.py "Hub
motion").
"""
import math

import numpy as np
import pytest

import bearingless_ros as br
from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.results import joint_loads
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.analyses.simulation import simulate
from bearingless_ros.configuration.model_config import ConfigError
from bearingless_ros.configuration.scenario import load_scenario, scenario_from_data
from bearingless_ros.mechanics.system import Inputs

from testkit import ROOT, cantilever, straight_beam

BO105_SPEED = 44.506


def _bo105():
    """The BO-105 without its air block (the references predate it)."""
    from testkit import without_air
    system, _, options = br.build_system(without_air(br.load_config(ROOT / "config" / "bo105_bmr.yaml")))
    return system, options


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_uniform_hub_acceleration_equals_gravity_minus_a():
    """Reference: a uniform acceleration ``a`` of the hub origin is, in the
    accelerating frame, a gravity ``-a`` (d'Alembert; note F4).  The BO-105
    model (mass offsets, clevis, snubber-free) spinning at nominal speed with
    ``a`` = (3, -2, 15) m/s^2 and no gravity equals the same model with gravity
    ``-a`` within 1e-9 of the largest unknown; so does a time run that starts
    from it (20 steps) and stays at the steady state."""
    a = np.array([3.0, -2.0, 15.0])
    system, options = _bo105()
    g0 = system.gravity.copy()
    moving = solve_static(system, Inputs(rotor_speed=BO105_SPEED, hub_acceleration=a), options)
    system.gravity = g0 - a
    fixed = solve_static(system, Inputs(rotor_speed=BO105_SPEED), options)
    system.gravity = g0
    assert moving.report.converged and fixed.report.converged
    assert _rel(moving.x, fixed.x) < 1e-9
    # the hub reaction carries the inertial load: a non-trivial solution
    assert np.abs(moving.x).max() > 1e-3
    integ = Integrator(system, moving.x, np.zeros(system.n), moving.q_ref, moving.inputs, system.point_loads)
    integ.run(1e-3, 20, np.full(20, BO105_SPEED), hub_motion=np.tile([np.zeros(3), a], (20, 1, 1)))
    assert _rel(integ.x, fixed.x) < 1e-9


def test_global_balance_counts_the_hub_acceleration_as_a_load():
    """Reference: static equilibrium of the whole model: ground reactions
    plus applied loads, with the d'Alembert load ``-mu a`` of a hub
    acceleration, sum to zero (``global_balance``) within 1e-9 of the load
    scale (BO-105 at rest, a = (4, -3, 20) m/s^2)."""
    from bearingless_ros.analyses.results import global_balance
    system, options = _bo105()
    inp = Inputs(hub_acceleration=(4.0, -3.0, 20.0))
    sol = solve_static(system, inp, options)
    total, scale = global_balance(system, sol.x, sol.q_ref, sol.inputs)
    assert np.abs(total).max() < 1e-9 * scale
    wrong, _ = global_balance(system, sol.x, sol.q_ref, Inputs())
    assert np.abs(wrong).max() > 1e-3 * scale


@pytest.mark.validation
def test_cantilever_under_hub_acceleration_matches_beam_theory():
    """Reference: Euler-Bernoulli cantilever under the uniform inertial load
    ``q = -mu a`` of a hub acceleration ``a`` along z: tip deflection
    ``q L^4 / 8 EI`` within 0.1 %, root shear ``mu a L`` (exact)."""
    L, EI, mu, acc = 1.0, 10.0, 2e-3, 0.05
    system = cantilever(straight_beam(length=L, elements=40, EI=EI, mass=mu))
    sol = solve_static(system, Inputs(hub_acceleration=(0.0, 0.0, acc)))
    assert sol.report.converged
    assert sol.beams["beam"].tip_displacement[2] == pytest.approx(-mu * acc * L**4 / (8 * EI), rel=1e-3)
    assert sol.joints["hub/beam"].force[2] == pytest.approx(mu * acc * L, rel=1e-9)


def _spinning_blade(R=5.0, mu=10.0, elements=20):
    """A stiff (quasi-rigid) cantilever blade from the rotor axis along x:
    flap frequency ~35/rev at 40 rad/s, negligible rotary inertia."""
    from bearingless_ros.mechanics.connections import Joint, PointRef
    from bearingless_ros.mechanics.system import StructuralSystem
    beam = straight_beam("blade", length=R, elements=elements, EI=1e9, EI_lag=1e9, GJ=1e8, mass=mu)
    return StructuralSystem([beam], [Joint("hub/blade", PointRef("blade", 0), role="hub")])


def _one_per_rev(psi, m):
    """Least-squares ``c0 + c cos psi + s sin psi``: (c0, c, s)."""
    A = np.column_stack([np.ones_like(psi), np.cos(psi), np.sin(psi)])
    return np.linalg.lstsq(A, m, rcond=None)[0]


@pytest.mark.validation
def test_pitch_rate_gives_the_gyroscopic_one_per_rev_flap_moment_steady():
    """Reference: a rigid blade spinning at Omega in a hub pitching at a steady
    rate q (about the non-rotating shaft y axis) feels the Coriolis load
    ``-2 Omega q r sin(psi) dm`` normal to the disc, so the root flap moment
    (hub reaction about hub-frame y) is ``-2 Omega q I_beta sin(psi)``,
    ``I_beta = mu R^3 / 3`` (Johnson, Rotorcraft Aeromechanics, gyroscopic
    flap moment).  Quasi-steady solves at 8 azimuths (rates zero, the
    frame's angular acceleration ``Omega w_b x e3`` as an input) give this
    1/rev within 1 % (the cos part and the mean below 1 % of it).  A stiff
    cantilever; the hinged rigid blade (e = 0) of the issue is
    ``test_hinged_blade_in_a_pitch_rate_carries_the_gyroscopic_moment_on_its_hinge_spring``."""
    R, mu, Om, q = 5.0, 10.0, 40.0, 0.2
    system = _spinning_blade(R, mu)
    I_beta = mu * R**3 / 3
    psi = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    my = []
    for p in psi:
        sol = solve_static(system, Inputs.from_shaft(Om, p, angular_velocity=(0.0, q, 0.0)))
        assert sol.report.converged
        my.append(sol.joints["hub/blade"].moment[1])
    c0, c, s = _one_per_rev(psi, np.array(my))
    ref = 2 * Om * q * I_beta
    assert -s == pytest.approx(ref, rel=1e-2)
    assert abs(c) < 1e-2 * ref and abs(c0) < 1e-2 * ref


@pytest.mark.validation
def test_pitch_rate_gives_the_gyroscopic_one_per_rev_flap_moment_in_time():
    """Reference as the steady test (``-2 Omega q I_beta sin(psi)``, within
    1 %, cos part and mean below 1 %), from a time run: the integrator gets
    only the body rate ``Rz(psi)^T (0, q, 0)`` in the rotating frame at each
    step and differentiates the momenta (no angular acceleration input), one
    revolution after a quarter revolution of settling (dt = T/100, rho_inf
    0.5 damps the start transient of the stiff blade)."""
    R, mu, Om, q = 5.0, 10.0, 40.0, 0.2
    system = _spinning_blade(R, mu, elements=16)
    I_beta = mu * R**3 / 3
    T = 2 * np.pi / Om
    n = 100
    dt = T / n
    integ = Integrator.from_steady(system, Inputs.from_shaft(Om, 0.0, angular_velocity=(0.0, q, 0.0)),
                                   options=TimeOptions(rho_inf=0.5))
    psi, my = [], []
    for k in range(1, n + n // 4 + 1):
        body = Inputs.from_shaft(Om, Om * k * dt, angular_velocity=(0.0, q, 0.0)).body_rate
        integ.run(dt, 1, [Om], hub_motion=[[body, (0.0, 0.0, 0.0)]])
        assert integ.azimuth == pytest.approx(Om * k * dt, rel=1e-12)
        if k > n // 4:
            psi.append(integ.azimuth)
            my.append(joint_loads(system, integ.x, integ.q_ref)["hub/blade"].moment[1])
    c0, c, s = _one_per_rev(np.array(psi), np.array(my))
    ref = 2 * Om * q * I_beta
    assert -s == pytest.approx(ref, rel=1e-2)
    assert abs(c) < 1e-2 * ref and abs(c0) < 1e-2 * ref


def test_zero_hub_motion_reproduces_the_results_of_before_hub_motion():
    """Reference: results of the code before hub motion existed (main
    a171b66, with hinges and the BO-105's pitch link; regenerated at the
    merge from 68cff81's, whose model had no pitch link;
    test/data/no_hub_motion_reference.npz): the BO-105 steady state
    at nominal speed, its 6 lowest modes and a 30-step time run with a speed
    ramp.  With no hub motion (default) and with explicit zero hub motion
    every number agrees within 1e-12 (relative to the largest) with the
    reference and with each other; the time run's rates against the stored
    reference within 1e-9: numba compiles for the machine's vector units, so
    the round-off differs between machines, and the 30 steps' Newton
    corrections carry it into the rates (1.1e-10 on an AMD EPYC against the
    reference from an Intel Xeon; the same machine agrees to 1e-12)."""
    ref = np.load(ROOT / "test" / "data" / "no_hub_motion_reference.npz")
    first = None
    for zero in (None, (0.0, 0.0, 0.0)):
        system, options = _bo105()
        extra = {} if zero is None else dict(hub_velocity=zero, hub_acceleration=zero, body_rate=zero,
                                             body_acceleration=zero)
        inp = Inputs(rotor_speed=BO105_SPEED, **extra)
        sol = solve_static(system, inp, options)
        assert _rel(sol.x, ref["steady_x"]) < 1e-12
        hz = np.array([m.frequency_hz for m in modal_analysis(system, sol, n_modes=6).modes])
        assert _rel(hz, ref["mode_hz"]) < 1e-12
        integ = Integrator.from_steady(system, inp, system.point_loads, static_options=options)
        integ.run(1e-3, 30, np.linspace(BO105_SPEED, 46.0, 30),
                  hub_motion=None if zero is None else np.zeros((30, 2, 3)))
        assert _rel(integ.x, ref["time_x"]) < 1e-12
        assert _rel(integ.xdot, ref["time_xdot"]) < 1e-9
        if first is None:
            first = (integ.x.copy(), integ.xdot.copy())
        else:
            assert _rel(integ.x, first[0]) < 1e-12 and _rel(integ.xdot, first[1]) < 1e-12


def test_modes_about_a_steady_state_with_hub_motion_use_its_inputs():
    """Reference: the modes about a steady state with a hub acceleration
    ``a`` equal those with gravity ``-a`` (same linearisation, 1e-9); a body
    rate changes them (the linearisation sees the full frame rotation)."""
    a = np.array([0.0, 0.0, 30.0])
    system, options = _bo105()
    g0 = system.gravity.copy()
    hz = lambda s: np.array([m.frequency_hz for m in modal_analysis(system, s, n_modes=4).modes])  # noqa: E731
    f_moving = hz(solve_static(system, Inputs(rotor_speed=BO105_SPEED, hub_acceleration=a), options))
    system.gravity = g0 - a
    f_fixed = hz(solve_static(system, Inputs(rotor_speed=BO105_SPEED), options))
    system.gravity = g0
    assert _rel(f_moving, f_fixed) < 1e-9
    f_roll = hz(solve_static(system, Inputs(rotor_speed=BO105_SPEED, body_rate=(3.0, 0.0, 0.0)), options))
    assert _rel(f_roll, f_fixed) > 1e-6


def test_scenario_schedules_hub_motion_in_the_shaft_frame():
    """Reference: piecewise-linear schedules (values, slopes, exact integrals
    by hand) turned into the hub frame at the azimuth ``psi = int Omega dt``
    (``Rz(psi)^T``); exact to 1e-12."""
    system = _spinning_blade(elements=4)
    sc = scenario_from_data({"rotor_speed": [[0.0, 10.0], [2.0, 30.0]],
                             "hub_motion": {"angular_velocity": [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.4, 0.0]],
                                            "linear_acceleration": [[0.0, 1.0, 2.0, 3.0]]}}, system)
    t = 0.5
    psi = 10.0 * t + 0.5 * 10.0 * t**2            # Omega = 10 + 10 t
    assert sc.azimuth(t) == pytest.approx(psi, rel=1e-12)
    inp = sc.inputs_at(t)
    c, s_ = np.cos(psi), np.sin(psi)
    Rt = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(inp.body_rate, Rt @ [0.0, 0.2, 0.0], rtol=0, atol=1e-12)
    assert np.allclose(inp.body_acceleration, Rt @ [0.0, 0.4, 0.0], rtol=0, atol=1e-12)
    assert np.allclose(inp.hub_acceleration, Rt @ [1.0, 2.0, 3.0], rtol=0, atol=1e-12)
    assert np.allclose(inp.hub_velocity, Rt @ (t * np.array([1.0, 2.0, 3.0])), rtol=0, atol=1e-12)
    assert inp.rotor_speed == pytest.approx(15.0)
    # in the rotating frame itself: no turning
    hub = scenario_from_data({"hub_motion": {"frame": "rotor_hub", "angular_velocity": [[0.0, 0.1, 0.0, 0.0]]},
                              "rotor_speed": [[0.0, 10.0]]}, system)
    assert hub.inputs_at(1.3).body_rate == (0.1, 0.0, 0.0)
    # no hub motion: the inputs of before
    assert scenario_from_data({"rotor_speed": [[0.0, 10.0]]}, system).inputs_at(1.0) == Inputs(10.0)


@pytest.mark.parametrize("hub, field, words", [
    ({"angular_velocity": [[0, 0, 0, 0]], "angular_acceleration": [[0, 0, 0, 0]]}, "hub_motion",
     "give only one of angular_velocity, angular_acceleration"),
    ({"linear_velocity": [[0, 0, 0, 0], [0, 1, 0, 0]]}, "hub_motion.linear_velocity", "strictly increasing"),
    ({"angular_velocity": [[0, 0, 500.0, 0]]}, "hub_motion.angular_velocity", "within +/-100"),
    ({"linear_acceleration": [[0, 0, 0]]}, "hub_motion.linear_acceleration[0]", "list of 4 numbers"),
    ({"frame": "body"}, "hub_motion.frame", "rotor_shaft"),
    ({"angular_rate": [[0, 0, 0, 0]]}, "hub_motion.angular_rate", "unknown field"),
])
def test_bad_hub_motion_in_a_scenario_is_one_clear_error(hub, field, words):
    """Reference: docs/config.md (scenario.hub_motion): each bad entry is one
    ConfigError naming the file and field."""
    with pytest.raises(ConfigError) as err:
        scenario_from_data({"hub_motion": hub}, _spinning_blade(elements=4), "s.yaml")
    msg = str(err.value)
    assert "s.yaml" in msg and field in msg and words in msg


@pytest.mark.validation
def test_simulate_with_a_pitch_rate_scenario_gives_the_gyroscopic_moment():
    """Reference as the steady gyroscopic test (``-2 Omega q I_beta sin psi``
    within 1 %, the cos part and the mean below 1 %), through a scenario file
    and ``simulate`` (hub reaction series of the time history)."""
    R, mu, Om, q = 5.0, 10.0, 40.0, 0.2
    system = _spinning_blade(R, mu, elements=16)
    sc = scenario_from_data({"rotor_speed": [[0.0, Om]],
                             "hub_motion": {"angular_velocity": [[0.0, 0.0, q, 0.0]]}}, system)
    T = 2 * np.pi / Om
    hist = simulate(system, sc, 1.25 * T, T / 100, TimeOptions(rho_inf=0.5))
    k = hist.time > 0.25 * T + 1e-9
    my = hist.values[:, hist.names.index("hub/blade/my")]
    c0, c, s = _one_per_rev(Om * hist.time[k], my[k])
    ref = 2 * Om * q * mu * R**3 / 3
    assert -s == pytest.approx(ref, rel=1e-2)
    assert abs(c) < 1e-2 * ref and abs(c0) < 1e-2 * ref


def test_pitch_rate_scenario_file_loads_for_the_bo105():
    """The shipped example (config/scenarios/pitch_rate.yaml) validates
    against the BO-105 model and ramps the shaft pitch rate to 0.2 rad/s."""
    system, _ = _bo105()
    sc = load_scenario(ROOT / "config" / "scenarios" / "pitch_rate.yaml", system)
    inp = sc.inputs_at(0.2)
    assert np.hypot(*inp.body_rate[:2]) == pytest.approx(0.2, rel=1e-12)
    start = sc.inputs_at(0.0)                     # at rest, accelerating at the ramp's 2 rad/s^2
    assert start.body_rate == (0.0, 0.0, 0.0) and start.body_acceleration == pytest.approx((0.0, 2.0, 0.0))


def test_static_cli_takes_hub_motion(tmp_path, capsys):
    """Reference: the static CLI with ``--hub-acceleration a`` writes the
    solution of ``solve_static`` with that input (JSON tip displacement
    equal to 1e-12, the inputs echoed); a bad vector exits 2 with one error
    line after argparse's usage."""
    import json
    from bearingless_ros.cli import main
    cfg = ROOT / "config" / "table1_cantilever.yaml"
    out = tmp_path / "s.json"
    assert main(["static", str(cfg), "--hub-acceleration", "0", "0", "9.81", "--body-rate", "0", "0.5", "0",
                 "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["hub_motion"]["acceleration"] == [0.0, 0.0, 9.81]
    assert data["hub_motion"]["body_rate"] == [0.0, 0.5, 0.0]
    system, inputs, options = br.build_system(br.load_config(cfg))
    from dataclasses import replace
    sol = solve_static(system, replace(inputs, hub_acceleration=(0.0, 0.0, 9.81), body_rate=(0.0, 0.5, 0.0)), options)
    name = next(iter(sol.beams))
    assert np.allclose(data["beams"][name]["displacements"], sol.beams[name].displacements, rtol=1e-12, atol=1e-300)
    assert "hub motion (hub frame)" in capsys.readouterr().out
    with pytest.raises(SystemExit) as ex:
        main(["static", str(cfg), "--body-rate", "0", "nan", "0"])
    assert ex.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("bearingless-rotor static: error: argument --body-rate")


@pytest.mark.validation
def test_runtime_hub_twist_gives_the_gyroscopic_moment_on_every_blade():
    """Reference as the steady gyroscopic test: with a hub twist of pitch
    rate q in the shaft frame, the root flap moment of blade k at azimuth
    ``psi + psi_k`` is ``-2 Omega q I_beta sin(psi + psi_k)`` within 1 %
    (cos part and mean below 1 %), for both blades of a two-bladed rotor
    (``RotorRuntime``, the node's solver API), over the second revolution
    after the twist was set (a step from rest: the first one settles)."""
    from bearingless_ros.rotor import RotorRuntime
    R, mu, Om, q = 5.0, 10.0, 40.0, 0.2
    T = 2 * np.pi / Om
    rt = RotorRuntime([_spinning_blade(R, mu, elements=16) for _ in range(2)], T / 100, initial_speed=Om,
                      max_rotor_speed=100.0, options=TimeOptions(rho_inf=0.5), workers=1)
    rt.set_hub_twist((0.0, 0.0, 0.0), (0.0, q, 0.0))
    psi, my = [], [[], []]
    for k in range(200):                     # the twist starts as a step: one revolution to settle
        rt.advance((k + 1) * T / 100)
        if k >= 100:
            psi.append(rt.azimuth)
            for b in range(2):
                my[b].append(rt.snapshot(b).hub["blade"].moment)
    psi = np.array(psi)
    assert rt.azimuth == pytest.approx(Om * 2 * T, rel=1e-12)
    ref = 2 * Om * q * mu * R**3 / 3
    for b in range(2):
        m = np.array(my[b])
        # the snapshot is in rotor_hub: blade k's own flap moment is about its own y axis (turned by psi_k)
        pk = np.pi * b
        m_flap = -np.sin(pk) * m[:, 0] + np.cos(pk) * m[:, 1]
        c0, c, s = _one_per_rev(psi + pk, m_flap)
        assert -s == pytest.approx(ref, rel=1e-2)
        assert abs(c) < 1e-2 * ref and abs(c0) < 1e-2 * ref
    rt.close()


def test_runtime_rejects_and_counts_bad_hub_motion():
    """Reference: docs/ros.md input rules: a non-finite or out-of-range hub
    twist/accel is refused with ``InputError`` (reason ``non_finite`` /
    ``out_of_range``), as is one in another frame than ``rotor_shaft``
    (``wrong_frame``); each is counted by input and reason and changes
    nothing."""
    from bearingless_ros.rotor import InputError, RotorRuntime
    rt = RotorRuntime(_spinning_blade(elements=4), 1e-3, initial_speed=10.0, max_body_rate=1.0,
                      max_hub_acceleration=50.0)
    for call, args, reason in ((rt.set_hub_twist, ((0, 0, 0), (0, math.nan, 0)), "non_finite"),
                               (rt.set_hub_twist, ((0, 0, 0), (0, 1.5, 0)), "out_of_range"),
                               (rt.set_hub_accel, ((60.0, 0, 0), (0, 0, 0)), "out_of_range"),
                               (rt.set_hub_accel, (("a", 0, 0), (0, 0, 0)), "non_finite")):
        with pytest.raises(InputError) as err:
            call(*args)
        assert err.value.reason == reason
    with pytest.raises(InputError) as err:
        rt.set_hub_twist((0, 0, 0), (0, 0.1, 0), frame_id="rotor_hub")
    assert err.value.reason == "wrong_frame"
    st = rt.status
    assert st.rejected_hub_motion == {"twist": {"non_finite": 1, "out_of_range": 1, "wrong_frame": 1},
                                      "accel": {"non_finite": 1, "out_of_range": 1}}
    assert st.rejected_inputs == 5
    assert rt.hub_motion() == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    # the body rate follows the last angular acceleration, limited to max_body_rate
    rt.set_hub_accel((0.0, 0.0, 0.0), (0.0, 0.5, 0.0))
    assert rt.hub_motion(1.0)[2] == pytest.approx((0.0, 0.5, 0.0))
    assert rt.hub_motion(10.0)[2] == pytest.approx((0.0, 1.0, 0.0))
    rt.close()


def test_runtime_steps_equal_the_integrator_with_the_same_hub_motion():
    """Reference: an ``Integrator`` run with the per-step body rate and
    acceleration turned into the blade frame by hand (``Inputs.from_shaft``
    at the trapezoidal azimuth); the runtime's state equals it exactly."""
    from bearingless_ros.rotor import RotorRuntime
    Om, dt, n = 20.0, 2e-3, 30
    rt = RotorRuntime(_spinning_blade(elements=6), dt, initial_speed=Om)
    rt.set_hub_twist((1.0, 0.0, 0.0), (0.05, 0.0, 0.02))
    rt.set_hub_accel((0.0, 3.0, -2.0), (0.0, 0.4, 0.0))
    rt.advance(n * dt)
    system = _spinning_blade(elements=6)
    integ = Integrator.from_steady(system, Inputs(rotor_speed=Om))
    rows = []
    for k in range(1, n + 1):
        w = np.array([0.05, 0.4 * k * dt, 0.02])
        i = Inputs.from_shaft(Om, Om * k * dt, angular_velocity=w, acceleration=(0.0, 3.0, -2.0))
        rows.append([i.body_rate, i.hub_acceleration])
    integ.run(dt, n, np.full(n, Om), hub_motion=np.array(rows))
    assert np.allclose(rt.integrator.x, integ.x, rtol=0, atol=1e-12 * np.abs(integ.x).max())
    assert rt.integrator.azimuth == pytest.approx(Om * n * dt, rel=1e-12)
    rt.close()


def test_hub_motion_the_solver_diverges_with_is_rejected_and_the_run_goes_on():
    """Reference: docs/ros.md "Solver trouble": an accepted hub accel that
    the solver cannot follow (1e8 m/s^2 with the limit raised) is rejected
    after the fact (``diverged``, counted for ``accel``), the hub motion
    before it is back in effect and the batch is taken again: every step of
    the advance is done."""
    from bearingless_ros.rotor import RotorRuntime
    system, _, so = br.build_system(br.load_config(ROOT / "test" / "data" / "small_rotor.yaml"))
    rt = RotorRuntime(system, 0.001, initial_speed=20.0, max_rotor_speed=30.0, static_options=so,
                      options=TimeOptions(rho_inf=0.5, tolerance=1e-7), max_hub_acceleration=1e12)
    rt.set_hub_twist((0.0, 0.0, 0.0), (0.0, 0.1, 0.0))
    assert rt.advance(0.01) == 10
    rt.set_hub_accel((0.0, 0.0, 1e8), (0.0, 0.0, 0.0))
    assert rt.advance(0.02) == 10
    st = rt.status
    assert st.rejected_hub_motion["accel"] == {"diverged": 1} and st.rejected_hub_motion["twist"] == {}
    assert st.level == "ERROR" and "hub twist/accel rejected" in st.message
    assert rt.hub_motion() == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.0))
    assert rt.time == pytest.approx(0.02)
    rt.close()


def test_modes_cli_takes_hub_motion(tmp_path):
    """Reference: ``speed_sweep`` with the same constant hub motion (a body
    rate of 2 rad/s about hub x): the CLI's fan table equals it (1e-7, the
    CSV's precision), and it
    differs from the sweep without hub motion."""
    import csv
    from bearingless_ros.analyses.modal import speed_sweep
    from bearingless_ros.cli import main
    cfg = ROOT / "config" / "table1_cantilever.yaml"
    assert main(["modes", str(cfg), "--rpm", "0,300", "--modes", "3", "--body-rate", "2", "0", "0",
                 "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(next(tmp_path.glob("*_modes.csv")))))
    got = np.array([float(r["frequency_hz"]) for r in rows])
    system, _, options = br.build_system(br.load_config(cfg))
    speeds = np.array([0.0, 300.0]) * 2 * np.pi / 60
    ref = speed_sweep(system, speeds, n_modes=3, options=options, inputs=Inputs(body_rate=(2.0, 0.0, 0.0)))
    want = np.array([m.frequency_hz for r in ref for m in r.modes])
    assert np.allclose(np.sort(got), np.sort(want), rtol=1e-7, atol=0)          # the CSV keeps 8 digits
    plain = speed_sweep(system, speeds, n_modes=3, options=options)
    assert np.abs(np.sort(want) - np.sort([m.frequency_hz for r in plain for m in r.modes])).max() > 1e-6


@pytest.mark.validation
def test_hinged_blade_in_a_pitch_rate_carries_the_gyroscopic_moment_on_its_hinge_spring():
    """The issue's hinged version: a rigid blade (R = 5 m, 10 kg/m) on a flap
    hinge at the rotor axis (e = 0) with a hinge spring k = I_beta Omega^2 and
    damper c (zeta 0.4 of the hinged flap mode, nu = sqrt(2)/rev), spinning at
    Omega in a hub pitching at a steady rate q.  Reference: the flap equation
    I_beta (beta'' + Omega^2 beta) + c beta' + k beta = M_g with the gyroscopic
    moment M_g = 2 Omega q I_beta sin(psi) (Johnson, Rotorcraft Aeromechanics,
    gyroscopic flap moment; the sign is the hinge axis'): in the periodic
    state the 1/rev inertia and centrifugal terms cancel (beta'' = -Omega^2
    beta), so the spring-damper moment k beta + c beta' equals M_g exactly,
    whatever k and c.  From a time run (dt = T/100, the start transient damped
    over three revolutions, the fourth measured): amplitude 2 Omega q I_beta
    within 1 %, in phase with sin(psi) (cos part and mean below 1 % of it)."""
    from bearingless_ros.mechanics.connections import Hinge, PointRef
    from bearingless_ros.mechanics.system import StructuralSystem
    R, mu, Om, q = 5.0, 10.0, 40.0, 0.2
    I_beta = mu * R**3 / 3
    k = I_beta * Om**2
    c = 2 * 0.4 * I_beta * math.sqrt(2.0) * Om
    beam = straight_beam("blade", length=R, elements=16, EI=1e9, EI_lag=1e9, GJ=1e8, mass=mu)
    system = StructuralSystem([beam], hinges=[Hinge("flap", PointRef("blade", 0), None, axis=np.array([0.0, 1.0, 0.0]),
                                                    stiffness=k, damping=c)])
    T = 2 * np.pi / Om
    n = 100
    dt = T / n
    integ = Integrator.from_steady(system, Inputs.from_shaft(Om, 0.0, angular_velocity=(0.0, q, 0.0)),
                                   options=TimeOptions(rho_inf=0.8))
    psi, mh = [], []
    for j in range(1, 4 * n + 1):
        body = Inputs.from_shaft(Om, Om * j * dt, angular_velocity=(0.0, q, 0.0)).body_rate
        integ.run(dt, 1, [Om], hub_motion=[[body, (0.0, 0.0, 0.0)]])
        if j > 3 * n:
            psi.append(integ.azimuth)
            mh.append(system.hinge_states(integ.x, integ.xdot, integ.q_ref)["flap"][2])
    c0, cc, s = _one_per_rev(np.array(psi), np.array(mh))
    ref = 2 * Om * q * I_beta
    assert abs(s) == pytest.approx(ref, rel=1e-2)
    assert abs(cc) < 1e-2 * ref and abs(c0) < 1e-2 * ref
    angle = np.array([system.hinge_states(integ.x, integ.xdot, integ.q_ref)["flap"][0]])
    assert np.all(np.abs(angle) < 0.05)          # small flapping: the linear reference holds
