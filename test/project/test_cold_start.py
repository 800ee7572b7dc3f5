"""Cold start (issue 9, part 5): where compiled kernels are cached, the
cold-cache notice and the ``compile`` command.

Reference for "compiled" vs "cached": numba's own per-kernel statistics
(``dispatcher.stats.cache_hits`` / ``cache_misses``) and the package's record
of ``numba:compile`` events (numba broadcasts one only after its disk cache
missed).  Every run that must start cold gets its own empty
``NUMBA_CACHE_DIR``; small kernels stand in for the whole set where the
mechanism, not the set, is under test.  No timing is asserted.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from testkit import ROOT

NOTICE = "compiling numba kernels"

# one small kernel called from a given copy of the package; prints its cache statistics
_SMALL_KERNEL = textwrap.dedent("""
    import json, numpy as np, bearingless_ros
    from bearingless_ros.compile import cache as compile_cache
    from bearingless_ros.mechanics import rotations as r
    r.quaternion_conjugate(np.array([1.0, 0.0, 0.0, 0.0]))
    d = r.quaternion_conjugate
    print(json.dumps({"hits": sum(d.stats.cache_hits.values()), "misses": sum(d.stats.cache_misses.values()),
                      "cache_path": d._cache.cache_path, "package": bearingless_ros.__file__,
                      "digest": compile_cache.source_digest()}))
""")


def _env(cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def _copy_package(dst: Path, touch_mtime: float | None = None) -> Path:
    shutil.copytree(ROOT / "bearingless_ros", dst / "bearingless_ros",
                    ignore=shutil.ignore_patterns("__pycache__"))
    if touch_mtime is not None:
        for f in (dst / "bearingless_ros").rglob("*.py"):
            os.utime(f, (touch_mtime, touch_mtime))
    return dst


def _small_kernel(copy: Path, cache: Path) -> tuple[dict, str]:
    # `python -c` puts the working directory first on sys.path: the copy in `copy` is imported
    run = subprocess.run([sys.executable, "-c", _SMALL_KERNEL], cwd=copy, env=_env(cache),
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1]), run.stderr


def test_cold_cache_notice_on_stderr_at_the_first_compile(tmp_path):
    """An empty cache: the CLI says on stderr that it compiles, before the
    solve ends (the process is killed as soon as the line is read)."""
    proc = subprocess.Popen([sys.executable, "-m", "bearingless_ros", "static", "config/table1_cantilever.yaml"],
                            cwd=ROOT, env=_env(tmp_path / "cache"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
        while line and NOTICE not in line:                # anything else on stderr first (warnings)
            line = proc.stderr.readline()
    finally:
        proc.kill()
        out, _ = proc.communicate(timeout=60)
    assert NOTICE in line and "first run after install" in line, line
    assert str(tmp_path / "cache") in line               # it says where the cache is
    assert "converged" not in out                         # it was said before the solve finished


def test_cache_is_shared_by_copies_of_the_same_sources(tmp_path):
    """A copy of the package elsewhere with other mtimes (what a colcon
    install is) loads the kernel compiled by the first copy; a copy with an
    edited kernel module gets its own cache and compiles."""
    cache = tmp_path / "cache"
    a = _copy_package(tmp_path / "a")
    b = _copy_package(tmp_path / "b", touch_mtime=1e9)
    first, err_a = _small_kernel(a, cache)
    assert first["package"].startswith(str(a)) and (first["hits"], first["misses"]) == (0, 1)
    assert NOTICE in err_a
    second, err_b = _small_kernel(b, cache)
    assert second["package"].startswith(str(b))
    assert (second["hits"], second["misses"]) == (1, 0), second
    assert NOTICE not in err_b
    assert second["cache_path"] == first["cache_path"] == str(cache / "bearingless_ros" / first["digest"] / "mechanics")
    edited = _copy_package(tmp_path / "c")
    with open(edited / "bearingless_ros" / "mechanics" / "element.py", "a") as f:
        f.write("\n# edited\n")
    third, err_c = _small_kernel(edited, cache)
    assert third["digest"] != first["digest"] and (third["hits"], third["misses"]) == (0, 1)
    assert NOTICE in err_c


_EVERY_CONFIG = textwrap.dedent("""
    import glob, json, sys
    import numpy as np
    import bearingless_ros as br
    from bearingless_ros.compile import cache as compile_cache
    from bearingless_ros.compile.precompile import kernel_stats
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.analyses.modal import speed_sweep
    from bearingless_ros.analyses.simulation import simulate
    from bearingless_ros.configuration.scenario import default_scenario
    from bearingless_ros.rotor import RotorRuntime
    compiled = {}
    for path in sys.argv[1:]:
        n0 = len(compile_cache.compile_events())
        cfg = br.load_config(path)
        system, inputs, options = br.build_system(cfg)
        sol = br.solve_static(system, inputs, options)
        sol.beams, sol.joints, sol.clevis_loads, sol.hub_reactions
        speed_sweep(system, np.array([0.0, 10.0]), n_modes=2, options=options)
        system, inputs, options = br.build_system(cfg)
        rt = RotorRuntime(system, 3.92e-4, rotor_acceleration=200.0,
                          options=TimeOptions(rho_inf=0.5, tolerance=1e-7, convergence="predicted"),
                          static_options=options)
        rt.command_rotor_speed(5.0)
        beam = system.beams[-1].name
        rt.set_load(beam + "/tip", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
        rt.set_load(beam + "/node_1/hub_aligned", (0.0, 1.0, 0.0), (0.0, 0.0, 0.0))
        rt.advance(0.004)
        rt.snapshot()
        system, inputs, options = br.build_system(cfg)
        simulate(system, default_scenario(system, 10.0, 0.1), 0.002, 3.92e-4, TimeOptions(), options)
        compiled[path] = [name for name, _ in compile_cache.compile_events()[n0:]]
    hits, misses = kernel_stats()
    print(json.dumps({"compiled": compiled, "hits": hits, "misses": misses}))
""")


@pytest.mark.slow
def test_compile_command_leaves_nothing_to_compile_for_real_runs():
    """After ``compile`` (in the user's cache: warm if anything ran before),
    a second process running every shipped model and the test models through
    static, modes, the node's runtime and a simulation compiles nothing and
    loads every kernel from the cache."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    run = subprocess.run([sys.executable, "-m", "bearingless_ros", "compile"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "kernels ready" in run.stdout and NOTICE not in run.stderr    # it reports on stdout itself
    models = [str(p) for p in sorted((ROOT / "config").glob("*.yaml")) if p.name != "rotor_node.yaml"]
    models += [str(p) for p in sorted((ROOT / "test" / "data").glob("*.yaml"))]
    check = subprocess.run([sys.executable, "-c", _EVERY_CONFIG, *models], cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=900)
    assert check.returncode == 0, check.stderr
    res = json.loads(check.stdout.strip().splitlines()[-1])
    assert res["compiled"] == {m: [] for m in models}, res["compiled"]
    assert res["misses"] == 0 and res["hits"] > 0, res
    assert NOTICE not in check.stderr


# a compile worker's share, checked against the compiled `assemble` (warm cache): every kernel of the
# share is called with the argument types whose code `assemble` links (numba names a compiled
# function by its argument types), and no kernel of the other share is compiled
_WORKER_SHARE = textwrap.dedent("""
    import json, sys
    import bearingless_ros as br
    from bearingless_ros.compile import workers
    from bearingless_ros.compile.precompile import _static_phase
    from bearingless_ros.mechanics import assembly as asm
    from bearingless_ros.mechanics import element as el
    _static_phase()
    (linked,) = [{f.name for f in cres.library._get_module_for_linking().functions}
                 for cres in asm.assemble.overloads.values()]
    kernels = {n: (el.element_residuals if n == "element_residuals" else getattr(asm, n))
               for share in workers.SHARES for n in share}
    index = int(sys.argv[1])
    workers.compile_share(index)
    out = {}
    for n, d in kernels.items():
        names = [cres.fndesc.mangled_name for cres in d.overloads.values()]
        out[n] = {"mine": n in workers.SHARES[index], "n": len(names), "linked": all(m in linked for m in names),
                  "misses": sum(d.stats.cache_misses.values())}
    print(json.dumps(out))
""")


def test_compile_workers_compile_what_assemble_links():
    """Each worker of a parallel ``compile`` (``compile/workers.py``) gives
    its share of the term kernels exactly the signatures the compiled
    ``assemble`` calls, loads them from a warm cache, and leaves the other
    share alone; the shares name every kernel ``assemble`` calls."""
    from bearingless_ros.compile import workers
    from bearingless_ros.mechanics import assembly as asm
    from numba.core.registry import CPUDispatcher

    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    run = subprocess.run([sys.executable, "-m", "bearingless_ros", "compile"], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout + run.stderr
    called = {n for n in asm.assemble.py_func.__code__.co_names if isinstance(getattr(asm, n, None), CPUDispatcher)}
    shared = {n for share in workers.SHARES for n in share}
    assert called - {"named", "air_velocity", "element_induced"} <= shared, called
    for index in range(len(workers.SHARES)):
        check = subprocess.run([sys.executable, "-c", _WORKER_SHARE, str(index)], cwd=ROOT, env=env,
                               capture_output=True, text=True, timeout=900)
        assert check.returncode == 0, check.stderr
        res = json.loads(check.stdout.strip().splitlines()[-1])
        for name, r in res.items():
            if r["mine"]:
                assert r["n"] >= 1 and r["linked"] and r["misses"] == 0, (index, name, r)
            else:
                assert r["n"] == 0, (index, name, r)
