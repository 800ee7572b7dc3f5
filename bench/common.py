"""Shared timing helpers for the benchmarks (single-threaded, warm JIT)."""
from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# the tests' helpers (testkit, the node tests' start_node and Peer), from whichever folder of test/
# holds them, as pytest.ini's pythonpath gives them to the tests
for _d in sorted({p.parent for p in (ROOT / "test").rglob("test_*.py")} | {ROOT / "test"}, reverse=True):
    sys.path.insert(0, str(_d))

try:                # the docs' `python` is the project venv's: say so to an interpreter without it
    import numba  # noqa: F401, E402
    import numpy  # noqa: F401, E402
except ImportError as _exc:
    sys.exit(f"{Path(sys.argv[0]).name}: no {_exc.name} in {sys.executable}; run the benchmarks with the "
             "project venv: .venv/bin/python (make venv)")


def pin_to_one_core() -> None:
    """Run on one CPU so figures are 'one core' figures."""
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass


def timeit(fn, repeat: int = 30, warmup: int = 3) -> dict:
    """Median / min wall time (s) of ``fn()`` after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median": statistics.median(times), "min": min(times), "repeat": repeat}


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, Python {platform.python_version()}, 1 core"


def speed_probe() -> float:
    """``time_bench.run_probe`` in a fresh process pinned to one core: the
    machine's speed now, us per BO-105 blade-step at the node's settings
    (NaN if it fails).  Quiet figures of the AMD EPYC class of the issues:
    89 - 100 us."""
    import subprocess

    try:
        out = subprocess.run([sys.executable, str(ROOT / "bench" / "time_bench.py"), "--probe"], capture_output=True,
                             text=True, timeout=600).stdout
        return float(next(ln.split()[1] for ln in out.splitlines() if ln.startswith("PROBE ")))
    except (StopIteration, ValueError, OSError, subprocess.SubprocessError):
        return float("nan")


def spread(values, scale: float = 1.0, fmt: str = ".3g") -> str:
    """``median [min .. max]`` of ``values`` times ``scale``, each as ``fmt``."""
    v = [x * scale for x in values]
    return f"{statistics.median(v):{fmt}} [{min(v):{fmt}} .. {max(v):{fmt}}]"


def print_rows(rows: list[dict]) -> None:
    """Each row's ``case`` line, then its figures."""
    for r in rows:
        print(r["case"])
        print_values({k: v for k, v in r.items() if k != "case"})


def print_values(values: dict) -> None:
    for k, v in values.items():
        if isinstance(v, float):
            print(f"  {k:34s} {v:12.3e}" if v != 0.0 and abs(v) < 1e-2 else f"  {k:34s} {v:12.3f}")
        elif isinstance(v, int):
            print(f"  {k:34s} {v:12d}")
        else:
            print(f"  {k:34s} {v!s:>12}")
