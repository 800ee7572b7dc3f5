"""The rotor inflow of a periodic state in forward flight
(``aerodynamics.inflow_coupling: rotor``; ``periodic.solve_periodic``).

In a periodic steady state the rotor's N identical blades are copies of
blade 0 shifted in time: blade k, ``psi_k = 2 pi k / N`` ahead, is at step
n in the state blade 0 reaches at step ``n + k s`` (``s = steps / N``, the
steps per revolution a multiple of N).  The rotor's loads at step n are so
the sum of blade 0's (``rotor_inflow.blade_loads``, at its own azimuth) at
the shifted steps, docs/theory.md (T59)::

    (T, M_s, M_c)_n = sum_k L_0[(n + k s) mod steps]

and the inflow over step n follows from them by the time run's own
explicit coupling (``rotor.inflow_coupling``, interval one step): momentum
``v_n = momentum_inflow(T_n)``; Pitt-Peters ``v_n = pitt_peters_step(v_{n-1},
c_n, dt)``, stepped over revolutions until the three states are periodic.

The periodic state and its inflow are found by a fixed-point iteration
around the shooting (``InflowIteration``; as comprehensive codes iterate
the wake around their periodic solution): the blade's periodic state under
a prescribed inflow history (``Integrator.prescribe_inflow`` at every
step), its loads summed into the rotor's, the rotor's inflow history from
them, mixed with the last ones into the next prescribed history (Anderson,
(T60)), until it changes by less than ``PeriodicOptions.inflow_tolerance``
(relative to its largest value).  The
state found is then one a time run of the whole rotor with the same step
and ``inflow_interval`` 1 continues (``RotorRuntime.start_periodic``).
"""
from __future__ import annotations

import math

import numpy as np

from .rotor_inflow import momentum_inflow, pitt_peters_step

__all__ = ["InflowIteration", "needs_rotor_inflow", "rotor_loads", "inflow_history", "ANDERSON"]

ANDERSON = 4        # the updates Anderson's mixing remembers (``InflowIteration.update``)


def needs_rotor_inflow(system, hub_velocity) -> bool:
    """Whether a one-blade periodic analysis of ``system`` needs the inflow
    iteration: ``inflow_coupling: rotor`` in non-axial flight (in axial
    flight the blade's own rows are the rotor's, ``rotor_inflow``)."""
    aero = system.aerodynamics
    return (aero is not None and getattr(aero, "inflow_coupling", "blade") == "rotor"
            and math.hypot(hub_velocity[0], hub_velocity[1]) > 0.0)


def rotor_loads(blade_loads, blades: int) -> np.ndarray:
    """The rotor's ``(T, M_s, M_c)`` (steps, 3) at every step from blade 0's
    ``blade_loads`` (steps, 3) over a revolution: the sum over the ``blades``
    blades at their shifted steps (module docstring, (T59))."""
    L = np.asarray(blade_loads, dtype=float)
    steps = L.shape[0]
    s = steps // blades
    return sum(np.roll(L, -k * s, axis=0) for k in range(blades))


def inflow_history(loads, aero, radius: float, hub_velocity, dt: float, start) -> np.ndarray:
    """The rotor inflow (steps, 1 or 3) m/s held over every step of a
    periodic revolution of the rotor ``loads`` (steps, 3) (``rotor_loads``)
    with the runtime's coupling (module docstring); ``start``: the inflow
    of the step before the revolution (Newton's start of the momentum root,
    Pitt-Peters' first state).  ``RuntimeError`` if the Pitt-Peters states
    are not periodic after 1000 revolutions."""
    rho, eps = float(aero.air_density), float(aero.inflow_epsilon)
    steps = loads.shape[0]
    v = np.array(start, dtype=float).ravel()
    if aero.inflow == "momentum":
        out = np.empty((steps, 1))
        for n in range(steps):
            v[0] = momentum_inflow(loads[n, 0], rho, radius, hub_velocity, eps, v[0])
            out[n, 0] = v[0]
        return out
    c = np.column_stack([loads[:, 0], loads[:, 1] / radius, loads[:, 2] / radius]) / (rho * math.pi * radius ** 2)
    out = np.empty((steps, 3))
    for _ in range(1000):               # revolutions until the three states are periodic (their time
        last = v.copy()                  # constants are a fraction of a revolution to a few)
        for n in range(steps):
            v = pitt_peters_step(v, c[n], dt, radius, hub_velocity, eps)
            out[n] = v
        if np.abs(v - last).max() <= 1e-14 * (1.0 + np.abs(v).max()):
            return out
    raise RuntimeError("the Pitt-Peters inflow is not periodic after 1000 revolutions of the loads")


class InflowIteration:
    """The rotor inflow history of a periodic solve of ``system`` (one
    blade) in ``condition`` (module docstring): ``history`` (steps, 1 or 3)
    m/s, prescribed at the start of every step; ``update`` takes blade 0's
    loads over the revolution solved with it and moves it towards the
    rotor inflow they give.  ``start``: a history to begin from (a
    neighbouring solution's), else ``guess`` (the blade's own inflow) held.
    ``ValueError`` if the steps per revolution do not put every blade on a
    step."""

    def __init__(self, system, condition, steps: int, relaxation: float, start=None, guess=None) -> None:
        aero = system.aerodynamics          # (its inflow momentum or pitt_peters: checked when the system was built)
        self.blades = int(aero.blades)
        if steps % self.blades:
            raise ValueError(f"the rotor inflow in forward flight needs steps_per_revolution a multiple of the "
                             f"{self.blades} blades (every blade's azimuth on a step), got {steps}")
        self.aero, self.radius = aero, float(system.rotor_radius)
        self.hub_velocity = condition.hub_velocity
        self.dt = condition.period / steps
        self.relaxation = float(relaxation)
        nv = 1 if aero.inflow == "momentum" else 3
        if start is not None and np.shape(start) == (steps, nv):
            self.history = np.array(start, dtype=float)
        else:
            g = np.zeros(nv) if guess is None else np.asarray(guess, dtype=float).ravel()[:nv]
            self.history = np.tile(g, (steps, 1))
        #: the relative change of the history at the last update, the updates; ``stopped``: why the
        #: iteration cannot go on (one line: diverging, or stalled at the integrator's floor), else None
        self.change, self.iterations, self.stopped = math.inf, 0, None
        self._changes: list = []           # every update's change
        self._last = None
        self._steps: list = []             # (history difference, change difference) of the last updates

    def update(self, blade_loads) -> float:
        """The rotor inflow ``G(v)`` of blade 0's ``blade_loads`` (steps, 3)
        solved under the history ``v``; returns ``|G(v) - v|`` relative to
        the largest inflow (``change``) and moves the history to the next
        one: Anderson's mixing of the last ``ANDERSON`` updates (type II,
        Walker & Ni 2011; relaxation ``beta``), docs/theory.md (T60)::

            f_j = G(v_j) - v_j,  gamma = argmin |f_j - dF gamma|,
            v_{j+1} = v_j + beta f_j - (dV + beta dF) gamma

        (``dV``, ``dF`` the differences of the last histories and of their
        ``f``): the plain iteration ``v <- v + beta f`` shrinks the change
        by the inflow's feedback gain per shooting (about 0.3 at mu 0.2),
        the mixing takes the few directions it acts in at once.  Safeguards:
        a change larger than the last clears the memory and takes the plain
        step (``stopped`` after two in a row: diverging); ``lstsq`` drops the
        directions below 1e-10 of the largest (nearly parallel updates);
        ``ANDERSON`` 0 is the plain iteration.  ``stopped`` too when three
        updates have not halved the change: the map G carries the
        integrator's error (about its tolerance), a floor that a tighter
        ``inflow_tolerance`` cannot pass."""
        new = inflow_history(rotor_loads(blade_loads, self.blades), self.aero, self.radius, self.hub_velocity,
                             self.dt, self.history[-1])
        v, f = self.history.ravel(), (new - self.history).ravel()
        last_change = self.change
        self.change = float(np.abs(f).max() / max(np.abs(new).max(), 1e-12))
        self._changes.append(self.change)
        grows = self.change > last_change
        if grows or ANDERSON <= 0:
            self._steps = []
        elif self._last is not None:
            self._steps = (self._steps + [(v - self._last[0], f - self._last[1])])[-ANDERSON:]
        self._last = (v, f)
        beta = self.relaxation
        step = beta * f
        if self._steps:
            dV = np.column_stack([d[0] for d in self._steps])
            dF = np.column_stack([d[1] for d in self._steps])
            gamma = np.linalg.lstsq(dF, f, rcond=1e-10)[0]
            step = step - (dV + beta * dF) @ gamma
        self.history = (v + step).reshape(self.history.shape)
        self.iterations += 1
        c = self._changes
        if len(c) >= 3 and c[-1] > c[-2] > c[-3]:
            self.stopped = f"rotor inflow iteration diverges (change {c[-3]:.1e} → {c[-1]:.1e})"
        elif len(c) >= 4 and c[-1] > 0.5 * c[-4]:
            self.stopped = (f"rotor inflow change stalls at {c[-1]:.1e} (not halved over 3 updates: the "
                            "integrator's error in the inflow map; tighten time.tolerance or loosen inflow_tolerance)")
        return self.change
