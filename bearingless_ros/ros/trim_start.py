"""The node's start in a trimmed state (``initial_state: trim``): its
parameters, read and checked, and the trim before the clock starts.

``TRIM_PARAMETERS`` are declared beside the node's own (``parameters``);
``read_trim_settings(node)`` reads them into a ``TrimStart`` and refuses
what cannot work (``ValueError``, one line: exit 2).  ``start_trimmed``
trims one blade of the rotor (``rotor.periodic_start.solve_start_trim``:
the trim analysis with the node's step and ``rho_inf``) and starts the
runtime in the trimmed periodic state, each blade at its own azimuth
(``RotorRuntime.start_periodic``).  A trim that cannot meet its targets
raises ``analyses.trim.TrimError``: the node exits with status 3
(``lifecycle.run_node``).  docs/ros.md, "Starting trimmed".
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType

__all__ = ["TRIM_PARAMETERS", "TrimStart", "read_trim_settings", "start_trimmed"]


def _float(desc, lo, hi):
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=desc, read_only=True,
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=0.0)])


def _pair(desc):
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE_ARRAY, description=desc, read_only=True)


def _str(desc, constraints):
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=desc, read_only=True,
                               additional_constraints=constraints)


TRIM_PARAMETERS = {
    # name: (default, descriptor); the names are the trim analysis' (analyses/trim.py, TrimTarget)
    "initial_state": ("rest", _str("'rest': the steady state at initial_rotor_speed; 'trim': the trimmed periodic "
                                   "state of steady flight at the speed command (trim_* parameters)",
                                   "one of: rest, trim")),
    "trim_thrust": (0.0, _float("trim target: rotor thrust (N); 0 = trim_thrust_coefficient", 0.0, 1e9)),
    "trim_thrust_coefficient": (0.0, _float("trim target: C_T = T / (rho pi R^2 (Omega R)^2); 0 = trim_thrust",
                                            0.0, 0.1)),
    "trim_target": ("flapping", _str("the trim's other two targets: 'flapping' (trim_flapping) or 'hub_moments' "
                                     "(trim_hub_moments)", "one of: flapping, hub_moments")),
    "trim_flapping": ([0.0, 0.0], _pair("trim target: first-harmonic tip flapping [beta_1c, beta_1s] (rad); "
                                        "0 0 = wind-tunnel trim")),
    "trim_hub_moments": ([0.0, 0.0], _pair("trim target: rotor hub moments [M_x, M_y] (N m, rotor_shaft)")),
    "trim_advance_ratio": (0.0, _float("flight of the trim: advance ratio mu = V / (Omega R), the air from "
                                       "azimuth 180 deg", 0.0, 1.0)),
    "trim_climb_ratio": (0.0, _float("flight of the trim: climb velocity / (Omega R), the air down through the "
                                     "disc", -0.5, 0.5)),
    "trim_collective": (0.0, _float("the trim's first guess of theta0 (rad)", -0.785, 0.785)),
    "trim_cyclic_cos": (0.0, _float("the trim's first guess of theta1c (rad)", -0.785, 0.785)),
    "trim_cyclic_sin": (0.0, _float("the trim's first guess of theta1s (rad)", -0.785, 0.785)),
    "trim_max_iterations": (20, ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, read_only=True,
                                                    description="trim iterations (each one periodic solve)")),
}


@dataclass(frozen=True)
class TrimStart:
    """The trim parameters as read (``TRIM_PARAMETERS``)."""

    wanted: bool                   # initial_state == "trim"
    thrust: float | None           # N
    thrust_coefficient: float | None
    flapping: tuple | None         # (beta_1c, beta_1s) rad
    hub_moments: tuple | None      # (M_x, M_y) N m
    advance_ratio: float
    climb_ratio: float
    controls: tuple                # the first guess (theta0, theta1c, theta1s) rad
    max_iterations: int


def read_trim_settings(node) -> TrimStart:
    """Declare ``TRIM_PARAMETERS`` on ``node``, read and check them
    (``ValueError`` naming the parameters)."""
    for name, (default, desc) in TRIM_PARAMETERS.items():
        node.declare_parameter(name, default, desc)
    p = {name: node.get_parameter(name).value for name in TRIM_PARAMETERS}
    if p["initial_state"] not in ("rest", "trim"):
        raise ValueError(f"parameter initial_state must be 'rest' or 'trim', got {p['initial_state']!r}")
    if p["trim_target"] not in ("flapping", "hub_moments"):
        raise ValueError(f"parameter trim_target must be 'flapping' or 'hub_moments', got {p['trim_target']!r}")
    pair = [float(v) for v in p[f"trim_{p['trim_target']}"]]
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ValueError(f"parameter trim_{p['trim_target']} must be two finite numbers, got {list(pair)}")
    wanted = p["initial_state"] == "trim"
    if wanted and (p["trim_thrust"] > 0) == (p["trim_thrust_coefficient"] > 0):
        raise ValueError("initial_state trim needs exactly one of trim_thrust (N) and trim_thrust_coefficient > 0")
    if p["trim_max_iterations"] < 1:
        raise ValueError(f"parameter trim_max_iterations must be >= 1, got {p['trim_max_iterations']}")
    return TrimStart(wanted, p["trim_thrust"] or None, p["trim_thrust_coefficient"] or None,
                     tuple(pair) if p["trim_target"] == "flapping" else None,
                     tuple(pair) if p["trim_target"] == "hub_moments" else None,
                     float(p["trim_advance_ratio"]), float(p["trim_climb_ratio"]),
                     (float(p["trim_collective"]), float(p["trim_cyclic_cos"]), float(p["trim_cyclic_sin"])),
                     int(p["trim_max_iterations"]))


def start_trimmed(runtime, config, trim: TrimStart, rotor_speed: float, log) -> dict:
    """Trim a blade of ``config`` (the runtime's model file, a system of its
    own) at ``rotor_speed`` (rad/s) to ``trim`` and start ``runtime`` (before
    its first step) there; logs what it took
    and returns the /diagnostics values of the start.  ``ValueError`` for a
    start that cannot be (no speed, no pitch links, a hub velocity beyond
    max_hub_velocity), ``TrimError`` for targets it cannot meet."""
    from ..analyses.periodic import FlightCondition
    from ..analyses.trim import TrimTarget
    from ..configuration.model_config import build_system
    from ..rotor.periodic_start import solve_start_trim

    t0 = time.perf_counter()
    system, _, static_options = build_system(config)
    if not rotor_speed > 0:
        raise ValueError("initial_state trim needs a rotor speed > 0 (rotor_speed_command, or the model's "
                         "rotor.nominal_speed)")
    if not system.pitch_links or not system.has_aerodynamics:
        raise ValueError("initial_state trim needs a model with pitch_links and an aerodynamics block")
    if any(abs(c) > runtime.max_pitch for c in trim.controls):
        raise ValueError(f"the trim's first guess {list(trim.controls)} rad exceeds max_pitch {runtime.max_pitch:g}")
    cond = FlightCondition.from_advance_ratio(rotor_speed, trim.advance_ratio, system.rotor_radius,
                                              trim.climb_ratio).with_controls(trim.controls)
    speed = math.hypot(*cond.hub_velocity)
    if speed > runtime.max_hub_velocity:
        raise ValueError(f"the trim's hub velocity {speed:.4g} m/s exceeds max_hub_velocity "
                         f"{runtime.max_hub_velocity:g} m/s")
    target = TrimTarget(thrust=trim.thrust, thrust_coefficient=trim.thrust_coefficient, flapping=trim.flapping,
                        hub_moments=trim.hub_moments)
    # the trim's controls stay within what the swashplate topic accepts
    tr = solve_start_trim(system, cond, target, runtime.dt, runtime.n_blades, runtime.integrator.options,
                          static_options, trim.max_iterations, control_limit=runtime.max_pitch)
    runtime.start_periodic(tr.periodic)
    wall = time.perf_counter() - t0
    c = tr.controls
    achieved = ", ".join(f"{q} {a:.6g} (target {w:.6g})" for q, w, a, _ in tr.table())
    log.info(f"trimmed in {wall:.1f} s before the start ({tr.iterations} iterations, {tr.periodic_solves} periodic "
             f"solves of {tr.periodic.options.steps_per_revolution} steps per revolution): controls theta0 "
             f"{c[0]:.6g}, theta1c {c[1]:.6g}, theta1s {c[2]:.6g} rad; {achieved}; periodicity error "
             f"{tr.periodic.report.periodicity_error:.2e}")
    return {"initial_state": "trim", "trim_wall_s": float(wall), "trim_iterations": tr.iterations,
            "trim_periodic_solves": tr.periodic_solves, "trim_steps_per_revolution":
            tr.periodic.options.steps_per_revolution,
            **{f"trim_{k}_rad": float(v) for k, v in zip(("theta0", "theta1c", "theta1s"), c)},
            **{f"trim_{q}": float(a) for q, _, a, _ in tr.table()}}
