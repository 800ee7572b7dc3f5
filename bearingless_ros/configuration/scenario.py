"""Scenario files for time runs: rotor-speed and pitch schedules, load histories.

A scenario says how the inputs of a time run vary: the rotor speed and the
pitch controls (collective and cyclic, moving the pitch links' swashplate)
as piecewise-linear schedules, and point loads with a time profile
(constant, step, ramp or sine).  ``Scenario.inputs_at(t)`` and ``Scenario.loads_at(t)``
give the values at any time; the integrator interpolates linearly within a
step.  Without a scenario file, ``default_scenario`` spins the rotor up from
rest to the model's nominal speed with the model's own point loads.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..mechanics.beam import PointLoad
from ..mechanics.system import Inputs, StructuralSystem
from .model_config import MAX_LOAD, NAME, POINT_REF, ConfigError, read_yaml, resolve_point
from .schema import Flag, ListOf, Number, Record, Text, Vector

__all__ = ["SCENARIO_SCHEMA", "Scenario", "LoadHistory", "load_scenario", "scenario_from_data", "default_scenario"]

MAX_TIME = 1e7                   # s: times and durations of a scenario (about 4 months)
MAX_FREQUENCY = 1e6              # Hz

LOAD = Record(
    title="load history",
    doc="A point load `amplitude(t) x (force, moment)` on a beam point.",
    fields={
        **{k: v for k, v in POINT_REF.fields.items()},
        "force": Vector(doc="force (dead: hub frame; follower: section frame)", unit="N",
                        default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "moment": Vector(doc="moment", unit="N m", default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "follower": Flag(doc="turns with the section", default=False),
        "profile": Text(doc="time profile of the amplitude", choices=("constant", "step", "ramp", "sine"),
                        default="constant"),
        "start": Number(doc="time the profile starts (step/ramp/sine)", unit="s", minimum=0.0,
                        maximum=MAX_TIME, default=0.0),
        "end": Number(doc="time the load is removed (`inf`: never)", unit="s", minimum=0.0, maximum=MAX_TIME,
                      default=math.inf, allow_infinite=True),
        "ramp_time": Number(doc="duration of the ramp (profile `ramp`)", unit="s", minimum=0.0,
                            exclusive_minimum=True, maximum=MAX_TIME, default=0.1),
        "frequency": Number(doc="frequency of the sine (profile `sine`)", unit="Hz", minimum=0.0,
                            exclusive_minimum=True, maximum=MAX_FREQUENCY, default=1.0),
        "phase": Number(doc="phase of the sine", unit="rad", minimum=-1e3, maximum=1e3, default=0.0),
    },
    one_required=POINT_REF.one_required,
)

SCENARIO_SCHEMA = Record(
    title="scenario file",
    doc="Inputs of a time run (`bearingless-rotor simulate --scenario`).",
    fields={
        "name": Text(doc="scenario name", pattern=NAME, default="scenario"),
        "duration": Number(doc="default run length (`--duration` overrides)", unit="s", minimum=0.0,
                           exclusive_minimum=True, maximum=MAX_TIME, default=None),
        "rotor_speed": ListOf(doc="schedule of [time (s), rotor speed (rad/s)] pairs, piecewise linear, "
                                  "constant before the first and after the last", item=Vector(length=2),
                              min_items=1, default=None),
        "pitch": ListOf(doc="schedule of [time (s), theta0, theta1c, theta1s (rad)] rows, piecewise linear, "
                            "constant before the first and after the last: the commanded blade pitch "
                            "theta0 + theta1c cos psi + theta1s sin psi of the model's pitch links (psi the "
                            "blade azimuth); default zero", item=Vector(length=4), min_items=1, default=None),
        "include_model_loads": Flag(doc="keep the model file's point loads (constant) as well",
                                    default=True),
        "loads": ListOf(doc="load histories", item=LOAD, default=[]),
    },
)


@dataclass(frozen=True)
class LoadHistory:
    """One time-varying point load."""

    load: PointLoad
    profile: str = "constant"
    start: float = 0.0
    end: float = math.inf
    ramp_time: float = 0.1
    frequency: float = 1.0
    phase: float = 0.0

    def amplitude(self, t: float) -> float:
        """Multiplier of the load at time ``t`` (s)."""
        if t > self.end:
            return 0.0
        if self.profile == "constant":
            return 1.0
        if t < self.start:
            return 0.0
        if self.profile == "step":
            return 1.0
        if self.profile == "ramp":
            return min(1.0, (t - self.start) / self.ramp_time)
        return math.sin(2.0 * math.pi * self.frequency * (t - self.start) + self.phase)


@dataclass
class Scenario:
    """Rotor-speed schedule and load histories of a time run."""

    name: str
    speed_times: np.ndarray
    speed_values: np.ndarray
    loads: list[LoadHistory] = field(default_factory=list)
    duration: float | None = None
    pitch_times: np.ndarray = field(default_factory=lambda: np.zeros(1))
    pitch_values: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))   # theta0, theta1c, theta1s (rad)

    def rotor_speed(self, t: float) -> float:
        """Rotor speed (rad/s) at ``t``."""
        return float(np.interp(t, self.speed_times, self.speed_values))

    def pitch(self, t: float) -> np.ndarray:
        """Pitch controls ``(theta0, theta1c, theta1s)`` (3,) rad at ``t``."""
        return np.array([np.interp(t, self.pitch_times, self.pitch_values[:, k]) for k in range(3)])

    def inputs_at(self, t: float) -> Inputs:
        th = self.pitch(t)
        return Inputs(rotor_speed=self.rotor_speed(t), collective=float(th[0]), cyclic_cos=float(th[1]),
                      cyclic_sin=float(th[2]))

    def loads_at(self, t: float) -> list[PointLoad]:
        """Point loads at ``t``; the same list object while nothing varies
        (so the integrator need not rebuild its load state)."""
        if all(h.profile == "constant" and h.end == math.inf for h in self.loads):
            if getattr(self, "_constant", None) is None:
                self._constant = [h.load for h in self.loads]
            return self._constant
        out = []
        for h in self.loads:
            a = h.amplitude(t)
            if a != 0.0:
                out.append(PointLoad(h.load.beam, h.load.point, a * np.asarray(h.load.force, float),
                                     a * np.asarray(h.load.moment, float), h.load.follower))
        return out


def _smooth_ramp(t_end: float, value: float, n: int = 41) -> tuple[np.ndarray, np.ndarray]:
    """Cosine ramp 0 -> value over [0, t_end] as a fine piecewise-linear table."""
    t = np.linspace(0.0, t_end, n)
    return t, value * 0.5 * (1.0 - np.cos(np.pi * t / t_end))


def default_scenario(system: StructuralSystem, nominal_speed: float, spin_up_time: float = 1.0) -> Scenario:
    """Spin-up from rest to ``nominal_speed`` (rad/s, cosine ramp over
    ``spin_up_time`` s), with the model's point loads held constant."""
    t, v = _smooth_ramp(spin_up_time, nominal_speed) if nominal_speed > 0 else (np.zeros(1), np.zeros(1))
    return Scenario("spin_up", t, v, [LoadHistory(ld) for ld in system.point_loads])


def load_scenario(path: str | Path, system: StructuralSystem) -> Scenario:
    """Read and validate a scenario file against ``system`` (beam names and
    points are checked; errors name the file and field)."""
    return scenario_from_data(read_yaml(Path(path)), system, str(path))


def scenario_from_data(raw: dict, system: StructuralSystem, file: str = "<scenario>") -> Scenario:
    """A scenario from an already parsed mapping (e.g. a sweep case's merged
    scenario text), validated against ``system`` like ``load_scenario``;
    errors name ``file`` and the field."""
    p = file
    if not isinstance(raw, dict):
        raise ConfigError(p, "", "must be a mapping of fields")
    d = SCENARIO_SCHEMA.validate(raw, p, "")
    beams = {b.name: b for b in system.beams}
    hist = [LoadHistory(ld) for ld in system.point_loads] if d["include_model_loads"] else []
    for k, ld in enumerate(d["loads"]):
        ref = resolve_point(beams, ld, p, f"loads[{k}]")
        if ld["end"] < ld["start"]:
            raise ConfigError(p, f"loads[{k}].end", f"must be >= start ({ld['start']:g} s)")
        hist.append(LoadHistory(PointLoad(ref.beam, ref.point, np.array(ld["force"]), np.array(ld["moment"]),
                                          ld["follower"]), ld["profile"], ld["start"], ld["end"],
                                ld["ramp_time"], ld["frequency"], ld["phase"]))
    if d["rotor_speed"] is None:
        times, values = np.zeros(1), np.zeros(1)
    else:
        tab = np.array(d["rotor_speed"], dtype=float)
        if np.any(np.diff(tab[:, 0]) <= 0):
            raise ConfigError(p, "rotor_speed", "times must be strictly increasing")
        if np.any(tab[:, 0] < 0) or np.any(tab[:, 0] > MAX_TIME):
            raise ConfigError(p, "rotor_speed", f"times must be within 0..{MAX_TIME:g} s")
        if np.any(np.abs(tab[:, 1]) > 1e4):
            raise ConfigError(p, "rotor_speed", "speeds must be within +/-1e4 rad/s")
        times, values = tab[:, 0], tab[:, 1]
    p_times, p_values = np.zeros(1), np.zeros((1, 3))
    if d["pitch"] is not None:
        if not system.pitch_links:
            raise ConfigError(p, "pitch", f"the model {system.name!r} has no pitch_links to command")
        tab = np.array(d["pitch"], dtype=float)
        if np.any(np.diff(tab[:, 0]) <= 0):
            raise ConfigError(p, "pitch", "times must be strictly increasing")
        if np.any(tab[:, 0] < 0) or np.any(tab[:, 0] > MAX_TIME):
            raise ConfigError(p, "pitch", f"times must be within 0..{MAX_TIME:g} s")
        if np.any(np.abs(tab[:, 1:]) > math.pi / 4):
            raise ConfigError(p, "pitch", "pitch angles must be within +/-0.785 rad (45 deg)")
        p_times, p_values = tab[:, 0], tab[:, 1:]
    return Scenario(d["name"], times, values, hist, d["duration"], p_times, p_values)
