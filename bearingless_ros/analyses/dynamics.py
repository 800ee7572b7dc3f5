"""Time integration of the full multibody system: generalized-alpha, first order.

The residual ``R(xdot, x, t) = 0`` of ``StructuralSystem`` is first order in
time; its rates appear linearly.  It is integrated with the generalized-alpha
method for first-order systems (Jansen, Whiting & Hulbert 2000; formulation
note, "Analyses / Time domain")::

    x_{n+1}        = x_n + dt xdot_n + gamma dt (xdot_{n+1} - xdot_n)
    xdot_{n+am}    = xdot_n + a_m (xdot_{n+1} - xdot_n)
    x_{n+af}       = x_n + a_f (x_{n+1} - x_n)
    R(xdot_{n+am}, x_{n+af}, t_{n+af}) = 0

    a_m = (3 - rho_inf) / (2 (1 + rho_inf)),  a_f = 1 / (1 + rho_inf),
    gamma = 1/2 + a_m - a_f

Second order for any ``rho_inf`` in [0, 1]; ``rho_inf`` is the spectral radius
at infinite frequency: 1 keeps everything (implicit midpoint rule, energy
conserving for linear systems), smaller values damp the spurious
high-frequency content of the algebraic variables (forces, moments,
multipliers).  The Newton matrix is ``a_f J_x + a_m / (gamma dt) J_xdot`` from
the same exact Jacobians as every other analysis.

``Integrator`` is a steppable object (``step(dt, ...)``), as a ROS timer
needs; ``simulate`` is a thin loop over it.  A step whose Newton iteration
fails is retried as two half steps (recursively); if it still fails an
``IntegrationError`` says when and why and the integrator keeps its last
good state.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..mechanics.beam import PointLoad
from ..mechanics.system import Inputs, StructuralSystem
from numba import njit

from ..mechanics import assembly as asm
from .newton import FactorCache
from .sparse_lu import SparseLU, lu_solve
from .static import StaticOptions, solve_static

__all__ = ["TimeOptions", "StepReport", "IntegrationError", "Integrator", "generalized_alpha"]


def generalized_alpha(rho_inf: float) -> tuple[float, float, float]:
    """(a_m, a_f, gamma) of the first-order generalized-alpha method."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf}")
    am = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf)
    af = 1.0 / (1.0 + rho_inf)
    return am, af, 0.5 + am - af


@dataclass(frozen=True)
class TimeOptions:
    """Time integration settings.

    rho_inf : spectral radius at infinity, 0..1 (1 = no numerical dissipation)
    tolerance : scaled residual at which a step's Newton iteration stops
    max_iterations : Newton iterations per (sub)step
    max_cutbacks : how many times a failing step is halved
    modified_newton : reuse the Newton matrix factorisation across
        iterations and steps while it contracts well
    convergence : ``checked`` - a step ends when the evaluated scaled
        residual is below ``tolerance``; ``predicted`` - a Newton correction
        is also accepted when the residual it leaves, predicted from the
        measured contraction rate of the reused matrix, is below
        ``tolerance`` (simplified Newton with rate-based stopping, Hairer &
        Wanner, Solving ODEs II, IV.8); the prediction is checked against an
        evaluated residual every ``verify_every`` steps and whenever the
        matrix is refreshed.  ``predicted`` saves one residual evaluation
        per step (real-time runs); ``checked`` is the default.
    verify_every : steps between verifications in ``predicted`` mode
    """

    rho_inf: float = 0.8
    tolerance: float = 1e-9
    max_iterations: int = 12
    max_cutbacks: int = 5
    modified_newton: bool = True
    convergence: str = "checked"
    verify_every: int = 8

    def __post_init__(self) -> None:
        if self.convergence not in ("checked", "predicted"):
            raise ValueError(f"convergence must be 'checked' or 'predicted', not {self.convergence!r}")


@dataclass
class StepReport:
    """Outcome of one ``Integrator.step``."""

    time: float
    iterations: int
    residual_norm: float
    substeps: int
    factorizations: int


class IntegrationError(RuntimeError):
    """A time step failed even after cut-backs; the integrator kept its state."""

    def __init__(self, time: float, residual: float, reason: str) -> None:
        self.time, self.residual, self.reason = time, residual, reason
        super().__init__(f"time step from t = {time:.6g} s failed after cut-backs: {reason} "
                         f"(scaled residual {residual:.3e}); the last good state is kept")


def _load_list(loads) -> list[PointLoad]:
    return list(loads) if loads is not None else []


def _scaled(loads: list[PointLoad], w: float) -> list[PointLoad]:
    return [PointLoad(ld.beam, ld.point, w * np.asarray(ld.force, float), w * np.asarray(ld.moment, float),
                      ld.follower) for ld in loads]


class Integrator:
    """Generalized-alpha integrator of a ``StructuralSystem``.

    Parameters
    ----------
    system : the model (its point loads are managed by the integrator)
    x0, xdot0 : initial state and rates, shape (n,)
    q_ref : rotation chart of the state (kept fixed during the run)
    inputs : operating inputs at ``t0`` (rotor speed, rad/s)
    loads : point loads acting at ``t0``
    """

    def __init__(self, system: StructuralSystem, x0: np.ndarray, xdot0: np.ndarray, q_ref: np.ndarray,
                 inputs: Inputs = Inputs(), loads=None, t0: float = 0.0,
                 options: TimeOptions = TimeOptions()) -> None:
        self.system = system
        self.options = options
        self.am, self.af, self.gamma = generalized_alpha(options.rho_inf)
        self.t = float(t0)
        self.x = np.array(x0, dtype=float)
        self.xdot = np.array(xdot0, dtype=float)
        self.q_ref = np.array(q_ref, dtype=float)
        self.inputs = Inputs(rotor_speed=inputs.rotor_speed, load_factor=1.0)
        self.loads = _load_list(loads)
        self._cache = FactorCache()
        self._load_key = None
        self._rate = None            # measured residual contraction of the reused matrix
        self._since_verify = 0
        self._iters_avg = 0.0        # running mean of Newton corrections per step
        self._since_refresh = 0
        self.steps = 0
        self.last_report: StepReport | None = None

    @classmethod
    def from_steady(cls, system: StructuralSystem, inputs: Inputs = Inputs(), loads=None,
                    options: TimeOptions = TimeOptions(),
                    static_options: StaticOptions = StaticOptions()) -> "Integrator":
        """Start from the steady state at ``inputs`` (speed stepping from rest)."""
        system.set_point_loads(_load_list(loads))
        sol = solve_static(system, Inputs(rotor_speed=inputs.rotor_speed, load_factor=1.0), static_options)
        if not sol.report.converged:
            raise IntegrationError(0.0, sol.report.residual_norm,
                                   f"initial steady state did not converge ({sol.report.reason})")
        return cls(system, sol.x, np.zeros(system.n), sol.q_ref, sol.inputs, loads, 0.0, options)

    def warm_up(self, dt: float) -> None:
        """Take one step of ``dt`` and undo it: compiles the stepping kernels
        and factors the Newton matrix before a (real-time) run starts, so the
        first real step is not slow.  The state is left exactly as it was."""
        saved = (self.t, self.x.copy(), self.xdot.copy(), self.inputs, self.loads, self.steps,
                 self.last_report, self._rate, self._since_verify)
        try:
            self.step(dt)
        except IntegrationError:
            self._cache.clear()
        (self.t, self.x, self.xdot, self.inputs, self.loads, self.steps,
         self.last_report, self._rate, self._since_verify) = saved

    # ------------------------------------------------------------------ stepping
    def step(self, dt: float, inputs: Inputs | None = None, loads=None) -> StepReport:
        """Advance by ``dt`` (s) to the inputs/loads given for the end of the
        step (default: unchanged); both vary linearly over the step."""
        if not (dt > 0.0 and np.isfinite(dt)):
            raise ValueError(f"time step must be positive and finite, got {dt}")
        target_in = self.inputs if inputs is None else Inputs(rotor_speed=inputs.rotor_speed, load_factor=1.0)
        target_loads = self.loads if loads is None else _load_list(loads)
        rep = self._advance(dt, target_in, target_loads, depth=0)
        self.steps += 1
        self.last_report = rep
        return rep

    def _advance(self, dt, target_in, target_loads, depth) -> StepReport:
        ok, x1, xd1, iters, res, nfact, why = self._try(dt, target_in, target_loads)
        if ok:
            self.t += dt
            self.x, self.xdot = x1, xd1
            self.inputs, self.loads = target_in, target_loads
            return StepReport(self.t, iters, res, 1, nfact)
        if depth >= self.options.max_cutbacks:
            raise IntegrationError(self.t, res, why)
        self._cache.clear()
        mid_in = Inputs(rotor_speed=0.5 * (self.inputs.rotor_speed + target_in.rotor_speed), load_factor=1.0)
        mid_loads = _scaled(self.loads, 0.5) + _scaled(target_loads, 0.5)
        t_start, x_save, xd_save, in_save, ld_save = self.t, self.x, self.xdot, self.inputs, self.loads
        try:
            r1 = self._advance(0.5 * dt, mid_in, mid_loads, depth + 1)
            r2 = self._advance(0.5 * dt, target_in, target_loads, depth + 1)
        except IntegrationError:
            self.t, self.x, self.xdot, self.inputs, self.loads = t_start, x_save, xd_save, in_save, ld_save
            raise
        self.loads = target_loads
        return StepReport(self.t, r1.iterations + r2.iterations, r2.residual_norm,
                          r1.substeps + r2.substeps, r1.factorizations + r2.factorizations)

    def _set_alpha_loads(self, target_loads) -> None:
        """Loads at t_{n+af}: (1 - af) L_n + af L_{n+1}, rebuilt only when
        either list changed (loads hold until replaced)."""
        key = (id(self.loads), id(target_loads), self.system.loads_version)
        if key == self._load_key:
            return
        self.system.set_point_loads(_scaled(self.loads, 1.0 - self.af) + _scaled(target_loads, self.af))
        self._load_key = (id(self.loads), id(target_loads), self.system.loads_version)

    def _try(self, dt, target_in, target_loads):
        """One generalized-alpha step by (simplified) Newton on x_{n+1}.

        The iteration runs in compiled code (``_ga_newton``) with the factors
        of the last Newton matrix; it returns to Python only to refresh that
        matrix (no factors yet, slow contraction, or full Newton)."""
        sys_, am, af, g, opt = self.system, self.am, self.af, self.gamma, self.options
        xn, xdn = self.x, self.xdot
        omega_a = self.inputs.rotor_speed + af * (target_in.rotor_speed - self.inputs.rotor_speed)
        self._set_alpha_loads(target_loads)
        # xdot_{n+1} = (x - x_n) / (g dt) - (1 - g) / g xdot_n, hence
        # xdot_{n+am} = xdot_n (1 - am / g) - c x_n + c x with c = am / (g dt)
        c_rate = am / (g * dt)
        base_rate = xdn * (1.0 - am / g) - c_rate * xn
        key = (dt, sys_.pattern_version, opt.rho_inf)
        cache = self._cache
        if cache.key != key:
            cache.clear()
        # A refresh costs about as much as 25 corrections (docs/performance.md):
        # refresh when the reused matrix has needed > 3 corrections per step on
        # average, and not more often than every 10 steps.
        if cache.lu is not None and self._iters_avg > 3.0 and self._since_refresh >= 10:
            cache.clear()
        R0 = sys_.chart_matrix(self.q_ref)
        P = sys_.packed
        work = sys_.work_arrays()
        n = sys_.n
        buf = self._buffers(n)
        x = xn + dt * xdn                      # predictor: constant rates
        verify = (opt.convergence == "checked" or self._rate is None
                  or self._since_verify >= opt.verify_every)
        iters = nfact = 0
        norm = np.inf
        while True:
            if cache.lu is None:
                if nfact >= 3:
                    return False, x, None, iters, norm, nfact, "Newton matrix refreshed 3 times without convergence"
                xa = xn + af * (x - xn)
                _, vx, vxd = sys_.residual(xa, base_rate + c_rate * x, Inputs(omega_a, 1.0), self.q_ref, True)
                try:
                    cache.lu = SparseLU(sys_.csc(af * vx + c_rate * vxd))
                except RuntimeError as exc:
                    cache.clear()
                    return False, x, None, iters, norm, nfact, f"singular Newton matrix ({exc})"
                cache.key = key
                nfact += 1
                verify = True
                self._since_refresh = 0
                self._iters_avg = 0.0
            status, its, norm, rate = _ga_newton(
                x, xn, base_rate, af, c_rate, omega_a, R0, self.q_ref, P, *work, *buf, sys_.row_scale,
                sys_.col_scale, opt.tolerance, opt.max_iterations - iters, *cache.lu.arrays,
                opt.convergence == "predicted" and not verify, -1.0 if self._rate is None else self._rate,
                not opt.modified_newton)
            iters += its
            if rate > 0:
                self._rate, self._since_verify = rate, 0
            elif its:
                self._since_verify += 1
            if status == 0:
                break
            if status == 1:                    # refresh the Newton matrix and go on
                cache.clear()
                continue
            cache.clear()
            why = "non-finite residual" if not np.isfinite(norm) else "maximum iterations reached"
            return False, x, None, iters, norm, nfact, why
        self._since_refresh += 1
        self._iters_avg += 0.2 * (iters - self._iters_avg)
        xd1 = (x - xn) / (g * dt) - ((1.0 - g) / g) * xdn
        return True, x, xd1, iters, norm, nfact, "converged"

    def _buffers(self, n: int) -> tuple:
        if getattr(self, "_buf", None) is None or self._buf[0].shape[0] != n:
            self._buf = tuple(np.empty(n) for _ in range(6))
        return self._buf


@njit(cache=True)
def _ga_newton(x, xn, base_rate, af, c_rate, rotor_speed, R0, q_ref, P, res, jx, jxd, xe, xde,
               xa, xda, r, dx, z, rs_buf, row_scale, col_scale, tol, max_iterations,
               Lp, Li, Lx, Up, Ui, Ux, Udiag, perm_r, perm_c, accept_predicted, rate_prev, one_iteration):
    """Simplified-Newton iteration of one generalized-alpha step, in place on ``x``.

    Returns ``(status, iterations, scaled residual, measured contraction)``:
    status 0 converged, 1 the Newton matrix should be refreshed (slow
    contraction, or ``one_iteration`` for full Newton), 2 failed.  The
    contraction (residual ratio of the first correction) is > 0 only when it
    was measured.  With ``accept_predicted`` a correction is accepted when
    ``rate_prev`` times the current residual is below half the tolerance.
    """
    n = x.shape[0]
    empty = np.zeros(0)
    # False, but typed as a plain bool: a literal False would compile a second
    # variant of assemble and of every kernel under it (~1/2 of a cold compile)
    want = empty.size > 0

    def resid():
        for i in range(n):
            xa[i] = xn[i] + af * (x[i] - xn[i])
            xda[i] = base_rate[i] + c_rate * x[i]
        asm.assemble(xa, xda, rotor_speed, 1.0, R0, q_ref, want, P, res, jx, jxd, xe, xde, r, empty, empty)
        m = 0.0
        for i in range(n):
            r[i] /= row_scale[i]
            v = abs(r[i])
            if not v <= m:          # catches NaN too
                m = v
        return m

    norm = resid()
    rate = -1.0
    if norm <= tol:
        return 0, 0, norm, rate
    its = 0
    while True:
        if its >= max_iterations or not np.isfinite(norm):
            return 2, its, norm, rate
        lu_solve(Lp, Li, Lx, Up, Ui, Ux, Udiag, perm_r, perm_c, r, dx, z)
        for i in range(n):
            x[i] -= dx[i] * col_scale[i]
        its += 1
        if accept_predicted and rate_prev > 0 and rate_prev * norm <= 0.5 * tol:
            return 0, its, rate_prev * norm, rate
        new = resid()
        if its == 1 and norm > 0:
            rate = max(new / norm, 1e-12)
        if new <= tol:
            return 0, its, new, rate
        if not np.isfinite(new):
            return 2, its, new, rate
        if new > 0.25 * norm or one_iteration:
            return 1, its, new, rate
        norm = new
