"""Cost of the built-in aerodynamics (issue 13; goal: <= 20 % of a time step).

BO-105/BMR model (config/bo105_bmr.yaml, representative air block: 20
aerodynamic elements and the momentum-inflow unknown) against the same
model with the air switched off (``aerodynamics: {enabled: false}``), at
425 RPM, dt = 1 degree of azimuth, the time bench's 1/rev + 2/rev tip force:

* the compiled assembly alone (``assembly.assemble``, residual + exact
  Jacobian, and residual only): what the air-load terms and the inflow row
  add to each evaluation;
* the time step end to end at the node's settings (``Integrator.run`` in
  batches of 25): cost per step, Newton corrections per step, refreshes.
  With air the blade is damped, so the dynamics differ too; the assembly
  figures isolate the terms' own cost.

Single thread, best of three; the machine may be shared (say so when
quoting).  ``python bench/aero_bench.py``.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import common
import numpy as np

from bearingless_ros.analyses.dynamics import Integrator
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics import assembly as asm
from bearingless_ros.mechanics.system import Inputs
from time_bench import DT, NODE, OMEGA, tip_load, tip_values


def _systems():
    cfg = common.ROOT / "config" / "bo105_bmr.yaml"
    with tempfile.TemporaryDirectory() as d:
        off = Path(d) / "noair.yaml"
        off.write_text(f"extends: {cfg}\naerodynamics: {{enabled: false}}\n")
        frozen = Path(d) / "frozen.yaml"
        frozen.write_text(f"extends: {cfg}\naerodynamics: {{inflow: none}}\n")
        return {"with air": build_system(load_config(cfg)), "without air": build_system(load_config(off)),
                "air, no inflow unknown": build_system(load_config(frozen))}


def _assembly_us(system, base, want: bool) -> float:
    res, jx, jxd, xe, xde = system.work_arrays()
    R0 = system.chart_matrix(base.q_ref)
    r = np.empty(system.n)
    P = system.packed
    hub = np.zeros((3, 3))
    system.residual(base.x, base.xdot, base.inputs, base.q_ref, True)   # air parameters, pattern

    def once():
        asm.assemble(base.x, base.xdot, OMEGA, 1.0, R0, base.q_ref, want, P, res, jx, jxd, xe, xde, r,
                     system._vals_x, system._vals_xd, hub)
    t = common.timeit(lambda: [once() for _ in range(200)], repeat=15, warmup=2)
    return t["min"] / 200 * 1e6


def _steps(system, static_options, revs=3, repeats=3) -> dict:
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0),
                                  static_options=static_options)
    best = None
    for _ in range(repeats):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=NODE)
        for _ in range(360 // 25):
            integ.run(DT, 25, load_values=tip_values(integ.t, 25))
        n = (360 * revs // 25) * 25
        its = fac = 0
        t0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(n // 25):
            rep = integ.run(DT, 25, load_values=tip_values(integ.t, 25))
            its += rep.iterations
            fac += rep.factorizations
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        row = {"us_per_step": wall / n * 1e6, "cpu_us_per_step": cpu / n * 1e6,
               "corrections_per_step": its / n, "refreshes": fac}
        if best is None or row["cpu_us_per_step"] < best["cpu_us_per_step"]:
            best = row
    return best, base


def main() -> None:
    common.pin_to_one_core()
    print(common.machine())
    out = {}
    for name, (system, _, static_options) in _systems().items():
        steps, base = _steps(system, static_options)
        out[name] = {"unknowns": system.n, **steps,
                     "assemble_jacobian_us": _assembly_us(system, base, True),
                     "assemble_residual_us": _assembly_us(system, base, False)}
    for name, row in out.items():
        print(f"{name:22s} " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                          for k, v in row.items()))
    a, b = out["with air"], out["without air"]
    for k in ("assemble_jacobian_us", "assemble_residual_us"):
        print(f"air terms in {k[:-3]}: +{a[k] - b[k]:.1f} us ({(a[k] - b[k]) / b[k] * 100:.0f} % of the evaluation)")
    d = a["cpu_us_per_step"] - b["cpu_us_per_step"]
    share = (a["assemble_residual_us"] - b["assemble_residual_us"]) * a["corrections_per_step"]
    print(f"time step: {b['cpu_us_per_step']:.1f} -> {a['cpu_us_per_step']:.1f} us CPU "
          f"({d / b['cpu_us_per_step'] * 100:+.0f} %); "
          f"the air terms' own share of a step with air (residual evaluations x their added cost): "
          f"{share:.1f} us = {share / a['cpu_us_per_step'] * 100:.0f} %")


if __name__ == "__main__":
    main()
