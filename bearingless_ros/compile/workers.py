"""The physics-term kernels compiled in worker processes, in parallel, ahead of the rest.

Compiling ``assembly.assemble`` compiles every kernel it calls first (the
element, each physics term), one after the other; numba files each in the
disk cache as it is done.  Two processes that each compile a share of those
callees into the shared cache, at the same time, leave ``assemble`` itself
(and the stepping loop above it) to the main process, which then loads the
callees instead of compiling them (decision 029).

A worker compiles its share by evaluating the tiny model's residual once
through the *Python* body of ``assemble`` (``py_func``): every term kernel is
then called, from Python, with the argument types the compiled ``assemble``
passes it, and those of the other share are skipped.  A worker is an
optimisation only: if it fails or types an argument otherwise, the main
process compiles what is missing, as it would without workers.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import types

from . import cache

__all__ = ["SHARES", "usable_cores", "cache_is_warm", "compile_share", "run_workers"]

# the kernels ``assemble`` calls, in two shares of about equal compile time (docs/performance.md,
# "Cold start"); names in ``assembly``'s namespace, ``element_residuals`` through its ``el``
SHARES = (
    ("element_residuals", "chart_transfers", "scatter_elements", "point_identities", "assemble_hinges"),
    ("assemble_follower_loads", "assemble_joints", "assemble_snubbers", "assemble_dampers", "assemble_inflow",
     "assemble_pitch_links"),
)

# helpers of ``assemble`` run as Python in a worker: inlined into the compiled ``assemble``, so
# compiling them on their own would be wasted
_AS_PYTHON = ("assemble", "named", "air_velocity", "element_induced")


def usable_cores() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def cache_is_warm() -> bool:
    """Whether the cache already holds ``assemble`` (then there is nothing
    for workers to do: loading is faster than starting them)."""
    where = cache.cache_dir()
    return where is not None and any((where / "mechanics").glob("assembly.assemble-*.nbi"))


def _skip(*args):
    return 0


def compile_share(index: int) -> None:
    """Compile share ``index`` of ``SHARES`` (a worker's whole job; it
    patches the assembly module of its own throwaway process)."""
    import numpy as np

    from ..mechanics import assembly as asm
    from ..mechanics import element as el
    from ..mechanics.system import Inputs
    from .precompile import _tiny_system

    others = {name for i, share in enumerate(SHARES) if i != index for name in share}
    for name in others:
        if name == "element_residuals":
            asm.el = types.SimpleNamespace(**{**vars(el), "element_residuals": _skip})
        else:
            setattr(asm, name, _skip)
    for name in _AS_PYTHON:
        setattr(asm, name, getattr(asm, name).py_func)
    _, system, inputs, _ = _tiny_system()
    x = np.zeros(system.n)
    try:
        system.residual(x, x, Inputs(rotor_speed=1.0, load_factor=inputs.load_factor),
                        np.array([1.0, 0.0, 0.0, 0.0]), want_jacobian=True)
    except RuntimeError:
        pass            # the skipped terms wrote no Jacobian entries: the count check fails, as it must


def run_workers(n_workers: int) -> tuple[list[float], list[str]]:
    """Compile ``SHARES`` in ``n_workers`` (at most ``len(SHARES)``) worker
    processes at once, into this process's cache; returns ``(seconds per
    worker, failures)``, one line per worker that failed (its share is then
    left to the caller).  The workers inherit the environment, so they find
    the same cache directory (``cache.cache_dir``)."""
    # the package this process runs, whatever the working directory (a colcon install, a copy)
    code = (f"import sys; sys.path.insert(0, {str(cache.PACKAGE_ROOT.parent)!r}); "
            "from bearingless_ros.compile.workers import compile_share; compile_share(int(sys.argv[1]))")
    t0 = time.perf_counter()
    procs = []
    for i in range(min(n_workers, len(SHARES))):
        err = tempfile.TemporaryFile("w+")          # a file, not a pipe: nothing blocks a worker that writes
        procs.append((i, err, subprocess.Popen([sys.executable, "-c", code, str(i)], stdout=subprocess.DEVNULL,
                                               stderr=err, text=True)))
    seconds = [0.0] * len(procs)
    failures = []
    while any(p.returncode is None for _, _, p in procs):
        for i, err, p in procs:
            if p.returncode is None and p.poll() is not None:
                seconds[i] = time.perf_counter() - t0
                if p.returncode != 0:
                    err.seek(0)
                    last = (err.read().strip().splitlines() or ["no message"])[-1]
                    failures.append(f"worker {i + 1} exited with {p.returncode} ({last})")
                err.close()
        time.sleep(0.05)
    return seconds, failures
