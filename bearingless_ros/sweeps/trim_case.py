"""A sweep case of analysis type ``trim``: the case's model trimmed in
steady flight (``analyses.trim.solve_trim``, docs/aeromechanics.md), its
row the trimmed controls, what the trim achieved and the harmonics of the
trimmed periodic state.

Row columns (SI, angles in rad; ``TRIM_COLUMNS``, rendered into
docs/sweeps.md):

- ``theta0_rad``, ``theta1c_rad``, ``theta1s_rad``: the trimmed controls;
- the achieved targets and the rotor's mean values: ``rotor_thrust_N``,
  ``thrust_coefficient``, ``rotor_power_W``, ``beta_0_rad``,
  ``beta_1c_rad``, ``beta_1s_rad``, ``rotor_hub_mx_Nm``, ``rotor_hub_my_Nm``;
- ``periodicity_error``, ``trim_iterations``, ``periodic_solves``,
  ``revolutions``;
- per quantity of the periodic state (``rotor_outputs``: tip motion, flap
  angle, clevis and hub loads, hinge angles, pitch-link loads, air loads,
  the blade's and the rotor's hub loads) its mean ``<q>_mean`` and the
  amplitudes ``<q>_<n>p = sqrt(a_n^2 + b_n^2)`` of its harmonics n =
  1..``harmonics``, as ``simulate``'s columns are.

A case that cannot be trimmed (``TrimError``: stall, a control at its
limit, a periodic solve that fails, no convergence) is a failed row whose
error is the trim's one line; the sweep goes on.
"""
from __future__ import annotations

import math

from ..analyses.columns import MOMENT_UNIT

__all__ = ["run_trim", "trim_scalars", "TRIM_COLUMNS"]

#: the result columns of a trim case: (pattern, unit, analyses, meaning) -- rendered into docs/sweeps.md
TRIM_COLUMNS = (
    ("theta0_rad, theta1c_rad, theta1s_rad", "rad", "trim",
     "the trimmed swashplate controls: collective, cosine and sine cyclic (commanded, as the `swashplate` topic)"),
    ("rotor_thrust_N, thrust_coefficient, rotor_power_W", "N, -, W", "trim",
     "the trimmed rotor's mean thrust, C_T and power"),
    ("beta_0_rad, beta_1c_rad, beta_1s_rad", "rad", "trim", "tip flapping: coning and first harmonics"),
    ("rotor_hub_mx_Nm, rotor_hub_my_Nm", "N m", "trim", "the rotor's mean hub roll and pitch moments, shaft frame"),
    ("periodicity_error, trim_iterations, periodic_solves, revolutions", "", "trim",
     "the trimmed periodic state's periodicity error ‖Φ(z) − z‖ / ‖z‖; the trim's iterations, periodic solves "
     "and revolutions integrated"),
    ("<quantity>_mean, <quantity>_<n>p", "as the quantity", "trim",
     "mean and harmonic amplitudes n = 1..`harmonics` over the trimmed revolution of every quantity of the "
     "periodic state: `tip_<beam>_u{x,y,z}_m`, `flap_<beam>_rad`, clevis and hub loads, `hinge_<name>_angle_rad`, "
     "`pitch_link_<name>_{tension_N,command_rad}`, `aero_*`, the blade's `hub_load_{fx..mz}` and the rotor's "
     "`rotor_{fx..mz}` (N, N m)"),
)

_UNITS = {"m": "m", "rad": "rad", "N": "N", "N m": MOMENT_UNIT, "W": "W", "m/s": "m_per_s", "": ""}


def column_stem(name: str) -> str:
    """Column stem of a periodic-state quantity (``rotor_outputs`` names):
    ``tip/blade/z`` -> ``tip_blade_uz_m``, ``flap/blade`` -> ``flap_blade_rad``,
    ``rotor/mx`` -> ``rotor_mx_Nm``, ``aero/induced_velocity`` ->
    ``aero_induced_velocity_m_per_s``."""
    from ..analyses.rotor_outputs import unit

    parts = name.split("/")
    if parts[0] == "tip":
        parts[-1] = "u" + parts[-1]
    u = _UNITS[unit(name)]
    return "_".join(parts) + (f"_{u}" if u else "")


def trim_scalars(tr, harmonics: int) -> dict:
    """The row of a ``TrimSolution`` (module docstring)."""
    sol = tr.periodic
    out = sol.outputs
    row = {"converged": True, **dict(zip(("theta0_rad", "theta1c_rad", "theta1s_rad"), map(float, tr.controls)))}
    row.update({k: float(v) for k, v in out.summary().items() if k not in ("blades", "flap_beam")})
    row.update(periodicity_error=float(sol.report.periodicity_error), trim_iterations=int(tr.iterations),
               periodic_solves=int(tr.periodic_solves), revolutions=int(tr.revolutions))
    for i, name in enumerate(out.names):
        stem = column_stem(name)
        row[f"{stem}_mean"] = float(out.cos[i, 0])
        for n in range(1, harmonics + 1):
            row[f"{stem}_{n}p"] = float(math.hypot(out.cos[i, n], out.sin[i, n]))
    return row


def run_trim(task: dict, files: dict, model) -> tuple[dict, str]:
    """The case ``task`` of analysis type ``trim`` (``case.run_case``);
    ``model(task)``: its ``(config, system, inputs, static options)``.
    Returns (row, error): a trim that cannot meet its targets is its one
    line, with the row of how far it got."""
    from ..analyses.periodic import FlightCondition, PeriodicOptions
    from ..analyses.trim import TrimError, TrimOptions, TrimTarget, solve_trim
    from .case import _json

    a = task["analysis"]
    cfg, system, _, static_options = model(task)
    speed = a["rotor_speed"] or cfg.data["rotor"]["nominal_speed"]
    if not speed > 0:
        return {"converged": False}, "trim needs a rotor speed > 0 (analysis.rotor_speed or rotor.nominal_speed)"
    if not system.has_aerodynamics or not system.pitch_links:
        return {"converged": False}, "trim needs a model with pitch_links and an aerodynamics block"
    cond = FlightCondition.from_advance_ratio(speed, a["advance_ratio"], system.rotor_radius, a["climb_ratio"],
                                              collective=a["collective"], cyclic_cos=a["cyclic_cos"],
                                              cyclic_sin=a["cyclic_sin"])
    target = TrimTarget(thrust=a["thrust"], thrust_coefficient=a["thrust_coefficient"],
                        flapping=None if a["flapping"] is None else tuple(a["flapping"]),
                        hub_moments=None if a["hub_moments"] is None else tuple(a["hub_moments"]))
    options = TrimOptions(max_iterations=a["max_iterations"],
                          periodic=PeriodicOptions(steps_per_revolution=a["steps_per_revolution"],
                                                   harmonics=a["harmonics"]))
    try:
        tr = solve_trim(system, cond, target, options, static_options)
    except TrimError as exc:
        return {"converged": False}, f"trim failed: {exc}"
    files["result.json"] = _json({"case": task["case"], "model": cfg.name, "analysis": a,
                                  "overrides": task["overrides"], **tr.to_dict()})
    return trim_scalars(tr, a["harmonics"]), ""
