"""The hub (fuselage) motion of a live run (docs/theory.md (T34) - (T36)).

``set_hub_twist`` and ``set_hub_accel`` give the shaft's linear and angular
velocity and acceleration in the non-rotating shaft frame ``rotor_shaft``
(``inputs.HubMotionState``); ``HubMotion`` holds what is in effect (the one
before it too, while no step has used it: a failed batch falls back on it)
and turns it, step by step, into each blade's frame at the rotor azimuth
``psi = int Omega dt`` plus the blade's ``psi_k``: the integrator gets the
body rate and the origin's acceleration.  The linear velocity does not load
the structure (only its rate does); with built-in aerodynamics it is the
air's freestream.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..mechanics.system import Inputs
from .inputs import HeldInput, HubMotionState

if TYPE_CHECKING:
    from .blade import Blade

__all__ = ["HubMotion"]


class HubMotion:
    """The hub motion in effect (``held``, shaft frame) and what each blade's
    steps get from it."""

    def __init__(self) -> None:
        self.held = HeldInput(HubMotionState())
        self.ever = False                   # some hub motion was set (then always the hub path)

    def set(self, motion: HubMotionState, kind: str, blades) -> None:
        """Put ``motion`` in effect (input ``kind``: ``twist`` or ``accel``);
        every blade's inputs have changed."""
        self.held.replace(motion, kind)
        for b in blades:
            b.inputs_changed = True
        self.ever = self.ever or motion.used

    def at(self, t: float, max_body_rate: float) -> tuple[tuple, tuple, tuple, tuple]:
        """The hub motion in effect at ``t``, shaft frame: (linear velocity
        m/s, linear acceleration m/s^2, body rate rad/s, angular acceleration
        rad/s^2)."""
        h = self.held.value
        return (h.velocity, h.acceleration, tuple(float(c) for c in h.body_rate(t, max_body_rate)),
                h.angular_acceleration)

    def blade_steps(self, b: Blade, n: int, speeds: np.ndarray, dt: float, max_body_rate: float):
        """(n, 2, 3) body rate and origin acceleration in blade ``b``'s frame
        at the end of each of the next ``n`` steps of ``dt`` (speeds
        ``speeds``), or None while no hub motion has ever been set (the plain
        stepping path; once set, zeros are passed explicitly, the integrator
        holding none).  With built-in aerodynamics it also hands the hub
        velocity to the integrator as the air's freestream (held over the
        batch)."""
        h = self.held.value
        if b.system.has_aerodynamics:
            b.integrator.set_freestream(Inputs(hub_velocity=h.velocity))        # shaft frame = frame a at psi 0
        if not self.ever:
            return None
        integ = b.integrator
        return h.blade_steps(integ.t, integ.azimuth, integ.inputs.rotor_speed, speeds[:n], dt, max_body_rate)
