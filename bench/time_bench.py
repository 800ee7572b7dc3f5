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

Options: ``--probe`` (the machine's speed now, ``run_probe``), ``--split``
(where a step's time goes, ``run_split``), ``--residual`` and ``--cpu``
(one residual evaluation; CPU time per step of ``run() x 24`` and
``step()``): the last two use only what the branch start cb73de2 had, so
that an A/B runs this script in both trees.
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
from testkit import straight_beam
from numba import njit

from bearingless_ros.analyses.sparse_lu import lu_solve, refactor
from bearingless_ros.mechanics.assembly import assemble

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


@njit(cache=True)
def _repeat_assemble(m, x, xd, omega, R0, q, want, P, res, jx, jxd, xe, xde, r, vx, vxd, hub):
    for _ in range(m):
        assemble(x, xd, omega, 1.0, R0, q, want, P, res, jx, jxd, xe, xde, r, vx, vxd, hub)


@njit(cache=True)
def _repeat_solve(m, Lp, Li, Lx, Up, Ui, Ux, Ud, pr, pc, b, out, z):
    for _ in range(m):
        lu_solve(Lp, Li, Lx, Up, Ui, Ux, Ud, pr, pc, b, out, z)


@njit(cache=True)
def _repeat_refactor(m, Bp, Bi, Bx, Lp, Li, Lx, Up, Ui, Ux, Ud, w):
    for _ in range(m):
        refactor(Bp, Bi, Bx, Lp, Li, Lx, Up, Ui, Ux, Ud, w, 1e-12)


def run_split(revs: int = 3) -> dict:
    """Where a step's time goes at the node's settings (``run() x 24``, the
    probe's path): CPU time per step, and the part of it spent in residual
    evaluations, triangular solves and refreshes of the Newton matrix
    (counts per step from the compiled runner times the cost of one, timed
    in compiled loops), the rest of the compiled runner (predictor, updates,
    the loops around them), the call into it (argument unboxing, measured
    with nothing to do) and Python around it (``run``: loads, boundary
    values, bookkeeping; the remainder)."""
    import bearingless_ros.analyses.newton_matrix as nm
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0), static_options=static_options)
    integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=NODE)
    for _ in range(360 // 24):                      # warm-up revolution
        integ.run(DT, 24, load_values=tip_values(integ.t, 24))
    inside = [0.0]
    args = {}
    kernel = nm._ga_run

    def timed(*a):
        args["a"] = a
        t0 = time.thread_time()
        out = kernel(*a)
        inside[0] += time.thread_time() - t0
        return out
    nm._ga_run = timed
    try:
        n = 360 * revs
        st0 = integ._state.copy()
        fac = its = 0
        c0 = time.thread_time()
        for _ in range(n // 24):
            rep = integ.run(DT, 24, load_values=tip_values(integ.t, 24))
            fac += rep.factorizations
            its += rep.iterations
        total = (time.thread_time() - c0) / n * 1e6
    finally:
        nm._ga_run = kernel
    st = integ._state
    n_res = (st[5] - st0[5]) / n
    n_sol = (st[6] - st0[6]) / n
    a = list(args["a"])
    empty = list(a)
    empty[11], empty[12] = a[11][:1], a[12][:1]   # no steps to take: the cost of the call alone
    reps = 300
    c0 = time.thread_time()
    for _ in range(reps):
        kernel(*empty)
    call = (time.thread_time() - c0) / reps * 1e6
    x, xd, q = integ.x.copy(), integ.xdot.copy(), integ.q_ref
    R0, P = system.chart_matrix(q), integ._packed()
    res, jx, jxd, xe, xde = system.work_arrays()
    r, none, hub = np.empty(system.n), np.zeros(0), np.zeros((3, 3))
    vx, vxd = system._vals_x, system._vals_xd

    def per(fn, m):
        fn(1)
        t = []
        for _ in range(5):
            c = time.thread_time()
            fn(m)
            t.append((time.thread_time() - c) / m * 1e6)
        return statistics.median(t)
    t_res = per(lambda m: _repeat_assemble(m, x, xd, OMEGA, R0, q, none.size > 0, P, res, jx, jxd, xe, xde, r,
                                           none, none, hub), 2000)
    t_jac = per(lambda m: _repeat_assemble(m, x, xd, OMEGA, R0, q, vx.size > 0, P, res, jx, jxd, xe, xde, r,
                                           vx, vxd, hub), 200)
    lu = integ._cache.lu
    b = np.random.default_rng(0).normal(size=system.n)
    t_sol = per(lambda m: _repeat_solve(m, *lu.arrays, b, np.empty(system.n), np.empty(system.n)), 2000)
    Lp, Li, Lx, Up, Ui, Ux, Ud = (v.copy() for v in lu.arrays[:7])
    t_fac = per(lambda m: _repeat_refactor(m, *lu.b_pattern, lu.b_data.copy(), Lp, Li, Lx, Up, Ui, Ux, Ud,
                                           np.zeros(system.n)), 100)
    per_call = call / 24                                           # one call per 24 steps
    residual = n_res * t_res
    solve = n_sol * t_sol
    refresh = fac / n * (t_jac + t_fac)
    kernel_rest = inside[0] / n * 1e6 - per_call - residual - solve - refresh
    return {"cpu_us_per_step": total, "residual_evaluations_per_step": n_res, "solves_per_step": n_sol,
            "refreshes_per_step": fac / n, "corrections_per_step": its / n,
            "residual_us (one)": t_res, "residual_and_jacobian_us (one)": t_jac, "refactor_us (one)": t_fac,
            "solve_us (one)": t_sol,
            "split: residual us/step": residual, "split: solve us/step": solve,
            "split: refresh (Jacobian + refactor) us/step": refresh,
            "split: rest of the compiled runner us/step": kernel_rest,
            "split: call into the runner us/step": per_call,
            "split: Python around it us/step": total - inside[0] / n * 1e6}


def run_residual(rounds: int = 30, evaluations: int = 300) -> tuple[float, float]:
    """One residual evaluation (``assembly.assemble``, no Jacobian) of the
    BO-105/BMR blade at a stepped state, in a compiled loop: the best and
    the 25th percentile of ``rounds`` CPU times (us).  Uses only what the
    branch start had too, so that the same script times either tree
    (``--residual``)."""
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0), static_options=static_options)
    integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=NODE)
    for _ in range(5):
        integ.run(DT, 24, load_values=tip_values(integ.t, 24))
    P, q = integ._packed(), integ.q_ref
    R0 = system.chart_matrix(q)
    res, jx, jxd, xe, xde = system.work_arrays()
    r, none, hub = np.empty(system.n), np.zeros(0), np.zeros((3, 3))
    x, xd = integ.x.copy(), integ.xdot.copy()
    _repeat_assemble(1, x, xd, OMEGA, R0, q, none.size > 0, P, res, jx, jxd, xe, xde, r, none, none, hub)
    t = []
    for _ in range(rounds):
        c = time.thread_time()
        _repeat_assemble(evaluations, x, xd, OMEGA, R0, q, none.size > 0, P, res, jx, jxd, xe, xde, r, none, none, hub)
        t.append((time.thread_time() - c) / evaluations * 1e6)
    t.sort()
    return t[0], t[len(t) // 4]


def run_cpu(rounds: int = 8) -> dict:
    """CPU time per step (us) of the BO-105/BMR blade at the node's settings,
    the node's path (``run() x 24``, one revolution per round) and
    ``step()`` with a ``PointLoad`` list per step (120 steps per round),
    rounds in turns after a warm-up revolution: the best and the median
    round of each (``--cpu``; uses only what the branch start had too, so
    that the same script times either tree in an A/B)."""
    system, _, static_options = build_system(load_config(common.ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=tip_load("blade", 20, 0.0), static_options=static_options)
    integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads, options=NODE)
    for _ in range(360 // 24):
        integ.run(DT, 24, load_values=tip_values(integ.t, 24))
    run_t, step_t = [], []
    for _ in range(rounds):
        c = time.thread_time()
        for _ in range(360 // 24):
            integ.run(DT, 24, load_values=tip_values(integ.t, 24))
        run_t.append((time.thread_time() - c) / 360 * 1e6)
        c = time.thread_time()
        for _ in range(120):
            integ.step(DT, loads=tip_load("blade", 20, integ.t + DT))
        step_t.append((time.thread_time() - c) / 120 * 1e6)
    return {"run_best": min(run_t), "run_median": statistics.median(run_t),
            "step_best": min(step_t), "step_median": statistics.median(step_t)}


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
    if sys.argv[1:] == ["--cpu"]:
        print("CPU " + " ".join(f"{k} {v:.1f}" for k, v in run_cpu().items()))
        sys.exit(0)
    if sys.argv[1:] == ["--residual"]:
        best, p25 = run_residual()
        print(f"RESIDUAL best {best:.2f} us, 25th percentile {p25:.2f} us")
        sys.exit(0)
    if sys.argv[1:] == ["--split"]:
        print(common.machine())
        print("where a step goes (bo105_bmr, the node's settings, run() x 24):")
        common.print_values(run_split())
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
    print("where a step goes (bo105_bmr, the node's settings, run() x 24):")
    common.print_values(run_split())
    common.print_rows(run_scaling())
