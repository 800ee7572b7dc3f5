"""Stepping a whole rotor: 4 blades one after the other, on threads, in processes.

config/bo105_rotor.yaml (four bo105_bmr blades) at 425 RPM, dt = 3.92e-4 s
(1 deg of azimuth), the node's real-time settings (rho_inf 0.5, tolerance
1e-7, predicted convergence), a tip force that blade k sees at its own
azimuth (Fz = 100 + 60 sin(psi + psi_k) + 30 sin 2(psi + psi_k) N, set every
25 steps = at 100 Hz, as the node receives inputs).  One revolution (360
steps) of warm-up, then ``REVS`` timed; the best of ``REPEATS``.

Modes:
  sequential   RotorRuntime(workers=1): the blades stepped in the caller
  threads      RotorRuntime(workers=2): a thread pool (numba kernels that
               release the GIL run in parallel; the Python parts of a step do not)
  processes    two worker processes, two single-blade runtimes each, driven
               over pipes (advance, send back the state); not in the product,
               measured to choose (docs/performance.md)

    python bench/rotor_bench.py [--revs 1] [--repeats 3] [--modes sequential,threads,processes]
"""
from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import time

import common
import numpy as np

from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.runtime import RotorRuntime

CONFIG = common.ROOT / "config" / "bo105_rotor.yaml"
OMEGA = 44.506
DT = 3.92e-4
CHUNK = 25                               # steps per advance: 100 Hz of simulated time
OPTIONS = TimeOptions(rho_inf=0.5, tolerance=1e-7, convergence="predicted")


def tip_force(t: float, psi_k: float) -> tuple[float, float, float]:
    psi = OMEGA * t + psi_k
    return (0.0, 0.0, 100.0 + 60.0 * math.sin(psi) + 30.0 * math.sin(2.0 * psi))


def _drive(advance, steps: int) -> float:
    """Wall time (s) of ``steps`` steps in chunks, loads updated per chunk."""
    t0 = time.perf_counter()
    done = 0
    while done < steps:
        n = min(CHUNK, steps - done)
        advance(n)
        done += n
    return time.perf_counter() - t0


def run_runtime(workers: int, revs: int, repeats: int) -> dict:
    cfg = load_config(CONFIG)
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        rt = RotorRuntime.from_config(cfg, DT, initial_speed=OMEGA, options=OPTIONS, workers=workers)
        start = time.perf_counter() - t0

        def advance(n):
            for b in rt.blades:
                rt.set_load("blade/tip/hub_aligned", tip_force(rt.time, b.azimuth), (0.0, 0.0, 0.0), blade=b.index)
            rt.advance(rt.time + n * DT)

        _drive(advance, 360)
        wall = _drive(advance, 360 * revs)
        assert rt.status.level == "OK", rt.status
        rt.close()
        row = {"us_per_rotor_step": wall / (360 * revs) * 1e6, "real_time_factor": 360 * revs * DT / wall,
               "start_s": start}
        if best is None or row["us_per_rotor_step"] < best["us_per_rotor_step"]:
            best = row
    return best


def _worker(conn, azimuths):
    """Worker process: single-blade runtimes for the given azimuths."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    cfg = load_config(CONFIG)
    rts = []
    for _ in azimuths:
        system, _, so = build_system(cfg)
        rts.append(RotorRuntime(system, DT, initial_speed=OMEGA, options=OPTIONS, static_options=so))
    conn.send("ready")
    while True:
        n = conn.recv()
        if n is None:
            break
        for rt, psi in zip(rts, azimuths):
            rt.set_load("blade/tip/hub_aligned", tip_force(rt.time, psi), (0.0, 0.0, 0.0))   # z: same in any blade frame
            rt.advance(rt.time + n * DT)
        conn.send([(rt.time, rt.integrator.x) for rt in rts])


def run_processes(revs: int, repeats: int, workers: int = 2) -> dict:
    ctx = mp.get_context("forkserver")        # no fork of a process that may run DDS threads
    best = None
    az = [2 * math.pi * k / 4 for k in range(4)]
    for _ in range(repeats):
        t0 = time.perf_counter()
        pipes, procs = [], []
        for w in range(workers):
            a, b = ctx.Pipe()
            p = ctx.Process(target=_worker, args=(b, az[w::workers]), daemon=True)
            p.start()
            pipes.append(a)
            procs.append(p)
        for a in pipes:
            a.recv()
        start = time.perf_counter() - t0

        def advance(n):
            for a in pipes:
                a.send(n)
            for a in pipes:
                a.recv()

        _drive(advance, 360)
        wall = _drive(advance, 360 * revs)
        for a in pipes:
            a.send(None)
        for p in procs:
            p.join()
        row = {"us_per_rotor_step": wall / (360 * revs) * 1e6, "real_time_factor": 360 * revs * DT / wall,
               "start_s": start}
        if best is None or row["us_per_rotor_step"] < best["us_per_rotor_step"]:
            best = row
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--revs", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--modes", default="sequential,threads,processes")
    args = ap.parse_args()
    print(common.machine().replace(", 1 core", f", {os.cpu_count()} cores"))
    print(f"bo105_rotor.yaml, 4 blades, dt = {DT * 1e3:.3f} ms, {args.revs} revolution(s) timed, "
          f"best of {args.repeats}; load average {os.getloadavg()[0]:.2f} at start")
    rows = []
    for mode in args.modes.split(","):
        if mode == "sequential":
            r = run_runtime(1, args.revs, args.repeats)
        elif mode == "threads":
            r = run_runtime(2, args.revs, args.repeats)
        elif mode == "processes":
            r = run_processes(args.revs, args.repeats)
        else:
            raise SystemExit(f"unknown mode {mode!r}")
        rows.append({"case": mode, **r})
    common.print_rows(rows)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
