"""Static-solve benchmark: cantilever elastica at lambda = P L^2 / EI = 1.

Times ``solve_static`` on a built system (warm JIT), 20 and 40 elements,
and breaks one Newton iteration into its parts.  Goal (issue 2): a
20-element nonlinear static solve in under 15 ms on one core.
"""
from __future__ import annotations

import common  # noqa: F401  (sets threads, paths)
import numpy as np
from scipy.sparse.linalg import splu

from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.system import Inputs
from testkit import cantilever, straight_beam


def run() -> list[dict]:
    rows = []
    for n in (20, 40):
        system = cantilever(straight_beam(elements=n, EA=1e6, GA=1e6, EI=1.0), tip_force=(0, 0, 1.0))
        sol = solve_static(system)
        t = common.timeit(lambda: solve_static(system), repeat=40)
        x = sol.x
        xd = np.zeros_like(x)
        q = sol.q_ref
        t_res = common.timeit(lambda: system.residual(x, xd, Inputs(), q, False), repeat=200)
        t_jac = common.timeit(lambda: system.residual(x, xd, Inputs(), q, True), repeat=200)
        _, vx, _ = system.residual(x, xd, Inputs(), q, True)
        t_csc = common.timeit(lambda: system.csc(vx), repeat=200)
        J = system.csc(vx)
        t_lu = common.timeit(lambda: splu(J, permc_spec="COLAMD"), repeat=100)
        lu = splu(J, permc_spec="COLAMD")
        b = np.ones(system.n)
        t_solve = common.timeit(lambda: lu.solve(b), repeat=200)
        rows.append({
            "case": f"cantilever lambda=1, {n} elements ({system.n} unknowns)",
            "solve_ms": t["median"] * 1e3,
            "solve_min_ms": t["min"] * 1e3,
            "iterations": sol.report.iterations,
            "residual_us": t_res["median"] * 1e6,
            "residual_jacobian_us": t_jac["median"] * 1e6,
            "assemble_csc_us": t_csc["median"] * 1e6,
            "factorize_us": t_lu["median"] * 1e6,
            "back_substitute_us": t_solve["median"] * 1e6,
        })
    return rows


def run_rotor() -> list[dict]:
    """Static solve of config/bo105_bmr.yaml (and the snubber variant), non-rotating
    and at the nominal 425 RPM."""
    from bearingless_ros.configuration.model_config import build_system, load_config
    rows = []
    for name in ("bo105_bmr", "bo105_bmr_snubber"):
        system, inputs, options = build_system(load_config(common.ROOT / "config" / f"{name}.yaml"))
        for omega in (0.0, 44.506):
            inp = Inputs(rotor_speed=omega)
            sol = solve_static(system, inp, options)
            t = common.timeit(lambda: solve_static(system, inp, options), repeat=20)
            rows.append({"case": f"{name} at {omega:g} rad/s ({system.n} unknowns, "
                                 f"{system.n_elements} elements)",
                         "solve_ms": t["median"] * 1e3, "iterations": sol.report.iterations,
                         "load_steps": sol.report.load_steps})
    return rows




if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    common.print_rows(run())
    common.print_rows(run_rotor())
