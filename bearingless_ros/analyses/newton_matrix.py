"""The Newton matrix of an ``Integrator``: its factorisation (ordering
chosen once per system), and the driver of the compiled runner that
refreshes it when asked."""
from __future__ import annotations

import operator
import weakref

import numpy as np

from ..mechanics import assembly as asm
from .alpha import _set_alpha_boundary, _set_alpha_loads
from .alpha_kernel import _ADVISE, _DONE, _FAILED, _REFRESH, _ga_run
from .sparse_lu import SparseLU

# The factor ordering chosen for a system (``SparseLU.sparsest``, on its first pattern), shared by all
# its integrators: system -> (pattern version, ordering, last factors, entries of the last searched factors)
_ORDERINGS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


class NewtonMatrix:
    """Factorisation and compiled stepping of ``Integrator`` (a mixin: it
    reads and writes the integrator's attributes)."""

    def _chart_rotations(self):
        """``R0`` of the integrator's charts (``chart_matrix``), kept while
        ``q_ref`` is the same array: the integrator replaces it, never
        writes into it (re-centring, restore), so a step does not hash it."""
        q, charts, R0 = self._R0_known
        if q is not self.q_ref or charts is not self.system.charts:
            R0 = self.system.chart_matrix(self.q_ref)
            self._R0_known = (self.q_ref, self.system.charts, R0)
        return R0

    def _compiled(self, dt, bv, fm):
        """Run ``_ga_run`` over the boundary values, refreshing the Newton
        matrix when it asks; returns (steps done, status, iterations,
        residual, factorisations).  Leaves ``why`` in ``self._why``."""
        sys_, opt = self.system, self.options
        am, af, g = self.am, self.af, self.gamma
        P = self._packed()
        key = (dt, sys_.pattern_version, opt.rho_inf, self._hub_support)
        cache = self._cache
        if cache.key != key:
            cache.clear()
        if self._hist_dt != dt:
            self._hist, self._hist_dt = 0, dt
        R0 = self._chart_rotations()
        done = iters = nfact = 0
        resume = False
        norm = 0.0
        while True:
            if cache.lu is None:
                if nfact >= 3:
                    self._why = "Newton matrix refreshed 3 times without convergence"
                    return done, _FAILED, iters, norm, nfact
                try:
                    self._refresh(dt, bv[done], bv[done + 1], fm[done], fm[done + 1],
                                  self._xp if resume else None, R0, P)
                except RuntimeError as exc:
                    cache.clear()
                    self._why = f"singular Newton matrix ({exc})"
                    return done, _FAILED, iters, norm, nfact
                cache.key = key
                nfact += 1
                self._state[1] = opt.verify_every      # verify the next step
                self._state[2] = 0.0
                self._state[3] = 0.0
            if self.entering_kernel is not None:
                self.entering_kernel()     # a caller on another thread may take the GIL from here on
            k, status, its, norm, hist = _ga_run(
                self.x, self.xdot, self._d1, self._d2, self._xp, self._hist, resume, dt, am, af, g,
                bv[done:] if done else bv, fm[done:] if done else fm, *self._kernel_arguments(R0, P))
            self._hist = hist
            nfact += int(self._state[4])
            self._state[4] = 0.0
            self.t += k * dt
            done += k
            iters += its
            if k:                              # (the azimuth was advanced per step by _ga_run)
                self._end_inputs(bv[done])
            if status == _DONE:
                return done, _DONE, iters, norm, nfact
            if status == _ADVISE:              # factor anew (pivoting) at the start of the next step
                cache.clear()
                resume = False
                continue
            if status == _REFRESH:             # factor anew at the current iterate, go on with the step
                cache.clear()
                resume = True
                continue
            cache.clear()
            self._hist = 0
            self._why = "non-finite residual" if not np.isfinite(norm) else "maximum iterations reached"
            return done, _FAILED, iters, norm, nfact

    def _kernel_arguments(self, R0, P) -> tuple:
        """The arguments of ``_ga_run`` after the state and the boundary
        values: arrays and settings that live across runs, gathered once
        per factorisation, packed model, charts and options (one tuple, so
        a caller stepping one step at a time does not gather some fifty
        attributes per step)."""
        sys_, opt, lu = self.system, self.options, self._cache.lu
        key = (lu, P, R0, self.q_ref, opt, sys_.pattern_version, sys_._vals_x, sys_.row_scale, sys_.col_scale,
               self._dead_w, self._fol_w, self._state, self._azimuth, self._controls)
        known = self._kernel_known
        if known is not None and all(map(operator.is_, known[0], key)):
            return known[1]
        res, jx, jxd, xe, xde = sys_.work_arrays()
        xa, xda, r, dx, z, base, xd_new = self._buf
        args = (self._dead_idx, self._dead_rows, self._fol_idx, self._dead_w, self._fol_w, R0, self.q_ref, P,
                res, jx, jxd, xe, xde, xa, xda, r, dx, z, base, xd_new,
                sys_.row_scale, sys_.col_scale, opt.tolerance, opt.max_iterations, *lu.arrays,
                sys_._vals_x, sys_._vals_xd, sys_._coo_to_csc, sys_._entry_scale, lu.b_from_a,
                self._csc_work(), *lu.b_pattern, lu.b_data, lu.work,
                opt.convergence == "predicted", opt.verify_every, not opt.modified_newton, float(opt.refresh_cost),
                2 if opt.predictor == "extrapolated" else 0, self._state, self._azimuth, self._controls)
        self._kernel_known = (key, args)
        return args

    def _csc_work(self) -> np.ndarray:
        if getattr(self, "_cw", None) is None or self._cw.shape[0] != self.system.nnz:
            self._cw = np.zeros(self.system.nnz)
        return self._cw

    def _refresh(self, dt, b0, b1, f0, f1, xp, R0, P) -> None:
        """Factor the Newton matrix ``a_f J_x + a_m/(gamma dt) J_xdot`` of the
        step from ``(b0, f0)`` to ``(b1, f1)`` (boundary values, loads) at the
        iterate ``xp`` (default: the start of the step)."""
        sys_, am, af, g = self.system, self.am, self.af, self.gamma
        c = am / (g * dt)
        xn, xdn = self.x, self.xdot
        x1 = xn + dt * xdn if xp is None else xp
        xa = xn + af * (x1 - xn)
        xda = xdn * (1.0 - am / g) - c * xn + c * x1
        keep = sys_.jacobian_support(self._hub_support)   # (uses the system's work arrays: before the assembly)
        _set_alpha_loads(f0, f1, af, self._dead_idx, self._dead_rows, self._fol_idx, self._dead_w, self._fol_w)
        hub = np.zeros((3, 3))
        omega_a = _set_alpha_boundary(b0, b1, af, dt, self._azimuth[0], self._controls, hub)
        res, jx, jxd, xe, xde = sys_.work_arrays()
        r = np.empty(sys_.n)
        asm.assemble(xa, xda, omega_a, 1.0, R0, self.q_ref, True, P, res, jx, jxd, xe, xde, r,
                     sys_._vals_x, sys_._vals_xd, hub)
        # without the model's identically zero entries, in the ordering (momenta first or not,
        # COLAMD or minimum degree) that gives the sparsest factors, chosen once per system:
        # a third fewer entries than COLAMD on the whole pattern for the BO-105 (docs/performance.md).
        # A later pattern of the same system (a stack's first load on a new follower target adds
        # a few entries) keeps the choice: the search is four factorisations, ~0.1 s on the BO-105,
        # that a running node must not spend per new target
        # and a new pattern of a system already factored (a few new entries) is first factored in the
        # orders of its last factors (no search, no Schur complement: 3 - 4 times cheaper), unless a
        # pivot is too small in that order or the factors grow by more than a tenth
        known = _ORDERINGS.get(sys_)
        ordering = known[1] if known is not None else None
        matrix = sys_.csc(af * sys_._vals_x + c * sys_._vals_xd)
        lu = None
        if known is not None and known[0] != sys_.pattern_version and known[2].n == sys_.n:
            try:
                lu = SparseLU.with_orders_of(matrix, known[2], keep=keep)
            except RuntimeError:
                lu = None
            if lu is not None and lu.nnz > 1.1 * known[3]:
                lu = None
        base = known[3] if lu is not None else None
        if lu is None:
            lu = SparseLU.sparsest(matrix, first=sys_.momentum_pairs, keep=keep, ordering=ordering,
                                   last=sys_.last_pairs)
            base = lu.nnz
        _ORDERINGS[sys_] = (sys_.pattern_version, lu.ordering, lu, base)
        self._cache.lu = lu
