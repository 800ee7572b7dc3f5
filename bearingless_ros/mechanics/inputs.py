"""Operating inputs of one evaluation: rotor speed, load factor, pitch controls
and hub (fuselage) motion (docs/theory.md (T34) - (T36)), as every analysis takes them."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Inputs"]


_ZERO3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Inputs:
    """Operating inputs of one evaluation.

    rotor_speed : hub angular speed Omega about hub z (rad/s)
    load_factor : multiplies every applied load, gravity and prescribed
        support motion (used for load stepping; 1 = full load); also the
        hub acceleration, which acts as gravity
    collective, cyclic_cos, cyclic_sin : commanded blade pitch
        ``theta(psi) = collective + cyclic_cos cos psi + cyclic_sin sin psi``
        (rad), which moves the pitch links' swashplate ends
        (``pitch_links.PitchLink``); not scaled by the load factor
    azimuth : rotor azimuth psi (rad) at which a static/steady solve freezes
        the cyclic pitch (the blade's azimuth is this plus its own) and at
        which ``from_shaft`` turned the hub motion into frame a
    Hub (fuselage) motion beyond the spin (docs/theory.md (T34)), each (3,)
    in components of frame a (the frame the model is written in), about its
    origin on the rotor axis:
    hub_velocity : linear velocity of the origin (m/s); it does not load
        the structure (only its rate does, Galilean invariance: element.py
        "Hub motion") and is carried for reporting and airloads
    hub_acceleration : inertial acceleration of the origin (m/s^2); acts as
        a gravity ``-a``
    body_rate : angular velocity of the non-rotating shaft (the fuselage,
        rad/s); frame a turns at ``omega = Omega e3 + body_rate``
    body_acceleration : inertial rate of ``body_rate`` (rad/s^2); with the
        spin it makes the frame's angular acceleration
        ``frame_angular_acceleration``, used by static/steady analyses and
        modes (time integration differentiates ``omega(t)`` instead)

    ``Inputs.from_shaft`` builds these from components in the non-rotating
    shaft frame at a rotor azimuth.  Construct with keywords beyond
    ``rotor_speed`` and ``load_factor``.
    """

    rotor_speed: float = 0.0
    load_factor: float = 1.0
    hub_velocity: tuple = _ZERO3
    hub_acceleration: tuple = _ZERO3
    body_rate: tuple = _ZERO3
    body_acceleration: tuple = _ZERO3
    collective: float = 0.0
    cyclic_cos: float = 0.0
    cyclic_sin: float = 0.0
    azimuth: float = 0.0

    def __post_init__(self) -> None:
        for name in ("hub_velocity", "hub_acceleration", "body_rate", "body_acceleration"):
            v = getattr(self, name)
            if v is not _ZERO3:
                t = tuple(float(e) for e in np.asarray(v, dtype=float).reshape(3))
                object.__setattr__(self, name, t)

    @property
    def pitch_controls(self) -> np.ndarray:
        """``(collective, cyclic_cos, cyclic_sin)`` (3,) rad."""
        return np.array([self.collective, self.cyclic_cos, self.cyclic_sin], dtype=float)

    @property
    def omega(self) -> np.ndarray:
        """Angular velocity of frame a, (3,) rad/s: spin plus body rate."""
        w = np.array(self.body_rate, dtype=float)
        w[2] += float(self.rotor_speed)
        return w

    @property
    def frame_angular_acceleration(self) -> np.ndarray:
        """Inertial angular acceleration of frame a (3,) rad/s^2 at constant
        spin: ``d/dt (w_b + Omega e3) = alpha_b + Omega w_b x e3`` (e3 turns
        with the shaft)."""
        wb = self.body_rate
        al = np.array(self.body_acceleration, dtype=float)
        om = float(self.rotor_speed)
        al[0] += om * wb[1]
        al[1] -= om * wb[0]
        return al

    @property
    def has_hub_motion(self) -> bool:
        """Whether any hub motion input is non-zero."""
        return any(v != 0.0 for f in (self.hub_velocity, self.hub_acceleration, self.body_rate,
                                      self.body_acceleration) for v in f)

    def hub_motion(self, steady: bool = True) -> np.ndarray:
        """(3, 3) hub motion rows for the compiled assembly
        (``assembly.assemble``): body rate, frame angular acceleration
        (zero unless ``steady``: a time integrator differentiates the
        momenta instead) and origin acceleration, frame-a components."""
        out = np.zeros((3, 3))
        if self.has_hub_motion:
            out[0] = self.body_rate
            if steady:
                out[1] = self.frame_angular_acceleration
            out[2] = self.hub_acceleration
        return out

    @classmethod
    def from_shaft(cls, rotor_speed: float, azimuth: float, load_factor: float = 1.0,
                   velocity=_ZERO3, acceleration=_ZERO3, angular_velocity=_ZERO3,
                   angular_acceleration=_ZERO3, collective: float = 0.0, cyclic_cos: float = 0.0,
                   cyclic_sin: float = 0.0) -> "Inputs":
        """Inputs from hub motion in the non-rotating shaft frame
        (``rotor_shaft``: z along the rotor axis, coinciding with frame a at
        azimuth 0): every vector turned into frame a at ``azimuth`` psi (rad),
        ``v_a = Rz(psi)^T v_shaft``; the pitch controls are frozen at the same
        azimuth (``Inputs.azimuth``)."""
        c, s = math.cos(azimuth), math.sin(azimuth)

        def turn(v):
            x, y, z = (float(e) for e in v)
            return (c * x + s * y, c * y - s * x, z)

        return cls(float(rotor_speed), float(load_factor), collective=float(collective),
                   cyclic_cos=float(cyclic_cos), cyclic_sin=float(cyclic_sin), azimuth=float(azimuth),
                   hub_velocity=turn(velocity), hub_acceleration=turn(acceleration),
                   body_rate=turn(angular_velocity), body_acceleration=turn(angular_acceleration))

    def scaled_towards(self, other: "Inputs", tau: float) -> "Inputs":
        """The straight path ``self + tau (other - self)`` of every input
        (continuation of static solves) but the azimuth, which is
        ``other``'s throughout (the cyclic pitch is frozen there)."""
        def lerp(a, b):
            return tuple(float(x + tau * (y - x)) for x, y in zip(a, b))

        def mix(a, b):
            return float(a + tau * (b - a))

        return Inputs(mix(self.rotor_speed, other.rotor_speed), mix(self.load_factor, other.load_factor),
                      collective=mix(self.collective, other.collective),
                      cyclic_cos=mix(self.cyclic_cos, other.cyclic_cos),
                      cyclic_sin=mix(self.cyclic_sin, other.cyclic_sin),
                      azimuth=float(other.azimuth),
                      hub_velocity=lerp(self.hub_velocity, other.hub_velocity),
                      hub_acceleration=lerp(self.hub_acceleration, other.hub_acceleration),
                      body_rate=lerp(self.body_rate, other.body_rate),
                      body_acceleration=lerp(self.body_acceleration, other.body_acceleration))
