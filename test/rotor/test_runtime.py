"""RotorRuntime (the solver API the node drives): inputs, ramps, failure containment."""
import math

import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.rotor import InputError, RotorRuntime, SpeedRamp, parse_target

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"


def _runtime(**kw):
    system, _, so = build_system(load_config(SMALL))
    return RotorRuntime(system, 1e-3, static_options=so, **kw)


def test_targets_and_frames():
    rt = _runtime()
    s = rt.system
    assert parse_target(s, "blade/tip") == ("blade", 6, True)
    assert parse_target(s, "blade/root/hub_aligned") == ("blade", 0, False)
    assert parse_target(s, "flexbeam_1/node_2") == ("flexbeam_1", 2, True)
    for bad in ("blade", "blade/tip/other", "rotor_hub", "blade/node_7", "bladex/tip", ""):
        with pytest.raises(InputError):
            parse_target(s, bad)


def test_speed_ramp_is_smooth_and_reaches_the_target():
    r = SpeedRamp(0.0, 20.0, 1.0, 2.0)
    assert r(0.5) == 0.0 and r(3.5) == 20.0 and r(2.0) == pytest.approx(10.0)
    # zero slope at both ends (one-sided differences: the slope there is
    # O(eps) = pi^2/2 * 20/4 * eps ~ 2.5e-5 rad/s^2), peak pi/2 * 20 / 2
    eps = 1e-6
    assert abs(r(1.0 + eps) - r(1.0)) / eps < 1e-3
    assert abs(r(3.0) - r(3.0 - eps)) / eps < 1e-3
    assert r(3.0) == 20.0 and r(1.0) == 0.0
    assert (r(2.0 + eps) - r(2.0 - eps)) / (2 * eps) == pytest.approx(math.pi / 2 * 10.0, rel=1e-6)


def test_commands_are_validated_and_counted():
    rt = _runtime(max_rotor_speed=30.0, max_force=100.0)
    for bad in (float("nan"), float("inf"), -1.0, 31.0):
        with pytest.raises(InputError):
            rt.command_rotor_speed(bad)
    for target, f in (("blade/tip", (np.nan, 0, 0)), ("blade/tip", (0, 0, 101.0)), ("nowhere/tip", (0, 0, 1.0))):
        with pytest.raises(InputError):
            rt.set_load(target, f, (0, 0, 0))
    assert rt.status.rejected_inputs == 7
    rt.command_rotor_speed(10.0)
    rt.set_load("blade/tip", (0, 0, 5.0), (0, 0, 0))
    rt.set_load("blade/tip", (0, 0, 6.0), (0, 0, 0))       # replaces the first before any step
    assert rt.status.superseded_inputs == 1
    rt.advance(0.05)
    assert rt.rotor_speed > 0 and rt.status.steps == 50


def test_a_diverging_load_is_rejected_and_the_run_goes_on():
    """A load the solver cannot follow (1e10 N at the tip): the batch is
    taken again from its start without it, so the run goes on at once with
    the load before it (the model's 20 N) in effect.  Reference: a second
    runtime that never got the load, advanced the same way; equal within
    the Newton tolerance (tip position 1e-9 m; the two took different
    Newton matrices).  The advance reports ERROR naming the rejected target,
    the rejection counts under ``diverged``, the next advance is OK."""
    rt = _runtime(max_force=1e12, options=TimeOptions(max_iterations=4, max_cutbacks=2))
    ref = _runtime(max_force=1e12, options=TimeOptions(max_iterations=4, max_cutbacks=2))
    rt.advance(0.01)
    ref.advance(0.01)
    rt.set_load("blade/tip/hub_aligned", (0, 0, 1e10), (0, 0, 0))
    assert rt.advance(0.02) == 10 and ref.advance(0.02) == 10
    st = rt.status
    assert st.level == "ERROR" and "blade/tip/hub_aligned rejected" in st.message, st.message
    assert st.failures == 1 and st.rejected_by_reason == {"diverged": 1} and st.rejected_inputs == 1
    assert "residual" in st.last_error and st.last_recovery == st.message
    assert not rt.stalled and rt.time == pytest.approx(0.02)
    assert [(ld.beam, ld.point, list(ld.force)) for ld in rt.loads] == [("blade", 6, [0.0, 0.0, 20.0])]
    tip = rt.snapshot().beams["blade"].points[-1]
    assert np.abs(tip - ref.snapshot().beams["blade"].points[-1]).max() < 1e-9
    assert rt.advance(0.03) == 10 and rt.status.level == "OK" and rt.status.last_recovery == st.message
    assert rt.status.applied_inputs == 0                        # the rejected load never counted as applied


def test_removing_a_load_that_diverged_later_is_not_blamed():
    """At 20 rad/s, a 2.5 kN tip load the solver follows for 0.19 s, then diverges with
    (no new input in that batch: the rotor is stalled, nothing rejected).
    Then the load is removed (a zero load on the same target): the batch
    with the zero load diverges too, and so does the batch taken again
    without it (the 2.5 kN load).  So the zero load is not the cause: it
    stands (not rejected, the 2.5 kN load is not put back) and the rotor
    steps on with it (here two steps before the state, which the load
    left swinging, fails again).  Reference: the rule of
    ``RotorRuntime.advance`` (an input is rejected only if the batch goes
    through without it) and the same run on the rule before it, which
    rejected the zero load and kept the 2.5 kN load in effect for good."""
    rt = _runtime(max_force=1e12, initial_speed=20.0, max_rotor_speed=100.0,
                  options=TimeOptions(max_iterations=5, max_cutbacks=2))
    rt.advance(0.01)
    rt.set_load("blade/tip/hub_aligned", (0, 0, 2500.0), (0, 0, 0))
    assert rt.advance(0.02) == 10 and rt.status.level != "ERROR"
    while not rt.stalled and rt.time < 1.0:
        rt.advance(rt.time + 0.01)
    assert rt.stalled and rt.time == pytest.approx(0.2)
    assert rt.status.rejected_inputs == 0 and rt.status.applied_inputs == 1
    t_stall = rt.time
    rt.set_load("blade/tip/hub_aligned", (0, 0, 0.0), (0, 0, 0))
    rt.advance(rt.time + 0.01)
    st = rt.status
    assert st.level == "ERROR" and "not the cause and stand (blade/tip/hub_aligned)" in st.message, st.message
    assert st.rejected_inputs == 0 and st.rejected_by_reason == {}
    # the zero load is in effect, added to the model file's 20 N (which stays)
    assert [list(ld.force) for ld in rt.blades[0].input_loads.values()] == [[0.0, 0.0, 0.0]]
    assert [list(ld.force) for ld in rt.loads] == [[0.0, 0.0, 20.0]]
    assert rt.time > t_stall and st.applied_inputs == 2                 # and a step has used it
    for _ in range(3):                                                  # retries keep it (no input changes)
        rt.advance(rt.time + 0.01, retry=True)
    assert rt.status.rejected_inputs == 0
    assert [list(ld.force) for ld in rt.blades[0].input_loads.values()] == [[0.0, 0.0, 0.0]]


def test_a_diverging_speed_ramp_stops_and_a_stalled_run_waits():
    """A speed command whose ramp the solver cannot follow (20 000 rad/s at
    2e4 rad/s^2 peak with a 4-iteration, 2-cut-back Newton): once the
    command has been in use for a few batches, the failing batch stops the
    ramp at the last good speed (the command counts as rejected,
    ``diverged``).  If the rotor then still cannot step (here the held
    speed after that acceleration), it is stalled: it holds the last good
    state, takes no step without new inputs, and tries again with
    ``retry``.  Reference: the documented rules of ``RotorRuntime.advance``."""
    rt = _runtime(max_force=1e12, max_rotor_speed=1e5, rotor_acceleration=2e4,
                  options=TimeOptions(max_iterations=4, max_cutbacks=2))
    rt.advance(0.01)
    rt.command_rotor_speed(20000.0)
    stopped = None
    for _ in range(20):
        n = rt.advance(rt.time + 0.01)
        if rt.status.level == "ERROR":
            stopped = rt.status
            break
        assert n == 10
    assert stopped is not None and "speed ramp to 20000 rad/s stopped at" in stopped.message, stopped
    assert stopped.rejected_by_reason == {"diverged": 1}
    w = rt.rotor_speed
    assert 0 < w < 100 and rt.ramp.target == w and rt.ramp_done(rt.time)
    rt.advance(rt.time + 0.01)              # the held speed after that acceleration fails too: stalled
    assert rt.stalled and rt.rotor_speed == w
    t, x, failures = rt.time, rt.integrator.x.copy(), rt.status.failures
    assert rt.advance(rt.time + 0.01) == 0 and rt.time == t and np.array_equal(rt.integrator.x, x)
    assert rt.status.level == "ERROR" and "holding the last good state" in rt.status.message
    assert rt.status.failures == failures                  # no new inputs: not even tried
    rt.advance(rt.time + 0.01, retry=True)
    assert rt.status.failures == failures + 1              # tried again, failed again


def test_halved_step_is_reported_and_the_run_goes_on():
    """A sudden 50 kN tip load with a 10 ms step: the step's Newton iteration
    fails at full length, the integrator halves it and the halves converge.
    The step counts once, with ``substeps > 1`` and level WARN, no failure;
    the next full step is OK again with one substep."""
    rt = RotorRuntime(build_system(load_config(SMALL))[0], 0.01, max_force=1e6, initial_speed=20.0,
                      max_rotor_speed=30.0, static_options=build_system(load_config(SMALL))[2],
                      options=TimeOptions(rho_inf=0.5, tolerance=1e-7, convergence="predicted"))
    rt.advance(0.01)
    assert (rt.status.level, rt.status.substeps) == ("OK", 1)
    rt.set_load("blade/tip/hub_aligned", (0, 0, 5.0e4), (0, 0, 0))
    assert rt.advance(0.02) == 1
    assert rt.status.level == "WARN" and rt.status.substeps > 1 and rt.status.failures == 0
    assert not rt.stalled and rt.time == pytest.approx(0.02)
    assert rt.advance(0.03) == 1
    assert (rt.status.level, rt.status.substeps, rt.status.failures) == ("OK", 1, 0)
    assert rt.status.steps == 3


def test_a_restored_integrator_steps_as_if_the_undone_run_never_was():
    """The rollback the runtime relies on (``Integrator._saved`` /
    ``_restore``): run 5 steps towards a 500 N tip load, restore the state
    from before, run 5 steps with the loads of then.  Reference: an
    integrator that never ran the undone steps; equal within the Newton
    tolerance (1e-9 m; the two may use different Newton matrices).  Fails
    if the restored run starts from the undone run's end load values."""
    from bearingless_ros.analyses.dynamics import Integrator
    from bearingless_ros.mechanics.beam import PointLoad
    from bearingless_ros.mechanics.system import Inputs

    system, _, so = build_system(load_config(SMALL))
    ref_system, _, _ = build_system(load_config(SMALL))
    opts = TimeOptions(rho_inf=0.5)
    integ = Integrator.from_steady(system, Inputs(rotor_speed=20.0), system.point_loads, opts, so)
    ref = Integrator.from_steady(ref_system, Inputs(rotor_speed=20.0), ref_system.point_loads, opts, so)
    saved = integ._saved()
    integ.run(1e-3, 5, loads=[PointLoad("blade", 6, np.array([0.0, 0.0, 500.0]), np.zeros(3), False)])
    integ._restore(saved)
    integ.run(1e-3, 5)
    ref.run(1e-3, 5)
    tip = system.layout("blade").beam.n_points
    assert integ.t == ref.t and tip > 0
    assert np.abs(integ.x - ref.x).max() < 1e-9 * max(1.0, np.abs(ref.x).max()), np.abs(integ.x - ref.x).max()
