"""The rotor's control state as the compiled kernels read it, and the
swashplate motion it commands.

Every residual evaluation writes one float array ``controls``
(``N_CONTROLS``,) of the packed model (``assembly.SystemPack.controls``):
the rotor azimuth psi (rad, ``CONTROL_AZIMUTH``), the rotor speed Omega
(rad/s, ``CONTROL_SPEED``), the blade pitch commands theta0, theta1c,
theta1s (rad, ``CONTROL_PITCH`` and the two after it) and their rates
(rad/s, ``CONTROL_PITCH_RATE`` and the two after it).  A static or steady
evaluation freezes the swashplate (zero rates, ``write_controls``); a time
integrator writes the values at t_{n+af} and the rates of the step
(``analyses.dynamics``).  The pitch links move with it
(``pitch_links.py``) and the aerodynamics reads the azimuth (``inflow.py``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["CONTROL_AZIMUTH", "CONTROL_SPEED", "CONTROL_PITCH", "CONTROL_PITCH_RATE", "N_CONTROLS",
           "write_controls", "swashplate_height"]

CONTROL_AZIMUTH = 0          # rotor azimuth psi (rad)
CONTROL_SPEED = 1            # rotor speed Omega (rad/s)
CONTROL_PITCH = 2            # collective, cyclic cos, cyclic sin: 2, 3, 4 (rad)
CONTROL_PITCH_RATE = 5       # their rates: 5, 6, 7 (rad/s)
N_CONTROLS = 8


def write_controls(controls: np.ndarray, inputs, rates=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Write the azimuth, rotor speed and pitch controls of ``inputs``
    (``inputs.Inputs``) and the pitch rates ``rates`` (rad/s) into
    ``controls``; returns it."""
    controls[CONTROL_AZIMUTH] = inputs.azimuth
    controls[CONTROL_SPEED] = inputs.rotor_speed
    controls[CONTROL_PITCH] = inputs.collective
    controls[CONTROL_PITCH + 1] = inputs.cyclic_cos
    controls[CONTROL_PITCH + 2] = inputs.cyclic_sin
    controls[CONTROL_PITCH_RATE:CONTROL_PITCH_RATE + 3] = rates
    return controls


@njit(cache=True, error_model="numpy")
def swashplate_height(kappa, azimuth, ctl):
    """Lower-end height ``z = kappa sin theta(psi)`` (m, docs/theory.md (T30), (T31)) of a pitch link and
    its rate (m/s), ``theta(psi) = theta0 + theta1c cos psi + theta1s sin psi``
    at the blade azimuth ``psi = rotor azimuth + azimuth`` (rad), from the
    control state ``ctl`` (module docstring); ``kappa`` the horn's effective
    arm (m, ``pitch_links.PitchLink``)."""
    psi = ctl[CONTROL_AZIMUTH] + azimuth
    cp = np.cos(psi)
    sp = np.sin(psi)
    th0 = ctl[CONTROL_PITCH]
    thc = ctl[CONTROL_PITCH + 1]
    ths = ctl[CONTROL_PITCH + 2]
    th = th0 + thc * cp + ths * sp
    thd = (ctl[CONTROL_PITCH_RATE] + ctl[CONTROL_PITCH_RATE + 1] * cp + ctl[CONTROL_PITCH_RATE + 2] * sp
           + ctl[CONTROL_SPEED] * (ths * cp - thc * sp))
    return kappa * np.sin(th), kappa * np.cos(th) * thd
