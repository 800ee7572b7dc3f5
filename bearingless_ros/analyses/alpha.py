"""Generalized-alpha for first-order systems: the coefficients, and the
boundary values and point loads of a step at its alpha point.

``generalized_alpha`` gives ``(a_m, a_f, gamma)`` (``dynamics`` module
docstring; Jansen, Whiting & Hulbert 2000).  A step's inputs are its
boundary values (``BOUNDARY_*`` columns) and point-load values at both
ends, each linear over the step; the compiled helpers here write them at
``t_{n+af}`` into what ``assembly.assemble`` reads.
"""
from __future__ import annotations

from numba import njit

from ..mechanics.controls import CONTROL_AZIMUTH, CONTROL_PITCH, CONTROL_PITCH_RATE, CONTROL_SPEED

__all__ = ["generalized_alpha", "BOUNDARY_SPEED", "BOUNDARY_PITCH", "BOUNDARY_BODY_RATE",
           "BOUNDARY_ACCELERATION", "BOUNDARY_HUB", "N_BOUNDARY"]


def generalized_alpha(rho_inf: float) -> tuple[float, float, float]:
    """(a_m, a_f, gamma) of the first-order generalized-alpha method."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf}")
    am = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf)
    af = 1.0 / (1.0 + rho_inf)
    return am, af, 0.5 + am - af


# Columns of the per-step boundary values (``Integrator`` docstring): rotor speed (rad/s), pitch
# controls (collective, cyclic_cos, cyclic_sin; rad), hub body rate (rad/s) and origin
# acceleration (m/s^2), frame-a components; ``_set_alpha_boundary`` reads them by these offsets
BOUNDARY_SPEED = 0
BOUNDARY_PITCH = slice(1, 4)
BOUNDARY_BODY_RATE = slice(4, 7)
BOUNDARY_ACCELERATION = slice(7, 10)
BOUNDARY_HUB = slice(4, 10)
N_BOUNDARY = 10


@njit(cache=True, error_model="numpy", nogil=True)
def _set_alpha_loads(f0, f1, af, dead_idx, dead_rows, fol_idx, dead_w, fol_w):
    """Point loads at t_{n+af}: (1 - af) L_n + af L_{n+1} into the dead-load
    vector and the follower values (docs/theory.md (T19) point loads)."""
    for j in range(dead_idx.shape[0]):
        for a in range(6):
            dead_w[dead_rows[j, a]] = 0.0
    for j in range(dead_idx.shape[0]):
        i = dead_idx[j]
        for a in range(6):
            dead_w[dead_rows[j, a]] += (1.0 - af) * f0[i, a] + af * f1[i, a]
    for j in range(fol_idx.shape[0]):
        i = fol_idx[j]
        for a in range(6):
            fol_w[j, a] = (1.0 - af) * f0[i, a] + af * f1[i, a]


@njit(cache=True, error_model="numpy", nogil=True)
def _set_alpha_boundary(b0, b1, af, dt, psi_n, ctl_now, hub):
    """The step's inputs at t_{n+af} from its boundary values ``b0, b1``
    (``BOUNDARY_*`` columns), each linear over the step: the control state
    ``ctl_now`` (``mechanics.controls``: azimuth ``psi_n + int Omega dt``,
    speed, pitch controls and their rates ``(c1 - c0)/dt``), the
    hub rows ``hub`` (3, 3) of ``assembly.assemble`` (body rate, no frame
    angular acceleration: the rates carry it, origin acceleration).
    Returns the rotor speed at t_{n+af} (rad/s)."""
    w0 = b0[0]
    w1 = b1[0]
    ctl_now[CONTROL_AZIMUTH] = psi_n + dt * af * (w0 + 0.5 * af * (w1 - w0))
    ctl_now[CONTROL_SPEED] = w0 + af * (w1 - w0)
    for a in range(3):
        ctl_now[CONTROL_PITCH + a] = b0[1 + a] + af * (b1[1 + a] - b0[1 + a])
        ctl_now[CONTROL_PITCH_RATE + a] = (b1[1 + a] - b0[1 + a]) / dt
        hub[0, a] = b0[4 + a] + af * (b1[4 + a] - b0[4 + a])
        hub[1, a] = 0.0
        hub[2, a] = b0[7 + a] + af * (b1[7 + a] - b0[7 + a])
    return w0 + af * (w1 - w0)
