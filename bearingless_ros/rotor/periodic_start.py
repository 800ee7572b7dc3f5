"""Starting a running rotor in a periodic state of steady flight (the
node's ``initial_state: trim``; docs/aeromechanics.md, "Starting the node
trimmed").

A periodic solution (``analyses.periodic``, e.g. a trim's) is one blade's
state over a revolution from azimuth 0.  In steady flight the N identical
blades of the rotor each go through it at their own azimuth, blade k
``psi_k = 2 pi k / N`` ahead: blade k starts in the state the solution
reaches ``k/N`` of a revolution after its start.  That is a state of the
integrator's own scheme only if the solution was found with the runtime's
step: ``start_steps`` chooses the steps per revolution of the periodic
solve as the revolution ``T = 2 pi / Omega`` over the runtime's ``dt``,
rounded to a multiple of N (so that every psi_k falls on a step), and a
``dt`` that divides the revolution makes the run continue the periodic
state exactly (otherwise the run's step and the solve's differ by the
rounding, and the state it starts in is that close to its own periodic one).
"""
from __future__ import annotations

import math

import numpy as np

from ..analyses.dynamics import Integrator, TimeOptions
from ..analyses.periodic import PeriodicOptions, PeriodicSolution, Revolution
from ..analyses.periodic_inflow import needs_rotor_inflow
from ..analyses.static import StaticOptions
from ..analyses.trim import TrimError, TrimOptions, TrimSolution, TrimTarget, solve_trim
from ..mechanics.system import Inputs

__all__ = ["start_steps", "solve_start_trim", "periodic_integrators"]


def start_steps(rotor_speed: float, dt: float, blades: int) -> int:
    """Steps per revolution of a periodic solve the runtime can start from:
    the revolution ``2 pi / Omega`` (``rotor_speed`` rad/s) over ``dt`` (s)
    rounded to a multiple of ``blades``, at least 16."""
    n = max(1, int(blades))
    per = 2.0 * math.pi / (rotor_speed * dt)
    return n * max(round(per / n), math.ceil(16 / n))


def solve_start_trim(system, condition, target: TrimTarget, dt: float, blades: int, options: TimeOptions,
                     static_options: StaticOptions = StaticOptions(), max_iterations: int = 20,
                     control_limit: float = math.radians(40.0)) -> TrimSolution:
    """Trim ``system`` (one blade) in ``condition`` (its controls the first
    guess) to ``target`` with the periodic solves on the runtime's scheme:
    ``start_steps`` steps per revolution for a runtime of ``blades`` blade
    systems and ``options.rho_inf`` (the map is evaluated to the periodic
    solve's own tight tolerance).  Raises ``TrimError`` (before trimming
    if the rotor inflow in forward flight sums other blades than these)."""
    if needs_rotor_inflow(system, condition.hub_velocity) and int(blades) != int(system.aerodynamics.blades):
        raise TrimError(f"the rotor inflow in forward flight sums the model's {int(system.aerodynamics.blades)} "
                        f"blades; a rotor of {int(blades)} blade systems cannot start in its periodic state")
    steps = start_steps(condition.rotor_speed, dt, blades)
    # (the rotor's thrust and hub loads are the model's aerodynamics.blades times the blade's, as the trim
    # command has them; ``blades``, the runtime's blade systems, only place the azimuths on steps)
    periodic = PeriodicOptions(steps_per_revolution=steps,
                               time=TimeOptions(rho_inf=options.rho_inf, tolerance=1e-10, max_cutbacks=3))
    return solve_trim(system, condition, target, TrimOptions(max_iterations=max_iterations,
                                                             control_limit=control_limit, periodic=periodic),
                      static_options)


def periodic_integrators(blades, solution: PeriodicSolution, dt: float, options: TimeOptions,
                         rotor_blades: int | None = None, warm_up: bool = True) -> list[Integrator]:
    """One integrator per blade (``rotor.Blade``, blade k = ``Blade.index``
    of a rotor of ``rotor_blades`` blades (default: these), at azimuth
    psi_k) in ``solution``'s periodic state at psi_k, with its rotor speed,
    controls and hub velocity (the air's freestream), warmed up for steps of
    ``dt`` (s) unless ``warm_up`` is False (a rotor inflow pins the inflow
    rows first: ``RotorRuntime`` warms those up).  ``ValueError`` if the solution is of another model, its
    steps per revolution do not put every psi_k on a step or its rotor
    inflow (forward flight, ``analyses.periodic_inflow``) sums another
    number of blades."""
    n = len(blades) if rotor_blades is None else int(rotor_blades)
    system = blades[0].system
    if solution.x0.shape != (system.n,):
        raise ValueError(f"the periodic state has {solution.x0.size} unknowns, the rotor's blades {system.n}")
    steps = solution.options.steps_per_revolution
    if steps % n:
        raise ValueError(f"a periodic solve of {steps} steps per revolution does not put the {n} blades' azimuths "
                         "on its steps")
    inflow_blades = int(system.aerodynamics.blades) if system.has_aerodynamics else n
    if getattr(solution, "inflow", None) is not None and n != inflow_blades:
        raise ValueError(f"the periodic state's rotor inflow sums {inflow_blades} blades; this rotor has {n}")
    cond = solution.condition
    states = [(solution.x0, solution.xdot0)]
    if n > 1:        # the states k/N of a revolution on: the solution's own revolution
        rev = Revolution(system, cond, solution.x0, solution.xdot0, solution.q_ref, blades[0].loads,
                         solution.options, inflow=solution.inflow)
        states = [(rev.xs[b.index * steps // n].copy(), rev.xds[b.index * steps // n].copy()) for b in blades]
    out = []
    for b, (x, xd) in zip(blades, states):
        inputs = Inputs.from_shaft(cond.rotor_speed, b.azimuth, velocity=cond.hub_velocity,
                                   collective=cond.collective, cyclic_cos=cond.cyclic_cos,
                                   cyclic_sin=cond.cyclic_sin)
        integ = Integrator(b.system, np.array(x), np.array(xd), solution.q_ref, inputs, b.loads, 0.0, options)
        if warm_up:
            integ.warm_up(dt)
        out.append(integ)
    return out
