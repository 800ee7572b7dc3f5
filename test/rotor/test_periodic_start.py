"""A running rotor started in a trimmed periodic state (issue 28: the node's
``initial_state: trim``), through ``RotorRuntime`` without ROS.

Reference: the trim analysis (``analyses.trim.solve_trim``) of the same
model on a system of its own, whose periodic solution is sampled at every
step of its revolution (``outputs.series``); blade k of the rotor must
start in that solution's state at its azimuth psi_k = 2 pi k / N and, the
run's step being the solve's, go through it again a revolution later."""
from __future__ import annotations

import math

import numpy as np
import pytest

from test_periodic import OMEGA
from test_trim import MODEL_YAML, _assert_met

from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.analyses.periodic import FlightCondition
from bearingless_ros.analyses.trim import TrimError, TrimOptions, TrimTarget
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.rotor import RotorRuntime
from bearingless_ros.rotor.periodic_start import solve_start_trim, start_steps

STEPS = 36                                 # per revolution: the run's step divides the revolution
DT = 2 * math.pi / OMEGA / STEPS          # s
MU, CT = 0.1, 0.005


def _model(tmp_path, stall=1.5, inflow="momentum", coupling="blade"):
    p = tmp_path / "articulated.yaml"
    p.write_text(MODEL_YAML.replace("STALL_INFLOW", f"{inflow}\n  inflow_coupling: {coupling}")
                 .replace("STALL_ANGLE", str(stall)))
    return load_config(p)


def _trim(cfg, options, ct=CT, mu=MU):
    system, _, static_options = build_system(cfg)
    cond = FlightCondition.from_advance_ratio(OMEGA, mu, system.rotor_radius, collective=math.radians(6.0))
    return solve_start_trim(system, cond, TrimTarget(thrust_coefficient=ct), DT, cfg.n_blades, options,
                            static_options)


def _assert_one_revolution_on(rt, first, tip, cfg):
    """A revolution of ``rt`` (four blades) on: no failed step, every
    blade's tip where it was (``first``; 1e-6 of the periodic ``tip``'s
    range) and the rotor's thrust averaged over the revolution at the
    target C_T (1e-4)."""
    rotor = []
    for j in range(1, STEPS + 1):
        rt.advance(j * DT)
        rotor.append(sum(rt.snapshot(k).aero.thrust for k in range(4)))
    assert rt.status.failures == 0
    rng = np.ptp(tip, axis=0).max()
    for k in range(4):
        again = rt.snapshot(k).beams["blade"].displacements[-1]
        assert np.allclose(again, first[k], rtol=0, atol=1e-6 * rng), (k, again - first[k])
    area = cfg.data["aerodynamics"]["air_density"] * math.pi * 5.0 ** 2 * (OMEGA * 5.0) ** 2
    assert np.mean(rotor) / area == pytest.approx(CT, rel=1e-4)


def test_start_steps_put_every_blade_on_a_step():
    """A revolution over the step, rounded to a multiple of the blades (at least 16)."""
    assert start_steps(OMEGA, DT, 4) == 36
    assert start_steps(44.506, 3.92e-4, 4) == 360          # 360.14 steps of the node's default step
    assert start_steps(44.506, 3.92e-4, 3) == 360
    assert start_steps(OMEGA, DT * 1.1, 4) == 32           # 32.7: the nearest multiple of 4
    assert start_steps(OMEGA, 1.0, 1) == 16


def test_a_rotor_started_trimmed_is_in_the_periodic_state_at_every_blade_azimuth(tmp_path):
    """Four blades, mu = 0.1, C_T = 0.005 wind-tunnel trim, 36 steps per
    revolution.  At t = 0 blade k's tip displacement and air thrust equal the
    trim's periodic solution at psi_k (its sampled series at step 9 k, the tip
    turned by psi_k into rotor_hub, 1e-7 of the largest: the snapshot's
    positions come from the results kernel's pass over the beam, ~1e-8 from
    the unknowns; the thrust 1e-9); the controls and rotor
    speed are the trim's, no ramp in progress; blades 2 and 3 of a runtime
    stepping only those (a split rotor) start in the same states.  Stepped on (rho_inf 0.5,
    checked convergence to 1e-10) the tip after one revolution is where it
    was (periodicity, 1e-6 of the tip's range over the revolution, measured
    1e-7; the node's default predicted convergence to 1e-6 leaves 3e-3, its
    per-step error), and the
    rotor thrust averaged over the revolution (36 samples: the mean of the
    sampled periodic series) meets the target C_T to 1e-4."""
    cfg = _model(tmp_path)
    options = TimeOptions(rho_inf=0.5, tolerance=1e-10, convergence="checked")
    tr = _trim(cfg, options)
    sol = tr.periodic
    assert sol.options.steps_per_revolution == STEPS
    out = sol.outputs
    tip = np.array([out.series(f"tip/blade/{c}") for c in "xyz"]).T       # (N + 1, 3) blade frame
    thrust = np.asarray(out.series("aero/thrust"))
    with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, options=options, max_pitch=0.5) as rt:
        rt.start_periodic(sol)
        assert np.array_equal(rt.pitch, tr.controls) and rt.rotor_speed == OMEGA and rt.ramp_done(0.0)
        scale = np.abs(tip).max()
        first = []
        for k in range(4):
            snap = rt.snapshot(k)
            c, s = math.cos(snap.azimuth), math.sin(snap.azimuth)
            want = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ tip[9 * k]
            got = snap.beams["blade"].displacements[-1]
            assert np.allclose(got, want, rtol=0, atol=1e-7 * scale), k
            assert snap.aero.thrust == pytest.approx(thrust[9 * k], rel=1e-9), k
            first.append(got)
        # a rotor split over processes: blades 2 and 3 alone start where the whole rotor's do
        with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, options=options, max_pitch=0.5,
                                      blades=(2, 3)) as part:
            part.start_periodic(sol)
            for k in (2, 3):
                assert np.array_equal(part.snapshot(k).beams["blade"].displacements,
                                      rt.snapshot(k).beams["blade"].displacements), k
        _assert_one_revolution_on(rt, first, tip, cfg)


@pytest.mark.slow
@pytest.mark.parametrize("inflow", ["momentum", "pitt_peters"])
def test_a_rotor_trimmed_with_the_rotor_inflow_in_forward_flight_meets_its_targets_and_stays(tmp_path, inflow):
    """``inflow_coupling: rotor``, mu = 0.2, C_T = 0.005 wind-tunnel trim,
    36 steps: the trim (its periodic solves iterating the rotor inflow,
    analyses/periodic_inflow.py) meets thrust and zero 1P flapping to the
    trim's tolerances (``TrimOptions``), and the four-blade rotor started
    in it (its inflow updated every step from the blades' summed loads)
    has every blade's tip where it started a revolution later (1e-6 of the
    tip's range) and its thrust averaged over the revolution at the target
    C_T (1e-4)."""
    cfg = _model(tmp_path, inflow=inflow, coupling="rotor")
    options = TimeOptions(rho_inf=0.5, tolerance=1e-10, convergence="checked")
    tr = _trim(cfg, options, mu=0.2)
    _assert_met(tr, TrimOptions())
    sol = tr.periodic
    assert sol.inflow is not None and sol.report.inflow_iterations >= 1
    tip = np.array([sol.outputs.series(f"tip/blade/{c}") for c in "xyz"]).T
    with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, options=options, max_pitch=0.5) as rt:
        rt.start_periodic(sol)
        first = [rt.snapshot(k).beams["blade"].displacements[-1] for k in range(4)]
        _assert_one_revolution_on(rt, first, tip, cfg)


def test_a_periodic_start_is_refused_after_the_first_step_or_off_the_steps(tmp_path):
    """After a step, or from a solution whose steps do not put the four
    blades' azimuths on a step (a one-blade solve of 18 steps), the start is
    one ``ValueError``."""
    from bearingless_ros.analyses.periodic import PeriodicOptions, solve_periodic

    cfg = _model(tmp_path)
    system, _, static_options = build_system(cfg)
    sol = solve_periodic(system, FlightCondition(OMEGA, collective=0.1), PeriodicOptions(steps_per_revolution=18),
                         static_options=static_options)
    with RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA) as rt:
        with pytest.raises(ValueError, match="does not put the 4 blades' azimuths on its steps"):
            rt.start_periodic(sol)
        rt.advance(DT)
        with pytest.raises(ValueError, match="only possible before the first step"):
            rt.start_periodic(sol)


@pytest.mark.slow
def test_an_unreachable_start_trim_is_one_trim_error(tmp_path):
    """Hover, stall at 0.25 rad and C_T = 0.03: ``TrimError``, one line
    saying the target is not reachable (in forward flight the periodic
    solve near stall may stop converging first: its own line)."""
    cfg = _model(tmp_path, stall=0.25)
    with pytest.raises(TrimError, match="not reachable") as err:
        _trim(cfg, TimeOptions(), ct=0.03, mu=0.0)
    assert "\n" not in str(err.value)


def test_a_start_trim_with_the_rotor_inflow_for_other_blades_is_refused_at_once(tmp_path):
    """``inflow_coupling: rotor`` at mu = 0.2, the model's 4 blades, a
    start trim for a rotor of 2 blade systems: one TrimError line before
    any periodic solve (the rotor inflow sums the model's blades)."""
    cfg = _model(tmp_path, coupling="rotor")
    system, _, static_options = build_system(cfg)
    cond = FlightCondition.from_advance_ratio(OMEGA, 0.2, system.rotor_radius, collective=math.radians(6.0))
    with pytest.raises(TrimError, match="sums the model's 4 blades; a rotor of 2 blade systems") as err:
        solve_start_trim(system, cond, TrimTarget(thrust_coefficient=CT), DT, 2, TimeOptions(), static_options)
    assert "\n" not in str(err.value)
