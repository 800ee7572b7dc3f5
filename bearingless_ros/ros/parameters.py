"""The node's parameters: declared with descriptors, read once, checked.

``read_settings(node)`` declares every parameter of ``PARAMETERS`` on the
node, reads them into a ``NodeSettings`` record, warns of parameters given
that the node does not have, and refuses the combinations that cannot work
(``ValueError``, one line: the node exits with status 2).
``rotor_speeds(settings, rotor)`` resolves the speed limits that default to
the model's nominal speed.  ``pacing`` is the one parameter that may change
at run time: the record holds its value at start, the node reads it anew.
docs/ros.md lists the parameters.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from .. import topics
from ..configuration.shipped import default_model_file

__all__ = ["PARAMETERS", "NodeSettings", "RotorSpeeds", "default_config", "inflow_interval", "read_settings",
           "rotor_speeds"]


def default_config() -> str:
    """The shipped BO-105/BMR model of this copy of the package (source tree,
    wheel or colcon install alike: ``configuration.shipped``)."""
    return str(default_model_file())


def _float(desc, lo, hi, read_only=True, step=0.0):
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=desc, read_only=read_only,
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=float(step))])


def _int(desc, lo, hi, read_only=True):
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, description=desc, read_only=read_only,
                               integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)])


def _str(desc, read_only=True, constraints=""):
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=desc, read_only=read_only,
                               additional_constraints=constraints)


def _int_array(desc, read_only=True):
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER_ARRAY, description=desc, read_only=read_only)


def _bool(desc, read_only=True):
    return ParameterDescriptor(type=ParameterType.PARAMETER_BOOL, description=desc, read_only=read_only)


PARAMETERS = {
    # name: (default, descriptor)
    "config_file": ("", _str("model YAML (docs/config.md); empty = the shipped config/bo105_bmr.yaml")),
    "blades": (None, _int_array("the rotor's blades this node steps and publishes (e.g. [0, 1]), under the whole "
                              "rotor's names and azimuths; not given = every blade of the model's rotor")),
    "time_step": (3.92e-4, _float("integrator time step (s)", 1e-6, 0.1)),
    "publish_rate": (100.0, _float("rate of the state topics in simulated time (Hz)", 0.1, 1000.0)),
    "detail_rate": (0.0, _float("rate of the detail topics (section loads, dampers, pitch links, aerodynamics, "
                                "swashplate) in simulated time (Hz), at most publish_rate; below it publish_rate must "
                                "be a whole multiple of it; 0 = the rate at or below 10 Hz that divides publish_rate "
                                "(10 Hz at 100 Hz)",
                                0.0, 1000.0)),
    "diagnostics_rate": (2.0, _float("rate of /diagnostics in simulated time (Hz)", 0.1, 100.0)),
    "markers_rate": (10.0, _float("rate of the markers topic in simulated time (Hz)", 0.1, 1000.0)),
    "pacing": (1.0, _float("simulated seconds per wall second; 0 = as fast as possible "
                           "(ignored with use_sim_time)", 0.0, 100.0, read_only=False)),
    "start_time": (0.0, _float("wall-clock time (s since 1970) that is simulated time 0: the stamps' epoch and the "
                               "start of the pacing (the nodes of a rotor split over processes share it); 0 = the "
                               "node's own start", 0.0, 1e11)),
    "publish_clock": (False, _bool("act as the time source: publish /clock with the simulated time")),
    "overlap_stepping": (False, _bool("step each batch on a thread of its own while the main thread publishes the "
                                     "state before it and takes the inputs (false: step on the main thread "
                                     "between them)")),
    "duration": (0.0, _float("stop after this much simulated time (s); 0 = run until shut down", 0.0, 1e7)),
    "record_path": ("", _str("MCAP file recording everything published and received; empty = off")),
    "record_split": (False, _bool("after a recorder fault (disk full, file deleted, directory not writable) go "
                                  "on recording into a new split file <name>_<k>.mcap once writing works again")),
    "record_max_bytes": (0, _int("split the recording into files of at most this many bytes "
                                 "(<name>_<k>.mcap); 0 = no limit, else at least 1048576 (1 MiB: a file holds the "
                                 "model text, the schemas of every topic and at least one chunk)", 0, 2**62)),
    "record_max_duration": (0.0, _float("split the recording into files of at most this much recorded "
                                        "(simulated) time (s); 0 = no limit", 0.0, 1e7)),
    "qos_depth": (10, _int("history depth of every publisher", 1, 10000)),
    "input_queue_depth": (1000, _int("history depth of the input subscriptions (load, rotor_speed, swashplate, "
                                     "hub/twist, hub/accel, airloads): what "
                                     "arrives while the node steps waits here, and every message is applied",
                                     1, 100000)),
    "input_budget": (0.5, _float("share of wall time the node may spend taking input messages when it is behind "
                                 "its pacing: beyond it (a flood), each batch of steps takes at most this share of "
                                 "a publish period of inputs and the rest waits, so that the simulation catches up",
                                 0.01, 1.0)),
    "initial_rotor_speed": (0.0, _float("rotor speed of the initial steady state (rad/s)", 0.0, 1e4)),
    "rotor_speed_command": (-1.0, _float("initial speed command (rad/s); -1 = the model's nominal speed, "
                                         "i.e. spin up", -1.0, 1e4)),
    "rotor_acceleration": (0.0, _float("peak angular acceleration of speed ramps (rad/s^2); 0 = from the "
                                       "model's nominal speed and spin-up time", 0.0, 1e4)),
    "max_rotor_speed": (0.0, _float("largest accepted rotor_speed command (rad/s); 0 = 1.5 x nominal "
                                    "(or 100 rad/s)", 0.0, 1e4)),
    "max_load_force": (1e5, _float("largest accepted |force| on the load topic (N)", 0.0, 1e9)),
    "max_load_moment": (1e5, _float("largest accepted |moment| on the load topic (N m)", 0.0, 1e9)),
    "max_bulk_loads": (10000, _int("most points (loads) accepted in one loads cloud", 1, 1000000)),
    "max_pitch": (0.35, _float("largest accepted |theta0|, |theta1c|, |theta1s| on the swashplate topic (rad)",
                               0.0, 0.785)),
    "pitch_rate": (1.0, _float("peak rate of the pitch ramps towards a swashplate command (rad/s)", 1e-3, 100.0)),
    "max_hub_velocity": (100.0, _float("largest accepted |linear| velocity on hub/twist (m/s)", 0.0, 1e4)),
    "max_body_rate": (2.0, _float("largest accepted |angular| velocity on hub/twist (rad/s); also the limit of "
                                  "the body rate extrapolated with the hub/accel angular acceleration", 0.0, 100.0)),
    "max_hub_acceleration": (100.0, _float("largest accepted |linear| acceleration on hub/accel (m/s^2)",
                                           0.0, 1e5)),
    "max_body_acceleration": (50.0, _float("largest accepted |angular| acceleration on hub/accel (rad/s^2)",
                                           0.0, 1e5)),
    "max_airload_force": (1e5, _float("largest accepted |f| at any station of an airload cloud (N/m)", 0.0, 1e9)),
    "max_airload_moment": (1e5, _float("largest accepted |m| at any station of an airload cloud (N m/m)",
                                       0.0, 1e9)),
    "max_airload_points": (10000, _int("most points accepted in one airload cloud", 2, 1000000)),
    "inflow_interval": (0, _int("time steps between the updates of the rotor inflow (models with "
                                "aerodynamics.inflow_coupling: rotor); 0 = the model file's inflow_interval",
                                0, 100000)),
    "rho_inf": (0.5, _float("numerical dissipation of the integrator (spectral radius at infinity); "
                            "0.5 damps the high-frequency content that large transients excite", 0.0, 1.0)),
    "newton_tolerance": (1e-6, _float("scaled residual tolerance of each step", 1e-13, 1e-3)),
    "convergence": ("predicted", _str("'checked' or 'predicted' Newton convergence (docs/performance.md)",
                                      constraints="one of: checked, predicted")),
}

#: parameters declared with a type and no value (an empty default list would be a byte array); their
#: ``PARAMETERS`` default when not given
_TYPED = {"blades": Parameter.Type.INTEGER_ARRAY}

#: parameters every rclpy node has (not the node's own, not warned of)
_ROS_PARAMETERS = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class NodeSettings:
    """The node's parameters (``PARAMETERS``, their descriptions and units)
    as read at start, and what follows from them alone."""

    config_file: str
    blades: tuple | None           # the rotor's blades the node steps; None = all
    time_step: float               # s
    publish_rate: float            # Hz of simulated time
    detail_rate: float             # Hz of simulated time (publish_rate / detail_rate a whole number)
    diagnostics_rate: float        # Hz of simulated time
    markers_rate: float            # Hz of simulated time
    pacing: float                  # simulated s per wall s at start (may change at run time)
    start_time: float              # s since 1970: simulated time 0; 0 = the node's own start
    publish_clock: bool
    overlap_stepping: bool
    duration: float                # s of simulated time; 0 = no end
    record_path: str
    record_split: bool
    record_max_bytes: int          # bytes; 0 = no limit
    record_max_duration: float     # s of recorded time; 0 = no limit
    qos_depth: int
    input_queue_depth: int
    input_budget: float            # share of wall time
    initial_rotor_speed: float     # rad/s
    rotor_speed_command: float     # rad/s; -1 = the model's nominal speed
    rotor_acceleration: float      # rad/s^2; 0 = from the model
    max_rotor_speed: float         # rad/s; 0 = from the model
    max_load_force: float          # N
    max_load_moment: float         # N m
    max_bulk_loads: int            # points of one loads cloud
    max_pitch: float               # rad
    pitch_rate: float              # rad/s
    max_hub_velocity: float        # m/s
    max_body_rate: float           # rad/s
    max_hub_acceleration: float    # m/s^2
    max_body_acceleration: float   # rad/s^2
    max_airload_force: float       # N/m
    max_airload_moment: float      # N m/m
    max_airload_points: int
    inflow_interval: int           # steps; 0 = the model file's
    rho_inf: float
    newton_tolerance: float
    convergence: str               # "checked" or "predicted"
    use_sim_time: bool             # rclpy's own parameter: time from /clock
    config_path: str               # the model file: config_file, or the shipped default
    publish_period: float = field(init=False)    # s of simulated time between two publish slots

    def __post_init__(self) -> None:
        object.__setattr__(self, "publish_period", 1.0 / self.publish_rate)

    def as_dict(self) -> dict:
        """``{name: value}`` of the node's own parameters, in ``PARAMETERS``'s order."""
        return {name: getattr(self, name) for name in PARAMETERS}


@dataclass(frozen=True)
class RotorSpeeds:
    """The speed settings once the model's nominal speed is known."""

    acceleration: float     # rad/s^2, peak of the speed ramps
    max_speed: float        # rad/s, the largest accepted rotor_speed command
    command: float          # rad/s, the speed command at start


def read_settings(node) -> NodeSettings:
    """Declare the parameters on ``node`` (an rclpy ``Node``), read them and
    refuse what cannot work: ``ValueError`` naming the parameters."""
    for name, (default, desc) in PARAMETERS.items():
        node.declare_parameter(name, _TYPED.get(name, default), desc)
    p = {name: _value(node, name) for name in PARAMETERS}
    _warn_unknown_parameters(node)
    use_sim_time = bool(node.get_parameter("use_sim_time").value)
    if p["convergence"] not in ("checked", "predicted"):
        raise ValueError(f"parameter convergence must be 'checked' or 'predicted', got {p['convergence']!r}")
    if p["publish_clock"] and use_sim_time:
        raise ValueError("parameters use_sim_time and publish_clock exclude each other: the node would wait "
                         "for the /clock it is to publish itself")
    if 1.0 / p["publish_rate"] < p["time_step"] * (1.0 - 1e-9):
        raise ValueError(f"parameter publish_rate {p['publish_rate']:g} Hz publishes more often than the node "
                         f"steps (time_step {p['time_step']:g} s): at most {1.0 / p['time_step']:g} Hz with "
                         "this time_step")
    if p["detail_rate"] == 0.0:
        p["detail_rate"] = default_detail_rate(p["publish_rate"])
    _check_detail_rate(p["detail_rate"], p["publish_rate"])
    if p["blades"] is not None:
        p["blades"] = tuple(int(k) for k in p["blades"])
    return NodeSettings(**p, use_sim_time=use_sim_time, config_path=p["config_file"] or default_config())


def default_detail_rate(publish_rate: float) -> float:
    """The detail topics' rate when ``detail_rate`` is 0 (Hz): the largest
    publish_rate / n at or below 10 Hz, so that the default works with any
    publish_rate (100 Hz: 10 Hz; 25 Hz: 8.33 Hz; 5 Hz: 5 Hz)."""
    return publish_rate / max(1, math.ceil(publish_rate / topics.DETAIL_RATE.default_hz - 1e-9))


def _check_detail_rate(detail_rate: float, publish_rate: float) -> None:
    """The detail topics go out at every n-th publish slot (n = publish_rate /
    detail_rate, a whole number): then their slots k / detail_rate are
    publish slots, and a subscriber sees detail_rate exactly (another ratio
    would give uneven gaps of n and n + 1 publish periods).  A detail_rate
    at or above publish_rate sends them at every publish slot."""
    n = publish_rate / detail_rate
    if n > 1.0 and abs(n - round(n)) > 1e-9 * n:
        whole = [publish_rate / k for k in range(1, 11) if publish_rate / k >= 0.1]
        raise ValueError(f"parameter detail_rate {detail_rate:g} Hz must divide publish_rate {publish_rate:g} Hz "
                         f"(the detail topics go out at every n-th publish slot): e.g. "
                         + ", ".join(f"{r:g}" for r in whole[:4]) + " Hz")


def _value(node, name: str):
    """A declared parameter's value (its default when declared without one and not given)."""
    try:
        return node.get_parameter(name).value
    except ParameterUninitializedException:
        return PARAMETERS[name][0]


def rotor_speeds(settings: NodeSettings, rotor: dict) -> RotorSpeeds:
    """The speed limits of ``settings`` with the model's defaults filled in
    (``rotor``: the model file's ``rotor`` section); ``ValueError`` if a
    start speed exceeds the largest accepted one."""
    nominal = rotor["nominal_speed"]
    accel = settings.rotor_acceleration or (0.5 * math.pi * nominal / rotor["spin_up_time"] if nominal > 0
                                            else 20.0)
    max_speed = settings.max_rotor_speed or (1.5 * nominal if nominal > 0 else 100.0)
    for name in ("initial_rotor_speed", "rotor_speed_command"):
        value = getattr(settings, name)
        if value > max_speed:
            raise ValueError(f"parameter {name} {value:g} rad/s exceeds max_rotor_speed {max_speed:g} rad/s"
                             + ("" if settings.max_rotor_speed else " (1.5 x the model's nominal speed)"))
    command = nominal if settings.rotor_speed_command < 0 else settings.rotor_speed_command
    return RotorSpeeds(acceleration=accel, max_speed=max_speed, command=command)


def inflow_interval(settings: NodeSettings, aerodynamics: dict | None) -> dict:
    """``RotorRuntime`` keyword for the ``inflow_interval`` parameter
    (``aerodynamics``: the model file's block, or None): none for 0 (the
    file's), else the interval; ``ValueError`` for a model without a rotor
    inflow, whose blades solve their own."""
    if not settings.inflow_interval:
        return {}
    if (aerodynamics or {}).get("inflow_coupling") != "rotor":
        raise ValueError(f"parameter inflow_interval {settings.inflow_interval} needs a model with "
                         "aerodynamics.inflow_coupling: rotor (its blades share one inflow)")
    return {"inflow_interval": settings.inflow_interval}


def _warn_unknown_parameters(node) -> None:
    """Warn of parameters given (``-p``, a params file) that the node does
    not have: ROS ignores them, and a mistyped ``duration`` would make a
    run that never ends.  The closest parameter names are suggested."""
    from .trim_start import TRIM_PARAMETERS
    known = set(PARAMETERS) | set(TRIM_PARAMETERS) | set(_ROS_PARAMETERS)
    for name in sorted(set(getattr(node, "_parameter_overrides", {})) - known):
        close = difflib.get_close_matches(name, sorted(known), n=1)
        node.get_logger().warning(f"unknown parameter {name!r} ignored"
                                  + (f" (did you mean {close[0]!r}?)" if close else "")
                                  + "; the parameters are listed in docs/ros.md")

