"""One inflow for the rotor's blades (``aerodynamics.inflow_coupling: rotor``).

Every ``interval`` steps each blade's thrust and shaft-frame thrust moments
at its current state are summed (``analyses.rotor_inflow.blade_loads``), the
rotor's momentum or Pitt-Peters inflow is updated from the sums
(``RotorInflow.update``) and every blade's inflow unknowns are held at it
over the next interval (``Integrator.prescribe_inflow``): an explicit
coupling with a delay of one interval.  It starts from the blades' steady
state (identical blades at rest in the air: the per-blade inflow is the
rotor's there).  No ROS here.
"""
from __future__ import annotations

import numpy as np

from ..analyses.rotor_inflow import RotorInflow, blade_loads

__all__ = ["InflowCoupling", "check_interval"]


def check_interval(interval) -> int:
    """``interval`` as a whole number of steps >= 1 (``ValueError`` else)."""
    if isinstance(interval, bool) or not isinstance(interval, (int, np.integer)) or interval < 1:
        raise ValueError(f"inflow_interval must be a whole number of steps >= 1, got {interval!r}")
    return int(interval)


class InflowCoupling:
    """The rotor inflow of ``blades`` (``rotor.Blade``), updated every
    ``interval`` steps; ``hub``: the held hub motion (its ``value.velocity``
    in the shaft frame, m/s).  ``inflow``: the ``RotorInflow`` (its state
    and ``loads``, the sums).  It starts from blade 0's inflow unknowns and
    updates them at once from the blades' loads (the steady state of the
    first loads); ``previous``: the time (s) of the update that gave them
    instead (a periodic start's, whose blades hold the inflow of its last
    step: Pitt-Peters steps from there, and the first update is the first
    step's, so that the start's state stays the periodic one)."""

    def __init__(self, blades, hub, interval: int, time: float, previous: float | None = None) -> None:
        first = blades[0]
        self._blades = blades
        self._hub = hub
        self.interval = interval
        self._coupled = None                 # (time, hub velocity) of the last update
        self.inflow = RotorInflow(first.system.aerodynamics, first.system.rotor_radius,
                                  first.integrator.aero_state().inflow_states, time if previous is None else previous)
        if previous is None:
            self.couple(time)

    @staticmethod
    def wanted(system) -> bool:
        """Whether ``system``'s model couples its inflow at rotor level."""
        aero = system.aerodynamics
        return aero is not None and aero.inflow_coupling == "rotor"

    def couple(self, time: float) -> None:
        """Update the rotor inflow from every blade's loads now (``time``, s)
        and hold each blade's inflow at it; once per time (the first step
        after the start couples at the start's time again: the loads of the
        blades with the inflow they now hold would change it, and the
        interval's inflow is that of its start), unless the hub velocity
        changed since."""
        velocity = tuple(self._hub.value.velocity)
        if self.inflow.updates and (float(time), velocity) == self._coupled:
            return
        self._coupled = (float(time), velocity)
        loads = [blade_loads(b.system, b.integrator.aero_state(), b.integrator.azimuth) for b in self._blades]
        v = self.inflow.update(loads, velocity, time)
        for b in self._blades:
            b.integrator.prescribe_inflow(v)

    def take(self, take, n: int, time) -> int:
        """Up to ``n`` steps by ``take(t0, m)`` (steps taken) in intervals,
        coupling before each; ``time()``: the rotor's time now (s)."""
        done = 0
        while done < n:
            m = min(self.interval, n - done)
            self.couple(time())
            took = take(time(), m)
            done += took
            if took < m:
                break
        return done
