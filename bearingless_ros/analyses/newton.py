"""Newton–Raphson on the assembled, scaled sparse system.

The solver works in scaled variables (``StructuralSystem.row_scale`` and
``col_scale``), so its tolerances are dimensionless: residual rows are divided
by a reference force, moment, length or momentum, unknowns likewise.  It stops
when the scaled residual falls below ``tolerance``, or when it has reached the
round-off floor (no further decrease after a tiny step), and reports why.

Each iteration is docs/theory.md (T48).  The Jacobian is the exact one of the residual (``J_x + c J_xdot`` for the
time integrators), factorised with SuperLU.  ``modified=True`` keeps one
factorisation for several iterations (and across calls, through ``cache``)
and refactorises only when convergence slows.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.sparse.linalg import splu

__all__ = ["NewtonOptions", "NewtonReport", "newton_solve", "FactorCache"]


@dataclass(frozen=True)
class NewtonOptions:
    """Newton settings.

    tolerance : scaled residual infinity norm at which Newton stops
    max_iterations : iterations before giving up
    divergence_factor : give up when the residual grows by this factor
    line_search : halve the step (up to 4 times) when it increases the residual
    """

    tolerance: float = 1e-10
    max_iterations: int = 30
    divergence_factor: float = 1e6
    line_search: bool = True


@dataclass
class NewtonReport:
    """Outcome of one Newton solve."""

    converged: bool
    iterations: int
    residual_norm: float
    reason: str
    factorizations: int = 0
    history: list[float] = field(default_factory=list)


class FactorCache:
    """Holds a sparse LU factorisation for modified Newton."""

    def __init__(self) -> None:
        self.lu = None
        self.key = None

    def clear(self) -> None:
        self.lu = None
        self.key = None


def _factor(matrix):
    return splu(matrix, permc_spec="COLAMD", options={"SymmetricMode": False})


def newton_solve(
    residual: Callable[[np.ndarray, bool], tuple[np.ndarray, object]],
    x0: np.ndarray,
    row_scale: np.ndarray,
    col_scale: np.ndarray,
    options: NewtonOptions = NewtonOptions(),
    modified: bool = False,
    cache: FactorCache | None = None,
    cache_key=None,
    guard: Callable[[np.ndarray], str | None] | None = None,
) -> tuple[np.ndarray, NewtonReport]:
    """Solve ``residual(x) = 0`` from ``x0``.

    ``residual(x, want_jacobian)`` returns ``(r, J)`` with ``J`` a scaled CSC
    matrix (or ``None`` when not asked).  ``guard(x)`` may stop the iteration
    early by returning a reason (e.g. the state left the rotation chart).
    Returns the last iterate and a report; the caller decides what to do
    with a failure.
    """
    x = x0.copy()
    r, _ = residual(x, False)
    rs = r / row_scale
    norm = float(np.max(np.abs(rs))) if rs.size else 0.0
    history = [norm]
    nfact = 0
    if not np.isfinite(norm):
        return x, NewtonReport(False, 0, norm, "non-finite residual at the start", 0, history)
    if norm <= options.tolerance:
        return x, NewtonReport(True, 0, norm, "residual below tolerance", 0, history)
    if cache is None:
        cache = FactorCache()
    if cache.key != cache_key:
        cache.clear()
    norm0 = max(norm, 1e-300)
    for it in range(1, options.max_iterations + 1):
        need_new = (not modified) or cache.lu is None
        if need_new:
            _, J = residual(x, True)
            try:
                cache.lu = _factor(J)
            except RuntimeError as exc:  # singular factor
                return x, NewtonReport(False, it - 1, norm, f"singular Jacobian ({exc})", nfact, history)
            cache.key = cache_key
            nfact += 1
        dx = -cache.lu.solve(rs) * col_scale
        if not np.all(np.isfinite(dx)):
            cache.clear()
            return x, NewtonReport(False, it, norm, "non-finite Newton step", nfact, history)
        step = 1.0
        x_new = x + dx
        r_new, _ = residual(x_new, False)
        rs_new = r_new / row_scale
        new_norm = float(np.max(np.abs(rs_new)))
        if options.line_search and not need_new and not (new_norm < norm):
            # a stale factorisation failed to reduce the residual: refresh it
            cache.clear()
            continue
        if options.line_search:
            tries = 0
            while not (new_norm < norm) and tries < 4 and norm > 1e3 * options.tolerance:
                step *= 0.5
                x_new = x + step * dx
                r_new, _ = residual(x_new, False)
                rs_new = r_new / row_scale
                new_norm = float(np.max(np.abs(rs_new)))
                tries += 1
        small_step = float(np.max(np.abs(dx / col_scale))) * step / max(1.0, float(np.max(np.abs(x / col_scale))))
        x, rs, prev, norm = x_new, rs_new, norm, new_norm
        history.append(norm)
        if not np.isfinite(norm):
            cache.clear()
            return x, NewtonReport(False, it, norm, "non-finite residual", nfact, history)
        stop = guard(x) if guard is not None else None
        if stop:
            cache.clear()
            return x, NewtonReport(False, it, norm, stop, nfact, history)
        if norm <= options.tolerance:
            return x, NewtonReport(True, it, norm, "residual below tolerance", nfact, history)
        if small_step < 1e-13 and norm < 1e3 * options.tolerance:
            return x, NewtonReport(True, it, norm, "step at round-off level", nfact, history)
        if norm > options.divergence_factor * norm0:
            cache.clear()
            return x, NewtonReport(False, it, norm, "diverging residual", nfact, history)
        if modified and norm > 0.25 * prev:
            cache.clear()   # slow contraction: refactorise next iteration
    return x, NewtonReport(False, options.max_iterations, norm,
                           "maximum iterations reached", nfact, history)
