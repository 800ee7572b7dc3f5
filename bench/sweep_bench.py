"""Sweep-runner benchmark (issue 15): 48 static+modes cases of bo105_bmr.

The sweep: ``config/bo105_bmr.yaml``, analysis ``modes`` (the steady solve
and 8 modes about it: a static and a modal analysis per case), a grid of 12
rotor speeds (0..425 RPM) x 4 blade tip loads (0..400 N) = 48 cases.

Three ways of running the same cases take turns (``--repeat`` rounds, so that
load from other jobs on the machine hits them alike):

- **loop**: ``case.run_case`` on every case's task in this process, one after
  the other, plus the same writes the runner does (``store.save``), after the
  kernels are loaded (``prepare_worker``) -- no Dask at all;
- **dask 1**: ``run_sweep`` on a LocalCluster of 1 single-threaded worker;
- **dask 2**: the same with 2 workers.

For the Dask runs the figure is the case phase (first submit to last record
written); the cluster's start (with the workers' kernel warm-up) and
shut-down are reported apart.  Derived: cases/s, parallel efficiency
``T(dask 1) / (2 T(dask 2))`` (goal >= 85 % on 2 cores) and the per-case
overhead of Dask ``(T(dask 1) - T(loop)) / 48`` (goal <= 5 % of a case).
Each process is single-threaded (BLAS and numba threads = 1, as Dask's
workers are).  ``os.getloadavg()`` is printed with every round: the machine
may be shared.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import common
import numpy as np

SWEEP = """
name: bench_bmr_48
model: {model}
analysis: {{type: modes, modes: 8}}
grid:
  rotor.rotor_speed: {speeds}
  beams[name=blade].point_loads[0].force: [[0.0, 0.0, 0.0], [0.0, 0.0, 100.0], [0.0, 0.0, 200.0], [0.0, 0.0, 400.0]]
"""


def make_sweep(tmp: Path):
    from bearingless_ros.sweeps import load_sweep

    speeds = [round(float(v), 4) for v in np.linspace(0.0, 44.506, 12)]
    f = tmp / "bench_sweep.yaml"
    f.write_text(SWEEP.format(model=common.ROOT / "config" / "bo105_bmr.yaml", speeds=speeds))
    return load_sweep(f)


def run_loop(sweep, out: Path) -> dict:
    from bearingless_ros.sweeps.case import run_case
    from bearingless_ros.sweeps.store import SweepStore

    times, cpu, thread = [], [], []
    with SweepStore(out) as store:
        t0, c0 = time.perf_counter(), time.process_time()
        for c in sweep.cases:
            t1 = time.perf_counter()
            o = run_case(c.task(sweep))
            assert o["status"] == "ok", o["error"]
            store.save(c, o, "loop", None)
            times.append(time.perf_counter() - t1)
            cpu.append(o["cpu_time_s"])
            thread.append(o["thread_cpu_s"])
        total = time.perf_counter() - t0
        driver_cpu = time.process_time() - c0
    return {"case_phase_s": total, "median_case_s": statistics.median(times), "case_cpu_s": sum(cpu),
            "case_thread_cpu_s": sum(thread),
            "process_cpu_s": driver_cpu}


def run_dask(sweep, out: Path, workers: int) -> dict:
    from bearingless_ros.sweeps.runner import run_sweep

    import json

    t0, c0 = time.perf_counter(), time.process_time()
    res = run_sweep(sweep, out, workers=workers, progress=False, say=lambda line: None)
    wall, driver_cpu = time.perf_counter() - t0, time.process_time() - c0
    assert res.counts["ok"] == len(sweep.cases), res.counts
    recs = [json.loads(f.read_text()) for f in out.glob("cases/*/record.json")]
    return {"case_phase_s": res.case_phase_s, "overhead_s": wall - res.case_phase_s, "phase_cpu_s": res.case_phase_cpu_s,
            "case_cpu_s": sum(r["cpu_time_s"] for r in recs), "case_thread_cpu_s": sum(r["thread_cpu_s"] for r in recs),
            "process_cpu_s": driver_cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds of loop / dask 1 / dask 2 (default 3)")
    args = ap.parse_args()
    from bearingless_ros.sweeps.case import prepare_worker

    print(common.machine().replace(", 1 core", f", {len(os.sched_getaffinity(0))} cores (not pinned)"))
    tmp = Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    try:
        sweep = make_sweep(tmp)
        n = len(sweep.cases)
        prepare_worker(("modes",))
        rows: dict[str, list] = {"loop": [], "dask 1": [], "dask 2": []}
        for r in range(args.repeat):
            for label in rows:
                out = tmp / f"{label.replace(' ', '')}_{r}"
                la = os.getloadavg()[0]
                fig = run_loop(sweep, out) if label == "loop" else run_dask(sweep, out, int(label[-1]))
                fig["load_before"] = la
                rows[label].append(fig)
                extra = f", cluster start+stop {fig['overhead_s']:.2f} s" if "overhead_s" in fig else ""
                print(f"round {r + 1} {label:7s}: {fig['case_phase_s']:6.2f} s for {n} cases "
                      f"({n / fig['case_phase_s']:5.2f} cases/s){extra}; CPU in the cases {fig['case_cpu_s']:.2f} s, "
                      f"of this (driver) process {fig['process_cpu_s']:.2f} s; load average before {la:.2f}",
                      flush=True)
                shutil.rmtree(out, ignore_errors=True)
        best = {k: min(f["case_phase_s"] for f in v) for k, v in rows.items()}
        med = {k: statistics.median(f["case_phase_s"] for f in v) for k, v in rows.items()}
        print(f"\n{n} cases (modes: steady solve + 8 modes of bo105_bmr, {sweep.cases[0].analysis['type']})")
        for k in rows:
            print(f"  {k:7s} best {best[k]:6.2f} s ({n / best[k]:5.2f} cases/s), median {med[k]:6.2f} s "
                  f"({n / med[k]:5.2f} cases/s)")
        print(f"  median case in the loop: {statistics.median(f['median_case_s'] for f in rows['loop']) * 1e3:.0f} ms")
        for tag, t in (("best", best), ("median", med)):
            eff = t["dask 1"] / (2 * t["dask 2"])
            over = (t["dask 1"] - t["loop"]) / n
            print(f"  {tag:6s}: parallel efficiency on 2 workers {eff * 100:5.1f} % (goal >= 85 %); Dask overhead "
                  f"per case {over * 1e3:+.1f} ms = {over / (t['loop'] / n) * 100:+.1f} % of a case (goal <= 5 %)")
        for k in rows:
            print(f"  {k:7s} CPU per case in the case {statistics.median(f['case_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms "
                  f"(its own thread {statistics.median(f['case_thread_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms), "
                  f"driver process CPU per case {statistics.median(f['process_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms "
                  "(loop: the cases themselves; Dask: client, scheduler and file writes, with start-up)")
        for k in ("dask 1", "dask 2"):
            print(f"  {k:7s} driver CPU per case in the case phase only (client, scheduler, nannies, records): "
                  f"{statistics.median(f['phase_cpu_s'] for f in rows[k]) / n * 1e3:5.1f} ms")
        print(f"  cluster start + stop: {statistics.median(f['overhead_s'] for f in rows['dask 1']):.2f} s (1 worker), "
              f"{statistics.median(f['overhead_s'] for f in rows['dask 2']):.2f} s (2 workers)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
