"""One inflow for the rotor (`aerodynamics.inflow_coupling: rotor`;
analyses/rotor_inflow.py, rotor/runtime.py): the blades' thrust and hub
moments summed, the rotor's momentum or Pitt-Peters inflow handed to every
blade once per coupling interval.

References: the uniform momentum inflow of the rotor thrust, T = 2 rho A
v sqrt(V_xy^2 + (V_z + v)^2) (Glauert; Johnson, *Rotorcraft Aeromechanics*
2013, Sec. 4.1), written here; Pitt & Peters (1981): steady states v = L c
with L = diag(1/(2 V_T), ...) in axial flight.  The per-blade model
(`inflow_coupling: blade`, N_b times the blade's thrust) is the reference
of the steady states of N identical blades.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from testkit import assert_jacobians_match_fd
from test_aerodynamics import OMEGA, R, RHO, _aero, _clamped_blade

from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.analyses.rotor_inflow import RotorInflow, blade_loads, momentum_inflow, pitt_peters_step
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.inflow import AIR_PRESCRIBED, AIR_PRESCRIBED_INFLOW
from bearingless_ros.mechanics.system import Inputs

THETA0 = math.radians(8.0)
BLADES = 4
DT = 2 * math.pi / OMEGA / 180


def _coupled(inflow="momentum", coupling="rotor", **kw):
    return dataclasses.replace(_aero(THETA0, inflow=inflow, **kw), inflow_coupling=coupling)


def _rotor(aero, **kw):
    from bearingless_ros.rotor import RotorRuntime
    return RotorRuntime([_clamped_blade(aero) for _ in range(BLADES)], DT, initial_speed=OMEGA, workers=1,
                        options=TimeOptions(tolerance=1e-9), **kw)


def _inflows(rt):
    return np.array([b.integrator.x[b.system.inflow_cols] for b in rt.blades])


# ----------------------------------------------------------------- the pinned rows
@pytest.mark.parametrize("inflow", ["momentum", "pitt_peters"])
def test_prescribed_inflow_jacobian_matches_finite_differences(rng, inflow):
    """With the inflow prescribed (the rows `v - p`, the air loads still
    depending on v) the system Jacobians equal central differences (step
    1e-6) to 1e-6 of the largest entry at a random state in climbing forward
    flight, and the inflow rows are exactly v - p."""
    aero = _coupled(inflow, ac_offset=0.03, cm0=-0.02, twist_tip=-0.05)
    sys_ = _clamped_blade(aero, elements=4, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1, i33=0.2)
    air = sys_.pack.aero.air
    p = np.array([7.0, 1.0, -0.5])[:len(sys_.inflow_cols)]
    air[AIR_PRESCRIBED] = 1.0
    air[AIR_PRESCRIBED_INFLOW:AIR_PRESCRIBED_INFLOW + p.size] = p
    x = rng.normal(scale=0.02, size=sys_.n)
    x[sys_.inflow_cols] = np.array([8.0, 1.5, -2.0])[:p.size]
    xd = rng.normal(scale=0.5, size=sys_.n)
    inp = Inputs(rotor_speed=OMEGA, hub_velocity=(20.0, -5.0, 2.0), azimuth=0.4, collective=0.1)
    q = np.array([1.0, 0, 0, 0])
    r = sys_.residual(x, xd, inp, q)[0]
    np.testing.assert_allclose(r[sys_.inflow_rows], x[sys_.inflow_cols] - p, rtol=0, atol=1e-14)
    assert_jacobians_match_fd(sys_, x, xd, inp, q)


# ----------------------------------------------------------------- the rotor-level state
@pytest.mark.validation
def test_momentum_inflow_is_glauerts_root():
    """`momentum_inflow` solves T = 2 rho A v sqrt(V_xy^2 + (V_z + v)^2 +
    eps^2) (1e-12) in hover, climb and forward flight."""
    for T, V in ((5e3, (0, 0, 0)), (5e3, (0, 0, 4.0)), (5e3, (30.0, 0, -1.0)), (-2e3, (0, 0, 0))):
        v = momentum_inflow(T, RHO, R, V, 0.01)
        S = math.sqrt(V[0] ** 2 + V[1] ** 2 + (V[2] + v) ** 2 + 1e-4)
        assert 2 * RHO * math.pi * R ** 2 * v * S == pytest.approx(T, rel=1e-12)


@pytest.mark.validation
def test_pitt_peters_step_reaches_the_steady_state_with_its_time_constant():
    """Backward Euler of R M v_dot + L^-1 v = c in hover: the first step
    goes h / (tau + h) of the way to L c (1e-9; tau = R M_0 / (2 V_T) at the
    start, L frozen there), and 400 steps reach the steady state v_0 =
    c_0 / (2 V_T), the momentum inflow (1e-10), the cyclic states staying 0."""
    T = 8e3
    c = np.array([T, 0.0, 0.0]) / (RHO * math.pi * R ** 2)
    v_end = momentum_inflow(T, RHO, R, (0, 0, 0), 0.01)
    v = np.array([0.5 * v_end, 0.0, 0.0])
    vt = math.sqrt(v[0] ** 2 + 1e-4)
    tau = R * 8 / (3 * math.pi) / (2 * vt)      # R M_0 L_00, L_00 = 1 / (2 V_T) in hover
    h = 0.1 * tau
    v1 = pitt_peters_step(v, c, h, R, (0, 0, 0), 0.01)
    target = c[0] / (2 * vt)                  # L c at the start's V_T
    assert v1[0] - v[0] == pytest.approx((target - v[0]) * h / (tau + h), rel=1e-9)
    for _ in range(400):
        v = pitt_peters_step(v, c, h, R, (0, 0, 0), 0.01)
    assert v[0] == pytest.approx(v_end, rel=1e-10) and abs(v[1]) + abs(v[2]) < 1e-12


# ----------------------------------------------------------------- the runtime
@pytest.fixture(scope="module")
def hover_static():
    sys_ = _clamped_blade(_aero(THETA0))
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    assert sol.report.converged
    return sys_, sol


def test_shared_inflow_is_one_for_all_blades_and_carries_their_summed_thrust(hover_static):
    """Four identical blades, rotor coupling, hover at 40 rad/s: after a
    climb input (3 m/s, a transient) every blade's inflow unknown is the one
    rotor inflow (1e-12), the rotor's thrust is the sum of the blades' at the
    update (1e-12), and the inflow is Glauert's root of that thrust (1e-12)."""
    rt = _rotor(_coupled())
    rt.set_hub_twist((0.0, 0.0, 3.0), (0.0, 0.0, 0.0))
    rt.advance(rt.time + 20 * DT)
    assert rt.status.rejected_inputs == 0 and rt.hub_motion()[0] == (0.0, 0.0, 3.0)
    v = _inflows(rt)
    assert np.abs(v - v[0]).max() <= 1e-12 * abs(v[0, 0])
    assert v[0, 0] == pytest.approx(rt.rotor_inflow.state[0], rel=1e-12)
    T = sum(b.integrator.aero_state().thrust for b in rt.blades)
    loads = [blade_loads(b.system, b.integrator.aero_state(), b.integrator.azimuth) for b in rt.blades]
    rt.advance(rt.time + DT)
    assert rt.rotor_inflow.loads[0] == pytest.approx(T, rel=1e-12)
    np.testing.assert_allclose(rt.rotor_inflow.loads, np.sum(loads, axis=0), rtol=1e-12, atol=1e-9)
    assert rt.rotor_inflow.state[0] == pytest.approx(momentum_inflow(T, RHO, R, (0, 0, 3.0), 0.01), rel=1e-12)
    assert np.abs(_inflows(rt) - rt.rotor_inflow.state[0]).max() <= 1e-12 * abs(v[0, 0])


@pytest.mark.slow
@pytest.mark.parametrize("inflow", ["momentum", "pitt_peters"])
def test_shared_inflow_of_identical_blades_in_axial_flight_is_the_per_blade_model(inflow):
    """Four identical blades.  In hover, from the steady start, the
    rotor-coupled run (explicit, one step of delay) holds the per-blade
    model's steady state (the static solve with 4 times the blade's thrust):
    thrust and inflow of every blade within 1e-10 after 50 steps.  After a
    3 m/s climb input, the rotor-coupled and the per-blade run both settle
    on the static solve of the climb: within 1e-5 after 1.5 s (measured
    2e-7 per blade and 1.4e-6 rotor-coupled with momentum, 5e-8 with
    Pitt-Peters: the stiff blade's slowly decaying transient).  With Pitt-Peters
    the rotor's hub moments of the four blades cancel (1e-9 of T R), so the
    cyclic states stay 0 (1e-9 m/s)."""
    climb = (0.0, 0.0, 3.0)
    refs = {}
    for vel in ((0.0, 0.0, 0.0), climb):
        ref = solve_static(_clamped_blade(_aero(THETA0, inflow=inflow)), Inputs(rotor_speed=OMEGA, hub_velocity=vel))
        assert ref.report.converged
        refs[vel] = ref.aero
    for coupling in ("blade", "rotor"):
        rt = _rotor(_coupled(inflow, coupling))
        if coupling == "rotor":
            rt.advance(rt.time + 50 * DT)
            for b in rt.blades:
                st = b.integrator.aero_state()
                assert st.thrust == pytest.approx(refs[(0.0, 0.0, 0.0)].thrust, rel=1e-10)
                assert st.induced_velocity == pytest.approx(refs[(0.0, 0.0, 0.0)].induced_velocity, rel=1e-10)
        rt.set_hub_twist(climb, (0.0, 0.0, 0.0))
        rt.advance(rt.time + 1.5)
        assert rt.status.rejected_inputs == 0 and rt.status.failures == 0
        for b in rt.blades:
            st = b.integrator.aero_state()
            assert st.thrust == pytest.approx(refs[climb].thrust, rel=1e-5), coupling
            assert st.induced_velocity == pytest.approx(refs[climb].induced_velocity, rel=1e-5), coupling
        if coupling == "rotor":
            T = rt.rotor_inflow.loads[0]
            assert np.abs(rt.rotor_inflow.loads[1:]).max() < 1e-9 * T * R
            if inflow == "pitt_peters":
                assert np.abs(rt.rotor_inflow.state[1:]).max() < 1e-9


# ----------------------------------------------------------------- configuration and the one-blade analyses
def _write(tmp_path, edit):
    import yaml
    from test_aerodynamics import HOVER_YAML
    d = yaml.safe_load(HOVER_YAML)
    edit(d["aerodynamics"])
    p = tmp_path / "coupling.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


@pytest.mark.parametrize("edit,field,words", [
    (lambda a: a.update(inflow_coupling="fuselage"), "aerodynamics.inflow_coupling", "blade, rotor"),
    (lambda a: a.update(inflow_coupling="rotor", inflow="bemt"), "aerodynamics.inflow_coupling",
     "needs `inflow: momentum` or `pitt_peters`"),
    (lambda a: a.update(inflow_coupling="rotor", inflow="none"), "aerodynamics.inflow_coupling", "rotor needs"),
    (lambda a: a.update(inflow_interval=2), "aerodynamics.inflow_interval", "needs `inflow_coupling: rotor`"),
    (lambda a: a.update(inflow_coupling="rotor", inflow_interval=0), "aerodynamics.inflow_interval", ">= 1"),
    (lambda a: a.update(inflow_coupling="rotor", inflow_interval=1.5), "aerodynamics.inflow_interval",
     "must be an integer"),
])
def test_bad_inflow_coupling_is_one_config_error(tmp_path, edit, field, words):
    """An unknown coupling, or `rotor` with an inflow that has no rotor
    state, is one ConfigError line naming the file and the field."""
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    with pytest.raises(ConfigError) as err:
        build_system(load_config(_write(tmp_path, edit)))
    msg = str(err.value)
    assert field in msg and "coupling.yaml" in msg and words in msg and "\n" not in msg


def test_model_file_rotor_coupling_builds_the_shared_inflow(tmp_path):
    """`inflow_coupling: rotor` in a model file: `RotorRuntime.from_config`
    builds `rotor.blades` blades sharing one rotor inflow, updated every
    `inflow_interval` steps of the file (an argument overrides it)."""
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.rotor import RotorRuntime
    cfg = load_config(_write(tmp_path, lambda a: a.update(inflow_coupling="rotor", inflow_interval=3)))
    with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, workers=1, inflow_interval=5) as rt:
        assert rt.inflow_interval == 5
    with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, workers=1) as rt:
        assert rt.n_blades == 4 and rt.rotor_inflow is not None and rt.inflow_interval == 3
        assert rt.system.aerodynamics.inflow_coupling == "rotor"
        rt.advance(rt.time + 3 * DT)
        v = _inflows(rt)
        assert np.abs(v - rt.rotor_inflow.state[0]).max() <= 1e-12 * abs(v[0, 0])


def test_periodic_in_axial_flight_is_the_same_for_either_coupling():
    """In a 3 m/s climb (axial flight) a one-blade periodic analysis with
    `inflow_coupling: rotor` is the per-blade one (its rows are the rotor's
    there, module docstring of analyses/rotor_inflow.py): the same periodic
    state to 1e-12 of its largest entry, converged."""
    from bearingless_ros.analyses.periodic import FlightCondition, PeriodicOptions, solve_periodic
    cond = FlightCondition.from_advance_ratio(OMEGA, 0.0, R, climb_ratio=3.0 / (OMEGA * R))
    opts = PeriodicOptions(steps_per_revolution=36)
    sols = [solve_periodic(_clamped_blade(_coupled(coupling=c), elements=4), cond, opts) for c in ("blade", "rotor")]
    assert all(s.report.converged for s in sols)
    assert np.abs(sols[0].x0 - sols[1].x0).max() <= 1e-12 * np.abs(sols[0].x0).max()


def test_pitt_peters_rotor_at_zero_thrust_in_still_air_steps():
    """Pitt-Peters rotor inflow, four blades at rest in still air (no
    thrust, no flow through the disc: the cyclic gains of L are 0, L
    singular): the runtime steps with no fault and the rotor's inflow stays
    finite, 0 (1e-12 m/s), the backward-Euler step solving without L^-1."""
    from bearingless_ros.rotor import RotorRuntime

    aero = dataclasses.replace(_aero(0.0, inflow="pitt_peters"), inflow_coupling="rotor")
    with RotorRuntime([_clamped_blade(aero) for _ in range(BLADES)], DT, initial_speed=0.0, workers=1,
                      options=TimeOptions(tolerance=1e-9)) as rt:
        for n in range(3):
            rt.advance((n + 1) * DT)
        assert rt.rotor_inflow.updates >= 2 and rt.status.failures == 0
        assert np.isfinite(rt.rotor_inflow.state).all() and np.abs(rt.rotor_inflow.state).max() <= 1e-12


def test_the_rotor_inflow_is_updated_once_per_step_from_the_start():
    """A rotor started from rest with the rotor inflow (momentum, interval
    1): the start's update is the first step's, so after one step the
    inflow has been updated once and after two steps twice, the last at
    the second step's start (its `time`, 1e-15 s).  The warm-up followed
    the first update's pinning of the inflow rows: the first step reuses
    its Newton matrix (no factorisation in the four blades)."""
    with _rotor(_coupled()) as rt:
        assert rt.rotor_inflow.updates == 1
        rt.advance(DT)
        assert rt.rotor_inflow.updates == 1 and rt.status.factorizations == 0
        rt.advance(2 * DT)
        assert rt.rotor_inflow.updates == 2 and rt.rotor_inflow.time == pytest.approx(DT, abs=1e-15)
