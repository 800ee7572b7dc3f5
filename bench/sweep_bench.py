"""Sweep-runner benchmark (issue 15): 48 static+modes cases of bo105_bmr.

The sweep: ``config/bo105_bmr.yaml``, analysis ``modes`` (the steady solve
and 8 modes about it: a static and a modal analysis per case), a grid of 12
rotor speeds (0..425 RPM) x 4 blade tip loads (0..400 N) = 48 cases.

Four ways of running the same cases take turns (``--repeat`` rounds, so that
load from other jobs on the machine hits them alike):

- **loop**: ``case.run_case`` on every case's task in this process, one after
  the other, plus the same writes the runner does (``store.save``), after the
  kernels are loaded (``prepare_worker``) -- no Dask at all;
- **dask 1**: ``run_sweep`` on a LocalCluster of 1 single-threaded worker;
- **dask 2**: the same with 2 workers;
- **loop x2**: two plain loops, no Dask: two fresh processes with the Dask
  workers' environment (``worker_environ``) and their preparation
  (``prepare_worker``), each the loop above on every other case (both halves
  have every rotor speed; the grid's tip loads alternate, so one has 0 and
  200 N, the other 100 and 400 N), released together once both are ready (a line
  on their stdin); the case phase runs from the first one's start to the
  last one's end (``time.monotonic``).  It measures the machine's own
  ceiling for 2-way parallelism: two vCPUs need not give two cores'
  throughput (shared caches and memory bandwidth, a hypervisor's scheduling
  of the vCPUs), and a case in each of two processes at a time can take
  longer than alone with no runner in between.  No runner of two
  single-threaded processes can do better, so Dask's 2-worker efficiency is
  judged against it as well as against the 100 % of two ideal cores.

For the Dask runs the figure is the case phase (first submit to last record
written), for loop x2 the common case phase above; the cluster's start (with
the workers' kernel warm-up) and shut-down, and loop x2's processes' start
and exit, are reported apart.  Derived: cases/s, parallel efficiency
``T(dask 1) / (2 T(dask 2))`` per round (goal >= 85 % on 2 cores), the
machine's own 2-process efficiency ``T(loop) / (2 T(loop x2))``, Dask's
relative to it ``(T(dask 1) / (2 T(dask 2))) / (T(loop) / (2 T(loop x2)))``,
the median case's own wall time in each way (two at a time against one: the
plain loops' slowdown is the machine's, Dask's beyond it its own), and the
per-case overhead of Dask ``(T(dask 1) - T(loop)) / 48`` of the same round
(goal <= 5 % of a case), both as median [min .. max] over the rounds.  The
overhead is split with the records' monotonic time stamps (``overhead``):
*outside* the cases (before the first, after the last, and between two
cases on a worker: its files and record, which the loop writes too, and
Dask's task handling) and *inside* them (the same ``run_case`` code, slower
or faster in a worker: the machine's other load, or the worker's event loop
taking the GIL or a core), with the CPU time of the case's own thread
beside it, which load hardly moves.  The CPU Dask itself spends per case
(the driver process in the case phase: client, scheduler, nannies, records;
each worker outside the case's thread: its event loop) is printed too: the
figure that stays comparable when the machine is shared.

Each process is single-threaded (BLAS and numba threads = 1, as Dask's
workers are).  Before the rounds the loop runs untimed over the first
``--warmup`` cases (default 8) in this process, so that first-use costs do
not fall on round 1's loop and bias the overhead.  Every other round runs
the four backwards (loop, dask 1, dask 2, loop x2, then the reverse: each
pair compared stays side by side), so that a load that grows or fades does
not always favour the same one; the load average is printed before and
after each run: on a shared machine the wall-time figures measure the other
jobs as much as the runner.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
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

SWEEP_FILE = "bench_sweep.yaml"


def make_sweep(tmp: Path):
    from bearingless_ros.sweeps import load_sweep

    speeds = [round(float(v), 4) for v in np.linspace(0.0, 44.506, 12)]
    f = tmp / SWEEP_FILE
    f.write_text(SWEEP.format(model=common.ROOT / "config" / "bo105_bmr.yaml", speeds=speeds))
    return load_sweep(f)


def _timeline(recs: list[dict], t0: float, t1: float) -> dict:
    """What the records tell about where the time of a run went: ``walls``,
    the sum of the cases' own wall times (``run_case``, from parsing the
    model to the results); ``gap_med``, the median time on one worker (or
    the loop) from the end of a case to the start of its next (the case's
    files and record, task handling); ``head``, run start to the first case's
    start; ``tail``, the last record written to the run's end (``t0``/``t1``
    and the records' ``started_monotonic``/``finished_monotonic``:
    ``time.monotonic()``, one clock for all processes of the machine)."""
    by: dict[str, list] = {}
    for r in sorted(recs, key=lambda r: r["started_monotonic"]):
        by.setdefault(r["worker"], []).append(r)
    gaps = [b["started_monotonic"] - (a["started_monotonic"] + a["wall_time_s"])
            for rs in by.values() for a, b in zip(rs, rs[1:])]
    return {"walls_s": sum(r["wall_time_s"] for r in recs), "case_wall_med_s": statistics.median(r["wall_time_s"] for r in recs),
            "gap_med_s": statistics.median(gaps) if gaps else 0.0,
            "head_s": min(r["started_monotonic"] for r in recs) - t0,
            "tail_s": t1 - max(r["finished_monotonic"] for r in recs),
            "case_cpu_s": sum(r["cpu_time_s"] for r in recs), "case_thread_cpu_s": sum(r["thread_cpu_s"] for r in recs)}


def run_loop(sweep, out: Path, cases=None) -> dict:
    """The plain loop: ``run_case`` and ``store.save`` on each of ``cases``
    (default: all the sweep's) in this process, one after the other.  Its
    case phase is from ``start_monotonic`` to ``end_monotonic``."""
    from bearingless_ros.sweeps.case import run_case
    from bearingless_ros.sweeps.store import SweepStore

    recs = []
    with SweepStore(out) as store:
        fsync = [0.0]
        sync = store.sync

        def timed_sync(force: bool = False) -> bool:    # the fsync batches, in line in the loop
            t = time.perf_counter()
            try:
                return sync(force)
            finally:
                fsync[0] += time.perf_counter() - t
        store.sync = timed_sync
        t0, c0, w0 = time.perf_counter(), time.process_time(), time.monotonic()
        for c in (sweep.cases if cases is None else cases):
            o = run_case(c.task(sweep))
            assert o["status"] == "ok", o["error"]
            recs.append(store.save(c, o, "loop", None))
        total = time.perf_counter() - t0
        driver_cpu = time.process_time() - c0
    return {"case_phase_s": total, "process_cpu_s": driver_cpu, "fsync_s": fsync[0],
            "start_monotonic": w0, "end_monotonic": w0 + total, **_timeline(recs, w0, w0 + total)}


#: the processes of ``loop x2``
PARTS = 2


def worker_environ() -> dict[str, str]:
    """The environment a local Dask worker of the runner starts with: this
    process's (BLAS and numba threads = 1, ``common``) with what the nanny
    sets before it spawns the worker (``distributed.nanny.pre-spawn-environ``
    and ``.environ`` under the runner's ``_WORKER_ENVIRON``: no
    ``MALLOC_TRIM_THRESHOLD_``; a variable already set keeps its value;
    ``PYTHONHASHSEED`` 6640), as ``distributed.nanny.Nanny`` builds it."""
    import dask
    import distributed  # noqa: F401 - loads distributed's config defaults

    from bearingless_ros.sweeps.runner import _WORKER_ENVIRON

    with dask.config.set(_WORKER_ENVIRON):      # copies: leaving the block puts the old values back in these dicts
        pre = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
        extra = dict(dask.config.get("distributed.nanny.environ"))
    env = dict(os.environ)
    env.update({k: os.environ.get(k, str(v)) for k, v in {**pre, **extra}.items() if v is not None})
    if pre.get("PYTHONHASHSEED") in (None, "0", 0):
        env["PYTHONHASHSEED"] = "6640"
    return env


def loop_part(sweep_file: Path, part: int, out: Path) -> None:
    """One process of ``loop x2`` (``--loop-part``): made ready as a Dask
    worker is (``distributed`` imported, ``prepare_worker``), it says
    ``READY``, waits for a line on stdin (the common start), runs the plain
    loop on every ``PARTS``-th case from ``part`` and prints ``RESULT`` and
    its figures as JSON."""
    import distributed  # noqa: F401 - a Dask worker has it; a case looks it up (case._where)

    from bearingless_ros.sweeps import load_sweep
    from bearingless_ros.sweeps.case import prepare_worker

    prepare_worker(("modes",))
    sweep = load_sweep(sweep_file)
    cases = sweep.cases[part::PARTS]
    print("READY", flush=True)
    if sys.stdin.readline().strip() != "go":
        raise SystemExit(f"loop part {part}: no go on stdin")
    fig = run_loop(sweep, out, cases)
    print("RESULT " + json.dumps({k: fig[k] for k in ("start_monotonic", "end_monotonic", "process_cpu_s", "fsync_s")}
                                 | {"cases": len(cases)}), flush=True)


def run_loop_x2(sweep_file: Path, out: Path, n: int) -> dict:
    """``loop x2``: ``PARTS`` fresh processes (``loop_part``, the Dask
    workers' environment, ``worker_environ``), each a plain loop over every
    other case, released at the same time once all are ready; the case phase
    is from the first one's start to the last one's end (``time.monotonic``,
    one clock for the machine), its records' timeline from both; a process
    that fails raises with its stderr."""
    t0 = time.perf_counter()
    env = worker_environ()
    procs, errs = [], []
    try:
        for k in range(PARTS):
            errs.append(open(out.parent / f"{out.name}_part{k}.stderr", "w+"))
            procs.append(subprocess.Popen(
                [sys.executable, str(Path(__file__).resolve()), "--loop-part", str(k), "--sweep-file", str(sweep_file),
                 "--out", str(out / f"part{k}")], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=errs[-1],
                env=env, text=True))

        def failed(k: int, what: str) -> RuntimeError:
            rc = procs[k].wait(timeout=60)
            errs[k].seek(0)
            return RuntimeError(f"loop x2 process {k} {what} (exit {rc}); its stderr:\n{errs[k].read()}")
        for k, p in enumerate(procs):
            line = p.stdout.readline()
            while line and line.strip() != "READY":
                line = p.stdout.readline()
            if not line:
                raise failed(k, "ended before it was ready")
        for p in procs:                             # the common start: every process is waiting on its stdin
            p.stdin.write("go\n")
            p.stdin.flush()
        parts = []
        for k, p in enumerate(procs):
            stdout, _ = p.communicate(timeout=3600)
            res = [ln for ln in stdout.splitlines() if ln.startswith("RESULT ")]
            if p.returncode != 0 or not res:
                raise failed(k, "failed")
            parts.append(json.loads(res[-1][len("RESULT "):]))
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
        for e in errs:
            e.close()
    wall = time.perf_counter() - t0
    assert sum(q["cases"] for q in parts) == n, parts
    recs = [json.loads(f.read_text()) for f in out.glob("part*/cases/*/record.json")]
    assert len(recs) == n, len(recs)
    starts, ends = [q["start_monotonic"] for q in parts], [q["end_monotonic"] for q in parts]
    w0, w1 = min(starts), max(ends)
    return {"case_phase_s": w1 - w0, "overhead_s": wall - (w1 - w0), "process_cpu_s": sum(q["process_cpu_s"] for q in parts),
            "fsync_s": sum(q["fsync_s"] for q in parts), "start_skew_s": max(starts) - min(starts),
            "end_skew_s": max(ends) - min(ends), **_timeline(recs, w0, w1)}


def run_dask(sweep, out: Path, workers: int) -> dict:
    from bearingless_ros.sweeps.runner import run_sweep

    t0, c0 = time.perf_counter(), time.process_time()
    res = run_sweep(sweep, out, workers=workers, progress=False, say=lambda line: None)
    wall, driver_cpu = time.perf_counter() - t0, time.process_time() - c0
    assert res.counts["ok"] == len(sweep.cases), res.counts
    recs = [json.loads(f.read_text()) for f in out.glob("cases/*/record.json")]
    return {"case_phase_s": res.case_phase_s, "overhead_s": wall - res.case_phase_s, "phase_cpu_s": res.case_phase_cpu_s,
            "process_cpu_s": driver_cpu,
            **_timeline(recs, res.case_phase_start, res.case_phase_start + res.case_phase_s)}


def _spread(values, scale: float = 1e3, fmt: str = "+.1f") -> str:
    """``common.spread`` in ms (``values`` in s) with a sign, unless told otherwise."""
    return common.spread(values, scale, fmt)


def overhead(loop: dict, dask1: dict, n: int) -> dict:
    """Dask's per-case overhead from one pair of runs of the same ``n`` cases
    (a plain loop and one worker, taken in turn), split where it goes, s per
    case: ``total`` = (T(dask 1) - T(loop)) / n = ``outside`` + ``inside``,
    ``outside`` the time not spent in the cases' own code (head, tail, and
    between cases: files, records, Dask's task handling; the loop pays its
    writes and its fsync batches in line), ``inside`` the cases' wall time in
    a worker against in the loop (no Dask code runs there: a difference is the
    machine's other load, or the worker's other threads taking the GIL or a
    core); ``thread_cpu`` the CPU time of the case's own thread against the
    loop's; ``gap`` the median time between two cases on the worker against
    the loop's; ``ends`` Dask's time before the first case and after the
    last, per case; ``case`` the loop's time per case; ``steady`` =
    ``outside`` + ``inside`` - ``thread_cpu``: the overhead with the case's
    own CPU time taken as equal in both ways (the same code; the direct
    experiments in docs/performance.md found it so within 1 %), i.e. what
    Dask adds around the cases plus the time a case's thread waits inside
    the case (the GIL held by the worker's event loop, another process on
    its core).  This VM's speed drifts by up to 1.5x within minutes and
    moves a case's wall time and its CPU time alike (no steal time is
    reported), so ``total`` of two runs seconds apart carries that drift
    and ``steady`` does not."""
    outside = ((dask1["case_phase_s"] - dask1["walls_s"]) - (loop["case_phase_s"] - loop["walls_s"])) / n
    inside = (dask1["walls_s"] - loop["walls_s"]) / n
    thread_cpu = (dask1["case_thread_cpu_s"] - loop["case_thread_cpu_s"]) / n
    return {"total": (dask1["case_phase_s"] - loop["case_phase_s"]) / n, "outside": outside, "inside": inside,
            "thread_cpu": thread_cpu, "gap": dask1["gap_med_s"] - loop["gap_med_s"],
            "ends": (dask1["head_s"] + dask1["tail_s"]) / n, "case": loop["case_phase_s"] / n,
            "steady": outside + inside - thread_cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds of loop / dask 1 / dask 2 / loop x2 (default 3)")
    ap.add_argument("--warmup", type=int, default=8, metavar="N",
                    help="cases of the loop run untimed in this process before the rounds (default 8; 0: none)")
    ap.add_argument("--overhead-only", action="store_true",
                    help="only loop and dask 1 in each round (the overhead's pair): more rounds in the same time")
    ap.add_argument("--loop-part", type=int, help=argparse.SUPPRESS)    # one process of loop x2 (loop_part)
    ap.add_argument("--sweep-file", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.loop_part is not None:
        loop_part(args.sweep_file, args.loop_part, args.out)
        return
    if args.repeat < 1 or args.warmup < 0:
        ap.error("--repeat must be >= 1 and --warmup >= 0")
    from bearingless_ros.sweeps.case import prepare_worker

    print(common.machine().replace(", 1 core", f", {len(os.sched_getaffinity(0))} cores (not pinned)"))
    tmp = Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    try:
        sweep = make_sweep(tmp)
        n = len(sweep.cases)
        prepare_worker(("modes",))
        if args.warmup:
            # first-use costs of the loop's code paths (lazy imports, first allocations, the page cache of the
            # files it writes) would otherwise fall on round 1's loop and bias its overhead figure
            t = time.perf_counter()
            warm = sweep.cases[:args.warmup]
            run_loop(sweep, tmp / "warmup", warm)
            shutil.rmtree(tmp / "warmup", ignore_errors=True)
            print(f"warm-up: the loop over the first {len(warm)} cases in this process, untimed "
                  f"({time.perf_counter() - t:.2f} s)", flush=True)
        else:
            print("warm-up: none (--warmup 0): round 1's loop pays the first-use costs", flush=True)
        rows: dict[str, list] = {"loop": [], "dask 1": [], "dask 2": [], "loop x2": []}
        order = ["loop", "dask 1"] if args.overhead_only else list(rows)
        for k in set(rows) - set(order):
            del rows[k]
        for r in range(args.repeat):
            # every other round backwards (loop, dask 1, dask 2, loop x2, then loop x2, dask 2, dask 1, loop): a
            # load that grows or fades over the rounds does not always favour the same way; loop and dask 1 stay
            # next to each other, they are the pair the overhead compares, and so do dask 2 and loop x2, the pair
            # the ceiling compares
            for label in (order if r % 2 == 0 else order[::-1]):
                out = tmp / f"{label.replace(' ', '')}_{r}"
                la = os.getloadavg()[0]
                if label == "loop":
                    fig = run_loop(sweep, out)
                elif label == "loop x2":
                    fig = run_loop_x2(tmp / SWEEP_FILE, out, n)
                else:
                    fig = run_dask(sweep, out, int(label[-1]))
                fig["load_before"], fig["load_after"] = la, os.getloadavg()[0]
                rows[label].append(fig)
                if label == "loop x2":
                    extra = (f", {PARTS} processes' start+stop {fig['overhead_s']:.2f} s, their case phases began "
                             f"{fig['start_skew_s'] * 1e3:.1f} ms and ended {fig['end_skew_s'] * 1e3:.0f} ms apart")
                else:
                    extra = f", cluster start+stop {fig['overhead_s']:.2f} s" if "overhead_s" in fig else ""
                print(f"round {r + 1} {label:7s}: {fig['case_phase_s']:6.2f} s for {n} cases "
                      f"({n / fig['case_phase_s']:5.2f} cases/s){extra}; in the cases {fig['walls_s']:.2f} s (median "
                      f"{fig['case_wall_med_s'] * 1e3:.1f} ms), between two cases {fig['gap_med_s'] * 1e3:.2f} ms (median), "
                      f"before the first + after the last {(fig['head_s'] + fig['tail_s']) * 1e3:.0f} ms; "
                      f"CPU of {'its processes' if label == 'loop x2' else 'this (driver) process'} "
                      f"{fig['process_cpu_s']:.2f} s; load average {la:.2f} -> "
                      f"{fig['load_after']:.2f}", flush=True)
                shutil.rmtree(out, ignore_errors=True)
        best = {k: min(f["case_phase_s"] for f in v) for k, v in rows.items()}
        med = {k: statistics.median(f["case_phase_s"] for f in v) for k, v in rows.items()}
        loads = [f[k] for v in rows.values() for f in v for k in ("load_before", "load_after")]
        print(f"\n{n} cases (modes: steady solve + 8 modes of bo105_bmr, {sweep.cases[0].analysis['type']}); "
              f"load average {min(loads):.2f} .. {max(loads):.2f} over the runs (2 cores: above ~0.3 other jobs share them)")
        for k in rows:
            print(f"  {k:7s} best {best[k]:6.2f} s ({n / best[k]:5.2f} cases/s), median {med[k]:6.2f} s "
                  f"({n / med[k]:5.2f} cases/s)")
        case = statistics.median(f["case_phase_s"] for f in rows["loop"]) / n
        print(f"  a case in the loop: {case * 1e3:.1f} ms (median round, per case with its writes), its own code "
              f"{statistics.median(f['case_wall_med_s'] for f in rows['loop']) * 1e3:.1f} ms (median case)")
        if "dask 2" in rows:
            effs = [a["case_phase_s"] / (2 * b["case_phase_s"]) for a, b in zip(rows["dask 1"], rows["dask 2"])]
            print(f"  parallel efficiency on 2 workers T(1) / (2 T(2)), per round: median [min .. max] "
                  f"{_spread(effs, 100, '.1f')} % (goal >= 85 %); from the best runs {best['dask 1'] / (2 * best['dask 2']) * 100:.1f} %, "
                  f"the median runs {med['dask 1'] / (2 * med['dask 2']) * 100:.1f} %")
            ceil = [a["case_phase_s"] / (2 * b["case_phase_s"]) for a, b in zip(rows["loop"], rows["loop x2"])]
            print(f"  the machine's own 2-process efficiency T(loop) / (2 T(loop x2)), per round: median [min .. max] "
                  f"{_spread(ceil, 100, '.1f')} % (the ceiling of any runner of {PARTS} single-threaded processes here); "
                  f"from the best runs {best['loop'] / (2 * best['loop x2']) * 100:.1f} %")
            print(f"  Dask's 2-worker efficiency relative to that ceiling, (T(dask 1) / (2 T(dask 2))) / (T(loop) / "
                  f"(2 T(loop x2))), per round: median [min .. max] {_spread([e / c for e, c in zip(effs, ceil)], 100, '.1f')} %")
            own = {k: statistics.median(f["case_wall_med_s"] for f in rows[k]) for k in rows}
            print("  a case's own code, median case (median round): " + ", ".join(
                f"{k} {own[k] * 1e3:.1f} ms" for k in rows) + f"; with two at a time against one: plain "
                  f"{(own['loop x2'] / own['loop'] - 1) * 100:+.1f} %, Dask {(own['dask 2'] / own['dask 1'] - 1) * 100:+.1f} %")
        ov = [overhead(a, b, n) for a, b in zip(rows["loop"], rows["dask 1"])]
        pct = [o["total"] / o["case"] for o in ov]
        print(f"  Dask overhead per case, (T(dask 1) - T(loop)) / {n} of the same round: median [min .. max] "
              f"{_spread([o['total'] for o in ov])} ms = {_spread(pct, 100)} % of a case (goal <= 5 %)")
        nosync = [(b["case_phase_s"] - (a["case_phase_s"] - a["fsync_s"])) / n for a, b in zip(rows["loop"], rows["dask 1"])]
        print(f"    against a loop that does not fsync (its fsync batches' time taken off): {_spread(nosync)} ms = "
              f"{_spread([x / ((a['case_phase_s'] - a['fsync_s']) / n) for x, a in zip(nosync, rows['loop'])], 100)} %")
        print(f"    outside the cases (head, tail, between cases: Dask's task handling; the loop's writes taken off): "
              f"{_spread([o['outside'] for o in ov])} ms = {_spread([o['outside'] / o['case'] for o in ov], 100)} %")
        print(f"      of which between two cases on the worker, median, against the loop: {_spread([o['gap'] for o in ov], fmt='+.2f')} ms; "
              f"Dask's before the first and after the last, per case: {_spread([o['ends'] for o in ov], fmt='.2f')} ms; "
              f"the loop's fsync batches in line (the runner's driver does them beside the worker), per case: "
              f"{_spread([f['fsync_s'] / n for f in rows['loop']], fmt='.2f')} ms")
        print(f"    inside the cases (their wall time in the worker against the loop; no Dask code runs there): "
              f"{_spread([o['inside'] for o in ov])} ms = {_spread([o['inside'] / o['case'] for o in ov], 100)} %; "
              f"CPU of the case's own thread {_spread([o['thread_cpu'] for o in ov])} ms")
        print(f"    the same without the VM's drift (outside + inside - the case thread's CPU: the same code taken to "
              f"need the same CPU; overhead()): {_spread([o['steady'] for o in ov])} ms = "
              f"{_spread([o['steady'] / o['case'] for o in ov], 100)} % (goal <= 5 %)")
        for k in rows:
            print(f"  {k:7s} CPU per case in the case {statistics.median(f['case_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms "
                  f"(its own thread {statistics.median(f['case_thread_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms), "
                  f"driver process CPU per case {statistics.median(f['process_cpu_s'] for f in rows[k]) / n * 1e3:6.1f} ms "
                  "(loop: the cases themselves; loop x2: the cases in its processes, not this one; Dask: client, "
                  "scheduler and file writes, with start-up)")
        for k in [k for k in ("dask 1", "dask 2") if k in rows]:
            print(f"  {k:7s} Dask's own CPU per case, median [min .. max]: driver in the case phase (client, scheduler, "
                  f"nannies, records) {_spread([f['phase_cpu_s'] / n for f in rows[k]], fmt='.2f')} ms; workers outside "
                  f"the case's thread (event loop) {_spread([(f['case_cpu_s'] - f['case_thread_cpu_s']) / n for f in rows[k]], fmt='.2f')} ms")
        print(f"  cluster start + stop: {statistics.median(f['overhead_s'] for f in rows['dask 1']):.2f} s (1 worker)"
              + (f", {statistics.median(f['overhead_s'] for f in rows['dask 2']):.2f} s (2 workers); loop x2's {PARTS} "
                 f"processes' start (import, kernels, sweep file) + stop "
                 f"{statistics.median(f['overhead_s'] for f in rows['loop x2']):.2f} s" if "dask 2" in rows else ""))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
