"""Trim: the swashplate controls that meet thrust and flapping (or hub
moment) targets in a steady flight condition.

The unknowns are the commanded controls ``c = (theta0, theta1c, theta1s)``
(rad, ``periodic.FlightCondition``); the targets three numbers of the
periodic state (``periodic.solve_periodic``):

- the rotor thrust ``N_b mean(T_blade)`` (N), or the thrust coefficient
  ``C_T = thrust / (rho pi R^2 (Omega R)^2)``;
- either the first-harmonic tip flapping ``(beta_1c, beta_1s)`` (rad,
  ``rotor_outputs``: the tip-path-plane tilt; wind-tunnel trim: zero), or
  the rotor's mean hub moments ``(M_x, M_y)`` (N m, shaft frame: roll and
  pitch; ``rotor_outputs``, ``rotor/mx``, ``rotor/my``).

Newton's method on ``g(c) = 0`` (the targets' errors, scaled: thrust by
the target, flapping by 0.01 rad, moments by ``thrust R / 100``) with a
Broyden update of the Jacobian (Broyden 1965, the "good" rank-one update;
docs/theory.md (T55)) between forward-difference Jacobians: one periodic solve per iteration,
three more when the Jacobian is (re)built; every periodic solve starts from
the last periodic state, so that it needs one or two Newton iterations.
A step is limited to ``max_step`` per control and halved while the error
grows or its periodic solve fails; the Jacobian is rebuilt after a halving.

A target that cannot be met ends in ``TrimError`` with one line: a control
pinned at its limit, the thrust not growing with collective (stall), a
periodic solve that fails, or no convergence.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..mechanics.system import StructuralSystem
from .periodic import FlightCondition, PeriodicError, PeriodicOptions, PeriodicSolution, solve_periodic
from .static import StaticOptions

__all__ = ["TrimTarget", "TrimOptions", "TrimSolution", "TrimError", "solve_trim"]

_NAMES = ("collective", "cyclic_cos", "cyclic_sin")


class TrimError(RuntimeError):
    """The trim targets could not be met (one-line message)."""


@dataclass(frozen=True)
class TrimTarget:
    """What the trim must meet: one of ``thrust`` (rotor, N) and
    ``thrust_coefficient``; one of ``flapping`` ``(beta_1c, beta_1s)`` (rad)
    and ``hub_moments`` ``(M_x, M_y)`` (rotor, shaft frame, N m).  The
    default second pair is zero flapping (wind-tunnel trim)."""

    thrust: float | None = None
    thrust_coefficient: float | None = None
    flapping: tuple | None = None
    hub_moments: tuple | None = None

    def __post_init__(self) -> None:
        if (self.thrust is None) == (self.thrust_coefficient is None):
            raise ValueError("give exactly one of thrust (N) and thrust_coefficient")
        if self.flapping is not None and self.hub_moments is not None:
            raise ValueError("give flapping or hub_moments, not both")
        if self.flapping is None and self.hub_moments is None:
            object.__setattr__(self, "flapping", (0.0, 0.0))
        for name in ("thrust", "thrust_coefficient"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v}")
        pair = self.flapping if self.flapping is not None else self.hub_moments
        pair = tuple(float(v) for v in pair)
        if len(pair) != 2 or not all(np.isfinite(pair)):
            raise ValueError("flapping and hub_moments are two finite numbers")
        object.__setattr__(self, "flapping" if self.flapping is not None else "hub_moments", pair)

    @property
    def kind(self) -> str:
        return "flapping" if self.flapping is not None else "hub_moments"


@dataclass(frozen=True)
class TrimOptions:
    """Settings of ``solve_trim``.

    thrust_tolerance : relative error of the thrust
    flapping_tolerance : rad, of each flapping harmonic
    moment_tolerance : of each hub moment, relative to ``thrust R``
    max_iterations : trim iterations (each one periodic solve)
    control_limit : |control| bound (rad) of each of theta0, theta1c, theta1s
    max_step : largest change of a control in one iteration (rad)
    difference_step : step of the forward-difference Jacobian (rad)
    periodic : the periodic solves' settings
    """

    thrust_tolerance: float = 1e-4
    flapping_tolerance: float = 1e-5
    moment_tolerance: float = 1e-4
    max_iterations: int = 20
    control_limit: float = math.radians(40.0)
    max_step: float = math.radians(4.0)
    difference_step: float = math.radians(0.2)
    periodic: PeriodicOptions = PeriodicOptions()


@dataclass
class TrimSolution:
    """A trimmed flight condition.

    controls : (theta0, theta1c, theta1s) rad;  periodic : the trimmed
    periodic state;  achieved / target : the targets' values (thrust N or
    C_T, then beta_1c, beta_1s rad or M_x, M_y N m);  iterations : trim
    iterations;  periodic_solves : periodic solves made (Jacobians
    included);  revolutions : revolutions integrated by all of them (and
    linearised ones);  history : per iteration the controls and the scaled
    target errors;  jacobian : the last d(errors)/d(controls) (scaled, 1/rad)
    """

    controls: np.ndarray
    periodic: PeriodicSolution
    target: TrimTarget
    labels: tuple
    achieved: np.ndarray
    wanted: np.ndarray
    iterations: int
    periodic_solves: int
    revolutions: int
    linear_revolutions: int
    wall_time: float
    history: list = field(default_factory=list)
    jacobian: np.ndarray | None = None

    def table(self) -> list[tuple[str, float, float, str]]:
        """Rows (quantity, target, achieved, unit) of the trim summary."""
        units = {"thrust": "N", "thrust_coefficient": "", "beta_1c": "rad", "beta_1s": "rad", "hub_mx": "N m",
                 "hub_my": "N m"}
        return [(k, float(w), float(a), units[k]) for k, w, a in zip(self.labels, self.wanted, self.achieved)]

    def to_dict(self) -> dict:
        return {"controls_rad": dict(zip(_NAMES, map(float, self.controls))),
                "controls_deg": dict(zip(_NAMES, map(float, np.degrees(self.controls)))),
                "targets": [{"quantity": q, "target": w, "achieved": a, "unit": u} for q, w, a, u in self.table()],
                "iterations": self.iterations, "periodic_solves": self.periodic_solves,
                "revolutions": self.revolutions, "linear_revolutions": self.linear_revolutions,
                "wall_time_s": self.wall_time,
                "history": [{"controls_rad": list(map(float, c)), "scaled_errors": list(map(float, e))}
                            for c, e in self.history],
                "periodic": self.periodic.to_dict()}


class _Evaluator:
    """Periodic solves at controls, warm-started from the last state; the
    scaled target errors of each."""

    def __init__(self, system, condition, target, options, static_options, progress=None):
        self.system, self.condition, self.target, self.options = system, condition, target, options
        self.progress = progress
        self.static_options = static_options
        self.start = None
        self.solves = self.revolutions = self.linear = 0
        R = system.rotor_radius
        om = condition.rotor_speed
        self.q_area = system.aerodynamics.air_density * math.pi * R ** 2 * (om * R) ** 2
        wanted_thrust = target.thrust if target.thrust is not None else target.thrust_coefficient * self.q_area
        self.labels = ("thrust" if target.thrust is not None else "thrust_coefficient",
                       *(("beta_1c", "beta_1s") if target.kind == "flapping" else ("hub_mx", "hub_my")))
        pair = target.flapping if target.kind == "flapping" else target.hub_moments
        self.wanted = np.array([target.thrust if target.thrust is not None else target.thrust_coefficient, *pair])
        # scales of the errors: the thrust target, 0.01 rad, thrust R / 100
        self.scale = np.array([self.wanted[0], 0.01, 0.01] if target.kind == "flapping"
                              else [self.wanted[0], 0.01 * wanted_thrust * R, 0.01 * wanted_thrust * R])
        opt = options
        self.tolerance = np.array([opt.thrust_tolerance, opt.flapping_tolerance / 0.01, opt.flapping_tolerance / 0.01]
                                  if target.kind == "flapping"
                                  else [opt.thrust_tolerance, 100 * opt.moment_tolerance, 100 * opt.moment_tolerance])

    def __call__(self, controls, keep: bool = True):
        cond = self.condition.with_controls(controls)
        try:
            sol = solve_periodic(self.system, cond, self.options.periodic, start=self.start,
                                 static_options=self.static_options)
        except PeriodicError as exc:
            raise TrimError(f"periodic solve at {_deg(controls)} failed: {exc}") from None
        self.solves += 1
        self.revolutions += sol.report.revolutions
        self.linear += sol.report.linear_revolutions
        if not sol.report.converged:
            raise TrimError(f"periodic solve at {_deg(controls)} did not converge: {sol.report.reason} "
                            f"(periodicity error {sol.report.periodicity_error:.2e})")
        if keep:
            self.start = sol
        g = self.errors(sol)
        if self.progress is not None:
            self.progress(np.array(controls, dtype=float), g, sol)
        return sol, g

    def achieved(self, sol: PeriodicSolution) -> np.ndarray:
        out = sol.outputs
        s = out.summary()
        first = s["rotor_thrust_N"] if self.target.thrust is not None else s["thrust_coefficient"]
        if self.target.kind == "flapping":
            _, b1c, b1s = out.flapping
            return np.array([first, b1c, b1s])
        return np.array([first, s["rotor_hub_mx_Nm"], s["rotor_hub_my_Nm"]])

    def errors(self, sol) -> np.ndarray:
        return (self.achieved(sol) - self.wanted) / self.scale


def _deg(c) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in np.degrees(c)) + ") deg"


def solve_trim(system: StructuralSystem, condition: FlightCondition, target: TrimTarget,
               options: TrimOptions = TrimOptions(), static_options: StaticOptions = StaticOptions(),
               progress=None) -> TrimSolution:
    """Trim ``system`` in ``condition`` (its controls are the first guess)
    to ``target`` (module docstring).  ``progress(controls, errors,
    periodic_solution)`` is called after every periodic solve.  Raises
    ``TrimError``."""
    t0 = time.perf_counter()
    if not system.pitch_links:
        raise TrimError(f"trim needs a model with pitch_links (the swashplate controls); {system.name!r} has none")
    if not system.has_aerodynamics:
        raise TrimError(f"trim needs built-in aerodynamics (an aerodynamics block); {system.name!r} has none")
    ev = _Evaluator(system, condition, target, options, static_options, progress)
    lim = options.control_limit
    c = np.clip(condition.controls, -lim, lim)
    sol, g = ev(c)
    history = [(c.copy(), g.copy())]
    J = None
    its = 0
    while True:
        if np.all(np.abs(g) <= ev.tolerance):
            break
        if its >= options.max_iterations:
            worst = int(np.argmax(np.abs(g) / ev.tolerance))
            raise TrimError(f"trim did not converge in {options.max_iterations} iterations: {ev.labels[worst]} is "
                            f"{ev.achieved(sol)[worst]:.6g} against {ev.wanted[worst]:.6g} at controls {_deg(c)}")
        if J is None:
            J = _jacobian(ev, c, g, options)
        _check_reachable(J, ev, c, sol)
        step = _limited(-np.linalg.solve(J, g), options.max_step)
        for halving in range(5):
            c_new = np.clip(c + step, -lim, lim)
            try:
                sol_new, g_new = ev(c_new, keep=False)
            except TrimError:
                if halving == 4:
                    raise                  # (its periodic solve's own line: the nearest one that failed)
                sol_new, g_new = None, None
            if g_new is not None and np.linalg.norm(g_new) < np.linalg.norm(g):
                break
            step = 0.5 * step
        else:
            raise TrimError(_unreachable(ev, c, sol, c_new, lim))
        ev.start = sol_new
        d = c_new - c
        if halving:
            J = None                   # a poor model: rebuild the Jacobian at the new point
        else:                          # Broyden's rank-one update
            J = J + np.outer(g_new - g - J @ d, d) / float(d @ d)
        c, sol, g = c_new, sol_new, g_new
        its += 1
        history.append((c.copy(), g.copy()))
    return TrimSolution(c, sol, target, ev.labels, ev.achieved(sol), ev.wanted, its, ev.solves, ev.revolutions,
                        ev.linear, time.perf_counter() - t0, history, J)


def _unreachable(ev: _Evaluator, c, sol, c_new, lim) -> str:
    """Why no step along the Newton direction reduced the errors: a control
    at its limit, or the target beyond what the rotor makes."""
    got = ev.achieved(sol)
    pinned = [n for n, v in zip(_NAMES, c_new) if abs(v) >= lim * (1 - 1e-9)]
    worst = int(np.argmax(np.abs(ev.errors(sol)) / ev.tolerance))
    if pinned:
        why = f"{', '.join(pinned)} at its limit {math.degrees(lim):.3g} deg"
    elif worst == 0:
        why = (f"{ev.labels[0]} stays at {got[0]:.6g} against {ev.wanted[0]:.6g}: the blade stalls or the target is "
               "beyond the rotor")
    else:
        why = f"{ev.labels[worst]} stays at {got[worst]:.6g} against {ev.wanted[worst]:.6g}"
    return f"trim cannot reach the targets, not reachable from controls {_deg(c)}: {why}"


def _jacobian(ev: _Evaluator, c: np.ndarray, g: np.ndarray, options: TrimOptions) -> np.ndarray:
    """Forward differences of the scaled errors in each control (the step
    taken towards zero so that it stays within the limits)."""
    J = np.empty((3, 3))
    for k in range(3):
        h = options.difference_step * (-1.0 if c[k] > 0 else 1.0)
        ck = c.copy()
        ck[k] += h
        _, gk = ev(ck, keep=False)
        J[:, k] = (gk - g) / h
    return J


def _check_reachable(J: np.ndarray, ev: _Evaluator, c: np.ndarray, sol) -> None:
    """One line instead of a Newton step that cannot work: thrust that does
    not grow with collective (stall), or a singular Jacobian."""
    if not J[0, 0] > 0:
        raise TrimError(f"the thrust does not increase with collective at controls {_deg(c)} (stalled blade, "
                        f"{ev.labels[0]} {ev.achieved(sol)[0]:.6g}, target {ev.wanted[0]:.6g}): target not reachable")
    if np.linalg.cond(J) > 1e10:
        raise TrimError(f"the targets do not depend on the controls independently at {_deg(c)} (singular trim "
                        "Jacobian): check that the pitch links pass the swashplate commands to the blade")


def _limited(step: np.ndarray, largest: float) -> np.ndarray:
    m = float(np.abs(step).max())
    return step * (largest / m) if m > largest else step
