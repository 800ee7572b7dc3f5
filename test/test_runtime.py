"""RotorRuntime (the solver API the node drives): inputs, ramps, failure containment."""
import math

import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.runtime import InputError, RotorRuntime, SpeedRamp, parse_target

from conftest import ROOT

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


def test_divergence_is_contained_and_the_run_recovers():
    """A load the solver cannot follow in one step: the runtime reports
    ERROR, holds the last good state, does not step on; once the load is
    back in a solvable range it carries on (status OK)."""
    rt = _runtime(max_force=1e12, options=TimeOptions(max_iterations=4, max_cutbacks=2))
    rt.advance(0.01)
    x_good, t_good = rt.integrator.x.copy(), rt.time
    rt.set_load("blade/tip/hub_aligned", (0, 0, 1e10), (0, 0, 0))
    rt.advance(0.02)
    assert rt.status.level == "ERROR" and rt.stalled and rt.status.failures >= 1
    assert rt.time == t_good and np.array_equal(rt.integrator.x, x_good)
    assert "t = " in rt.status.last_error and "residual" in rt.status.last_error
    assert rt.advance(0.03) == 0                              # no new inputs: waits
    rt.set_load("blade/tip/hub_aligned", (0, 0, 30.0), (0, 0, 0))
    assert rt.advance(0.03) > 0
    assert rt.status.level == "OK" and not rt.stalled and rt.time == pytest.approx(0.03)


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
