"""Time-stepping benchmark (issues 4 and 9).

BO-105/BMR model (config/bo105_bmr.yaml) at 425 RPM, azimuth step 1 degree
(dt = 2 pi / Omega / 360 = 0.392 ms), starting from the steady state, with a
tip force varying at 1/rev and 2/rev (Fz = 100 + 60 sin psi + 30 sin 2 psi N),
the kind of azimuthal loading a rotor sees.  One revolution of warm-up, then
five timed.  Reports steps/s and the real-time factor on one core for the
default (checked, tolerance 1e-8) and the real-time setting (predicted,
tolerance 1e-7), each through ``Integrator.step`` (one Python call per step,
loads as PointLoad lists) and through ``Integrator.run`` in batches of 25
steps (the node's batch: one 100 Hz publish period; the tip force given per
step as ``load_values``); the cost of the parts of a step; the accuracy of
each setting against a dt/8, tolerance 1e-12 reference over one revolution;
and how the cost per step grows with the number of elements (a rotating
BO-105-like blade, 10 -> 160).
"""
from __future__ import annotations

import statistics
import sys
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
NODE = TimeOptions(rho_inf=0.5, tolerance=1e-6, convergence="predicted")    # the node's defaults
DT = 2 * np.pi / OMEGA / 360            # 1 degree of azimuth


def tip_load(beam: str, point: int, t: float) -> list[PointLoad]:
    psi = OMEGA * t
    return [PointLoad(beam, point, np.array([0.0, 0.0, 100.0 + 60.0 * np.sin(psi) + 30.0 * np.sin(2 * psi)]))]


def tip_values(t0: float, n: int, dt: float = DT) -> np.ndarray:
    """The tip force of ``tip_load`` at the end of each of n steps, (n, 1, 6)."""
    psi = OMEGA * (t0 + dt * np.arange(1, n + 1))
    v = np.zeros((n, 1, 6))
    v[:, 0, 2] = 100.0 + 60.0 * np.sin(psi) + 30.0 * np.sin(2 * psi)
    return v


def _run(system, beam, point, options, static_options=None, revs=5, repeats=3, batch=0):
    """Best of ``repeats``; ``batch`` > 0 steps through ``Integrator.run`` in
    batches of that many steps, 0 through ``Integrator.step``."""
    kw = {} if static_options is None else {"static_options": static_options}
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load(beam, point, 0.0), **kw)
    best = None
    for _ in range(repeats):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=options)
        for k in range(360):                       # warm-up revolution
            integ.step(DT, loads=tip_load(beam, point, (k + 1) * DT))
        n = 360 * revs
        its = fac = 0
        t0, c0 = time.perf_counter(), time.thread_time()
        if batch:
            for _ in range(n // batch):
                rep = integ.run(DT, batch, load_values=tip_values(integ.t, batch))
                its += rep.iterations
                fac += rep.factorizations
        else:
            for k in range(n):
                rep = integ.step(DT, loads=tip_load(beam, point, integ.t + DT))
                its += rep.iterations
                fac += rep.factorizations
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        row = {"us_per_step": wall / n * 1e6, "cpu_us_per_step": cpu / n * 1e6, "steps_per_s": n / wall,
               "real_time_factor": n * DT / wall,
               "iterations_per_step": its / n, "factorizations": fac}
        if best is None or row["us_per_step"] < best["us_per_step"]:
            best = row
    return best


def run_rotor() -> list[dict]:
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    rows = []
    for name, opts in (("checked, tol 1e-8 (default)", TimeOptions(tolerance=1e-8)),
                       ("predicted, tol 1e-7", TimeOptions(tolerance=1e-7, convergence="predicted")),
                       ("the node's: rho_inf 0.5, predicted, tol 1e-6 (real time)", NODE),
                       ("predicted, tol 1e-7, constant-rate predictor",
                        TimeOptions(tolerance=1e-7, convergence="predicted", predictor="constant"))):
        for batch in (0, 25):
            r = _run(system, "blade", 20, opts, static_options, batch=batch)
            how = f"run() x {batch}" if batch else "step()"
            rows.append({"case": f"bo105_bmr, {system.n} unknowns, {name}, {how}", **r})
    return rows


def run_accuracy() -> list[dict]:
    """Tip displacement (m) and clevis force errors (relative) after one
    revolution against a dt/8, tolerance 1e-12 reference (time-step plus
    Newton error) and against tolerance 1e-12 at the same dt (Newton error
    alone)."""
    from bearingless_ros.analyses.results import beam_results, clevis_loads
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0),
                                  static_options=static_options)

    def final(options, dt):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=options)
        n = int(round(360 * DT / dt))
        for _ in range(n // 40):
            integ.run(dt, 40, load_values=tip_values(integ.t, 40, dt))
        st = system.point_states(integ.x, integ.q_ref)
        tip = beam_results(system, integ.x, integ.q_ref, st)["blade"].points[-1]
        cl = {k: v.force for c in clevis_loads(system, integ.x, integ.q_ref, st).values() for k, v in c.items()}
        return tip, cl

    refs = {}
    rows = []
    for name, opts in (("checked, tol 1e-8", TimeOptions(tolerance=1e-8)),
                       ("predicted, tol 1e-7", TimeOptions(tolerance=1e-7, convergence="predicted")),
                       ("the node's: rho_inf 0.5, predicted, tol 1e-6", NODE)):
        if opts.rho_inf not in refs:             # references with the same numerical dissipation
            refs[opts.rho_inf] = (final(TimeOptions(rho_inf=opts.rho_inf, tolerance=1e-12), DT / 8),
                                  final(TimeOptions(rho_inf=opts.rho_inf, tolerance=1e-12), DT))
        fine, same = refs[opts.rho_inf]
        tip, cl = final(opts, DT)
        row = {"case": name}
        for ref_name, (rt, rc) in (("vs dt/8", fine), ("Newton only", same)):
            row[f"tip_error_m ({ref_name})"] = float(np.linalg.norm(tip - rt))
            for k in ("flexbeam_1", "torque_tube", "blade"):
                row[f"clevis_{k}_rel ({ref_name})"] = float(np.linalg.norm(cl[k] - rc[k]) / np.linalg.norm(rc[k]))
        rows.append(row)
    return rows


def run_ringing() -> list[dict]:
    """A stack takes over the loads: from the steady state with the model's
    100 N tip load the tip load drops to 5 N at once and the undamped blade
    rings (what the realtime bench's stack does).  One revolution at the
    node's rho_inf 0.5: cost per step, corrections, refreshes, and the
    errors against a dt/8, tolerance 1e-12 reference and against tolerance
    1e-12 at the same dt (Newton error alone)."""
    from bearingless_ros.analyses.results import beam_results, clevis_loads
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    tip = system.beams[system.beam_index["blade"]].n_elements
    start = [PointLoad("blade", tip, np.array([0.0, 0.0, 100.0]))]
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=start, static_options=static_options)

    def final(options, dt):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=start, options=options)
        n = int(round(360 * DT / dt))
        chunk = 25 * max(1, int(round(DT / dt)))
        its = fac = 0
        c0 = time.thread_time()
        for _ in range(n // chunk):
            rep = integ.run(dt, chunk, loads=[PointLoad("blade", tip, np.array([0.0, 0.0, 5.0]))])
            its += rep.iterations
            fac += rep.factorizations
        cpu = time.thread_time() - c0
        st = system.point_states(integ.x, integ.q_ref)
        tp = beam_results(system, integ.x, integ.q_ref, st)["blade"].points[-1]
        cl = {k: v.force for c in clevis_loads(system, integ.x, integ.q_ref, st).values()
              for k, v in c.items()}["torque_tube"]
        return tp, cl, its / n, fac, cpu / n * 1e6

    fine = final(TimeOptions(rho_inf=0.5, tolerance=1e-12), DT / 8)
    same = final(TimeOptions(rho_inf=0.5, tolerance=1e-12), DT)
    rows = []
    for tol in (1e-7, 1e-6):
        tp, cl, its, fac, us = final(TimeOptions(rho_inf=0.5, tolerance=tol, convergence="predicted"), DT)
        rows.append({"case": f"ringing blade, rho_inf 0.5, predicted, tol {tol:g}", "cpu_us_per_step": us,
                     "iterations_per_step": its, "factorizations": fac,
                     "tip_error_m (vs dt/8)": float(np.linalg.norm(tp - fine[0])),
                     "tip_error_m (Newton only)": float(np.linalg.norm(tp - same[0])),
                     "clevis_torque_tube_rel (vs dt/8)": float(np.linalg.norm(cl - fine[1]) / np.linalg.norm(fine[1])),
                     "clevis_torque_tube_rel (Newton only)": float(np.linalg.norm(cl - same[1]) / np.linalg.norm(same[1]))})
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
    keep = system.jacobian_support()

    def factor():                                 # as the integrator factors (its chosen ordering)
        return SparseLU(M, first=system.momentum_pairs if ordering[0] else None, permc_spec=ordering[1], keep=keep)
    best = SparseLU.sparsest(M, first=system.momentum_pairs, keep=keep)
    ordering = best.ordering
    t_fac = common.timeit(factor, repeat=30)
    lu, slu = factor(), splu(M, permc_spec="COLAMD")
    whole = SparseLU(M)
    from bearingless_ros.analyses.sparse_lu import coo_to_permuted
    work = np.zeros(system.nnz)

    def refresh():
        system.residual(x, xd, inp, q, True)
        coo_to_permuted(vx, vxd, 0.55, 2800.0, system._coo_to_csc, system._entry_scale, lu.b_from_a, work, lu.b_data)
        lu.refactor(lu.b_data)
    t_ref = common.timeit(refresh, repeat=100)
    b = np.random.default_rng(0).normal(size=system.n)
    t_sol = common.timeit(lambda: lu.solve(b), repeat=1000)
    t_slu = common.timeit(lambda: slu.solve(b), repeat=1000)
    return {"residual_us": t_res["median"] * 1e6, "residual_and_jacobian_us": t_jac["median"] * 1e6,
            "factorize_ms (SuperLU + structure)": t_fac["median"] * 1e3,
            "refresh_us (Jacobian + in-place refactorisation)": t_ref["median"] * 1e6, "solve_compiled_us": t_sol["median"] * 1e6,
            "solve_superlu_us": t_slu["median"] * 1e6, "nnz_LU": lu.nnz,
            "nnz_LU (COLAMD on the whole pattern, as before)": whole.nnz,
            "ordering (momenta first, permc_spec)": str(ordering), "nnz_matrix": M.nnz,
            "nnz_matrix_identically_nonzero": int(keep.sum())}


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


def run_probe() -> float:
    """The machine's speed now, on the node's own work: median wall time per
    step (us) of the BO-105/BMR blade at the node's settings, ``run() x 24``,
    five rounds of one revolution after a warm-up revolution (one core; about
    3 s with the kernels cached).  Other benchmarks print it before and after
    their runs (``common.speed_probe``): this VM's speed moves by up to ~1.5x
    within minutes, and a figure is read against the probe of its own run."""
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0), static_options=static_options)
    integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=NODE)
    times = []
    for r in range(6):
        t0 = time.perf_counter()
        for _ in range(360 // 24):
            integ.run(DT, 24, load_values=tip_values(integ.t, 24))
        if r:
            times.append((time.perf_counter() - t0) / 360 * 1e6)
    return statistics.median(times)


if __name__ == "__main__":
    common.pin_to_one_core()
    if sys.argv[1:] == ["--probe"]:
        print(f"PROBE {run_probe():.3f}")
        sys.exit(0)
    print(common.machine())
    print(f"dt = {DT * 1e3:.4f} ms (1 deg azimuth at {OMEGA} rad/s)")
    common.print_rows(run_rotor())
    print("accuracy after one revolution (bo105_bmr):")
    common.print_rows(run_accuracy())
    print("a ringing blade (the stack replaced the model's tip load):")
    common.print_rows(run_ringing())
    print("parts of a step (bo105_bmr):")
    common.print_values(run_parts())
    common.print_rows(run_scaling())
