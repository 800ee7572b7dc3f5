"""The rotor inflow of a periodic state in forward flight
(`aerodynamics.inflow_coupling: rotor`; analyses/periodic_inflow.py): the
one-blade periodic solve iterates the rotor's inflow from the blades at
their azimuths.

References: a time run of the whole four-blade rotor (`RotorRuntime`,
every blade its own system, the rotor inflow updated every step from the
sum of their loads) started in the periodic state must go through it again
a revolution later; Glauert's momentum equation T = 2 rho A v sqrt(V_xy^2
+ (V_z + v)^2 + eps^2) (Johnson, *Rotorcraft Aeromechanics* 2013, Sec.
4.1), written here, for the thrust summed over the blades at their
azimuths.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from test_periodic import OMEGA, R, RHO
from test_trim import articulated_blade

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.periodic import FlightCondition, PeriodicError, PeriodicOptions, Revolution, solve_periodic

STEPS = 36                                 # per revolution, a multiple of the 4 blades
DT = 2 * math.pi / OMEGA / STEPS           # s
TIME = TimeOptions(tolerance=1e-10, max_cutbacks=3)
CONDITION = FlightCondition.from_advance_ratio(OMEGA, 0.2, R, collective=math.radians(6.0),
                                               cyclic_sin=math.radians(-2.0))


def _solve(inflow):
    sol = solve_periodic(articulated_blade(inflow, coupling="rotor"), CONDITION,
                         PeriodicOptions(steps_per_revolution=STEPS, time=TIME))
    assert sol.report.converged and sol.report.inflow_iterations >= 2, sol.report.summary()
    return sol


@pytest.mark.parametrize("inflow", ["momentum", "pitt_peters"])
def test_the_rotor_started_in_the_periodic_state_goes_through_it_again(inflow):
    """mu = 0.2, theta0 6 deg, theta1s -2 deg, 36 steps.  Four blades in a
    `RotorRuntime` started in the solution (blade k at psi_k) and stepped
    one revolution with the solve's step: at every step the rotor inflow
    is the solution's (1e-7 of its largest: the inflow iteration's
    tolerance 1e-8), the first step reuses the warm-up's Newton matrix
    (no factorisation), and after the revolution every blade is in the state
    it started in, the periodic one at psi_k (all unknowns and rates,
    scaled, 1e-7 of the largest)."""
    from bearingless_ros.rotor import RotorRuntime

    sol = _solve(inflow)
    system = sol.system
    rev = Revolution(system, CONDITION, sol.x0, sol.xdot0, sol.q_ref, [], sol.options, inflow=sol.inflow)
    w = system.col_scale
    with RotorRuntime([articulated_blade(inflow, coupling="rotor") for _ in range(4)], DT, initial_speed=OMEGA,
                      workers=1, options=TIME, max_pitch=0.5) as rt:
        rt.start_periodic(sol)
        scale = np.abs(sol.inflow).max()
        for n in range(STEPS):
            rt.advance((n + 1) * DT)           # (over step n the inflow of its start)
            assert np.abs(rt.rotor_inflow.state - sol.inflow[n]).max() <= 1e-7 * scale, n
            if n == 0:                          # warmed up with the inflow rows pinned: no refactoring
                assert rt.status.factorizations == 0
        assert rt.status.failures == 0
        for k, b in enumerate(rt.blades):
            want = np.concatenate([rev.xs[9 * k], rev.xds[9 * k] / OMEGA]) / np.tile(w, 2)
            got = np.concatenate([b.integrator.x, b.integrator.xdot / OMEGA]) / np.tile(w, 2)
            assert np.abs(got - want).max() <= 1e-7 * np.abs(want).max(), k


@pytest.mark.validation
def test_momentum_inflow_of_every_step_is_glauerts_for_the_blades_summed_thrust():
    """Momentum inflow, the same flight: the inflow held over step n
    satisfies Glauert's equation (Johnson, *Rotorcraft Aeromechanics* 2013,
    Sec. 4.1) for the rotor thrust at the step's start,
    the sum of the blade's thrust (`aero_state`) at the four azimuths psi_n
    + psi_k, i.e. at its steps n + 9 k of the revolution (1e-7 relative:
    the inflow iteration's tolerance 1e-8); the inflow varies over the
    revolution with the 4/rev of the summed thrust (period 9 steps, 1e-12)
    and differs from the per-blade model's (its own 1/rev)."""
    sol = _solve("momentum")
    system = sol.system
    rev = Revolution(system, CONDITION, sol.x0, sol.xdot0, sol.q_ref, [], sol.options, inflow=sol.inflow)
    dpsi = 2 * math.pi / STEPS
    thrust = np.array([system.aero_state(rev.xs[m], rev.xds[m], CONDITION.inputs_at(m * dpsi), sol.q_ref).thrust
                       for m in range(STEPS)])
    vx, vy, vz = CONDITION.hub_velocity
    eps = system.aerodynamics.inflow_epsilon
    for n in range(STEPS):
        T = sum(thrust[(n + 9 * k) % STEPS] for k in range(4))
        v = sol.inflow[n, 0]
        glauert = 2 * RHO * math.pi * R ** 2 * v * math.sqrt(vx ** 2 + vy ** 2 + (vz + v) ** 2 + eps ** 2)
        assert glauert == pytest.approx(T, rel=1e-7), n
    assert np.abs(sol.inflow[:9] - sol.inflow[9:18]).max() <= 1e-12 * sol.inflow.max()
    assert np.ptp(sol.inflow) > 1e-4 * sol.inflow.max()


def test_pitt_peters_inflow_of_every_step_is_the_backward_euler_step_of_the_summed_loads():
    """Pitt-Peters, the same flight: written here from the blade's
    element forces (`aero_state`), the rotor's thrust and moments at step
    n sum the four blades at psi_n + psi_k (blade 0's state at step n + 9 k),
    T = sum F_z, M_s = sum Y F_z, M_c = sum X F_z over the element centres
    turned into the shaft frame (docs/theory.md (T59)); the inflow held over
    step n is then the backward-Euler step R M (v_n - v_{n-1}) / dt +
    L^-1 v_n = c_n, c = (T, M_s / R, M_c / R) / (rho pi R^2), M = diag(8 /
    (3 pi), 16 / (45 pi), 16 / (45 pi)) (Pitt & Peters), L (the gain
    matrix, `pitt_peters_matrix`, tested on its own) at v_{n-1}, around the
    periodic revolution (residual 1e-7 of the largest inflow: the inflow
    iteration's tolerance 1e-8)."""
    from bearingless_ros.mechanics.inflow import pitt_peters_matrix

    sol = _solve("pitt_peters")
    system = sol.system
    rev = Revolution(system, CONDITION, sol.x0, sol.xdot0, sol.q_ref, [], sol.options, inflow=sol.inflow)
    dpsi = 2 * math.pi / STEPS
    blade = []
    for m in range(STEPS):
        st = system.aero_state(rev.xs[m], rev.xds[m], CONDITION.inputs_at(m * dpsi), sol.q_ref)
        fz, X = st.force[:, 2], system.centres[st.elements]
        c, s = math.cos(m * dpsi), math.sin(m * dpsi)
        blade.append((fz.sum(), ((s * X[:, 0] + c * X[:, 1]) * fz).sum(), ((c * X[:, 0] - s * X[:, 1]) * fz).sum()))
    blade = np.array(blade)
    RM = R * np.diag([8 / (3 * math.pi), 16 / (45 * math.pi), 16 / (45 * math.pi)]) / DT
    vx, vy, vz = CONDITION.hub_velocity
    vxy = math.hypot(vx, vy)
    eps = system.aerodynamics.inflow_epsilon
    v = sol.inflow
    scale = np.abs(v).max()
    for n in range(STEPS):
        T, Ms, Mc = sum(blade[(n + 9 * k) % STEPS] for k in range(4))
        cn = np.array([T, Ms / R, Mc / R]) / (RHO * math.pi * R ** 2)
        L, dL = np.empty((3, 3)), np.empty((3, 3))
        pitt_peters_matrix(vxy, vz, float(v[n - 1, 0]), eps ** 2, -vx / vxy, -vy / vxy, L, dL)
        residual = L @ (RM @ (v[n] - v[n - 1]) - cn) + v[n]        # L times the step's equation
        assert np.abs(residual).max() <= 1e-7 * scale, n
    assert np.abs(v[:, 1:]).max() > 1e-3 * scale            # the cyclic states carry the moments


def test_the_rotor_inflow_needs_every_blade_on_a_step():
    """18 steps per revolution do not put the four blades' azimuths on
    steps: one PeriodicError line saying so."""
    with pytest.raises(PeriodicError, match="multiple of the 4 blades") as err:
        solve_periodic(articulated_blade("momentum", coupling="rotor"), CONDITION,
                       PeriodicOptions(steps_per_revolution=18))
    assert "\n" not in str(err.value)


def test_a_warmed_up_integrator_takes_the_prescribed_inflow_at_once():
    """Pinning the inflow rows after steps on the blade's own rows (the
    runtime's warm-up, then the rotor's first inflow) drops the Newton
    matrix: the step is not cut back and equals a fresh integrator's (1e-12
    of the largest scaled unknown)."""
    sol = _solve("momentum")
    out = []
    for warm in (False, True):
        system = articulated_blade("momentum", coupling="rotor")
        integ = Integrator(system, sol.x0, sol.xdot0, sol.q_ref, CONDITION.inputs_at(0.0), [], 0.0, TIME)
        if warm:
            integ.warm_up(DT)
        integ.prescribe_inflow(sol.inflow[0])
        report = integ.run(DT, 1)
        assert report.cutbacks == 0
        out.append(integ.x / system.col_scale)
    assert np.abs(out[1] - out[0]).max() <= 1e-12 * np.abs(out[0]).max()


def test_a_failing_rotor_inflow_update_is_one_periodic_error_line(monkeypatch):
    """The momentum root failing inside the inflow update (its
    `RuntimeError`) ends the solve with one PeriodicError line naming the
    rotor inflow, not a traceback of the update."""
    from bearingless_ros.analyses import periodic_inflow

    def fails(thrust, *args):
        raise RuntimeError(f"rotor momentum inflow did not converge (thrust {thrust:g} N)")

    monkeypatch.setattr(periodic_inflow, "momentum_inflow", fails)
    with pytest.raises(PeriodicError, match="^rotor inflow: rotor momentum inflow did not converge") as err:
        solve_periodic(articulated_blade("momentum", coupling="rotor"), CONDITION,
                       PeriodicOptions(steps_per_revolution=STEPS, time=TIME))
    assert "\n" not in str(err.value)


def _iteration(thrust0):
    """An inflow iteration of the articulated blade in the test flight
    (relaxation 1) starting from the rotor inflow of a steady thrust
    `thrust0` N, and the history G(T) of a steady rotor thrust T."""
    from bearingless_ros.analyses.periodic_inflow import InflowIteration, inflow_history

    system = articulated_blade("momentum", coupling="rotor")

    def G(T):
        loads = np.tile([T, 0.0, 0.0], (STEPS, 1))
        return inflow_history(loads, system.aerodynamics, R, CONDITION.hub_velocity, DT, [0.0])

    return InflowIteration(system, CONDITION, STEPS, 1.0, start=G(thrust0)), G


def _blade(T):
    """Blade 0's loads (steps, 3) giving a steady rotor thrust T N."""
    return np.tile([T / 4, 0.0, 0.0], (STEPS, 1))


def test_anderson_zero_is_the_plain_inflow_iteration(monkeypatch):
    """`ANDERSON = 0` keeps no updates: with relaxation 1 every update
    moves the history to G of its loads (1e-12), whatever came before."""
    from bearingless_ros.analyses import periodic_inflow

    monkeypatch.setattr(periodic_inflow, "ANDERSON", 0)
    it, G = _iteration(1000.0)
    for T in (1010.0, 1015.0, 1017.0):
        it.update(_blade(T))
        assert np.abs(it.history - G(T)).max() <= 1e-12 * G(T).max(), T


def test_a_growing_inflow_change_takes_the_plain_step_and_two_in_a_row_stop():
    """Loads whose rotor inflow moves more at every update (thrust 1010,
    1040, 1130 N after 1000 N): the second change is larger than the
    first, so the memory is cleared and the history is G of the loads
    (1e-12; the mixing would extrapolate off it); the third grows again:
    `stopped` says the iteration diverges, with the changes, in one line."""
    it, G = _iteration(1000.0)
    it.update(_blade(1010.0))
    assert it.stopped is None
    c1 = it.update(_blade(1040.0))
    assert np.abs(it.history - G(1040.0)).max() <= 1e-12 * G(1040.0).max()
    assert it.stopped is None
    c2 = it.update(_blade(1130.0))
    assert c2 > c1
    assert it.stopped.startswith("rotor inflow iteration diverges (change") and "\n" not in it.stopped


def test_an_inflow_change_not_halved_over_three_updates_stops(monkeypatch):
    """Plain iteration (`ANDERSON` 0) on loads whose thrust steps shrink
    by 0.9 per update (the change by about as much): not halved over
    three updates, so after the fourth `stopped` says it stalls (one line);
    not after the third."""
    from bearingless_ros.analyses import periodic_inflow

    monkeypatch.setattr(periodic_inflow, "ANDERSON", 0)
    it, _ = _iteration(1000.0)
    T = 1000.0
    for j in range(4):
        assert it.stopped is None, j
        T += 10.0 * 0.9 ** j
        it.update(_blade(T))
    assert it.stopped.startswith("rotor inflow change stalls at") and "\n" not in it.stopped
