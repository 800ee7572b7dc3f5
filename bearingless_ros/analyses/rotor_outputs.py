"""What a revolution of a blade shows: sampled quantities, their harmonics
and the rotor's hub loads in the non-rotating frame.

``revolution_outputs`` samples a periodic revolution (states at the ``N + 1``
azimuths ``psi_k = 2 pi k / N``) with ``results.Probe`` (tip motion, clevis
loads, hub reactions, hinge angles, pitch-link loads, air loads; rotating
frame a) and adds per azimuth

- ``flap/<beam>`` (rad): the tip flap angle ``atan2(z, sqrt(x^2 + y^2))`` of
  the deformed tip position of the blade beam (the aerodynamic beam whose tip
  is farthest from the shaft): the elevation of the tip path seen from the
  hub centre, the flap angle of a rigid blade hinged on the axis;
- ``hub_load/{fx..mz}`` (N, N m, frame a): the load the blade exerts on the
  hub through all its connections to the ground (clamps, hinges: their
  multipliers and hinge springs), moments about the hub centre.  Pitch links
  load the swashplate, not the hub, and are reported on their own;
- ``rotor/{fx..mz}`` (N, N m, shaft frame): the hub loads of ``N_b``
  identical, equally spaced blades, ``sum_k Rz(psi + psi_k) h(psi + psi_k)``
  with h the blade's ``hub_load`` (blade k's response is the blade's at its
  own azimuth), from the discrete Fourier series of ``Rz(psi) h(psi)``: only
  its harmonics at multiples of N_b survive the sum, each times N_b (with N_b
  dividing N exactly the sum of the samples N / N_b apart).

Harmonics (``cos``, ``sin``: (m, H+1)) are the discrete Fourier coefficients
of the first N samples, ``f(psi) = a_0 + sum_n (a_n cos n psi + b_n sin n psi)``
(exact for a trigonometric polynomial of degree < N/2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mechanics.connections import hinge_frame
from ..mechanics.rotations import quaternion_to_matrix, wm_to_quaternion
from ..mechanics.system import StructuralSystem
from .results import Probe

__all__ = ["RevolutionOutputs", "revolution_outputs", "fourier", "blade_hub_load", "flap_beam"]

_COMPONENTS = ("fx", "fy", "fz", "mx", "my", "mz")


def fourier(values: np.ndarray, harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine coefficients (m, H+1) of ``values`` (N, m) sampled at
    ``psi_k = 2 pi k / N``; column 0 of ``cos`` is the mean, of ``sin`` zero."""
    v = np.asarray(values, dtype=float)
    N = v.shape[0]
    psi = 2.0 * math.pi * np.arange(N) / N
    n = np.arange(harmonics + 1)
    C, S = np.cos(np.outer(psi, n)), np.sin(np.outer(psi, n))
    cos = (2.0 / N) * v.T @ C
    sin = (2.0 / N) * v.T @ S
    cos[:, 0] *= 0.5
    sin[:, 0] = 0.0
    return cos, sin


@dataclass
class RevolutionOutputs:
    """Quantities over one revolution (module docstring).

    names : quantity names;  azimuth : (N+1,) rad, 0..2 pi;  time : (N+1,) s;
    values : (N+1, m);  cos, sin : (m, H+1) harmonics 0..H;  blades : N_b of
    the ``rotor/...`` quantities;  units : per name
    """

    names: list
    azimuth: np.ndarray
    time: np.ndarray
    values: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    blades: int
    flap_beam: str | None
    thrust_coefficient: float | None = None

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no quantity {name!r}; there are {', '.join(self.names)}") from None

    def series(self, name: str) -> np.ndarray:
        return self.values[:, self.index(name)]

    def harmonic(self, name: str, n: int) -> tuple[float, float]:
        i = self.index(name)
        if not 0 <= n < self.cos.shape[1]:
            raise ValueError(f"harmonic {n} not kept (0..{self.cos.shape[1] - 1})")
        return float(self.cos[i, n]), float(self.sin[i, n])

    def mean(self, name: str) -> float:
        return self.harmonic(name, 0)[0]

    @property
    def flapping(self) -> tuple[float, float, float] | None:
        """``(beta_0, beta_1c, beta_1s)`` (rad) of the tip flap angle, or None."""
        if self.flap_beam is None:
            return None
        name = f"flap/{self.flap_beam}"
        return self.mean(name), *self.harmonic(name, 1)

    def summary(self) -> dict:
        """The rotor-level numbers of a flight condition (JSON-ready)."""
        out = {"blades": self.blades}
        if "aero/thrust" in self.names:
            out["rotor_thrust_N"] = self.blades * self.mean("aero/thrust")
            out["rotor_power_W"] = self.blades * self.mean("aero/power")
            out["thrust_coefficient"] = self.thrust_coefficient
        for k in _COMPONENTS:
            out[f"rotor_hub_{k}_{'N' if k[0] == 'f' else 'Nm'}"] = self.mean(f"rotor/{k}")
        fl = self.flapping
        if fl is not None:
            out.update(flap_beam=self.flap_beam, beta_0_rad=fl[0], beta_1c_rad=fl[1], beta_1s_rad=fl[2])
        return out

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "azimuth_rad": self.azimuth.tolist(), "time_s": self.time.tolist(),
                "series": {n: self.values[:, i].tolist() for i, n in enumerate(self.names)},
                "harmonics": {n: {"cos": self.cos[i].tolist(), "sin": self.sin[i].tolist()}
                              for i, n in enumerate(self.names)},
                "units": {n: unit(n) for n in self.names}}


def unit(name: str) -> str:
    """SI unit of an output quantity."""
    last = name.rsplit("/", 1)[-1]
    if name.startswith(("tip/",)):
        return "m"
    if name.startswith(("flap/", "hinge/")) or last == "command":
        return "rad"
    if last in ("fx", "fy", "fz", "tension", "thrust"):
        return "N"
    if last in ("mx", "my", "mz", "torque"):
        return "N m"
    return {"power": "W", "induced_velocity": "m/s"}.get(last, "")


def flap_beam(system: StructuralSystem) -> str | None:
    """The blade beam: the aerodynamic beam (any beam without aerodynamics)
    whose undeformed tip is farthest from the shaft."""
    names = ([b.beam for b in system.aerodynamics.beams] if system.has_aerodynamics
             else [lay.beam.name for lay in system.layouts])
    if not names:
        return None

    def radius(name):
        p = system.layout(name).beam.mesh.x_points[-1]
        return math.hypot(p[0], p[1])
    return max(names, key=radius)


def blade_hub_load(system: StructuralSystem, x: np.ndarray, xdot: np.ndarray, q_ref) -> np.ndarray:
    """(6,) force (N) and moment about the hub centre (N m), frame a: the load
    the blade exerts on the hub through its joints to the ground (multipliers:
    the reactions on the blade, docs/theory.md (T21), (T22)) and its hinges to the hub (their
    two moment multipliers and spring-damper, ``connections.Hinge``)."""
    states = system.point_states(x, q_ref)
    R0 = system.chart_matrix(q_ref)
    f_on, m_on = np.zeros(3), np.zeros(3)         # the ground's reaction on the blade
    for j, cols in zip(system.joints, system.joint_cols):
        if j.master is not None:
            continue
        lam = x[cols]
        f = np.asarray(j.axes, dtype=float).T @ lam[:j.n_translation]
        m = lam[j.n_translation:] if j.rotation else np.zeros(3)
        pos = system.undeformed_position(j.slave) + states[j.slave.beam][0][j.slave.point]
        f_on += f
        m_on += m + np.cross(pos, f)
    springs = system.hinge_states(x, xdot, q_ref) if system.hinges else {}
    for h, cols in zip(system.hinges, system.hinge_cols):
        if h.master is not None:
            continue
        b1, b2, a0 = hinge_frame(h.axis)
        th = x[system.point_columns(h.slave)[3:6]]
        S = R0[system.point_chart(h.slave)] @ quaternion_to_matrix(wm_to_quaternion(th))
        a_s = S @ a0
        lam = x[cols]
        m_on += lam[0] * np.cross(a_s, b1) + lam[1] * np.cross(a_s, b2) - springs[h.name][2] * a0
    return -np.concatenate([f_on, m_on])


def revolution_outputs(system: StructuralSystem, condition, xs: np.ndarray, xds: np.ndarray, q_ref,
                       harmonics: int, blades: int) -> RevolutionOutputs:
    """Sample the states ``xs, xds`` (N+1, n) of a revolution of the flight
    ``condition`` (``periodic.FlightCondition``) at ``psi_k = 2 pi k / N``."""
    N = xs.shape[0] - 1
    if harmonics >= N / 2:
        raise ValueError(f"harmonics up to {harmonics}P need more than {2 * harmonics} steps per revolution")
    probe = Probe(system)
    fb = flap_beam(system)
    if fb is not None:
        lay = system.layout(fb)
        tip_cols = lay.point_cols[lay.beam.n_elements][0:3]
        tip0 = lay.beam.mesh.x_points[-1]
    psi = 2.0 * math.pi * np.arange(N + 1) / N
    rows = []
    for k in range(N + 1):
        inp = condition.inputs_at(psi[k])
        row = [probe.sample(xs[k], xds[k], inp, q_ref)]
        if fb is not None:
            p = tip0 + xs[k][tip_cols]
            row.append([math.atan2(p[2], math.hypot(p[0], p[1]))])
        h = blade_hub_load(system, xs[k], xds[k], q_ref)
        c, s = math.cos(psi[k]), math.sin(psi[k])
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        row += [h, np.concatenate([turn @ h[:3], turn @ h[3:]])]      # frame a; shaft frame (one blade)
        rows.append(np.concatenate(row))
    values = np.array(rows)
    names = list(probe.names) + ([f"flap/{fb}"] if fb is not None else [])
    names += [f"hub_load/{k}" for k in _COMPONENTS]
    # the rotor: the shaft-frame hub load's harmonics at multiples of N_b, times N_b (the discrete
    # Fourier transform: exactly the sum of the samples N / N_b apart when N_b divides N)
    F = np.fft.rfft(values[:N, -6:], axis=0)
    F[np.arange(F.shape[0]) % blades != 0] = 0.0
    rotor = np.fft.irfft(blades * F, n=N, axis=0)
    values = np.concatenate([values[:, :-6], np.vstack([rotor, rotor[:1]])], axis=1)
    names += [f"rotor/{k}" for k in _COMPONENTS]
    cos, sin = fourier(values[:N], harmonics)
    ct = None
    if system.has_aerodynamics:
        R = system.rotor_radius
        rho = system.aerodynamics.air_density
        thrust = blades * cos[names.index("aero/thrust"), 0]
        ct = thrust / (rho * math.pi * R ** 2 * (condition.rotor_speed * R) ** 2)
    return RevolutionOutputs(names, psi, psi / condition.rotor_speed, values, cos, sin, blades, fb, ct)
