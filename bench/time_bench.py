"""Time-stepping benchmark (issue 4).

BO-105/BMR model (config/bo105_bmr.yaml) at 425 RPM, azimuth step 1 degree
(dt = 2 pi / Omega / 360 = 0.392 ms), starting from the steady state, with a
tip force varying at 1/rev and 2/rev (Fz = 100 + 60 sin psi + 30 sin 2 psi N),
the kind of azimuthal loading a rotor sees.  One revolution of warm-up, then
five timed.  Reports steps/s and the real-time factor on one core for the
default (checked, tolerance 1e-8) and the real-time setting (predicted,
tolerance 1e-7), the cost of the parts of a step, and how the cost per step
grows with the number of elements (a rotating BO-105-like blade, 10 -> 160).
"""
from __future__ import annotations

import time

import common
import numpy as np

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Joint, PointRef
from bearingless_ros.mechanics.system import Inputs, StructuralSystem
from conftest import straight_beam

OMEGA = 44.506                          # rad/s (425 RPM)
DT = 2 * np.pi / OMEGA / 360            # 1 degree of azimuth


def tip_load(beam: str, point: int, t: float) -> list[PointLoad]:
    psi = OMEGA * t
    return [PointLoad(beam, point, np.array([0.0, 0.0, 100.0 + 60.0 * np.sin(psi) + 30.0 * np.sin(2 * psi)]))]


def _run(system, beam, point, options, static_options=None, revs=5, repeats=3):
    kw = {} if static_options is None else {"static_options": static_options}
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load(beam, point, 0.0), **kw)
    best = None
    for _ in range(repeats):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=options)
        for k in range(360):                       # warm-up revolution
            integ.step(DT, loads=tip_load(beam, point, (k + 1) * DT))
        n = 360 * revs
        its = fac = 0
        t0 = time.perf_counter()
        for k in range(n):
            rep = integ.step(DT, loads=tip_load(beam, point, integ.t + DT))
            its += rep.iterations
            fac += rep.factorizations
        wall = time.perf_counter() - t0
        row = {"us_per_step": wall / n * 1e6, "steps_per_s": n / wall, "real_time_factor": n * DT / wall,
               "iterations_per_step": its / n, "factorizations": fac}
        if best is None or row["us_per_step"] < best["us_per_step"]:
            best = row
    return best


def run_rotor() -> list[dict]:
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    rows = []
    for name, opts in (("checked, tol 1e-8 (default)", TimeOptions(tolerance=1e-8)),
                       ("predicted, tol 1e-7 (real time)", TimeOptions(tolerance=1e-7, convergence="predicted"))):
        r = _run(system, "blade", 20, opts, static_options)
        rows.append({"case": f"bo105_bmr, {system.n} unknowns, {name}", **r})
    return rows


def run_parts() -> dict:
    """Cost of one residual evaluation, one Jacobian + factorisation, one solve."""
    from scipy.sparse.linalg import splu

    from bearingless_ros.analyses.sparse_lu import SparseLU
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    integ = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0), static_options=static_options)
    x, xd, q = integ.x, integ.xdot, integ.q_ref
    inp = Inputs(OMEGA)
    t_res = common.timeit(lambda: system.residual(x, xd, inp, q, False), repeat=500)
    t_jac = common.timeit(lambda: system.residual(x, xd, inp, q, True), repeat=200)
    _, vx, vxd = system.residual(x, xd, inp, q, True)
    M = system.csc(0.55 * vx + 2800.0 * vxd)
    t_fac = common.timeit(lambda: SparseLU(M), repeat=30)
    lu, slu = SparseLU(M), splu(M, permc_spec="COLAMD")
    b = np.random.default_rng(0).normal(size=system.n)
    t_sol = common.timeit(lambda: lu.solve(b), repeat=1000)
    t_slu = common.timeit(lambda: slu.solve(b), repeat=1000)
    return {"residual_us": t_res["median"] * 1e6, "residual_and_jacobian_us": t_jac["median"] * 1e6,
            "factorize_ms": t_fac["median"] * 1e3, "solve_compiled_us": t_sol["median"] * 1e6,
            "solve_superlu_us": t_slu["median"] * 1e6, "nnz_LU": lu.nnz, "nnz_matrix": M.nnz}


def run_scaling() -> list[dict]:
    """A rotating BO-105-like blade (R = 4.9 m, root on the axis, cantilevered),
    N elements, same load and step."""
    rows = []
    for n in (10, 20, 40, 80, 160):
        b = straight_beam("blade", length=4.9, elements=n, EA=1e8, GA=2e7, EI=1.3e4, EI_lag=3.2e5, GJ=1.6e4,
                          mass=6.5, i22=0.002, i33=0.043)
        system = StructuralSystem([b], [Joint("hub/blade", PointRef("blade", 0), role="hub")])
        r = _run(system, "blade", n, TimeOptions(tolerance=1e-8), revs=2, repeats=2)
        rows.append({"case": f"rotating blade, {n} elements ({system.n} unknowns)", **r,
                     "us_per_step_per_element": r["us_per_step"] / n})
    return rows


if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    print(f"dt = {DT * 1e3:.4f} ms (1 deg azimuth at {OMEGA} rad/s)")
    common.print_rows(run_rotor())
    print("parts of a step (bo105_bmr):")
    common.print_values(run_parts())
    common.print_rows(run_scaling())
