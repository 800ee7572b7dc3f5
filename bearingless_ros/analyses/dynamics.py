"""Time integration of the full multibody system: generalized-alpha, first order.

The residual ``R(xdot, x, t) = 0`` of ``StructuralSystem`` is first order in
time; its rates appear linearly.  It is integrated with the generalized-alpha
method for first-order systems (Jansen, Whiting & Hulbert 2000; docs/theory.md
(T51), (T52))::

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

``Integrator`` is a steppable object (``step(dt, ...)``, ``run(dt, n, ...)``
for many steps in one compiled loop), as a ROS timer needs; ``simulate`` is a
thin loop over it.  A step whose Newton iteration
fails is retried as two half steps (recursively); if it still fails an
``IntegrationError`` says when and why and the integrator keeps its last
good state.

The parts: ``alpha`` (the coefficients, a step's inputs at its alpha
point), ``alpha_kernel`` (the compiled stepping loop: predictor, simplified
Newton, convergence policy), ``newton_matrix`` (factoring the Newton matrix,
driving the compiled loop), ``integrator_loads`` (point-load bookkeeping),
``integrator_state`` (save, restore, re-charting), ``time_options``
(settings, reports, the error); ``Integrator`` puts them together.
"""
from __future__ import annotations

import math

from dataclasses import replace

import numpy as np

from ..mechanics.beam import PointLoad
from ..mechanics.system import Inputs, StructuralSystem

from .alpha import (BOUNDARY_ACCELERATION, BOUNDARY_BODY_RATE, BOUNDARY_HUB, BOUNDARY_PITCH,  # noqa: F401
                    BOUNDARY_SPEED, N_BOUNDARY, _set_alpha_boundary, _set_alpha_loads, generalized_alpha)
from .alpha_kernel import _ADVISE, _DONE, _FAILED, _REFRESH, _ga_run  # noqa: F401
from .integrator_loads import PointLoadBook, _load_list, _target, _values_of  # noqa: F401
from .integrator_state import StateKeeping
from .newton import FactorCache
from .newton_matrix import _ORDERINGS, NewtonMatrix  # noqa: F401
from .static import StaticOptions, solve_static
from .time_options import IntegrationError, StepReport, TimeOptions

__all__ = ["TimeOptions", "StepReport", "IntegrationError", "Integrator", "generalized_alpha"]


class Integrator(PointLoadBook, StateKeeping, NewtonMatrix):
    """Generalized-alpha integrator of a ``StructuralSystem``.

    Parameters
    ----------
    system : the model (its point loads are managed by the integrator)
    x0, xdot0 : initial state and rates, shape (n,)
    q_ref : rotation charts of the state (one quaternion (4,), or one per
        element and point, ``system.n_charts`` x 4); ``self.q_ref`` is always
        the per-chart array
    inputs : operating inputs at ``t0`` (rotor speed, rad/s; hub motion:
        body rate and origin acceleration, frame-a components)
    loads : point loads acting at ``t0``

    Hub motion (docs/theory.md (T34) - (T36), ``mechanics/element.py``): the body
    rate and the origin's acceleration are boundary values of each step like
    the rotor speed (linear within a step).  The frame's angular
    acceleration is *not* an input here: the momenta carry ``omega(t)``
    through the centre equations and the integrator differentiates them, so
    ``Inputs.body_acceleration`` is ignored (it is the rate of the body-rate
    history the caller gives).  ``azimuth`` (rad) is the azimuth of frame a
    from the non-rotating shaft frame: ``inputs.azimuth`` at ``t0`` plus
    ``int Omega dt`` (trapezoidal per step: exact for the linear speed within
    a step); it drives the cyclic pitch of the pitch links and a caller needs
    it to turn shaft-frame hub motion into frame a.

    Per-step inputs: the boundary values of every step are one array
    ``(m+1, N_BOUNDARY)`` (``BOUNDARY_*`` columns: rotor speed, pitch
    controls, body rate, origin acceleration), built by ``run`` from its
    arguments, halved with a failing step as one and read by the compiled
    loop (``_ga_run``), all linear within a step.

    Stepping runs in one compiled loop (``_ga_run``) over as many steps as
    the caller gives (``run``); ``step`` is one of them.  Each step starts
    from an extrapolating predictor: the constant-rate guess
    ``x_n + dt xdot_n`` plus the extrapolated Newton corrections of the two
    previous steps (``2 d_n - d_{n-1}``, ``d_n = x_n - (x_{n-1} + dt
    xdot_{n-1})``), which leaves a scaled residual about 100 times smaller
    than the constant-rate guess on the BO-105 (docs/performance.md), so that
    one simplified-Newton correction on the reused matrix usually meets the
    tolerance.  The predictor changes the starting point of the iteration
    only, never the equations it solves.

    Rotations of any size: the charts are constant within a compiled run.
    At the start of every ``run``/``step``, and before a failing step is
    halved, the integrator checks how far the rotation unknowns are from
    their charts; past ``options.recentre_angle`` every element and point
    gets a chart centred on its current rotation
    (``StructuralSystem.local_chart``) and the state is carried over
    exactly: the parameters by ``rechart`` (the same rotations), their rates
    by ``dp' = Q^{-1}(p') Q(p) dp`` (the same angular velocities), all other
    unknowns and rates unchanged.  The generalized-alpha step then continues
    from that state in the new charts; the predictor history, which is in the
    old charts, is dropped (it only sets the starting point of the next
    step's iteration) and the Newton matrix is refactored.  ``recentrings``
    counts them.
    """

    def __init__(self, system: StructuralSystem, x0: np.ndarray, xdot0: np.ndarray, q_ref: np.ndarray,
                 inputs: Inputs = Inputs(), loads=None, t0: float = 0.0,
                 options: TimeOptions = TimeOptions()) -> None:
        self.system = system
        self.options = options
        # called (no arguments) right before each compiled stepping call, which releases the GIL
        self.entering_kernel = None
        self.am, self.af, self.gamma = generalized_alpha(options.rho_inf)
        self.t = float(t0)
        self.x = np.array(x0, dtype=float)
        self.xdot = np.array(xdot0, dtype=float)
        self.q_ref = system.full_chart(q_ref).copy()
        self.recentrings = 0
        self.inputs = replace(inputs, load_factor=1.0)     # (``inputs`` property)
        self._freestream = self.inputs     # its hub velocity is the air's freestream (built-in aerodynamics)
        self._azimuth = np.array([float(inputs.azimuth)])    # azimuth (rad), integrated from the speed
        self._hub_support = False          # Jacobian support for hub body rates (sticky once used)
        self._cache = FactorCache()
        self._targets: tuple = ()
        self.loads = _load_list(loads)
        n = system.n
        self._d1 = np.zeros(n)          # Newton correction of the last step (predictor history)
        self._d2 = np.zeros(n)          # ... and of the one before
        self._hist = 0                  # valid history entries (0..2), for steps of ``_hist_dt``
        self._hist_dt = 0.0
        self._xp = np.zeros(n)          # the iterate of the step in progress
        self._buf = tuple(np.empty(n) for _ in range(7))
        # rate, steps since verification, excess corrections, steps since refresh, refreshes,
        # residual evaluations, triangular solves (``alpha_kernel._ga_run``)
        self._state = np.array([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        self._P = None
        self._P_key = None
        self._index, self._index_key = {}, None
        # (load targets of a run, their rows, all targets, unique, whether the rows are all the targets in order)
        self._rows_cache = (None, None, None, True, False)
        self._known_new = self._known_now = None
        self._R0_known = (None, None, None)     # (q_ref, charts object, R0), ``_chart_rotations``
        self._kernel_known = None               # (what they depend on, the arguments), ``_kernel_arguments``
        self.steps = 0
        self.last_report: StepReport | None = None

    @classmethod
    def from_steady(cls, system: StructuralSystem, inputs: Inputs = Inputs(), loads=None,
                    options: TimeOptions = TimeOptions(),
                    static_options: StaticOptions = StaticOptions()) -> "Integrator":
        """Start from the steady state at ``inputs`` (speed stepping from rest)."""
        system.set_point_loads(_load_list(loads))
        sol = solve_static(system, replace(inputs, load_factor=1.0), static_options)
        if not sol.report.converged:
            raise IntegrationError(0.0, sol.report.residual_norm,
                                   f"initial steady state did not converge ({sol.report.reason})")
        return cls(system, sol.x, np.zeros(system.n), sol.q_ref, sol.inputs, loads, 0.0, options)


    @property
    def azimuth(self) -> float:
        """Azimuth of frame a (rad) now: the start's plus the integral of the
        rotor speed (linear within a step); drives the cyclic pitch and turns
        shaft-frame hub motion into frame a (class docstring)."""
        return float(self._azimuth[0])

    def step(self, dt: float, inputs: Inputs | None = None, loads=None) -> StepReport:
        """Advance by ``dt`` (s) to the inputs/loads given for the end of the
        step (default: unchanged); both vary linearly over the step (the
        rotor speed, pitch controls, body rate and origin acceleration of
        ``inputs``; its azimuth is not used: the integrator integrates its
        own, and its body acceleration neither: class docstring)."""
        if inputs is None:
            return self.run(dt, 1, None, loads)
        if self.system.has_aerodynamics:
            self.set_freestream(inputs)
        hub = None
        if inputs.has_hub_motion or self.inputs.has_hub_motion:
            hub = np.array([[inputs.body_rate, inputs.hub_acceleration]], dtype=float)
        return self.run(dt, 1, np.array([float(inputs.rotor_speed)]), loads,
                        controls=inputs.pitch_controls.reshape(1, 3), hub_motion=hub)

    def set_freestream(self, inputs: Inputs) -> None:
        """The air's freestream for the next steps: minus the hub velocity of
        ``inputs`` (frame a at ``inputs.azimuth``, held in the shaft frame
        and turned with the integrated azimuth; built-in aerodynamics only,
        mechanics/inflow.py).  It is held, not ramped, over a step."""
        self._freestream = replace(inputs, load_factor=1.0)
        if getattr(self, "_air", None) is not None:
            self.system.set_air(self._freestream, self._air)

    def prescribe_inflow(self, values) -> None:
        """Hold the inflow unknowns at ``values`` (m/s: the momentum v_i, or
        Pitt-Peters ``(v_0, v_s, v_c)``) from the next step on, instead of
        the blade's own inflow rows: a rotor-level inflow handed to the
        blade (``rotor.inflow.RotorInflow``, ``inflow.prescribed_inflow``);
        ``None`` gives the blade its own rows back.  Held, not ramped, over
        a step, like the freestream.  The inflow unknowns of the current
        state are set to ``values`` too: the scheme evaluates the rows at
        x_a = x_n + a_f (x_{n+1} - x_n), so a held value is met at the end
        of every step only from a start that has it (else the end value
        would overshoot by (1 - a_f)/a_f; the rows pinned carry no rates).
        Pinning or releasing the rows drops the Newton matrix: a factor of
        the other rows would not converge the step (it is cut back)."""
        was = getattr(self, "_prescribed", None)
        self._prescribed = None if values is None else np.array(values, dtype=float).ravel()
        if (was is None) != (self._prescribed is None):
            self._cache.clear()
        if self._prescribed is not None:
            self.x[self.system.inflow_cols[:self._prescribed.size]] = self._prescribed
        if getattr(self, "_air", None) is not None:
            self._write_prescribed(self._air)

    def _write_prescribed(self, air: np.ndarray) -> None:
        from ..mechanics.inflow import AIR_PRESCRIBED, AIR_PRESCRIBED_INFLOW
        p = getattr(self, "_prescribed", None)
        air[AIR_PRESCRIBED] = 0.0 if p is None else 1.0
        if p is not None:
            air[AIR_PRESCRIBED_INFLOW:AIR_PRESCRIBED_INFLOW + p.size] = p

    @property
    def air_inputs(self) -> Inputs:
        """``inputs`` with the air's freestream (``set_freestream``) as the hub
        velocity, in frame a at the current azimuth."""
        fs = self._freestream
        if not any(fs.hub_velocity):
            return self.inputs
        c, s = math.cos(fs.azimuth), math.sin(fs.azimuth)
        vx, vy, vz = fs.hub_velocity
        shaft = (c * vx - s * vy, s * vx + c * vy)          # frame a at the freestream's azimuth -> shaft
        c, s = math.cos(self.inputs.azimuth), math.sin(self.inputs.azimuth)
        return replace(self.inputs, hub_velocity=(c * shaft[0] + s * shaft[1], c * shaft[1] - s * shaft[0], vz))

    def aero_state(self, evaluate: bool = True):
        """The built-in aerodynamics at the current state and rates
        (``StructuralSystem.aero_state``: thrust, torque, power, inflow) with
        the freestream of ``set_freestream``; None without aerodynamics.
        ``evaluate`` False: the system's last residual evaluation was made at
        this state, rates and ``air_inputs`` (the runtime's snapshot)."""
        if not self.system.has_aerodynamics:
            return None
        return self.system.aero_state(self.x, self.xdot, self.air_inputs, self.q_ref, evaluate)

    def run(self, dt: float, n_steps: int, rotor_speeds=None, loads=None, load_values=None,
            controls=None, hub_motion=None) -> StepReport:
        """Take ``n_steps`` steps of ``dt`` (s) in one compiled loop.

        rotor_speeds : (n_steps,) rotor speed (rad/s) at the end of each step;
            default: the current speed, held
        loads : point loads reached at the end of the first step and held
            (default: the current loads); within a step they vary linearly.
            Either ``PointLoad``s or the pair ``(targets, values)``: a tuple
            of ``(beam, point, follower)`` and their (len(targets), 6) force
            and moment (the form for callers that set many loads per batch:
            pass the same targets tuple again and nothing is rebuilt)
        load_values : (n_steps, len(loads), 6) force (N) and moment (N m) of
            each load of ``loads`` (or of the current loads) at the end of
            each step, for loads that change every step
        controls : (n_steps, 3) pitch controls (collective, cyclic_cos,
            cyclic_sin; rad) at the end of each step, linear within a step
            (``Inputs``, ``pitch_links.PitchLink``); default: held
        hub_motion : (n_steps, 2, 3) hub body rate (rad/s) and origin
            acceleration (m/s^2), frame-a components, at the end of each
            step; default: the current ones, held (class docstring)
        Returns the report of the whole run (iterations and substeps summed,
        the last residual).  A step that fails is halved and retried (up to
        ``max_cutbacks`` times); if it still fails ``IntegrationError`` is
        raised and the integrator keeps the state of the last good step.
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"time step must be positive and finite, got {dt}")
        n_steps = int(n_steps)
        if n_steps < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        self._recentre()
        bv = np.empty((n_steps + 1, N_BOUNDARY))       # boundary values of the steps (class docstring)
        bv[0] = self._boundary_now()
        bv[1:] = bv[0]
        if rotor_speeds is not None:
            bv[1:, BOUNDARY_SPEED] = np.asarray(rotor_speeds, dtype=float).reshape(n_steps)
        if controls is not None:
            bv[1:, BOUNDARY_PITCH] = np.asarray(controls, dtype=float).reshape(n_steps, 3)
        if hub_motion is not None:
            bv[1:, BOUNDARY_HUB] = np.asarray(hub_motion, dtype=float).reshape(n_steps, 6)
        # without new hub motion every row is the start's: look at that one only
        if not self._hub_support and (bv[:, BOUNDARY_HUB] if hub_motion is not None else bv[0, BOUNDARY_HUB]).any():
            self._hub_support = True       # the Newton matrix needs the entries body rates fill
            self._cache.clear()
        if loads is None:
            new_targets, vals = self._loads_now
        elif isinstance(loads, tuple) and len(loads) == 2 and isinstance(loads[0], tuple):
            new_targets, vals = loads                  # the fast form: (targets, values (n, 6))
            vals = np.asarray(vals, dtype=float).reshape(len(new_targets), 6)
        else:
            lst = _load_list(loads)
            new_targets, vals = tuple([_target(ld) for ld in lst]), _values_of(lst)
        targets = self._merged_targets(new_targets)
        known = self._rows_cache
        if known[2] is targets and (known[0] is new_targets or known[0] == new_targets):
            rows, unique, whole = known[1], known[3], known[4]
        else:
            index = self._index if self._index_key is targets else self._make_index(targets)
            rows = np.array([index[t] for t in new_targets], dtype=np.int64)
            unique = len(set(new_targets)) == len(new_targets)
            whole = bool(np.array_equal(rows, np.arange(len(targets))))     # the new loads are all the targets
            self._rows_cache = (new_targets, rows, targets, unique, whole)
        fm = np.zeros((n_steps + 1, len(targets), 6))
        if self._fm_end is not None and self._fm_end[0] is targets:
            fm[0] = self._fm_end[1]            # the end values of the last run: no rebuild
        else:
            index = self._index if self._index_key is targets else self._make_index(targets)
            tg_now, v_now = self._loads_now
            for i, t in enumerate(tg_now):
                fm[0, index[t]] += v_now[i]
        if load_values is not None:
            vals = np.asarray(load_values, dtype=float).reshape(n_steps, len(new_targets), 6)
        if len(new_targets):
            if whole:
                fm[1:] = vals                   # every target, in order: no fancy indexing
            elif unique:
                fm[1:, rows] = vals             # one load per target (the usual case): no ufunc.at
            else:
                np.add.at(fm, (slice(1, None), rows), np.broadcast_to(vals, (n_steps, len(rows), 6)))
        t0 = self.t
        try:
            rep = self._segment(dt, bv, fm, 0)
        finally:                               # also after a failure: the steps taken stand
            done = int(round((self.t - t0) / dt))
            if done:
                last = fm[done]                # (this run's array: nothing writes into it any more)
                self._loads_now = (new_targets, last if whole else last[rows])
                self._loads_list = None
                self.system.set_point_load_values(targets, last)
                self._fm_end = (targets, last)
                self.steps += done
        self.last_report = rep
        return rep

    @property
    def inputs(self) -> Inputs:
        """The inputs now (rotor speed, controls, hub motion at the end of
        the last step, the integrated azimuth).  After a run they are made
        from its last boundary row when first asked (``_inputs_at``): a
        caller stepping one step at a time pays for them only if it reads
        them."""
        if self._inputs is None:
            row, azimuth, hub = self._boundary_known
            self._inputs = self._inputs_at(row, azimuth, hub)
        return self._inputs

    @inputs.setter
    def inputs(self, inputs: Inputs) -> None:
        self._inputs = inputs
        self._boundary_known = None

    def _end_inputs(self, b: np.ndarray) -> None:
        """The inputs now are those of the boundary row ``b`` at the current
        azimuth (made when asked: ``inputs``)."""
        self._inputs = None
        self._boundary_known = (b, float(self._azimuth[0]), self._hub_support)     # (a run's own row)

    def _boundary_now(self) -> np.ndarray:
        """The boundary values (N_BOUNDARY,) of ``self.inputs``."""
        if self._boundary_known is not None:     # the row the last run ended on (``_end_inputs``)
            return self._boundary_known[0]
        inp = self.inputs
        b = np.empty(N_BOUNDARY)
        b[BOUNDARY_SPEED] = inp.rotor_speed
        b[BOUNDARY_PITCH] = inp.pitch_controls
        b[BOUNDARY_BODY_RATE] = inp.body_rate
        b[BOUNDARY_ACCELERATION] = inp.hub_acceleration
        return b

    @staticmethod
    def _inputs_at(b: np.ndarray, azimuth: float, hub_support: bool) -> Inputs:
        """``Inputs`` of the boundary values ``b`` at ``azimuth`` (rad), with
        its hub motion when the Newton matrix has ``hub_support``."""
        kw = {}
        if hub_support:
            kw = dict(body_rate=tuple(b[BOUNDARY_BODY_RATE]), hub_acceleration=tuple(b[BOUNDARY_ACCELERATION]))
        return Inputs(rotor_speed=float(b[BOUNDARY_SPEED]), load_factor=1.0, collective=float(b[1]),
                      cyclic_cos=float(b[2]), cyclic_sin=float(b[3]), azimuth=azimuth, **kw)

    def _segment(self, dt, bv, fm, depth) -> StepReport:
        """Steps of ``dt`` between the boundary values ``bv`` (m+1,
        N_BOUNDARY) and ``fm`` (m+1, n_targets, 6); a failing step is
        halved recursively."""
        m = len(bv) - 1
        k0 = 0
        iters = subs = nfact = cuts = 0
        norm = 0.0
        while k0 < m:
            done, status, its, norm, nf = self._compiled(dt, bv[k0:] if k0 else bv, fm[k0:] if k0 else fm)
            k0 += done
            iters += its
            nfact += nf
            subs += done
            if status == _DONE:
                continue
            if self._recentre():               # deep in a chart: new charts, then the same step again
                continue
            # step k0 failed: two half steps (the step's own end values)
            if depth >= self.options.max_cutbacks:
                raise IntegrationError(self.t, norm, self._why)
            self._cache.clear()
            b2 = np.stack([bv[k0], 0.5 * (bv[k0] + bv[k0 + 1]), bv[k0 + 1]])
            f2 = np.stack([fm[k0], 0.5 * (fm[k0] + fm[k0 + 1]), fm[k0 + 1]])
            saved = self._saved()
            try:
                rep = self._segment(0.5 * dt, b2, f2, depth + 1)
            except IntegrationError:
                self._restore(saved)
                raise
            iters += rep.iterations
            subs += rep.substeps
            nfact += rep.factorizations
            cuts += 1 + rep.cutbacks
            norm = rep.residual_norm
            self._cache.clear()            # back to the full step: its own matrix
            k0 += 1
        return StepReport(self.t, iters, norm, subs, nfact, cuts)
