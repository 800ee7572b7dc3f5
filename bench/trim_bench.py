"""Trim of the BO-105 rotor and what a periodic solve saves (issue 28).

``config/bo105_rotor.yaml`` (four BO-105/BMR blades) at 425 RPM, mu = 0.2,
C_T = 0.005, zero first-harmonic tip flapping (wind-tunnel trim), one
degree of azimuth per step.  One blade is trimmed: with the hub motion
prescribed and the momentum inflow per blade, the four blades are
identical and independent, so each one's periodic state is this one's at
its own azimuth (docs/aeromechanics.md).

Figures: the trim's wall time, iterations, periodic solves and the
revolutions they integrated (nonlinear) and linearised (GMRES); one
periodic solve at the trimmed controls from the steady state (as the
``periodic`` command makes it), its wall time against one revolution of
time integration, and the revolutions a time run from the same start needs
to reach the same periodicity error (run until it does, at most
``--max-revolutions``; past that, extrapolated at the leading Floquet
multiplier, the decay per revolution a time run ends with).

``--node`` times the node's ``initial_state: trim`` instead: the trim on
the node's step (3.92e-4 s: 360 steps per revolution) and rho_inf 0.5,
then the 4-blade runtime started in it.  ``--inflow-coupling rotor`` trims
(also with ``--node``) with one rotor inflow (its periodic solves iterate it from the blades at
their azimuths, analyses/periodic_inflow.py); ``--trim-only`` stops after
the trim.

Single thread; the machine may be shared (say so when quoting).
``python bench/trim_bench.py [--steps N] [--max-revolutions K] [--node]
[--inflow-coupling blade|rotor] [--trim-only]``.
"""
from __future__ import annotations

import argparse
import math
import time

import common
import numpy as np

from bearingless_ros.analyses.dynamics import Integrator
from bearingless_ros.analyses.periodic import FlightCondition, PeriodicOptions, Revolution, solve_periodic
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.analyses.trim import TrimOptions, TrimTarget, solve_trim
from bearingless_ros.configuration.model_config import build_system, load_config

OMEGA, MU, CT = 44.506, 0.2, 0.005


def _config(coupling: str = "blade"):
    """``config/bo105_rotor.yaml``, with ``aerodynamics.inflow_coupling`` ``coupling``."""
    path = common.ROOT / "config" / "bo105_rotor.yaml"
    if coupling == "blade":
        return load_config(path)
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "bo105_rotor_inflow.yaml"
        p.write_text(f"extends: {path}\naerodynamics:\n  inflow_coupling: {coupling}\n")
        return load_config(p)


def run(steps: int = 360, max_revolutions: int = 150, coupling: str = "blade", trim_only: bool = False) -> dict:
    cfg = _config(coupling)
    system, _, static_options = build_system(cfg)
    popt = PeriodicOptions(steps_per_revolution=steps)
    cond = FlightCondition.from_advance_ratio(OMEGA, MU, system.rotor_radius)
    out = {"model": f"{cfg.name} ({cfg.n_blades} blades; one blade trimmed), {system.n} unknowns, "
                    f"inflow_coupling {coupling}",
           "condition": f"{OMEGA} rad/s, mu {MU}, C_T {CT}, zero 1P flapping, {steps} steps/rev"}

    def progress(c, g, sol):
        print(f"  controls {np.degrees(c).round(4)} deg, scaled errors {g}, {sol.report.iterations} Newton its, "
              f"{sol.report.wall_time:.1f} s", flush=True)
    t0 = time.perf_counter()
    tr = solve_trim(system, cond, TrimTarget(thrust_coefficient=CT), TrimOptions(periodic=popt), static_options,
                    progress)
    out["trim wall time (s)"] = time.perf_counter() - t0
    out["trim iterations"] = tr.iterations
    out["periodic solves"] = tr.periodic_solves
    out["revolutions integrated / linearised"] = f"{tr.revolutions} / {tr.linear_revolutions}"
    out["controls (deg)"] = np.degrees(tr.controls).round(4).tolist()
    out["achieved"] = [f"{q} {a:.6g} (target {w:.6g})" for q, w, a, _ in tr.table()]
    if trim_only:
        out["trimmed periodic state"] = tr.periodic.report.summary()
        return out

    # one periodic solve at the trimmed controls from the steady state, as the `periodic` command does
    trimmed = cond.with_controls(tr.controls)
    t0 = time.perf_counter()
    sol = solve_periodic(system, trimmed, replace_floquet(popt, 6), static_options=static_options)
    out["periodic solve from the steady state (s)"] = time.perf_counter() - t0
    out["  its report"] = sol.report.summary()
    out["  leading Floquet multipliers |mu|"] = np.abs(sol.report.floquet_multipliers).round(4).tolist()
    st = solve_static(system, trimmed.inputs_at(0.0), static_options)
    q = system.full_chart(st.q_ref).copy()
    t0 = time.perf_counter()
    Revolution(system, trimmed, st.x, np.zeros(system.n), q, system.point_loads, popt)
    out["one revolution of time integration (s)"] = time.perf_counter() - t0

    # the time run it replaces: from the same start until the same periodicity error
    w = np.concatenate([system.col_scale, system.col_scale * OMEGA])
    z_star = np.concatenate([sol.x0, sol.xdot0]) / w
    integ = Integrator(system, st.x, np.zeros(system.n), q, trimmed.inputs_at(0.0), system.point_loads, 0.0,
                       popt.time)
    dt = trimmed.period / steps
    errors = []
    t0 = time.perf_counter()
    for k in range(max_revolutions):
        integ.run(dt, steps)
        e = float(np.linalg.norm(np.concatenate([integ.x, integ.xdot]) / w - z_star) / np.linalg.norm(z_star))
        errors.append(e)
        if e <= popt.tolerance:
            break
    wall = time.perf_counter() - t0
    if errors[-1] <= popt.tolerance:
        out["time run to the same periodicity error"] = f"{len(errors)} revolutions, {wall:.1f} s"
    else:
        lead = float(np.abs(sol.report.floquet_multipliers).max())
        more = math.log(popt.tolerance / errors[-1]) / math.log(lead) if lead < 1 else float("inf")
        rate = (errors[-1] / errors[-11]) ** 0.1 if len(errors) > 10 else float("nan")
        out["time run to the same periodicity error"] = (
            f"{len(errors)} revolutions reach {errors[-1]:.2e} ({wall:.1f} s, the last ten {rate:.4f} per "
            f"revolution); at the leading Floquet multiplier {lead:.4f} about {len(errors) + more:.0f} in all")
    out["time run error after 1, 10, 50 revolutions"] = [f"{errors[i]:.2e}" for i in (0, 9, 49) if i < len(errors)]
    return out


def run_node_start(dt: float = 3.92e-4, coupling: str = "blade") -> dict:
    """The node's ``initial_state: trim`` on the same rotor and flight: the
    trim on the node's step and rho_inf (``solve_start_trim``), then the
    4-blade runtime started in it (``RotorRuntime.start_periodic``: one
    revolution integrated for the blades' azimuths); ``coupling``: the
    ``inflow_coupling``."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.rotor import RotorRuntime
    from bearingless_ros.rotor.periodic_start import solve_start_trim

    cfg = _config(coupling)
    system, _, static_options = build_system(cfg)
    cond = FlightCondition.from_advance_ratio(OMEGA, MU, system.rotor_radius)
    options = TimeOptions(rho_inf=0.5, tolerance=1e-6, convergence="predicted")      # the node's defaults
    t0 = time.perf_counter()
    tr = solve_start_trim(system, cond, TrimTarget(thrust_coefficient=CT), dt, cfg.n_blades, options,
                          static_options, control_limit=0.35)
    out = {"node start: trim wall time (s)": time.perf_counter() - t0,
           "node start: iterations, periodic solves": f"{tr.iterations}, {tr.periodic_solves}",
           "node start: steps per revolution": tr.periodic.options.steps_per_revolution,
           "node start: controls (deg)": np.degrees(tr.controls).round(4).tolist()}
    with RotorRuntime.from_config(cfg, dt, initial_speed=OMEGA, options=options) as rt:
        t0 = time.perf_counter()
        rt.start_periodic(tr.periodic)
        out["node start: start_periodic, 4 blades (s)"] = time.perf_counter() - t0
    return out


def replace_floquet(options: PeriodicOptions, k: int) -> PeriodicOptions:
    from dataclasses import replace
    return replace(options, floquet=k)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=360)
    ap.add_argument("--max-revolutions", type=int, default=150)
    ap.add_argument("--node", action="store_true", help="time the node's trimmed start instead "
                                                        "(initial_state: trim, the node's default step)")
    ap.add_argument("--inflow-coupling", choices=("blade", "rotor"), default="blade")
    ap.add_argument("--trim-only", action="store_true", help="stop after the trim")
    a = ap.parse_args()
    common.pin_to_one_core()
    print(common.machine())
    common.print_values(run_node_start(coupling=a.inflow_coupling) if a.node else run(a.steps, a.max_revolutions, a.inflow_coupling,
                                                             a.trim_only))
