"""One inflow for the whole rotor (``aerodynamics.inflow_coupling: rotor``).

The blades of a rotor are separate structural systems (``runtime``), each
with its own inflow unknowns.  With ``inflow_coupling: blade`` (the default)
each blade solves its own momentum or Pitt-Peters inflow from ``N_b`` times
its own thrust (and, Pitt-Peters ``single_blade``, its own moment): the
per-blade approximation, ``mechanics/inflow.py``.  With ``rotor`` the
inflow is one rotor state that ``RotorInflow`` computes from all blades'
loads and hands to every blade as a prescribed input; the blade's inflow
rows then hold its unknowns at that value (``mechanics.inflow.prescribed_inflow``,
``Integrator.prescribe_inflow``); ``rotor.runtime`` drives it, while its sections see it as before.

What is exchanged, and when (explicit coupling).  Once per coupling
interval (``RotorRuntime(inflow_interval=m)`` steps, default 1: every step),
at the interval's start time t_n:

- blade k -> rotor: three numbers ``blade_loads``, its air-load thrust along
  hub z ``T_k = sum_e F_z,e`` (N) and its first thrust moments in the shaft
  frame ``M_s,k = sum_e Y_e F_z,e``, ``M_c,k = sum_e X_e F_z,e`` (N m;
  ``(X, Y)_e`` the aerodynamic element centres turned by the blade's
  azimuth psi + psi_k, as Pitt-Peters weighs them), at its state at t_n;
- rotor -> every blade: the inflow ``v`` (m/s; momentum ``(v_i,)``,
  Pitt-Peters ``(v_0, v_s, v_c)``) held over the interval t_n..t_n + m dt.

The rotor sums ``T = sum_k T_k``, ``M_s = sum_k M_s,k``, ``M_c = sum_k
M_c,k`` (times ``N_b / n`` when a run has fewer blade systems n than the
model's ``blades`` N_b) and solves

- momentum (Glauert, the per-blade row with the rotor's thrust):
  ``v = T / (2 rho A S)``, ``S = sqrt(V_xy^2 + (V_z + v)^2 + eps^2)``, by
  Newton's method on the scalar row (``momentum_inflow``);
- Pitt-Peters, ``R M v_dot + L^-1 v = c``, ``c = (T, M_s / R, M_c / R) /
  (rho A)`` (``mechanics/inflow.py``): one backward-Euler step over the
  time since the last update, ``(R M / h + L^-1) v_n = c_n + (R M / h)
  v_{n-1}``, L at ``v_{0, n-1}`` (``pitt_peters_step``, docs/theory.md
  (T47)); stable at any h.

The delay this adds: the inflow over an interval is the one of the loads at
its start, so the air loads lag the rotor's inflow by one interval (m dt;
the momentum inflow, which responds at once, by exactly that; Pitt-Peters
adds the lag to its own time constants, 8 R / (3 pi V_T) for v_0).  In a
steady state (every blade's loads constant in time, e.g. identical blades
in hover or axial flight) the delay has no effect: the coupled fixed point
is the rotor's momentum balance.  For N identical blades in axial flight
it is exactly the per-blade model's (``N_b T_k = T``, and the moments of
the N >= 2 blades at their azimuths cancel, as with ``inflow_moments:
none``), which is why the steady, periodic and trim analyses of one blade
in axial flight use the blade's own rows for either coupling.  In forward
flight the rotor's thrust sums the blades at different azimuths: the
periodic solve (and so the trim) iterates the rotor's inflow over the
revolution from blade 0's loads at the steps the other blades are at
(``periodic_inflow``, with this module's ``momentum_inflow`` and
``pitt_peters_step`` on every step, as the time run couples), so that the
state it finds is one the time run of the whole rotor continues;
``static`` and ``modal`` there keep the per-blade rows.

Between processes (blades in separate nodes): each blade node publishes its
three loads with its step time once per interval; a rotor-inflow node
(or every blade node, redundantly) sums the N messages of one time stamp
and publishes the inflow with that time stamp; a blade uses the newest
inflow it has.  Over a network the delay is the interval plus the
round trip, and a blade that does not hear an inflow keeps the last one.
"""
from __future__ import annotations

import math

import numpy as np

from ..mechanics.inflow import PITT_PETERS_MASS, pitt_peters_matrix

__all__ = ["INFLOW_COUPLINGS", "RotorInflow", "blade_loads", "momentum_inflow", "pitt_peters_step"]

INFLOW_COUPLINGS = ("blade", "rotor")


def blade_loads(system, state, azimuth: float) -> np.ndarray:
    """``(T_k, M_s,k, M_c,k)`` (N, N m) of one blade (module docstring) from
    its ``AeroState`` ``state`` at its azimuth ``azimuth`` (rad, frame a of
    the blade from the shaft frame)."""
    fz = state.force[:, 2]
    X = system.centres[state.elements]
    c, s = math.cos(azimuth), math.sin(azimuth)
    xs = c * X[:, 0] - s * X[:, 1]
    ys = s * X[:, 0] + c * X[:, 1]
    return np.array([fz.sum(), (ys * fz).sum(), (xs * fz).sum()])


def momentum_inflow(thrust: float, rho: float, radius: float, hub_velocity, eps: float, v0: float = 0.0) -> float:
    """The uniform momentum inflow v (m/s) of the rotor thrust ``thrust``
    (N): the root of ``v - T / (2 rho A S(v))``, ``S = sqrt(V_xy^2 + (V_z +
    v)^2 + eps^2)`` (Glauert; ``hub_velocity`` (3,) m/s in the shaft
    frame), by Newton's method from ``v0`` with step halving."""
    vxy2 = hub_velocity[0] ** 2 + hub_velocity[1] ** 2
    vz = hub_velocity[2]
    k = 2.0 * rho * math.pi * radius ** 2

    def g(v):
        S = math.sqrt(vxy2 + (vz + v) ** 2 + eps ** 2)
        return v - thrust / (k * S), 1.0 + thrust * (vz + v) / (k * S ** 3)
    v = float(v0)
    r, d = g(v)
    for _ in range(100):
        if abs(r) <= 1e-13 * (1.0 + abs(v)):
            return v
        step = -r / d if d > 0.1 else -r
        for _ in range(30):
            r1, d1 = g(v + step)
            if abs(r1) < abs(r):
                break
            step *= 0.5
        v, r, d = v + step, r1, d1
    raise RuntimeError(f"rotor momentum inflow did not converge (thrust {thrust:g} N, last residual {r:g} m/s)")


def pitt_peters_step(v, c, h: float, radius: float, hub_velocity, eps: float) -> np.ndarray:
    """One backward-Euler step of ``R M v_dot + L^-1 v = c`` over ``h`` (s)
    from the states ``v`` (3,) m/s with the loads ``c`` (3,) m^2/s^2 (module
    docstring), L at ``v[0]`` and the shaft-frame ``hub_velocity``;
    ``h = inf`` (or 0 time constants) gives the steady state ``v = L c``."""
    vx, vy, vz = hub_velocity
    vxy = math.hypot(vx, vy)
    cb, sb = (-vx / vxy, -vy / vxy) if vxy > 0 else (1.0, 0.0)
    G, dG = np.empty((3, 3)), np.empty((3, 3))
    pitt_peters_matrix(vxy, vz, float(v[0]), eps ** 2, cb, sb, G, dG)
    if not math.isfinite(h):        # (G may be singular there: no thrust, no mass flow through the disc)
        return G @ np.asarray(c, dtype=float)
    RM = radius * np.diag(PITT_PETERS_MASS) / h
    # (RM/h + L^-1) v' = c + (RM/h) v times L: no inverse of L, which is singular with no flow through the disc
    return np.linalg.solve(np.eye(3) + G @ RM, G @ (np.asarray(c, dtype=float) + RM @ np.asarray(v, dtype=float)))


class RotorInflow:
    """The rotor-level inflow state of ``aero`` (``Aerodynamics``, inflow
    ``momentum`` or ``pitt_peters``) on a disc of ``radius`` (m); ``update``
    takes the blades' loads and returns the inflow every blade gets
    (module docstring).

    Attributes: ``state`` (1,) or (3,) m/s; ``loads`` (3,) the rotor's
    last summed ``(T, M_s, M_c)`` (N, N m); ``updates`` the number of
    updates; ``time`` the time (s) of the last."""

    def __init__(self, aero, radius: float, state=None, time: float = 0.0) -> None:
        if aero.inflow not in ("momentum", "pitt_peters"):
            raise ValueError(f"aerodynamics: inflow_coupling rotor needs inflow momentum or pitt_peters, "
                             f"got {aero.inflow!r}")
        self.model = aero.inflow
        self.rho, self.radius, self.eps = float(aero.air_density), float(radius), float(aero.inflow_epsilon)
        self.blades = int(aero.blades)
        n = 1 if self.model == "momentum" else 3
        self.state = np.zeros(n) if state is None else np.array(state, dtype=float).ravel()[:n].copy()
        self.loads = np.zeros(3)
        self.updates = 0
        self.time = float(time)

    def update(self, loads, hub_velocity, time: float) -> np.ndarray:
        """The inflow (m/s) from the blades' ``loads`` (each ``blade_loads``)
        at ``time`` (s), the hub velocity ``hub_velocity`` (3,) m/s in the
        shaft frame; Pitt-Peters steps its states over the time since the
        last update.  The rotor's loads are their sum times ``blades / n``
        (``n`` the loads given: a run with fewer blade systems than the
        model's ``blades`` counts each of them ``blades / n`` times, 1 for a
        full rotor).  Returns (a copy of) the new state."""
        given = np.asarray(loads, dtype=float).reshape(-1, 3)
        tot = np.sum(given, axis=0) * (self.blades / given.shape[0])
        self.loads = tot
        if self.model == "momentum":
            self.state[0] = momentum_inflow(tot[0], self.rho, self.radius, hub_velocity, self.eps, self.state[0])
        else:
            area = math.pi * self.radius ** 2
            c = np.array([tot[0], tot[1] / self.radius, tot[2] / self.radius]) / (self.rho * area)
            h = float(time) - self.time
            self.state = pitt_peters_step(self.state, c, h if h > 0 else math.inf, self.radius, hub_velocity,
                                          self.eps)
        self.time = float(time)
        self.updates += 1
        return self.state.copy()
