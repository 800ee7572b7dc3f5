"""Fill the numba cache ahead of the first real run (``python -m bearingless_ros compile``).

The kernels are compiled by *running* the analyses the way the command line
and the ROS node run them, on a tiny model that has every kind of part (two
clamped flexbeams, a free torque tube, clevis, snubber, a ground joint, a hinge, a pitch link, dead,
follower and distributed loads, gravity, pretwist): static and steady solves,
a modal sweep, the node's runtime (steady start, warm-up, speed ramp, loads,
airloads, snapshots) and a batch time simulation.  Every kernel these reach is compiled
with the argument types real runs pass, whatever kernels the modules define;
there is no list of function names to keep up to date.  With a cold cache
and two cores, two worker processes first compile the kernels ``assemble``
calls, half each, at the same time (``workers.py``; what they miss is
compiled here).  ``make venv`` and the package's install step
(``setup.py``) run it.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from functools import partial

from . import cache

__all__ = ["TINY_MODEL", "PhaseReport", "precompile", "kernel_stats", "warm"]

TINY_MODEL = """
name: precompile_tiny
description: Tiny model with every kind of part, run by `bearingless-rotor compile` (not a physical model).
rotor: {rotor_speed: 0.0, nominal_speed: 30.0, spin_up_time: 0.01, gravity: [0.0, 0.0, -9.81]}
beams:
  - name: flexbeam_1
    geometry: {keypoints: [[0.25, 0.035, 0.0], [0.30, 0.035, 0.0], [0.90, 0.035, 0.0]], elements: [1, 2]}
    sections:
      - {s: 0.0, EA: 6.0e7, GA2: 1.0e7, GA3: 1.0e7, GJ: 250.0, EI_flap: 2.0e3, EI_lag: 4.0e4,
         mass_per_length: 1.4, i11: 1.0e-3, i22: 1.0e-4, i33: 9.0e-4}
      - {s: 0.65, EA: 4.0e7, GJ: 150.0, EI_flap: 8.0e2, EI_lag: 2.5e4, mass_per_length: 1.0}
    start: clamped
  - name: flexbeam_2
    geometry: {keypoints: [[0.25, -0.035, 0.0], [0.90, -0.035, 0.0]], elements: 2}
    section: {EA: 6.0e7, GJ: 250.0, EI_flap: 2.0e3, EI_lag: 4.0e4, mass_per_length: 1.4, i22: 1.0e-4,
              i33: 9.0e-4}
    start: clamped
  - name: torque_tube
    geometry: {keypoints: [[0.30, 0.0, 0.0], [0.90, 0.0, 0.0]], elements: 2}
    section: {EA: 3.0e7, GA2: 5.0e6, GA3: 5.0e6, GJ: 2.0e4, EI_flap: 3.0e3, EI_lag: 8.0e3,
              mass_per_length: 1.2, i11: 8.0e-3, i22: 4.0e-3, i33: 4.0e-3, mass_offset: [0.001, 0.0]}
  - name: blade
    geometry: {keypoints: [[0.90, 0.0, 0.0], [2.0, 0.0, 0.0]], elements: 3, twist: [0.0, -0.1]}
    section: {EA: 1.0e8, GA2: 2.0e7, GA3: 2.0e7, GJ: 1.6e4, EI_flap: 1.3e4, EI_lag: 3.2e5,
              mass_per_length: 6.5, i11: 0.045, i22: 0.002, i33: 0.043}
    point_loads:
      - {at: end, force: [0.0, 0.0, 20.0]}
      - {at: 2, force: [0.0, 0.0, 5.0], moment: [0.5, 0.0, 0.0], follower: true}
    distributed_loads:
      - {force: [0.0, 0.0, 2.0]}
      - {force: [0.0, 0.0, 1.0], moment: [0.1, 0.0, 0.0], follower: true, s_range: [0.5, 1.1]}
  - name: tab
    geometry: {keypoints: [[2.0, 0.0, 0.0], [2.2, 0.0, 0.0]], elements: 1}
    section: {EA: 1.0e8, GJ: 1.0e4, EI_flap: 1.0e4, EI_lag: 1.0e5, mass_per_length: 1.0}
hinges:
  - {name: tab_hinge, slave: {beam: tab, at: start}, master: {beam: blade, at: end}, axis: [0.0, 1.0, 0.0],
     stiffness: 500.0, damping: 1.0}
pitch_links:
  - {name: pitch_rod, horn: {beam: torque_tube, at: start}, horn_arm: [0.0, 0.1, 0.0],
     swashplate: {radius: 0.31623, phase: 0.32175, height: -0.25}, stiffness: 1.0e6, damping: 10.0}
clevis:
  master: {beam: blade, at: start}
  members:
    - {beam: flexbeam_1, at: end}
    - {beam: flexbeam_2, at: end}
    - {beam: torque_tube, at: end}
joints:
  - {name: pitch_link, slave: {beam: torque_tube, at: start}, axes: [[0.0, 0.0, 1.0]], rotation: false}
snubbers:
  - name: snubber
    torque_tube: {beam: torque_tube, at: start}
    flexbeam: {beam: flexbeam_1, s: 0.05}
    stiffness_translation: [2.0e5, 1.0e6, 1.0e6]
    stiffness_rotation: [50.0, 200.0, 200.0]
    damping_translation: [200.0, 1000.0, 1000.0]
    damping_rotation: [0.5, 2.0, 2.0]
dampers:
  - {name: lag_damper, point_a: {beam: blade, at: 1}, hub_point: [0.9, 0.3, 0.0], stiffness: 1.0e4, damping: 50.0}
solver: {load_steps: 2}
"""


@dataclass
class PhaseReport:
    """One phase of the precompile run."""

    name: str
    seconds: float
    compiled: int          # kernel signatures compiled (cache misses) in the phase
    loaded: int            # kernel signatures loaded from the disk cache
    compile_seconds: float


def kernel_stats() -> tuple[int, int]:
    """``(cache hits, cache misses)`` summed over this package's kernels
    (numba dispatchers found in the loaded ``bearingless_ros`` modules)."""
    from numba.core.registry import CPUDispatcher

    hits = misses = 0
    seen = set()
    for name, mod in list(sys.modules.items()):
        if not (name == "bearingless_ros" or name.startswith("bearingless_ros.")) or mod is None:
            continue
        for obj in vars(mod).values():
            if isinstance(obj, CPUDispatcher) and id(obj) not in seen:
                seen.add(id(obj))
                hits += sum(obj.stats.cache_hits.values())
                misses += sum(obj.stats.cache_misses.values())
    return hits, misses


def _tiny_system():
    from ..configuration.build import build_system
    from ..configuration.model_schema import MODEL_SCHEMA, ModelConfig
    from ..configuration.reading import yaml_load

    cfg = ModelConfig("<precompile tiny model>", MODEL_SCHEMA.validate(yaml_load(TINY_MODEL),
                                                                       "<precompile tiny model>", ""))
    return cfg, *build_system(cfg)


def _check(ok: bool, what: str) -> None:
    if not ok:
        raise RuntimeError(f"precompile: {what} (the tiny model should always solve; please report this)")


def _static_phase() -> None:
    from ..analyses.energy import mechanical_energy
    from ..analyses.static import solve_static
    from ..mechanics.system import Inputs

    cfg, system, inputs, options = _tiny_system()
    sol = solve_static(system, inputs, options)
    _check(sol.report.converged, f"static solve did not converge ({sol.report.summary()})")
    sol.beams, sol.joints, sol.clevis_loads, sol.hub_reactions         # the CLI's and the node's results
    sol.to_dict()                                                      # (hinge and pitch-link states)
    steady = solve_static(system, Inputs(rotor_speed=20.0, load_factor=inputs.load_factor), options)
    _check(steady.report.converged, f"steady solve did not converge ({steady.report.summary()})")
    steady.beams, steady.clevis_loads
    mechanical_energy(system, steady.x, steady.q_ref)


def _modes_phase() -> None:
    import numpy as np

    from ..analyses.modal import speed_sweep

    cfg, system, inputs, options = _tiny_system()
    system.set_point_loads([])                     # `modes --unloaded`, as the CLI does
    speed_sweep(system, np.array([0.0, 15.0]), n_modes=2, options=options)


def _runtime_phase(dt: float) -> None:
    """The node's path: ``RotorRuntime`` with the node's default options."""
    import numpy as np

    from ..analyses.dynamics import TimeOptions
    from ..rotor import RotorRuntime

    cfg, system, inputs, options = _tiny_system()
    rt = RotorRuntime(system, dt, rotor_acceleration=2000.0, max_rotor_speed=100.0, initial_speed=0.0,
                      options=TimeOptions(rho_inf=0.5, tolerance=1e-7, convergence="predicted"),
                      static_options=options)
    rt.command_rotor_speed(30.0)
    rt.command_pitch(0.02, 0.01, -0.01)                                     # the swashplate
    rt.set_load("blade/tip", (0.0, 0.0, 10.0), (0.0, 0.0, 0.0))            # follower
    rt.set_load("blade/node_1/hub_aligned", (0.0, 5.0, 0.0), (0.0, 0.0, 1.0))  # dead
    s = np.array([0.0, 0.5, 1.1])                                              # airloads, both frames
    f = np.array([[0.0, 1.0, 5.0], [0.0, 2.0, 8.0], [0.0, 0.0, 3.0]])
    rt.set_airloads("blade", s, f, 0.1 * f, "blade/section")
    rt.set_airloads("flexbeam_1", s[:2], f[:2], 0.0 * f[:2], "rotor_hub")
    rt.snapshot()
    rt.advance(20 * dt)
    _check(not rt.stalled, f"runtime stalled ({rt.status.last_error})")
    rt.snapshot()


def _simulate_phase(dt: float) -> None:
    """``simulate`` with the CLI's default options (checked convergence)."""
    from ..analyses.dynamics import TimeOptions
    from ..analyses.scenario import default_scenario
    from ..analyses.simulation import simulate

    cfg, system, inputs, options = _tiny_system()
    scenario = default_scenario(system, cfg.data["rotor"]["nominal_speed"], cfg.data["rotor"]["spin_up_time"])
    simulate(system, scenario, 10 * dt, dt, TimeOptions(), options)


PHASES = (
    ("static and steady solves, results", _static_phase),
    ("modal sweep", _modes_phase),
    ("node runtime: steady start, warm-up, steps, snapshots", partial(_runtime_phase, 5e-4)),
    ("time simulation", partial(_simulate_phase, 5e-4)),
)


# the batch analyses' phases by name (what a sweep worker warms up before its first case)
BATCH_PHASES = {"static": _static_phase, "modes": _modes_phase, "simulate": partial(_simulate_phase, 5e-4)}


def warm(analyses=("static", "modes", "simulate")) -> tuple[int, float]:
    """Load (or compile) the kernels of the named batch analyses by running
    them on the tiny model, without output; returns ``(kernels compiled,
    seconds spent compiling)`` (both 0 with a warm cache)."""
    n0 = len(cache.compile_events())
    for name in analyses:
        BATCH_PHASES[name]()
    new = cache.compile_events()[n0:]
    return len(new), sum(s for _, s in new)


def precompile(out=print, jobs: int | None = None) -> list[PhaseReport]:
    """Run every phase; ``out`` gets one line per phase and a summary.
    With a cold cache and ``jobs`` > 1 (default: the usable cores, at most
    2) worker processes first compile the physics-term kernels in parallel
    (``workers.py``).  Raises ``RuntimeError`` if a phase fails (a broken
    install)."""
    from . import workers

    cache.notice_enabled(False)             # this command reports on ``out`` instead
    where = cache.cache_dir()
    hits0, misses0 = kernel_stats()
    out(f"bearingless_ros: compiling numba kernels into {where if where else 'the numba default cache'} "
        f"(a cold cache takes about {cache.cold_compile_estimate()} on 2 cores; a warm one a few s)")
    t_all = time.perf_counter()
    reports = []
    jobs = min(workers.usable_cores(), len(workers.SHARES)) if jobs is None else jobs
    if jobs > 1 and where is not None and not workers.cache_is_warm():
        seconds, failures = workers.run_workers(jobs)
        out(f"  physics-term kernels in {len(seconds)} worker processes: {max(seconds):.1f} s "
            f"({', '.join(f'{s:.1f}' for s in seconds)} s each)")
        for line in failures:
            out(f"  {line}: its kernels are compiled below instead")
    for name, fn in PHASES:
        n0, (h0, m0) = len(cache.compile_events()), kernel_stats()
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        h1, m1 = kernel_stats()
        rep = PhaseReport(name, dt, m1 - m0, h1 - h0, sum(s for _, s in cache.compile_events()[n0:]))
        reports.append(rep)
        what = []
        if rep.compiled:
            what.append(f"{rep.compiled} kernel(s) compiled in {rep.compile_seconds:.1f} s")
        if rep.loaded:
            what.append(f"{rep.loaded} loaded from the cache")
        out(f"  {name}: {dt:.1f} s ({', '.join(what) or 'nothing new'})")
    hits, misses = kernel_stats()
    out(f"bearingless_ros: kernels ready in {time.perf_counter() - t_all:.1f} s: "
        f"{misses - misses0} compiled, {hits - hits0} loaded from the cache")
    return reports
