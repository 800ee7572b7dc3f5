"""One sweep case, run where a worker runs it: from the task's texts to results.

``run_case(task)`` parses the case's merged model YAML (and scenario) text,
builds the structural system and runs the analysis through the package's
API (``solve_static``, ``modal_analysis``, ``simulate``).  It returns plain
data: the status (``ok`` or ``failed`` with the error; it never raises),
the scalar results of the case's row in ``cases.parquet`` and its full
results as file contents (``result.json`` for static and modes, the run's
MCAP recording in the node's topic layout for simulate), so that the worker
needs no disk shared with the driver.  Nothing here knows about Dask.

Scalar results (SI units, hub frame, named ``<quantity>_<unit>``):

- steady state (``static`` and ``modes``): tip displacement of every beam
  ``tip_<beam>_u{x,y,z}_m``, tip rotation vector ``tip_<beam>_theta{x,y,z}_rad``,
  loads every beam transmits to the clevis ``<clevis>_<beam>_{fx,fy,fz}_N`` /
  ``_{mx,my,mz}_Nm``, hub reactions ``hub_<beam>_...``; Newton iterations and
  the final scaled residual;
- ``modes``: ``mode_<k>_hz`` (damped frequency, rotating frame),
  ``mode_<k>_damping`` (ratio), ``mode_<k>_kind`` (flap, lag, torsion, axial:
  the largest share of the mode's kinetic energy, as ``modes`` labels it);
- ``simulate``: per recorded quantity (tip displacements, clevis loads, hub
  reactions, the names above) ``_min``, ``_max``, ``_mean``, ``_rms`` and
  the harmonics ``_1p`` ... ``_<N>p`` of the rotor speed over the window
  from ``statistics_from`` to the end (``series_statistics``);
- ``trim``: the trimmed controls, targets and harmonics (``trim_case``).
"""
from __future__ import annotations

import json
import math
import os
import socket
import tempfile
import time
import traceback
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .. import codec, topics
from ..analyses.columns import probe_unit
from ..compile import cache as compile_cache

__all__ = ["run_case", "run_case_into", "prepare_worker", "series_statistics", "harmonic_amplitudes", "steady_scalars",
           "mode_scalars", "quantity_name", "COLUMNS", "STATISTICS"]

STATISTICS = ("min", "max", "mean", "rms")

#: the result columns of cases.parquet: (pattern, unit, analyses, meaning) -- rendered into docs/sweeps.md
COLUMNS = (
    ("tip_<beam>_ux_m, _uy_m, _uz_m", "m", "static, modes", "tip displacement of each beam (steady state)"),
    ("tip_<beam>_thetax_rad, ...", "rad", "static, modes", "tip rotation vector of each beam, b to B"),
    ("<clevis>_<beam>_fx_N ... _fz_N", "N", "static, modes",
     "force each beam transmits to the clevis (the blade root: the clevis to the blade)"),
    ("<clevis>_<beam>_mx_Nm ... _mz_Nm", "N m", "static, modes", "moment about the beam's clevis point"),
    ("hub_<beam>_fx_N ... _mz_Nm", "N, N m", "static, modes", "hub reaction on each cantilevered beam root"),
    ("newton_iterations", "", "all", "Newton iterations of the steady solve (simulate: mean per step)"),
    ("residual", "", "static, modes", "final scaled residual of the steady solve"),
    ("rotor_speed_rad_s", "rad/s", "static, modes", "rotor speed of the steady state"),
    ("mode_<k>_hz", "Hz", "modes", "damped frequency of mode k (k = 1 lowest), rotating frame"),
    ("mode_<k>_damping", "", "modes", "damping ratio of mode k"),
    ("mode_<k>_kind", "", "modes", "label of mode k, as `modes` labels it: flap, lag, torsion or axial, the "
     "motion that holds the largest share of its kinetic energy"),
    ("flap_<n>_hz, lag_<n>_hz, torsion_<n>_hz, axial_<n>_hz", "Hz", "modes",
     "frequency of the n-th mode of each kind among the computed modes (`lag_1_hz`: the first lag mode)"),
    ("<quantity>_min, _max, _mean, _rms", "as the quantity", "simulate",
     "statistics over the window of every steady-state quantity above (RMS about zero, as `log info`)"),
    ("<quantity>_<n>p", "as the quantity", "simulate",
     "amplitude of the n-th harmonic of the rotor speed (n = 1..`harmonics`), least-squares fit over the window"),
    ("aero_thrust_N, aero_torque_Nm, aero_power_W, aero_induced_velocity_m_per_s", "N, N m, W, m/s", "simulate",
     "a model with an `aerodynamics:` block: the built-in aerodynamics' rotor thrust, torque, power and induced "
     "velocity, with the statistics and harmonics above"),
    ("simulated_time_s, steps, real_time_factor", "s, -, -", "simulate", "how far the run got and how fast"),
    ("rotor_speed_mean_rad_s", "rad/s", "simulate", "mean rotor speed over the window"),
)

_AXES = ("x", "y", "z")
_WRENCH = ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")


def quantity_name(probe_name: str) -> str:
    """Column stem of a ``Probe`` quantity: ``tip/blade/z`` -> ``tip_blade_uz_m``,
    ``clevis/blade/fz`` -> ``clevis_blade_fz_N``, ``hub/flexbeam_1/my`` -> ``hub_flexbeam_1_my_Nm``,
    ``hinge/flap/angle`` -> ``hinge_flap_angle_rad``, ``pitch_link/pl/tension`` -> ``pitch_link_pl_tension_N``,
    the built-in aerodynamics' rotor values ``aero/thrust`` -> ``aero_thrust_N`` (``torque`` N m, ``power`` W,
    ``induced_velocity`` m/s)."""
    parts = probe_name.split("/")
    if parts[0] == "aero" and len(parts) == 2:
        return f"aero_{parts[1]}_{probe_unit(probe_name)}"
    group, beam, comp = parts
    if group == "tip":
        return f"tip_{beam}_u{comp}_{probe_unit(probe_name)}"
    return f"{group}_{beam}_{comp}_{probe_unit(probe_name)}"


def steady_scalars(sol) -> dict:
    """The row of a steady (static) solution: tips, clevis loads, hub reactions."""
    rep = sol.report
    out: dict = {"rotor_speed_rad_s": float(sol.inputs.rotor_speed), "newton_iterations": int(rep.iterations),
                 "residual": float(rep.residual_norm)}
    for name, b in sol.beams.items():
        for k, c in enumerate(_AXES):
            out[f"tip_{name}_u{c}_m"] = float(b.displacements[-1, k])
        for k, c in enumerate(_AXES):
            out[f"tip_{name}_theta{c}_rad"] = float(b.rotations[-1, k])
    for cname, loads in sol.clevis_loads.items():
        for beam, ld in loads.items():
            for k, c in enumerate(_WRENCH):
                out[f"{cname}_{beam}_{c}"] = float((ld.force if k < 3 else ld.moment)[k % 3])
    for beam, ld in sol.hub_reactions.items():
        for k, c in enumerate(_WRENCH):
            out[f"hub_{beam}_{c}"] = float((ld.force if k < 3 else ld.moment)[k % 3])
    return out


def mode_scalars(result) -> dict:
    """The modes of a row: ``mode_<k>_*`` in frequency order, and
    ``<kind>_<n>_hz``, the n-th mode of each kind (``lag_1_hz``: the first
    lag mode, whichever its place in the frequency order at this case)."""
    out: dict = {}
    for k, m in enumerate(result.modes, start=1):
        out[f"mode_{k}_hz"] = float(m.frequency_hz)
        out[f"mode_{k}_damping"] = float(m.damping_ratio)
        out[f"mode_{k}_kind"] = m.kind
    seen: dict[str, int] = {}
    for m in result.modes:
        seen[m.kind] = seen.get(m.kind, 0) + 1
        out[f"{m.kind}_{seen[m.kind]}_hz"] = float(m.frequency_hz)
    return out


def harmonic_amplitudes(azimuth: np.ndarray, values: np.ndarray, n_harmonics: int) -> np.ndarray:
    """Amplitudes ``A_n`` (n = 1..N) of ``values(psi) ~ a_0 + sum_n a_n cos(n psi)
    + b_n sin(n psi)``, ``A_n = sqrt(a_n^2 + b_n^2)``, fitted by least squares
    over the samples (``azimuth`` psi in rad, ``values`` (k,) or (k, m)); exact
    for a signal that is such a sum.  NaN when the samples cover less than one
    revolution or too few points."""
    v = np.asarray(values, dtype=float)
    shape = v.shape[1:]
    if n_harmonics <= 0:
        return np.zeros((0, *shape))
    psi = np.asarray(azimuth, dtype=float)
    if len(psi) < 2 * n_harmonics + 2 or not np.isfinite(psi).all() or abs(psi[-1] - psi[0]) < 2 * np.pi * (1 - 1e-9):
        return np.full((n_harmonics, *shape), np.nan)
    n = np.arange(1, n_harmonics + 1)
    basis = np.column_stack([np.ones_like(psi), np.cos(np.outer(psi, n)), np.sin(np.outer(psi, n))])
    coef, *_ = np.linalg.lstsq(basis, v.reshape(len(psi), -1), rcond=None)
    a, b = coef[1:1 + n_harmonics], coef[1 + n_harmonics:]
    return np.hypot(a, b).reshape((n_harmonics, *shape))


def series_statistics(hist, start: float, n_harmonics: int) -> dict:
    """The simulate row: min/max/mean/RMS and 1P..NP harmonics of every
    recorded quantity of a ``TimeHistory`` over ``t >= start``; the rotor
    azimuth is the integral of the recorded rotor speed (trapezoidal)."""
    t = np.asarray(hist.time, dtype=float)
    speed = np.asarray(hist.rotor_speed, dtype=float)
    vals = np.asarray(hist.values, dtype=float).reshape(len(t), -1)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))]) if len(t) else t
    sel = t >= start - 1e-12
    out: dict = {"simulated_time_s": float(t[-1]) if len(t) else 0.0, "steps": int(hist.steps),
                 "real_time_factor": float(hist.real_time_factor),
                 "newton_iterations": float(np.mean(hist.iterations[1:])) if len(hist.iterations) > 1 else 0.0,
                 "rotor_speed_mean_rad_s": float(np.mean(speed[sel])) if sel.any() else math.nan}
    w = vals[sel]
    amps = harmonic_amplitudes(psi[sel], w, n_harmonics) if sel.any() else np.full((n_harmonics, vals.shape[1]), np.nan)
    for j, name in enumerate(hist.names):
        stem = quantity_name(name)
        col = w[:, j]
        if col.size:
            stats = (col.min(), col.max(), col.mean(), np.sqrt(np.mean(col * col)))
        else:
            stats = (math.nan,) * 4
        for s, v in zip(STATISTICS, stats):
            out[f"{stem}_{s}"] = float(v)
        for k in range(n_harmonics):
            out[f"{stem}_{k + 1}p"] = float(amps[k, j])
    return out


# --------------------------------------------------------------------- recording
#: what a sweep's time run records of the node's topics: the structure's state and the solver's status
_RECORDED = (topics.POSES, topics.SECTION_LOADS, topics.CLEVIS_WRENCH, topics.HUB_WRENCH, topics.HUB_ROTOR_SPEED,
             topics.MARKERS, topics.DIAGNOSTICS)


class _NodeLayoutRecorder:
    """Records a batch time run as the rotor node records a live one: the
    node's topics (root namespace, one blade; those of ``_RECORDED``), header
    stamps in simulated time, ``record_rate`` samples per simulated second on
    the node's fixed slot schedule, the detail topics (section loads), the
    markers and diagnostics at the node's default rates (10 Hz, 10 Hz, 2 Hz); metadata with the model text, so that
    ``log info/plot`` read it like a node run."""

    def __init__(self, path: Path, system, rate: float, metadata: dict) -> None:
        from ..recording import McapRecorder, Qos

        self.system, self.period = system, 1.0 / rate
        self.rec = McapRecorder(path, metadata=metadata)
        channels = topics.expand(topics.RotorLayout.of(system), [t for t in topics.TOPICS if t in _RECORDED])
        named = [(ch, "/" + ch.name.lstrip("/")) for ch in channels]        # in the root namespace
        for ch, name in named:
            q = ch.topic.qos
            self.rec.topic(name, ch.topic.type_name, Qos(reliable=q.reliable, transient_local=q.transient_local,
                                                         depth=q.default_depth))
        self.cycle = [(ch, name) for ch, name in named if ch.topic.encode is not None]
        self.diagnostics_name = next(name for ch, name in named if ch.topic is topics.DIAGNOSTICS)
        # the groups with a rate of their own (the state goes out with every sample): their periods, next slots
        self.periods = {g: 1.0 / g.default_hz for g in (topics.DETAIL_RATE, topics.MARKERS_RATE)}
        self.next_group = dict.fromkeys(self.periods, 0.0)
        self.diagnostics_period = 1.0 / topics.DIAGNOSTICS_RATE.default_hz
        self.next_pub = self.next_diag = 0.0
        self.dt = 0.0
        self.last = None
        self.model = metadata.get("model", "")

    def _slot(self, slot: float, period: float, t: float) -> float:
        slot += period
        return t + period if slot <= t + 0.5 * self.dt else slot

    def observe(self, integ) -> None:
        t = integ.t
        if integ.steps == 1 and self.dt == 0.0:
            self.dt = t
        if t + 0.5 * self.dt < self.next_pub and integ.steps:
            return
        self.sample(integ)
        self.next_pub = self._slot(self.next_pub, self.period, t)

    def sample(self, integ, level: str = "OK", message: str = "running") -> None:
        from ..analyses.results import beam_results, clevis_loads, hub_reactions

        system = self.system
        t = integ.t
        ns = codec.stamp_ns(t)
        states = system.point_states(integ.x, integ.q_ref)
        snap = SimpleNamespace(beams=beam_results(system, integ.x, integ.q_ref, states),
                               clevis=clevis_loads(system, integ.x, integ.q_ref, states),
                               hub=hub_reactions(system, integ.x, integ.q_ref, states))
        state = topics.RotorState(t, float(integ.inputs.rotor_speed), (), [snap])   # (no pitch topic recorded)
        due = {g for g, slot in self.next_group.items() if t + 0.5 * self.dt >= slot}
        for ch, name in self.cycle:
            if ch.topic.rate in due or ch.topic.rate not in self.periods:
                self.rec.write(name, ch.topic.encode(state, ch, ns), ns)
        for g in due:
            self.next_group[g] = self._slot(self.next_group[g], self.periods[g], t)
        if t + 0.5 * self.dt >= self.next_diag or level != "OK":
            self.diagnostics(integ, ns, level, message)
            self.next_diag = self._slot(self.next_diag, self.diagnostics_period, t)
        self.last = t

    def diagnostics(self, integ, ns: int, level: str, message: str) -> None:
        values = {"simulated_time_s": float(integ.t), "rotor_speed_rad_s": float(integ.inputs.rotor_speed),
                  "steps": int(integ.steps)}
        self.rec.write(self.diagnostics_name, codec.diagnostics("/bearingless_rotor_sweep: solver", self.model, level,
                                                                message, values, ns), ns)

    def finish(self, integ=None, error: str = "") -> None:
        """The final state (if not just sampled) and a last diagnostics
        message (ERROR with the solver's error when the run failed)."""
        if integ is not None:
            if self.last != integ.t:
                self.sample(integ)
            self.diagnostics(integ, codec.stamp_ns(integ.t), "ERROR" if error else "OK", error or "finished")
        self.rec.close()


# --------------------------------------------------------------------- running
def _where() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except Exception:  # noqa: BLE001 - not on a Dask worker (a plain loop)
        return f"local:{os.getpid()}"


def _model(task: dict):
    from ..configuration.model_config import MODEL_SCHEMA, ModelConfig, build_system, yaml_load

    label = task.get("label", task["case"])
    cfg = ModelConfig(label, MODEL_SCHEMA.validate(yaml_load(task["model_yaml"]), label, ""))
    return (cfg, *build_system(cfg))


def _static(task: dict, files: dict) -> tuple[dict, str]:
    from ..analyses.static import solve_static

    cfg, system, inputs, options = _model(task)
    sol = solve_static(system, inputs, options)
    row = {"converged": bool(sol.report.converged), **steady_scalars(sol)}
    files["result.json"] = _json({"case": task["case"], "model": cfg.name, "analysis": task["analysis"],
                                  "overrides": task["overrides"], **sol.to_dict()})
    error = "" if sol.report.converged else f"static solve did not converge: {sol.report.summary()}"
    return row, error


def _modes(task: dict, files: dict) -> tuple[dict, str]:
    from ..analyses.modal import modal_analysis
    from ..analyses.static import solve_static

    a = task["analysis"]
    cfg, system, inputs, options = _model(task)
    if a["unloaded"]:
        system.set_point_loads([])
    sol = solve_static(system, inputs, options)
    row = {"converged": bool(sol.report.converged), **steady_scalars(sol)}
    if not sol.report.converged:
        return row, f"steady solve did not converge: {sol.report.summary()}"
    res = modal_analysis(system, sol, n_modes=a["modes"])
    row.update(mode_scalars(res))
    modes = [{"mode": k, "frequency_hz": m.frequency_hz, "natural_frequency_hz": m.natural_frequency_hz,
              "damping_ratio": m.damping_ratio, "kind": m.kind, "energy_shares": m.energy_shares,
              "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
              "shapes": {b: {"real": v.real.tolist(), "imag": v.imag.tolist()} for b, v in m.shapes.items()}}
             for k, m in enumerate(res.modes, start=1)]
    files["result.json"] = _json({"case": task["case"], "model": cfg.name, "analysis": a,
                                  "overrides": task["overrides"],
                                  "units": {"frequency": "Hz", "eigenvalue": "1/s", "shapes": "m, rad (unit "
                                            "largest displacement), hub frame; columns ux uy uz thx thy thz"},
                                  "steady": sol.to_dict(), "modes": modes})
    return row, ""


def _simulate(task: dict, files: dict) -> tuple[dict, str]:
    import yaml

    from ..analyses.dynamics import IntegrationError, TimeOptions
    from ..analyses.simulation import simulate
    from ..configuration.model_config import yaml_load
    from ..configuration.scenario import default_scenario, scenario_from_data

    a = task["analysis"]
    cfg, system, _, options = _model(task)
    label = task.get("label", task["case"])
    if task["scenario_yaml"] is not None:
        scenario = scenario_from_data(yaml_load(task["scenario_yaml"]), system, f"{label} scenario")
    else:
        rotor = cfg.data["rotor"]
        scenario = default_scenario(system, rotor["nominal_speed"], rotor["spin_up_time"])
    duration = a["duration"] if a["duration"] is not None else scenario.duration
    recorder, tmp = None, None
    if a["record_rate"] > 0:
        fd, tmp = tempfile.mkstemp(suffix=".mcap", prefix="sweep_case_")
        os.close(fd)
        recorder = _NodeLayoutRecorder(Path(tmp), system, a["record_rate"], {
            "model": cfg.name, "config": label, "model_yaml": task["model_yaml"],
            "node_parameters": yaml.safe_dump({"time_step": a["dt"], "duration": duration, "rho_inf": a["rho_inf"],
                                               "record_rate": a["record_rate"]}, sort_keys=False),
            "node": "bearingless-rotor sweep", "scenario": scenario.name,
            "sweep_case": json.dumps({"sweep": task["sweep"], "case": task["case"], "key": task["key"],
                                      "overrides": task["overrides"]})})
    last = {}

    def observe(integ):
        last["integ"] = integ
        if recorder is not None:
            recorder.observe(integ)

    error = ""
    try:
        try:
            hist = simulate(system, scenario, duration, a["dt"], TimeOptions(rho_inf=a["rho_inf"]), options,
                            observe=observe)
        except IntegrationError as exc:
            hist, error = exc.history, str(exc)
        if recorder is not None:
            recorder.finish(last.get("integ"), error)
            files["run.mcap"] = Path(tmp).read_bytes()
    finally:
        if recorder is not None and not recorder.rec.closed:
            recorder.rec.close()
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
    row = series_statistics(hist, a["statistics_from"], a["harmonics"])
    return row, error


def _trim(task: dict, files: dict) -> tuple[dict, str]:
    from .trim_case import run_trim
    return run_trim(task, files, _model)


_RUN = {"static": _static, "modes": _modes, "simulate": _simulate, "trim": _trim}
_PROGRESS = ("converged", "newton_iterations", "residual", "simulated_time_s", "steps")


def _json(data) -> bytes:
    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (np.floating, np.integer, np.bool_)):
            return v.item()
        raise TypeError(f"not JSON serialisable: {type(v).__name__}")
    # compact: an indent makes json use its pure-Python encoder, twice as slow (9.7 vs 4.4 ms for the
    # 256 kB of a BO-105 modes case, about a tenth of the case)
    return json.dumps(data, separators=(",", ":"), default=plain).encode()


def run_case(task: dict) -> dict:
    """Run one case (a task from ``Case.task``); never raises: a failure
    (solver divergence, any error) is returned as ``status: failed`` with
    a one-line ``error`` and the traceback."""
    m0 = time.monotonic()      # the start stamp, taken with t0: started_monotonic + wall_time_s is the end
    t0, c0, h0 = time.perf_counter(), time.process_time(), time.thread_time()
    n0 = len(compile_cache.compile_events())
    files: dict[str, bytes] = {}
    row: dict = {}
    out = {"case": task["case"], "key": task["key"], "worker": _where(), "host": socket.gethostname(),
           "pid": os.getpid(), "started": time.time(), "started_monotonic": m0}
    try:
        row, error = _RUN[task["analysis"]["type"]](task, files)
        tb = ""
    except Exception as exc:  # noqa: BLE001 - a failing case is a result, not a crash of the sweep
        error = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
        tb = traceback.format_exc(limit=20)
    if error:       # the last converged state of a failed case is no result of it: keep what tells how far it got
        row = {k: v for k, v in row.items() if k in _PROGRESS}
    new = compile_cache.compile_events()[n0:]
    out.update({"status": "failed" if error else "ok", "error": error, "traceback": tb, "results": row,
                "files": files, "wall_time_s": time.perf_counter() - t0,
                "cpu_time_s": time.process_time() - c0, "thread_cpu_s": time.thread_time() - h0,
                "kernel_compiles": len(new),
                "kernel_compile_s": sum(s for _, s in new)})
    return out


def run_case_into(task: dict, case_dir: str, run_id: str, attempts: int) -> dict:
    """``run_case``, then write the case's result files and its record into
    ``case_dir`` (the case's directory of the sweep's output, on a disk this
    process shares with the driver: the local cluster's workers;
    ``store.write_case``).  Returns only the status: the driver reads the
    record from the disk, and nothing large crosses the cluster.  Never
    raises: files that cannot be written fail the case (the driver then
    records it)."""
    from .store import write_case

    out = run_case(task)
    try:
        rec = write_case(Path(case_dir), task, out, run_id, attempts)
    except OSError as exc:
        return {"status": "failed", "error": f"cannot write the case's files to {case_dir}: {exc.strerror or exc}"}
    return {"status": rec["status"]}


def prepare_worker(analyses=("static", "modes", "simulate")) -> dict:
    """Run on every worker before the first case: load (or, with a cold
    cache, compile) the kernels the analyses need from the package's shared
    numba cache (``compile.cache``), and say where it is and what it cost."""
    import platform

    import bearingless_ros
    from ..compile.precompile import warm

    t0 = time.perf_counter()
    # a trim steps and solves as a time run and a static solve do: their kernels
    names = dict.fromkeys(n for a in analyses for n in (("static", "simulate") if a == "trim" else (a,)))
    compiled, compile_s = warm(tuple(names))
    where = compile_cache.cache_dir()
    return {"version": bearingless_ros.__version__, "source_digest": compile_cache.source_digest(),
            "cache_dir": str(where) if where else None, "host": socket.gethostname(), "pid": os.getpid(),
            "python": platform.python_version(), "kernels_compiled": compiled, "compile_s": compile_s,
            "warm_s": time.perf_counter() - t0, "malloc_trim_threshold": os.environ.get("MALLOC_TRIM_THRESHOLD_")}
