"""Periodic steady state of a blade in a flight condition, by shooting.

In steady flight (constant rotor speed Omega, hub velocity fixed in the
non-rotating shaft frame, swashplate controls theta0, theta1c, theta1s) the
blade's response is periodic with the revolution ``T = 2 pi / Omega``.  The
time integrator (``dynamics.Integrator``, generalized-alpha) over one
revolution of ``N`` steps is a map ``z_N = Phi(z_0)`` of its state ``z = (x,
xdot)`` (the first-order scheme carries both); the periodic state is its fixed
point, found by Newton's method on ``r(z) = Phi(z) - z`` (docs/theory.md (T53),
(T54))::

    (I - M) delta = Phi(z) - z,   z <- z + delta,   M = d Phi / d z

The monodromy ``M`` is the product of the steps' exact linearisations: a
step solves ``R(xdot_a, x_a) = 0`` with ``x_a = x_n + a_f (x_{n+1} - x_n)``,
``xdot_a = (1 - a_m/gamma) xdot_n + c (x_{n+1} - x_n)``, ``c = a_m / (gamma
dt)``, so (``J = dR/dx``, ``K = dR/dxdot`` at the converged step, ``A = a_f
J + c K`` the step's Newton matrix)::

    dx_{n+1}    = -((1 - a_f)/a_f) dx_n + A^-1 K ((c/a_f) dx_n - (1 - a_m/gamma) dxdot_n)
    dxdot_{n+1} = (dx_{n+1} - dx_n) / (gamma dt) - ((1 - gamma)/gamma) dxdot_n

(``Revolution.tangent``).  Each step's ``A`` is factored once per Newton
iteration (in the sparse orders of the first step) and ``M v`` costs one sparse
solve and one product with ``K`` per step; ``M`` itself is never formed.  The
Newton system is solved by GMRES (``gmres``): the generalized-alpha map damps
most directions of ``z`` to nothing in a revolution (the forces and multipliers
by ``rho_inf`` per step, stiff modes by their damping), so ``M`` is close to
a low-rank matrix and GMRES needs about as many iterations as there are
modes that survive a revolution.  The leading eigenvalues of ``M`` (Floquet
multipliers, ``floquet_multipliers``, on request) say how fast a time run
would settle.

The start is the steady state at azimuth 0 (or a given state, e.g. a
neighbouring periodic one) and a warm-up revolution; a Newton step that does
not reduce the error is halved, and where no halving helps, two revolutions
of time integration bring the state closer before Newton goes on.

The exact linearisation (rather than finite differences of the map) makes the
Newton convergence quadratic and its cost independent of a difference step;
it is the integrator's own scheme, so the fixed point is the state a long time
run with the same step converges to (test/flight/test_periodic.py).

Convergence is measured by the periodicity error ``|Phi(z) - z| / |z|`` in the
system's scaled unknowns (``StructuralSystem.col_scale``; rates scaled by
``Omega`` as well).

With one rotor inflow in forward flight (``inflow_coupling: rotor``) the
shooting runs under a prescribed inflow history, held at the start of every
step, and is repeated under the rotor inflow its loads give until that
history no longer changes (``periodic_inflow``; the solution's ``inflow``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..mechanics.inflow import AIR_PRESCRIBED, AIR_PRESCRIBED_INFLOW
from ..mechanics.system import Inputs, StructuralSystem
from .dynamics import IntegrationError, Integrator, TimeOptions, generalized_alpha
from .gmres import gmres
from .periodic_inflow import InflowIteration, needs_rotor_inflow
from .rotor_inflow import blade_loads
from .rotor_outputs import RevolutionOutputs, revolution_outputs
from .sparse_lu import SparseLU, coo_to_permuted, lu_solve, refactor
from .static import StaticOptions, solve_static

__all__ = ["FlightCondition", "PeriodicOptions", "PeriodicReport", "PeriodicSolution", "PeriodicError",
           "solve_periodic", "Revolution"]


class PeriodicError(RuntimeError):
    """The periodic solve cannot run or did not converge (one-line message)."""


@dataclass(frozen=True)
class FlightCondition:
    """A steady flight condition of the rotor.

    rotor_speed : Omega (rad/s, > 0)
    hub_velocity : (3,) velocity of the hub through the air, non-rotating
        shaft frame (m/s; the freestream is its opposite).  Forward flight at
        advance ratio mu is ``(-mu Omega R, 0, 0)``: the air comes from
        azimuth 180 deg and the blade advances at 90 deg (``from_advance_ratio``)
    collective, cyclic_cos, cyclic_sin : swashplate controls (rad): the
        commanded pitch ``theta0 + theta1c cos psi + theta1s sin psi`` at the
        blade azimuth psi (``connections.PitchLink``)
    """

    rotor_speed: float
    hub_velocity: tuple = (0.0, 0.0, 0.0)
    collective: float = 0.0
    cyclic_cos: float = 0.0
    cyclic_sin: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rotor_speed) and self.rotor_speed > 0):
            raise ValueError(f"the rotor speed must be > 0 rad/s, got {self.rotor_speed}")
        v = tuple(float(c) for c in np.asarray(self.hub_velocity, dtype=float).reshape(3))
        if not all(np.isfinite(v)):
            raise ValueError("the hub velocity must be finite")
        object.__setattr__(self, "hub_velocity", v)
        for name in ("collective", "cyclic_cos", "cyclic_sin"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")

    @classmethod
    def from_advance_ratio(cls, rotor_speed: float, advance_ratio: float, radius: float,
                           climb_ratio: float = 0.0, **controls) -> "FlightCondition":
        """Forward flight at advance ratio ``mu = V / (Omega R)`` (air from
        azimuth 180 deg) and a climb at ``climb_ratio * Omega R`` (air down
        through the disc)."""
        tip = rotor_speed * radius
        return cls(rotor_speed, (-advance_ratio * tip, 0.0, climb_ratio * tip), **controls)

    @property
    def controls(self) -> np.ndarray:
        """``(collective, cyclic_cos, cyclic_sin)`` (3,) rad."""
        return np.array([self.collective, self.cyclic_cos, self.cyclic_sin])

    def with_controls(self, controls) -> "FlightCondition":
        c = [float(v) for v in controls]
        return replace(self, collective=c[0], cyclic_cos=c[1], cyclic_sin=c[2])

    def inputs_at(self, azimuth: float) -> Inputs:
        """The blade's ``Inputs`` at rotor azimuth psi (rad): the hub velocity
        turned into frame a, the controls."""
        return Inputs.from_shaft(self.rotor_speed, azimuth, velocity=self.hub_velocity, collective=self.collective,
                                 cyclic_cos=self.cyclic_cos, cyclic_sin=self.cyclic_sin)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.rotor_speed


@dataclass(frozen=True)
class PeriodicOptions:
    """Settings of ``solve_periodic``.

    steps_per_revolution : time steps of one revolution (azimuth step 360/N deg)
    tolerance : periodicity error ``|Phi(z) - z| / |z|`` at which Newton stops
    max_iterations : Newton iterations
    krylov_tolerance : relative residual of each GMRES solve (inexact Newton:
        each Newton step then removes all but about this fraction of the error)
    max_krylov : GMRES iterations per Newton step (each one linearised revolution)
    warmup_revolutions : revolutions integrated from the start (the steady
        state at azimuth 0, or the given one) before Newton starts: they
        remove the fast transients (and those of a start at other controls)
    harmonics : highest harmonic reported (0..nP); default 2 N_b (at least 4)
    blades : number of blades of the rotor whose hub loads are reported
        (default: the aerodynamics' ``blades``, else 1)
    relaxations, relaxation_revolutions : when no Newton step (halved four
        times) reduces the error, integrate this many revolutions from the
        current state and go on with Newton, at most ``relaxations`` times
    floquet : how many leading Floquet multipliers to compute at the end
        (``floquet_multipliers``: about 2-3 linearised revolutions each; 0 none).
        With the rotor inflow in forward flight they are the blade's with the
        inflow frozen at the solution's history (the tangent holds it), not
        the coupled rotor's
    time : the integrator's settings; its tolerance sets how exactly the map
        is evaluated, and so the floor of the periodicity error (about 10 to
        100 times the tolerance)
    inflow_tolerance, inflow_relaxation, max_inflow_iterations : the rotor
        inflow in forward flight (``inflow_coupling: rotor``,
        ``periodic_inflow``): the iteration stops when the inflow history
        changes by at most this fraction of its largest value; the
        relaxation is the mixing's beta (``InflowIteration.update``).  It
        stops short (not converged, ``reason``) when the change grows
        twice in a row or is not halved over three updates (stalled)
    """

    steps_per_revolution: int = 360
    tolerance: float = 1e-8
    max_iterations: int = 12
    krylov_tolerance: float = 1e-4
    max_krylov: int = 200
    warmup_revolutions: int = 1
    harmonics: int | None = None
    blades: int | None = None
    relaxations: int = 3
    relaxation_revolutions: int = 2
    floquet: int = 0
    time: TimeOptions = TimeOptions(tolerance=1e-10, max_cutbacks=3)
    inflow_tolerance: float = 1e-8
    inflow_relaxation: float = 1.0
    max_inflow_iterations: int = 40

    def __post_init__(self) -> None:
        if self.steps_per_revolution < 8:
            raise ValueError(f"steps_per_revolution must be >= 8, got {self.steps_per_revolution}")
        if not 0 < self.tolerance < 1:
            raise ValueError(f"tolerance must be in (0, 1), got {self.tolerance}")
        if self.max_iterations < 0 or self.max_krylov < 1 or self.warmup_revolutions < 0:
            raise ValueError("max_iterations, warmup_revolutions >= 0 and max_krylov >= 1 needed")
        if not (0 < self.inflow_tolerance < 1 and 0 < self.inflow_relaxation <= 1 and self.max_inflow_iterations >= 1):
            raise ValueError("inflow_tolerance in (0, 1), inflow_relaxation in (0, 1] and max_inflow_iterations >= 1 "
                             "needed")


@dataclass
class PeriodicReport:
    """How the periodic solve went.

    converged : periodicity error <= tolerance
    iterations : Newton iterations (linearised solves)
    periodicity_error : the final ``|Phi(z) - z| / |z|``
    history : the periodicity error before each Newton step and at the end
    krylov_iterations : GMRES iterations of each Newton step
    revolutions : revolutions of nonlinear time integration made (warm-up,
        every evaluation of the map)
    linear_revolutions : linearised revolutions (one per GMRES iteration)
    floquet_multipliers : the leading eigenvalues of the monodromy matrix at
        the periodic state, largest modulus first (``PeriodicOptions.floquet``;
        empty if not asked for)
    wall_time : s
    reason : why it stopped
    inflow_iterations, inflow_change : the rotor inflow in forward flight
        (``periodic_inflow``): the shootings made, and the last relative
        change of the inflow history (NaN without)
    """

    converged: bool
    iterations: int
    periodicity_error: float
    history: list = field(default_factory=list)
    krylov_iterations: list = field(default_factory=list)
    revolutions: int = 0
    linear_revolutions: int = 0
    floquet_multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    wall_time: float = 0.0
    reason: str = ""
    inflow_iterations: int = 0
    inflow_change: float = float("nan")

    @property
    def largest_floquet_multiplier(self) -> float:
        """Modulus of the leading Floquet multiplier (NaN if none was
        estimated): below 1 the periodic state is stable, and a time run
        approaches it by that factor per revolution."""
        m = self.floquet_multipliers
        return float(np.abs(m).max()) if len(m) else float("nan")

    def summary(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        fl = self.largest_floquet_multiplier
        lead = f", largest Floquet multiplier |mu| {fl:.4f}" if np.isfinite(fl) else ""
        if self.inflow_iterations:
            lead += f", rotor inflow {self.inflow_iterations} iterations (change {self.inflow_change:.1e})"
        return (f"periodic solve {state}: periodicity error {self.periodicity_error:.2e} after {self.iterations} "
                f"Newton iterations ({sum(self.krylov_iterations)} GMRES iterations), {self.revolutions} "
                f"revolutions integrated + {self.linear_revolutions} linearised{lead}, "
                f"{self.wall_time:.2f} s ({self.reason})")

    def to_dict(self) -> dict:
        return {"converged": self.converged, "iterations": self.iterations,
                "periodicity_error": self.periodicity_error, "history": list(self.history),
                "krylov_iterations": list(self.krylov_iterations), "revolutions": self.revolutions,
                "linear_revolutions": self.linear_revolutions,
                "largest_floquet_multiplier": self.largest_floquet_multiplier,
                "floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.floquet_multipliers],
                "wall_time_s": self.wall_time, "reason": self.reason,
                "inflow_iterations": self.inflow_iterations,
                "inflow_change": self.inflow_change if self.inflow_iterations else None}


@dataclass
class PeriodicSolution:
    """The periodic state over one revolution.

    condition : the flight condition;  x0, xdot0 : the periodic state at
    azimuth 0 (charts ``q_ref``);  outputs : the sampled quantities, their
    harmonics and the rotor's hub loads (``rotor_outputs.RevolutionOutputs``);
    report : convergence;  inflow : the rotor inflow (steps, 1 or 3) m/s
    held over every step (``periodic_inflow``; None: the blade's own rows).
    """

    system: StructuralSystem
    condition: FlightCondition
    x0: np.ndarray
    xdot0: np.ndarray
    q_ref: np.ndarray
    outputs: RevolutionOutputs
    report: PeriodicReport
    options: PeriodicOptions
    inflow: np.ndarray | None = None

    def harmonic(self, name: str, n: int) -> tuple[float, float]:
        """``(cosine, sine)`` amplitudes of the nP harmonic of quantity ``name``
        (n = 0: the mean and 0)."""
        return self.outputs.harmonic(name, n)

    def to_dict(self) -> dict:
        c = self.condition
        return {"flight_condition": {"rotor_speed_rad_s": c.rotor_speed, "hub_velocity_m_s": list(c.hub_velocity),
                                     "collective_rad": c.collective, "cyclic_cos_rad": c.cyclic_cos,
                                     "cyclic_sin_rad": c.cyclic_sin,
                                     "steps_per_revolution": self.options.steps_per_revolution},
                "report": self.report.to_dict(), **self.outputs.to_dict(),
                **({} if self.inflow is None else {"rotor_inflow_m_s": self.inflow.tolist()})}


# ----------------------------------------------------------------------------- one revolution
class Revolution:
    """One revolution of the integrator from ``(x0, xdot0)`` (azimuth 0):
    the states ``xs, xds`` (N+1, n) at every step; ``tangent`` applies the
    exact linearisation of the map (module docstring) after ``linearise``.
    ``ramp_from`` (3,): controls at the start, ramped linearly to the
    condition's over the revolution (a warm-up from a state of other
    controls: a step change would jolt a stiff pitch link).  ``inflow``
    (N, 1 or 3): the rotor inflow prescribed at the start of every step
    (``periodic_inflow``; the step's tangent then holds it too), after
    taking the blade's loads ``air_loads`` (N, 3) there (``blade_loads``,
    as the runtime's coupling does)."""

    def __init__(self, system: StructuralSystem, condition: FlightCondition, x0, xdot0, q_ref, loads,
                 options: PeriodicOptions, ramp_from=None, inflow=None) -> None:
        self.system, self.condition, self.options = system, condition, options
        self.q_ref = q_ref
        n, N = system.n, options.steps_per_revolution
        self.dt = condition.period / N
        self.xs = np.empty((N + 1, n))
        self.xds = np.empty((N + 1, n))
        self.xs[0], self.xds[0] = x0, xdot0
        first = condition if ramp_from is None else condition.with_controls(ramp_from)
        integ = Integrator(system, x0, xdot0, q_ref, first.inputs_at(0.0), loads, 0.0, options.time)
        self.inflow = None if inflow is None else np.asarray(inflow, dtype=float)
        self.air_loads = None if inflow is None else np.empty((N, 3))
        for k in range(N):
            if inflow is not None:
                self.air_loads[k] = blade_loads(system, integ.aero_state(), integ.azimuth)
                integ.prescribe_inflow(self.inflow[k])
            if ramp_from is None:
                integ.run(self.dt, 1)
            else:
                tau = (k + 1) / N
                integ.run(self.dt, 1, controls=(1 - tau) * np.asarray(ramp_from) + tau * condition.controls)
            if integ.recentrings:
                raise PeriodicError("a rotation left its chart during the revolution (more than "
                                    f"{options.time.recentre_angle:.3g} rad from it): the periodic solve needs "
                                    "the charts of the start to hold over a revolution")
            self.xs[k + 1], self.xds[k + 1] = integ.x, integ.xdot
        self.steps = N
        self._factors = None

    @property
    def end(self) -> tuple[np.ndarray, np.ndarray]:
        return self.xs[-1], self.xds[-1]

    def linearise(self) -> None:
        """Factor every step's Newton matrix ``a_f J + c K`` at its converged
        state and keep ``K`` (scaled, sparse)."""
        sys_, opt = self.system, self.options.time
        am, af, g = generalized_alpha(opt.rho_inf)
        dt = self.dt
        c = am / (g * dt)
        om = self.condition.rotor_speed
        factors, rates = [], []
        work = np.zeros(sys_.nnz)
        air = sys_.pack.aero.air if self.inflow is not None else None
        try:
            self._linearise_steps(sys_, am, af, g, dt, c, om, air, factors, rates, work)
        finally:
            if air is not None:             # (the system's own rows back for its other users)
                air[AIR_PRESCRIBED] = 0.0
        self._factors, self._rates = factors, rates
        self._coef = (af, c, am, g, dt, om)

    def _linearise_steps(self, sys_, am, af, g, dt, c, om, air, factors, rates, work) -> None:
        lu = None
        for k in range(self.steps):
            if air is not None:             # the step's Jacobian with the inflow held (``prescribe_inflow``)
                air[AIR_PRESCRIBED] = 1.0
                air[AIR_PRESCRIBED_INFLOW:AIR_PRESCRIBED_INFLOW + self.inflow.shape[1]] = self.inflow[k]
            x0, xd0, x1 = self.xs[k], self.xds[k], self.xs[k + 1]
            xa = x0 + af * (x1 - x0)
            xda = xd0 * (1.0 - am / g) + c * (x1 - x0)
            if lu is None:                     # (before the evaluation: it uses the system's Jacobian buffers)
                keep = sys_.jacobian_support()
            _, vx, vxd = sys_.residual(xa, xda, self.condition.inputs_at(k * dt * om + af * dt * om), self.q_ref,
                                       True, steady=False)
            if lu is None:
                lu = SparseLU.sparsest(sys_.csc(af * vx + c * vxd), first=sys_.momentum_pairs, keep=keep,
                                       last=sys_.last_pairs)
            b = np.empty(len(lu.b_from_a))
            coo_to_permuted(vx, vxd, af, c, sys_._coo_to_csc, sys_._entry_scale, lu.b_from_a, work, b)
            Lp, Li, Lx, Up, Ui, Ux, ud, pr, pc = lu.arrays
            Lx, Ux, ud = Lx.copy(), Ux.copy(), ud.copy()
            if not refactor(*lu.b_pattern, b, Lp, Li, Lx, Up, Ui, Ux, ud, lu.work, 1e-12):
                lu = SparseLU(sys_.csc(af * vx + c * vxd), keep=keep)        # fresh pivots from here on
                Lp, Li, Lx, Up, Ui, Ux, ud, pr, pc = lu.arrays
            factors.append((Lp, Li, Lx, Up, Ui, Ux, ud, pr, pc))
            K = sys_.csc(vxd).copy()           # (its index arrays are the system's: eliminate_zeros
            K.eliminate_zeros()                # works in place) a quarter of the pattern on the BO-105
            rates.append(K)

    def tangent(self, v: np.ndarray) -> np.ndarray:
        """``M v`` for ``v = (dx, dxdot / Omega)`` in scaled unknowns (2n,)."""
        if self._factors is None:
            self.linearise()
        af, c, am, g, dt, om = self._coef
        n = self.system.n
        dx = v[:n].copy()
        dxd = om * v[n:]
        if self.inflow is not None:         # (overwritten by the prescribed inflow before the first step)
            dx[self.system.inflow_cols[:self.inflow.shape[1]]] = 0.0
        y, z = np.empty(n), np.empty(n)
        for lu, K in zip(self._factors, self._rates):
            rhs = K @ ((c / af) * dx - (1.0 - am / g) * dxd)
            lu_solve(*lu, rhs, y, z)
            dx1 = y - ((1.0 - af) / af) * dx
            dxd = (dx1 - dx) / (g * dt) - ((1.0 - g) / g) * dxd
            dx = dx1
        return np.concatenate([dx, dxd / om])


# ----------------------------------------------------------------------------- Newton-GMRES
def floquet_multipliers(revolution: "Revolution", count: int) -> np.ndarray:
    """The ``count`` eigenvalues of largest modulus of the monodromy matrix
    (``Revolution.tangent``; implicitly restarted Arnoldi, ARPACK): the
    Floquet multipliers of the periodic state, largest modulus first.  A
    time run approaches the state by the largest modulus per revolution;
    above 1 the state is unstable."""
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

    m = 2 * revolution.system.n
    count = min(int(count), m - 2)
    op = LinearOperator((m, m), matvec=revolution.tangent, dtype=float)
    v0 = np.random.default_rng(7).normal(size=m)
    try:
        vals = eigs(op, k=count, which="LM", v0=v0, ncv=min(m, max(2 * count + 1, 20)), tol=1e-8,
                    return_eigenvectors=False)
    except ArpackNoConvergence as exc:        # (those that converged)
        vals = exc.eigenvalues
    return vals[np.argsort(-np.abs(vals))]


def _weights(system: StructuralSystem, condition: FlightCondition) -> np.ndarray:
    """Scale of ``z = (x, xdot)``: the unknowns' scales, the rates' times Omega."""
    s = system.col_scale
    return np.concatenate([s, s * condition.rotor_speed])


def solve_periodic(system: StructuralSystem, condition: FlightCondition, options: PeriodicOptions = PeriodicOptions(),
                   start: tuple | None = None, static_options: StaticOptions = StaticOptions(),
                   loads=None) -> PeriodicSolution:
    """The periodic state of ``system`` in ``condition`` (module docstring).

    start : a ``PeriodicSolution`` (a neighbouring periodic state: its
        controls are ramped to these over the first warm-up revolution) or
        ``(x0, xdot0, q_ref)`` to begin from; default the steady state at
        azimuth 0; either way ``options.warmup_revolutions`` revolutions are
        integrated before Newton starts
    loads : the point loads (default the system's, ``system.point_loads``)
    Raises ``PeriodicError`` (one line) if the start cannot be found or a
    revolution cannot be integrated; a solve that ends without meeting the
    tolerance returns with ``report.converged`` False.
    """
    t_start = time.perf_counter()
    if any(condition.controls) and not system.pitch_links:
        raise PeriodicError(f"pitch controls need a model with pitch_links; {system.name!r} has none")
    loads = list(system.point_loads if loads is None else loads)
    revs = 0
    ramp = None
    if start is None:
        system.set_point_loads(loads)
        steady = solve_static(system, condition.inputs_at(0.0), static_options)
        if not steady.report.converged:
            raise PeriodicError(f"no steady state at azimuth 0 to start from ({steady.report.reason}, scaled "
                                f"residual {steady.report.residual_norm:.3g})")
        x, xd, q_ref = steady.x, np.zeros(system.n), steady.q_ref
    elif isinstance(start, PeriodicSolution):
        x, xd, q_ref = start.x0, start.xdot0, start.q_ref
        if np.any(start.condition.controls != condition.controls):
            ramp = start.condition.controls
    else:
        x, xd, q_ref = (np.asarray(v, dtype=float) for v in start)
    q_ref = system.full_chart(q_ref).copy()
    w = _weights(system, condition)
    iteration = None
    if needs_rotor_inflow(system, condition.hub_velocity):        # (module periodic_inflow)
        try:
            iteration = InflowIteration(system, condition, options.steps_per_revolution, options.inflow_relaxation,
                                        getattr(start, "inflow", None), x[system.inflow_cols])
        except ValueError as exc:
            raise PeriodicError(f"periodic: {exc}") from None

    def revolution(xv, xdv, trial=False, ramp_from=None):
        nonlocal revs
        try:
            rev = Revolution(system, condition, xv, xdv, q_ref, loads, options, ramp_from,
                             None if iteration is None else iteration.history)
        except IntegrationError as exc:
            if trial:
                return None
            raise PeriodicError(f"a revolution could not be integrated: {exc}") from None
        revs += 1
        return rev

    def error(rev, z):
        r = np.concatenate(rev.end) / w - z
        return r, float(np.linalg.norm(r) / max(np.linalg.norm(z), 1e-300))

    for k in range(max(options.warmup_revolutions, 1 if ramp is not None else 0)):
        x, xd = revolution(x, xd, ramp_from=ramp if k == 0 else None).end
    rev = revolution(x, xd)
    z = np.concatenate([x, xd]) / w
    r, err = error(rev, z)
    report = PeriodicReport(False, 0, err, [err])
    linear = 0
    reason = "tolerance met"
    relaxations = 0
    while True:
        budget = report.iterations + options.max_iterations          # (each shooting's own)
        # under a new rotor inflow one Newton step at least: the state's error from an inflow change
        # below the tolerance would otherwise stay, and the next inflow be that inexact
        fresh = iteration is not None and iteration.iterations > 0 and err > 1e-3 * options.tolerance
        while err > options.tolerance or fresh:
            fresh = False
            if report.iterations >= budget:
                reason = f"{options.max_iterations} Newton iterations without meeting the tolerance" + (
                    " under the last inflow history" if iteration is not None and iteration.iterations else "")
                break
            delta, k = gmres(lambda v: v - rev.tangent(v), r, options.krylov_tolerance, options.max_krylov)
            linear += k
            report.krylov_iterations.append(k)
            report.iterations += 1
            for _ in range(4):              # halve a step that does not reduce the error (a far start)
                z_new = z + delta
                rev_new = revolution(*np.split(z_new * w, 2), trial=True)
                err_new = math.inf
                if rev_new is not None:             # (a step the integrator cannot take is halved too)
                    r_new, err_new = error(rev_new, z_new)
                if err_new < err:
                    break
                delta = 0.5 * delta
            if err_new < err:
                z, rev, r, err = z_new, rev_new, r_new, err_new
            elif err <= options.tolerance:      # (a step under a new inflow at the floor: periodic enough)
                break
            elif relaxations < options.relaxations:
                # outside Newton's reach: let the time run itself approach the periodic state (a stable
                # one attracts it), then try again
                relaxations += 1
                for _ in range(options.relaxation_revolutions):
                    z = np.concatenate(rev.end) / w
                    rev = revolution(*np.split(z * w, 2))
                r, err = error(rev, z)
            else:
                reason = (f"the Newton step did not reduce the periodicity error ({err:.2e}), also after "
                          f"{options.relaxations} relaxations by time integration: the integrator's tolerance "
                          "(its floor), or a periodic state the time run does not approach (unstable)")
                break
            report.history.append(err)
        if iteration is None or err > options.tolerance:
            break
        # the rotor inflow of this periodic state; shoot again under it until it no longer changes
        try:
            change = iteration.update(rev.air_loads)
        except (RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise PeriodicError(f"rotor inflow: {exc}") from None
        if not np.isfinite(iteration.history).all():
            raise PeriodicError(f"rotor inflow: not finite after {iteration.iterations} updates")
        if change <= options.inflow_tolerance:
            break
        if iteration.stopped:
            reason = iteration.stopped
            break
        if iteration.iterations >= options.max_inflow_iterations:
            reason = (f"{iteration.iterations} rotor inflow iterations without meeting the inflow tolerance "
                      f"(change {iteration.change:.1e})")
            break
        rev = revolution(*np.split(z * w, 2))
        r, err = error(rev, z)
        report.history.append(err)
    report.periodicity_error = err
    report.converged = err <= options.tolerance and (iteration is None or iteration.change <= options.inflow_tolerance)
    if iteration is not None:
        report.inflow_iterations, report.inflow_change = iteration.iterations, iteration.change
    if options.floquet:
        report.floquet_multipliers = floquet_multipliers(rev, options.floquet)
        linear += 3 * options.floquet
    report.revolutions, report.linear_revolutions = revs, linear
    report.reason = reason
    blades = options.blades or (int(system.aerodynamics.blades) if system.has_aerodynamics else 1)
    harmonics = options.harmonics if options.harmonics is not None else max(4, 2 * blades)
    outputs = revolution_outputs(system, condition, rev.xs, rev.xds, q_ref, harmonics, blades)
    report.wall_time = time.perf_counter() - t_start
    x0, xd0 = np.split(z * w, 2)
    return PeriodicSolution(system, condition, x0, xd0, q_ref, outputs, report, options, rev.inflow)
