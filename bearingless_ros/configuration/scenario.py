"""Scenario files for time runs: rotor-speed, pitch and hub-motion schedules, load histories.

A scenario says how the inputs of a time run vary: the rotor speed, the
pitch controls (collective and cyclic, moving the pitch links' swashplate)
and the hub (fuselage) motion (the shaft's linear and angular velocity, or
acceleration) as piecewise-linear schedules, and point loads with a time
profile (constant, step, ramp or sine).  ``Scenario.inputs_at(t)`` and ``Scenario.loads_at(t)``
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

__all__ = ["SCENARIO_SCHEMA", "Scenario", "LoadHistory", "HubMotion", "VectorSchedule", "load_scenario",
           "scenario_from_data", "default_scenario"]

MAX_TIME = 1e7                   # s: times and durations of a scenario (about 4 months)
MAX_FREQUENCY = 1e6              # Hz
MAX_HUB_VELOCITY = 1e3           # m/s, each component of a linear velocity schedule
MAX_HUB_ACCELERATION = 1e4       # m/s^2
MAX_BODY_RATE = 1e2              # rad/s
MAX_BODY_ACCELERATION = 1e4      # rad/s^2

_ROW = Vector(length=4)


def _schedule(what: str, unit: str, other: str, limit: float) -> ListOf:
    return ListOf(doc=f"schedule of [time (s), x, y, z ({unit})] rows of the {what}, piecewise linear, "
                      f"constant before the first and after the last row; times 0..{MAX_TIME:g} s, strictly "
                      f"increasing, components within +/-{limit:g} {unit}; exclusive with `{other}`",
                  item=_ROW, min_items=1, default=None)


HUB_MOTION = Record(
    title="hub motion",
    doc="Motion of the hub (the fuselage) beyond the rotor spin (formulation note F4). Give a velocity "
        "schedule (its slope is the acceleration) or an acceleration schedule (the velocity is its "
        "integral from zero at t = 0) for each of the linear and angular motion. The origin's linear "
        "velocity does not load the structure (only its acceleration does: a gravity `-a`); the angular "
        "velocity turns the hub frame beyond the spin (gyroscopic and centrifugal loads).",
    fields={
        "frame": Text(doc="frame of the vector components: `rotor_shaft` (non-rotating shaft: z along the "
                          "rotor axis, equal to the hub frame at azimuth 0, t = 0) or `rotor_hub` (the rotating "
                          "hub frame itself)", choices=("rotor_shaft", "rotor_hub"), default="rotor_shaft"),
        "linear_velocity": _schedule("hub origin's linear velocity", "m/s", "linear_acceleration",
                                     MAX_HUB_VELOCITY),
        "linear_acceleration": _schedule("hub origin's inertial acceleration", "m/s^2", "linear_velocity",
                                         MAX_HUB_ACCELERATION),
        "angular_velocity": _schedule("shaft's (body) angular velocity", "rad/s", "angular_acceleration",
                                      MAX_BODY_RATE),
        "angular_acceleration": _schedule("shaft's (body) angular acceleration", "rad/s^2", "angular_velocity",
                                          MAX_BODY_ACCELERATION),
    },
    exclusive=(("linear_velocity", "linear_acceleration"), ("angular_velocity", "angular_acceleration")),
    default=None,
)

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
        "hub_motion": HUB_MOTION,
    },
)


@dataclass(frozen=True)
class VectorSchedule:
    """A piecewise-linear schedule ``times`` (k,) s, ``values`` (k, 3),
    constant outside; ``integral(t)`` from t = 0 and ``slope(t)`` (the
    segment's, zero outside) give its other kinematic level."""

    times: np.ndarray
    values: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.times, self.values[:, a]) for a in range(3)])

    def slope(self, t: float) -> np.ndarray:
        tt = self.times
        if len(tt) < 2 or t < tt[0] or t >= tt[-1]:
            return np.zeros(3)
        i = int(np.searchsorted(tt, t, side="right")) - 1
        return (self.values[i + 1] - self.values[i]) / (tt[i + 1] - tt[i])

    def integral(self, t: float) -> np.ndarray:
        """``int_0^t value dt`` (exact for the piecewise-linear value)."""
        knots = np.concatenate([[0.0], self.times[(self.times > 0.0) & (self.times < t)], [t]]) if t > 0 \
            else np.array([0.0, 0.0])
        vals = np.array([self(k) for k in knots])
        return np.trapezoid(vals, knots, axis=0)


@dataclass(frozen=True)
class HubMotion:
    """Hub motion of a scenario: components in ``frame`` (``rotor_shaft`` or
    ``rotor_hub``); each of the linear and angular motion is either a
    velocity schedule (``*_rate=False``: the acceleration is its slope) or an
    acceleration schedule (the velocity its integral from zero)."""

    frame: str = "rotor_shaft"
    linear: VectorSchedule | None = None
    linear_is_acceleration: bool = False
    angular: VectorSchedule | None = None
    angular_is_acceleration: bool = False

    @staticmethod
    def _levels(sched, is_acc, t):
        if sched is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if is_acc:
            return tuple(sched.integral(t)), tuple(sched(t))
        return tuple(sched(t)), tuple(sched.slope(t))

    def at(self, t: float) -> tuple:
        """(velocity, acceleration, angular velocity, angular acceleration)
        at ``t``, each (3,) in ``frame`` components."""
        v, a = self._levels(self.linear, self.linear_is_acceleration, t)
        w, al = self._levels(self.angular, self.angular_is_acceleration, t)
        return v, a, w, al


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
    """Rotor-speed, pitch and hub-motion schedules and load histories of a time run."""

    name: str
    speed_times: np.ndarray
    speed_values: np.ndarray
    loads: list[LoadHistory] = field(default_factory=list)
    duration: float | None = None
    pitch: VectorSchedule | None = None     # theta0, theta1c, theta1s (rad); None: zero
    hub_motion: HubMotion | None = None

    def rotor_speed(self, t: float) -> float:
        """Rotor speed (rad/s) at ``t``."""
        return float(np.interp(t, self.speed_times, self.speed_values))

    def pitch_controls(self, t: float) -> np.ndarray:
        """Pitch controls ``(theta0, theta1c, theta1s)`` (3,) rad at ``t``."""
        return np.zeros(3) if self.pitch is None else self.pitch(t)

    def azimuth(self, t: float) -> float:
        """Rotor azimuth ``int_0^t Omega dt`` (rad; exact for the
        piecewise-linear speed schedule; the azimuth at the knots is kept)."""
        if getattr(self, "_azimuth_knots", None) is None:
            kt = np.concatenate([[0.0], self.speed_times[self.speed_times > 0.0]])
            kv = np.interp(kt, self.speed_times, self.speed_values)
            cum = np.concatenate([[0.0], np.cumsum(0.5 * (kv[1:] + kv[:-1]) * np.diff(kt))])
            self._azimuth_knots = (kt, kv, cum)
        kt, kv, cum = self._azimuth_knots
        i = max(int(np.searchsorted(kt, t, side="right")) - 1, 0)
        return float(cum[i] + 0.5 * (kv[i] + self.rotor_speed(t)) * (t - kt[i]))

    def inputs_at(self, t: float) -> Inputs:
        """Operating inputs at ``t``: rotor speed, pitch controls and hub
        motion in frame a (shaft-frame schedules turned by the azimuth, which
        the inputs then carry: ``Inputs.from_shaft``; a time integrator
        integrates its own azimuth)."""
        th = self.pitch_controls(t)
        om = self.rotor_speed(t)
        pitch = dict(collective=float(th[0]), cyclic_cos=float(th[1]), cyclic_sin=float(th[2]))
        if self.hub_motion is None:
            return Inputs(rotor_speed=om, **pitch)
        v, a, w, al = self.hub_motion.at(t)
        if self.hub_motion.frame == "rotor_hub":
            return Inputs(rotor_speed=om, hub_velocity=v, hub_acceleration=a, body_rate=w, body_acceleration=al,
                          **pitch)
        return Inputs.from_shaft(om, self.azimuth(t), 1.0, v, a, w, al, **pitch)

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
    pitch = None
    if d["pitch"] is not None:
        if not system.pitch_links:
            raise ConfigError(p, "pitch", f"the model {system.name!r} has no pitch_links to command")
        pitch = _vector_schedule(d["pitch"], p, "pitch", math.pi / 4,
                                 "pitch angles must be within +/-0.785 rad (45 deg)")
    return Scenario(d["name"], times, values, hist, d["duration"], pitch=pitch,
                    hub_motion=_hub_motion(d["hub_motion"], p))


def _vector_schedule(rows, p: str, field_: str, limit: float, beyond: str) -> VectorSchedule:
    """A validated schedule of [time, x, y, z] rows (times strictly
    increasing within 0..MAX_TIME, components within +/-``limit``, else the
    error ``beyond``)."""
    tab = np.array(rows, dtype=float)
    if np.any(np.diff(tab[:, 0]) <= 0):
        raise ConfigError(p, field_, "times must be strictly increasing")
    if np.any(tab[:, 0] < 0) or np.any(tab[:, 0] > MAX_TIME):
        raise ConfigError(p, field_, f"times must be within 0..{MAX_TIME:g} s")
    if np.any(np.abs(tab[:, 1:]) > limit):
        raise ConfigError(p, field_, beyond)
    return VectorSchedule(tab[:, 0], tab[:, 1:].copy())


def _hub_motion(d: dict | None, p: str) -> HubMotion | None:
    """The validated ``hub_motion`` record as a ``HubMotion`` (None: none)."""
    if d is None:
        return None
    levels = {}
    for kind, limits in (("linear", (MAX_HUB_VELOCITY, MAX_HUB_ACCELERATION)),
                         ("angular", (MAX_BODY_RATE, MAX_BODY_ACCELERATION))):
        vel, acc = d[f"{kind}_velocity"], d[f"{kind}_acceleration"]      # at most one (schema: exclusive)
        rows, is_acc = (acc, True) if acc is not None else (vel, False)
        if rows is None:
            levels[kind] = (None, False)
            continue
        field_ = f"hub_motion.{kind}_{'acceleration' if is_acc else 'velocity'}"
        lim = limits[1] if is_acc else limits[0]
        unit = {("linear", False): "m/s", ("linear", True): "m/s^2", ("angular", False): "rad/s",
                ("angular", True): "rad/s^2"}[(kind, is_acc)]
        levels[kind] = (_vector_schedule(rows, p, field_, lim, f"components must be within +/-{lim:g} {unit}"),
                        is_acc)
    return HubMotion(d["frame"], levels["linear"][0], levels["linear"][1], levels["angular"][0], levels["angular"][1])
