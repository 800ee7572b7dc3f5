"""Scenario files for time runs: their schema and reading them into a ``Scenario``.

A scenario file gives the rotor-speed, pitch and hub-motion schedules and the
point loads with a time profile of a time run; ``load_scenario`` validates
one against the model's structural system and returns the
``analyses.scenario.Scenario`` the integrator runs (those data types live
with the analyses, which use them; their names are re-exported here).
Without a scenario file, ``default_scenario`` spins the rotor up from rest
to the model's nominal speed with the model's own point loads.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analyses.scenario import HubMotion, LoadHistory, Scenario, VectorSchedule, default_scenario
from ..mechanics.beam import PointLoad
from ..mechanics.system import StructuralSystem
from .build import resolve_point
from .limits import MAX_LOAD, NAME
from .model_schema import POINT_REF
from .reading import read_yaml
from .schema import ConfigError, Flag, ListOf, Number, Record, Text, Vector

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
    doc="Motion of the hub (the fuselage) beyond the rotor spin (docs/theory.md (T34) - (T36)). Give a velocity "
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
