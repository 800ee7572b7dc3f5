"""Nonlinear static (and steady-rotation) analysis with load stepping.

The applied loads, gravity, prescribed support motions and the rotor speed are
ramped together by a load factor from the start state to 1 (docs/theory.md
(T49): static / steady state drop the frame-a rates).  Each step is a
Newton solve; a failed step is retried with half the increment (cut-back), an
easy one lets the next step grow.

Rotations of any size: the state starts in one chart for the whole model
(``q_ref``, default the identity).  After an accepted step in which some
rotation unknown has moved past ``recentre_angle`` from its chart's
reference, every element and every point gets a chart of its own, centred
on its current rotation (``StructuralSystem.local_chart`` and ``rechart``:
the parameters are rescaled element by element and point by point), and
the step is solved again in the new charts.  No single chart has to hold
the whole field, so a beam may wind up any number of turns while every
parameter stays far from the Wiener–Milenkovic singularity at 2 pi.
Re-solving matters: the one-point rule is applied to the chart parameters,
so the discrete solution is most accurate in charts centred on the field; a
step that ends deeper than ``max_chart_angle`` in some chart is cut back.
Once charts of their own are in use, the final state is re-centred on
itself until every element and point parameter is (nearly) zero
(``_centre_charts``), so the answer does not depend on the load steps that
led to it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..mechanics.system import Inputs, StructuralSystem
from .newton import NewtonOptions, newton_solve
from .results import (
    BeamResult,
    ConnectionLoad,
    JointLoad,
    beam_results,
    clevis_loads,
    hub_reactions,
    joint_loads,
)

__all__ = ["StaticOptions", "StaticReport", "StaticSolution", "solve_static", "IDENTITY_CHART",
           "chart_angle"]

IDENTITY_CHART = np.array([1.0, 0.0, 0.0, 0.0])
DEEP = "the step went too deep into the rotation chart"


@dataclass(frozen=True)
class StaticOptions:
    """Load stepping settings.

    load_steps : initial number of equal load increments
    max_cutbacks : how many times a step may be halved in a whole solve
    min_step : smallest continuation increment (fraction of the way) before giving up
    growth : increment growth after a step that converged in <= 4 iterations
    recentre_angle : re-centre the rotation charts (one per element and
        point) when a rotation unknown is further than this from its chart's
        reference (rad)
    max_chart_angle : reject (and cut back) a step that ends further than this
        from some chart reference (rad); the WM chart is singular at 2 pi
    newton : Newton settings of each step
    """

    load_steps: int = 1
    max_cutbacks: int = 20
    min_step: float = 1e-4
    growth: float = 1.5
    recentre_angle: float = 0.75 * np.pi
    max_chart_angle: float = 1.5 * np.pi
    newton: NewtonOptions = NewtonOptions()


@dataclass
class StaticReport:
    """Convergence report of a static solve."""

    converged: bool
    iterations: int
    load_steps: int
    cutbacks: int
    residual_norm: float
    reason: str
    load_factor: float
    recentrings: int = 0
    steps: list[tuple[float, int, float]] = field(default_factory=list)

    def summary(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        return (f"{state}: {self.iterations} Newton iterations in {self.load_steps} load "
                f"steps ({self.cutbacks} cut-backs), scaled residual {self.residual_norm:.2e}, "
                f"load factor {self.load_factor:g} ({self.reason})")


@dataclass
class StaticSolution:
    """State of a solved system: unknowns ``x`` in the charts ``q_ref``
    (one quaternion (4,) for the whole model, or one per element and point,
    shape (system.n_charts, 4), after a re-centring)."""

    system: StructuralSystem
    x: np.ndarray
    q_ref: np.ndarray
    inputs: Inputs
    report: StaticReport

    @property
    def beams(self) -> dict[str, BeamResult]:
        """Per-beam result arrays (points, displacements, rotations, loads)."""
        return beam_results(self.system, self.x, self.q_ref)

    @property
    def joints(self) -> dict[str, JointLoad]:
        """Loads of every joint (clevis, hub, supports) on its slave beam."""
        return joint_loads(self.system, self.x, self.q_ref)

    @property
    def clevis_loads(self) -> dict[str, dict[str, ConnectionLoad]]:
        """Per clevis, per beam: load the beam transmits to the clevis."""
        return clevis_loads(self.system, self.x, self.q_ref)

    @property
    def hub_reactions(self) -> dict[str, ConnectionLoad]:
        """Per cantilevered beam: reaction of the hub on the beam root."""
        return hub_reactions(self.system, self.x, self.q_ref)

    @property
    def aero(self):
        """The built-in aerodynamics at this state (``AeroState``: thrust,
        torque, power, inflow); None without aerodynamics."""
        return self.system.aero_state(self.x, None, self.inputs, self.q_ref)

    def to_dict(self) -> dict:
        """The solution as plain JSON-ready data (``static --json``): the
        report, operating point (with the pitch controls, rad), units,
        per-beam arrays, clevis loads, hub reactions, every joint's load,
        hinge states, pitch-link states and the aerodynamics (arrays as lists)."""
        rep = self.report
        air = self.aero
        return {
            "converged": rep.converged,
            "iterations": rep.iterations,
            "report": dict(rep.__dict__),
            "rotor_speed": self.inputs.rotor_speed,
            "load_factor": self.inputs.load_factor,
            "hub_motion": {"velocity": list(self.inputs.hub_velocity),
                           "acceleration": list(self.inputs.hub_acceleration),
                           "body_rate": list(self.inputs.body_rate),
                           "body_acceleration": list(self.inputs.body_acceleration),
                           "frame": "rotor_hub"},
            "units": {"length": "m", "angle": "rad", "force": "N", "moment": "N m"},
            "beams": {name: {**b.to_dict(), "converged": rep.converged, "iterations": rep.iterations}
                      for name, b in self.beams.items()},
            "clevis": {c: {b: ld.to_dict() for b, ld in loads.items()} for c, loads in self.clevis_loads.items()},
            "hub": {b: ld.to_dict() for b, ld in self.hub_reactions.items()},
            "joints": {name: j.to_dict() for name, j in self.joints.items()},
            "pitch": {"collective": self.inputs.collective, "cyclic_cos": self.inputs.cyclic_cos,
                      "cyclic_sin": self.inputs.cyclic_sin, "azimuth": self.inputs.azimuth},
            "hinges": {name: {"angle": a, "rate": r, "moment": m}
                       for name, (a, r, m) in self.system.hinge_states(self.x, q_ref=self.q_ref).items()},
            "pitch_links": {name: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in st.items()}
                            for name, st in self.system.pitch_link_states(self.x, inputs=self.inputs,
                                                                          q_ref=self.q_ref).items()},
            "aerodynamics": None if air is None else {
                **air.to_dict(), "units": {"thrust": "N", "torque": "N m", "power": "W", "induced_velocity": "m/s"}},
        }


def chart_angle(system: StructuralSystem, x: np.ndarray) -> float:
    """Largest rotation angle (rad) of any rotation unknown in its chart
    (the parameters' singularity is at 2 pi)."""
    cols = system.rotation_columns()
    if not cols.size:
        return 0.0
    flat = getattr(system, "_rotation_columns_flat", None)
    if flat is None or flat.size != cols.size:
        flat = system._rotation_columns_flat = np.ascontiguousarray(cols.ravel())
    v = x.take(flat).reshape(cols.shape)
    # the largest norm, as np.linalg.norm(axis=1) forms each (sqrt is monotonic: the square root of
    # the largest sum is the largest root), without its per-row roots and copies (a per-step cost)
    return float(4.0 * np.arctan(np.sqrt(np.add.reduce(v * v, axis=1).max()) / 4.0))


def charts_within(system: StructuralSystem, x: np.ndarray, angle: float) -> bool:
    """Whether every rotation unknown of ``x`` is within ``angle`` (rad) of
    its chart: ``chart_angle(system, x) <= angle``, decided first on the
    bound ``max |p_i|^2 <= sum |p_i|^2`` (one dot product), which settles
    the usual case of small rotations without the per-row norms (a per-call
    cost of ``Integrator.step``)."""
    flat = getattr(system, "_rotation_columns_flat", None)
    if flat is not None and flat.size == system.rotation_columns().size:
        v = x.take(flat)
        if 4.0 * math.atan(math.sqrt(float(np.dot(v, v))) / 4.0) < angle * (1.0 - 1e-12):    # margin: rounding
            return True
    return chart_angle(system, x) <= angle


def _centre_charts(system, x, q, make_fun, options, rep, tol=1e-8, passes=12):
    """Final state in charts centred on itself: re-centre every element and
    point chart on the solution and solve again, until no rotation unknown
    is further than ``tol`` (rad) from its chart.  The discrete solution
    depends (slightly, through the one-point rule) on the element charts;
    centred ones make it independent of the load path that led there.
    Each pass changes the solution by about ``h kappa`` times the previous
    change, so a few passes suffice.  A pass that does not converge is
    dropped (the previous state stands)."""
    for _ in range(passes):
        if chart_angle(system, x) <= tol:
            break
        q_new = system.local_chart(x, q)
        x_new, nrep = newton_solve(make_fun(q_new), system.rechart(x, q, q_new), system.row_scale,
                                   system.col_scale, options.newton)
        rep.iterations += nrep.iterations
        if not nrep.converged:
            break
        rep.residual_norm = nrep.residual_norm
        x, q = x_new, q_new
    return x, q


def _equilibrium(system, inputs, q_ref, xdot):
    def fun(x, want_jacobian):
        r, vx, _ = system.residual(x, xdot, inputs, q_ref, want_jacobian)
        return r, (system.csc(vx) if want_jacobian else None)
    return fun


def solve_static(
    system: StructuralSystem,
    inputs: Inputs = Inputs(),
    options: StaticOptions = StaticOptions(),
    x0: np.ndarray | None = None,
    q_ref: np.ndarray | None = None,
    start: Inputs | None = None,
) -> StaticSolution:
    """Solve the static (steady, if ``inputs.rotor_speed`` != 0) equilibrium.

    Continuation from the operating point ``start`` (state ``x0``; default:
    at rest and unloaded, undeformed state) to ``inputs``: rotor speed, the
    load factor and the pitch controls move together along a straight path,
    in steps that adapt to the Newton effort.  Returns the last converged
    state and a report; when the solve fails, ``report.converged`` is False
    and the state is the last one that converged (``report.load_factor``
    tells how far it got).

    Hinges without a spring: at the start state (no centrifugal tension
    yet) a free hinge has no stiffness and the Newton matrix is singular.
    The continuation then runs with a temporary spring ``1e-2 F L`` (F, L
    the system's force and length scales, ``StructuralSystem``) on every
    free hinge, which is then taken away in steps of 10 (down to ``1e-10 F
    L``, then 0), each a Newton solve at the full inputs from the state
    before.  The answer is that of the hinges as given; a model that is a
    mechanism without the temporary springs (a free hinge at rest) fails
    with a reason that says so.
    """
    free = [i for i, h in enumerate(system.hinges) if h.stiffness == 0.0]
    if not free:
        return _continuation(system, inputs, options, x0, q_ref, start)
    stiffness = system.pack.hinges.stiffness      # (the packed model's own array: changed in place)
    k0 = stiffness.copy()
    ref = system.force_scale * system.length_scale
    try:
        stiffness[free] = 1e-2 * ref
        sol = _continuation(system, inputs, options, x0, q_ref, start)
        if not sol.report.converged:
            return sol
        rep = sol.report
        x, q = sol.x, sol.q_ref
        for j in range(3, 12):
            stiffness[free] = 0.0 if j == 11 else 10.0 ** -j * ref
            x_new, nrep = newton_solve(_equilibrium(system, inputs, q, np.zeros(system.n)), x, system.row_scale,
                                       system.col_scale, options.newton)
            rep.iterations += nrep.iterations
            rep.residual_norm = nrep.residual_norm
            if not nrep.converged:
                names = ", ".join(system.hinges[i].name for i in free)
                rep.converged = False
                rep.reason = (f"the free hinges ({names}) leave a mechanism: no equilibrium without a hinge "
                              f"spring ({nrep.reason}); a free hinge needs rotation (centrifugal stiffness) "
                              "or a hinge stiffness")
                return StaticSolution(system, x, q, sol.inputs, rep)
            x = x_new
        return StaticSolution(system, x, q, sol.inputs, rep)
    finally:
        stiffness[:] = k0


def _continuation(system, inputs, options, x0, q_ref, start) -> StaticSolution:
    """``solve_static``'s load-stepping continuation (its docstring)."""
    x = system.zero_state() if x0 is None else np.array(x0, dtype=float)
    q = IDENTITY_CHART.copy() if q_ref is None else np.array(q_ref, dtype=float)
    xdot = np.zeros(system.n)
    a = Inputs(0.0, 0.0) if start is None else start
    b = inputs

    def inputs_at(tau: float) -> Inputs:
        return a.scaled_towards(b, tau)

    def guard(xi: np.ndarray) -> str | None:
        return DEEP if chart_angle(system, xi) > options.max_chart_angle else None

    tau = 0.0
    step = 1.0 / max(1, options.load_steps)
    rep = StaticReport(False, 0, 0, 0, np.nan, "not started", a.load_factor)
    x_prev, tau_prev = None, None
    while True:
        tau_try = min(1.0, tau + step)
        if x_prev is not None:
            x_guess = x + (x - x_prev) * ((tau_try - tau) / (tau - tau_prev))
        else:
            x_guess = x
        fun = _equilibrium(system, inputs_at(tau_try), q, xdot)
        x_new, nrep = newton_solve(fun, x_guess, system.row_scale, system.col_scale, options.newton,
                                   guard=guard)
        if not nrep.converged and x_guess is not x and nrep.reason != DEEP:
            # the secant predictor can overshoot near limit points: retry from x
            x_new, nrep2 = newton_solve(fun, x, system.row_scale, system.col_scale, options.newton,
                                        guard=guard)
            nrep2.iterations += nrep.iterations
            nrep = nrep2
        rep.iterations += nrep.iterations
        rep.residual_norm = nrep.residual_norm
        if nrep.converged and chart_angle(system, x_new) > options.recentre_angle:
            q_new = system.local_chart(x_new, q)
            x_c = system.rechart(x_new, q, q_new)
            x_c, nrep_c = newton_solve(_equilibrium(system, inputs_at(tau_try), q_new, xdot), x_c,
                                       system.row_scale, system.col_scale, options.newton)
            rep.iterations += nrep_c.iterations
            rep.residual_norm = nrep_c.residual_norm
            if nrep_c.converged:
                x = system.rechart(x, q, q_new)
                if x_prev is not None:
                    x_prev = system.rechart(x_prev, q, q_new)
                x_new, q = x_c, q_new
                rep.recentrings += 1
            else:
                nrep = nrep_c
        if nrep.converged:
            x_prev, tau_prev = x, tau
            x, tau = x_new, tau_try
            rep.load_steps += 1
            rep.load_factor = inputs_at(tau).load_factor
            rep.steps.append((rep.load_factor, nrep.iterations, rep.residual_norm))
            if nrep.iterations <= 4:
                step *= options.growth
            if tau >= 1.0:
                rep.converged = True
                rep.reason = nrep.reason
                if np.ndim(q) == 2:
                    x, q = _centre_charts(system, x, q, lambda qq: _equilibrium(system, inputs_at(tau), qq, xdot),
                                          options, rep)
                break
        else:
            rep.cutbacks += 1
            step = 0.5 * (tau_try - tau)
            if rep.cutbacks > options.max_cutbacks or step < options.min_step:
                rep.reason = (f"step to {tau_try:.6g} of the way to the target failed ({nrep.reason}) "
                              f"after {rep.cutbacks} cut-backs")
                break
    return StaticSolution(system, x, q, inputs_at(tau), rep)
