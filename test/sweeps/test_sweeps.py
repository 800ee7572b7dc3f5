"""Design sweeps on Dask (issue 15): sweep files, override paths, the runner on a
local cluster and on a real scheduler with two workers, resume after SIGINT and
SIGKILL of the driver, bad sweep files, the report."""
from __future__ import annotations

import ast
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from testkit import ROOT

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed", reason="the sweep runner needs dask and distributed (requirements/top.txt)")

from bearingless_ros.analyses.modal import modal_analysis  # noqa: E402
from bearingless_ros.analyses.static import solve_static  # noqa: E402
from bearingless_ros.configuration.model_config import ModelConfig, build_system, load_config  # noqa: E402
from bearingless_ros.sweeps import load_sweep  # noqa: E402
from bearingless_ros.sweeps.case import harmonic_amplitudes, mode_scalars, steady_scalars  # noqa: E402
from bearingless_ros.sweeps.spec import PathError, apply_override, parse_path  # noqa: E402
from bearingless_ros.configuration.model_config import MODEL_SCHEMA  # noqa: E402

SNUBBER = ROOT / "config" / "bo105_bmr_snubber.yaml"
BMR = ROOT / "config" / "bo105_bmr.yaml"
SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
ENV = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
       "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
SPEEDS = [0.0, 30.0, 44.506]
STIFF = [[2.0e5, 1.0e6, 1.0e6], [8.0e5, 1.0e6, 1.0e6]]


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, env=ENV, timeout=timeout)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _grid_sweep(tmp: Path, analysis: str, extra: str = "") -> Path:
    return _write(tmp / f"grid_{analysis}.yaml", f"""
model: {SNUBBER}
analysis: {{type: {analysis}{', modes: 6' if analysis == 'modes' else ''}}}
grid:
  rotor.rotor_speed: {SPEEDS}
  snubbers[0].stiffness_translation: {STIFF}
{extra}""")


IMPOSSIBLE = """cases:
  - name: impossible
    set:
      beams[name=blade].point_loads[0].force: [0.0, 0.0, 1.0e9]
      solver.max_cutbacks: 3
"""


def _direct(speed: float, stiffness: list, analysis: str) -> dict:
    """The same case solved directly through the API (no sweep machinery)."""
    cfg = load_config(SNUBBER)
    data = json.loads(json.dumps(cfg.data))
    data["rotor"]["rotor_speed"] = speed
    data["snubbers"][0]["stiffness_translation"] = stiffness
    system, inputs, options = build_system(ModelConfig(str(SNUBBER), data))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged
    out = steady_scalars(sol)
    if analysis == "modes":
        out.update(mode_scalars(modal_analysis(system, sol, n_modes=6)))
    return out


def _assert_rows_equal_direct(df: pd.DataFrame, analysis: str) -> None:
    ok = df[df.status == "ok"]
    direct = {r.case: _direct(r["set:rotor.rotor_speed"], json.loads(r["set:snubbers[0].stiffness_translation"]),
                              analysis) for _, r in ok.iterrows()}
    cols = list(dict.fromkeys(c for d in direct.values() for c in d))    # kinds of modes differ between cases
    assert set(cols) <= set(df.columns)
    for c in (c for c in cols if not c.endswith("_kind")):
        got = ok[c].to_numpy(dtype=float)
        want = np.array([direct[n].get(c, np.nan) for n in ok.case])
        scale = np.nanmax(np.abs(want))
        scale = max(1.0, scale) if c.endswith(("_N", "_Nm")) else scale
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale, err_msg=c)
    for c in (c for c in cols if c.endswith("_kind")):
        assert list(ok[c]) == [direct[n][c] for n in ok.case], c


@pytest.fixture(scope="module")
def grid_modes(tmp_path_factory):
    """The 3 x 2 modes grid run in-process on the runner's LocalCluster (2
    workers); with the tasks released (``Future.release`` counted when it
    takes effect: key and ``time.monotonic()``) while ``run_sweep`` ran."""
    from distributed import Future

    from bearingless_ros.sweeps.runner import run_sweep

    tmp = tmp_path_factory.mktemp("grid")
    sweep = load_sweep(_grid_sweep(tmp, "modes"))
    out = tmp / "out"
    released = []
    release = Future.release

    def counted(self):          # the releases that take effect (``__del__`` calls it again: a no-op then)
        if not self._cleared:
            released.append((self.key, time.monotonic()))
        return release(self)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Future, "release", counted)
        run = run_sweep(sweep, out, workers=2, progress=False, say=lambda line: None)
    return sweep, out, run, released


@pytest.mark.slow
def test_grid_modes_rows_equal_direct_api(grid_modes):
    """Reference: every case solved directly (load_config, build_system,
    solve_static, modal_analysis) in this process; tolerance 1e-12 relative
    (1e-12 of the largest value of the column for near-zero entries).  The
    workers load every kernel from the shared numba cache: no case compiles."""
    sweep, out, run, released = grid_modes
    assert run.counts == {"ok": 6, "failed": 0, "pending": 0} and run.computed == 6
    # every case's task released once by the runner within the case phase (in batches,
    # runner._RELEASE_INTERVAL_S), not left to the client's shut-down or the futures' garbage collection
    assert sorted(k for k, _ in released) == sorted(f"case-{c.name}-{c.key[:12]}" for c in sweep.cases)
    assert all(t <= run.case_phase_start + run.case_phase_s for _, t in released)
    df = pd.read_parquet(out / "cases.parquet")
    assert list(df.case) == [f"grid_{k:04d}" for k in range(6)]
    assert list(df["set:rotor.rotor_speed"]) == [s for s in SPEEDS for _ in STIFF]
    _assert_rows_equal_direct(df, "modes")
    assert (df.kernel_compiles == 0).all()
    assert len(set(df.worker)) >= 1 and all(w.startswith("tcp://127.0.0.1:") for w in df.worker)
    res = json.loads((out / df.result_file[5]).read_text())
    assert res["modes"][0]["frequency_hz"] == df.mode_1_hz[5]
    assert res["steady"]["beams"]["blade"]["displacements"][-1][2] == df.tip_blade_uz_m[5]
    # the records' monotonic stamps (one clock for the driver and its local workers) lie in the case phase
    recs = [json.loads(f.read_text()) for f in (out / "cases").glob("*/record.json")]
    end = run.case_phase_start + run.case_phase_s
    for r in recs:
        assert run.case_phase_start < r["started_monotonic"] < r["started_monotonic"] + r["wall_time_s"] \
            <= r["finished_monotonic"] < end, r["case"]
    man = json.loads((out / "sweep.json").read_text())
    assert man["package"]["version"] and man["environment"]["versions"]["distributed"].startswith("2026.8")
    assert man["counts"]["ok"] == 6 and len(man["runs"]) == 1 and len(man["runs"][0]["workers"]) == 2
    assert all(w["cache_dir"] == man["environment"]["numba_cache_dir"] for w in man["runs"][0]["workers"])


@pytest.mark.slow
def test_grid_static_cli_failure_recorded_others_succeed(tmp_path):
    """`sweep SWEEP.yaml --out DIR` on the default LocalCluster: the static grid
    rows equal the direct API solves (1e-12 relative); the case with an
    impossible tip load (1e9 N, 3 cut-backs allowed) fails with its error in
    the table, the six others succeed, exit code 1.  A rerun retries only the
    failed case."""
    f = _grid_sweep(tmp_path, "static", IMPOSSIBLE)
    out = tmp_path / "out"
    run = _cli("sweep", f, "--out", out, "--workers", "2")
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr
    df = pd.read_parquet(out / "cases.parquet")
    assert len(df) == 7 and list(df.status) == ["ok"] * 6 + ["failed"]
    bad = df[df.case == "impossible"].iloc[0]
    assert "did not converge" in bad.error and math.isnan(bad.tip_blade_uz_m)
    _assert_rows_equal_direct(df, "static")
    assert "6 ok, 1 failed" in run.stdout
    # a rerun skips the six finished cases and retries the failed one
    before = _records(out)
    again = _cli("sweep", f, "--out", out, "--workers", "1", "--quiet")
    assert again.returncode == 1 and "6 of 7 cases already finished" in again.stderr, again.stderr
    after = _records(out)
    assert after["impossible"]["attempts"] == 2 and after["impossible"]["run"] != before["impossible"]["run"]
    assert all(after[n] == before[n] for n in before if n != "impossible")


@pytest.mark.slow
def test_report_table_and_figures(grid_modes, tmp_path, capsys):
    """The report writes the table and one PNG per result group and varied
    parameter; --x/--y narrow it to one figure; a bad --y is one line, exit 2."""
    from bearingless_ros.cli import main

    sweep, out, *_ = grid_modes
    assert main(["sweep", "report", str(out), "--out", str(tmp_path / "r")]) == 0
    pngs = sorted(p.name for p in (tmp_path / "r").glob("*.png"))
    assert "modes_vs_rotor.rotor_speed.png" in pngs
    assert "modes_vs_snubbers_0_.stiffness_translation_0.png" in pngs
    assert len(pngs) == 10            # modes, modes_by_kind, tip, clevis_blade, hub vs each of the 2 parameters
    assert all((tmp_path / "r" / p).stat().st_size > 5000 for p in pngs)
    table = (tmp_path / "r" / "table.md").read_text()
    assert table.count("| grid_") == 6
    assert main(["sweep", "report", str(out), "--out", str(tmp_path / "r1"), "--x", "snubbers[0].stiffness_translation",
                 "--y", "mode_[12]_hz"]) == 0
    assert [p.name for p in (tmp_path / "r1").glob("*.png")] == ["selected_vs_snubbers_0_.stiffness_translation_0.png"]
    capsys.readouterr()
    assert main(["sweep", "report", str(out), "--y", "nope_*"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "nope_*" in err


SCENARIO = """name: sine_load
rotor_speed: [[0.0, 20.0]]
loads:
  - {beam: blade, at: end, force: [0.0, 0.0, 40.0], profile: sine, frequency: 9.5493}
"""


def _simulate_sweep(tmp: Path) -> Path:
    _write(tmp / "scenario.yaml", SCENARIO)
    return _write(tmp / "sim.yaml", f"""
model: {SMALL}
scenario: scenario.yaml
analysis: {{type: simulate, duration: 0.36, dt: 2.0e-3, record_rate: 500}}
grid:
  scenario.loads[0].force: [[0.0, 0.0, 40.0], [0.0, 0.0, 80.0]]
  beams[name=blade].section.EI_flap: [6.0e3, 1.2e4]
""")


def _default_sigint() -> None:
    """(in the child) SIGINT as a terminal's shell leaves it for a foreground
    job: a test run started in the background of a non-interactive shell
    (`make test &`) has SIGINT ignored, every child inherits that, and the
    driver would never see the Ctrl-C these tests send."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args, **kw):
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            start_new_session=True, preexec_fn=_default_sigint, **kw)


def _stop_group(proc) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(10)


@pytest.mark.slow
def test_scheduler_with_two_workers_equals_local_run(tmp_path):
    """A real `dask scheduler` and two `dask worker` processes on 127.0.0.1
    (random ports) run a small simulate sweep through --scheduler; every
    result column equals the local-cluster run of the same sweep (same code,
    same machine: 1e-12 relative).  Each case's MCAP is in the node's layout
    (readable by `log info`) and holds every step (record_rate = 1/dt), so its
    blade-root clevis Fz extremes equal the table's (1e-9 relative: Probe
    multipliers vs the node's clevis loads); the 3P harmonic of a load at 3P
    is the largest."""
    from bearingless_ros.logs import RunLog
    from bearingless_ros.sweeps.runner import run_sweep

    f = _simulate_sweep(tmp_path)
    dask = Path(sys.executable).parent / "dask"
    sched_file = tmp_path / "scheduler.json"
    procs = [_start([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(sched_file)])]
    try:
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            procs.append(_start([str(dask), "worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                                 "--no-dashboard", "--name", f"w{len(procs)}"]))
        from distributed import Client
        with Client(address, timeout="30s") as c:          # both workers up before the sweep starts
            c.wait_for_workers(2, timeout=120)
        remote = tmp_path / "remote"
        run = _cli("sweep", f, "--out", remote, "--scheduler", address)
        assert run.returncode == 0, run.stderr
        man = json.loads((remote / "sweep.json").read_text())
        assert man["runs"][-1]["scheduler"] == address and len(man["runs"][-1]["workers"]) == 2
        # nanny workers run with Dask's MALLOC_TRIM_THRESHOLD_ (8 x the page faults per case): the driver names them
        assert "2 worker(s) run with MALLOC_TRIM_THRESHOLD_ set" in run.stdout + run.stderr
    finally:
        for p in reversed(procs):
            _stop_group(p)
    local = tmp_path / "local"
    said = []
    res = run_sweep(load_sweep(f), local, workers=1, progress=False, say=said.append)
    assert res.counts["ok"] == 4
    assert not any("MALLOC_TRIM_THRESHOLD_" in line for line in said)     # the local cluster's workers unset it
    a, b = pd.read_parquet(remote / "cases.parquet"), pd.read_parquet(local / "cases.parquet")
    assert list(a.case) == list(b.case) and list(a.key) == list(b.key) and (a.status == "ok").all()
    results = [c for c in a.columns if c.startswith(("tip_", "clevis_", "hub_"))]
    assert len(results) == 4 * 3 * 8 + 4 * 6 * 8 + 2 * 6 * 8
    np.testing.assert_allclose(a[results].to_numpy(float), b[results].to_numpy(float), rtol=1e-12, atol=1e-15)
    assert set(a.worker) <= {w["address"] for w in man["runs"][-1]["workers"]}
    row = a.iloc[1]
    mcap = remote / row.result_file
    info = _cli("log", "info", mcap)
    assert info.returncode == 0, info.stderr
    assert "/clevis/blade/wrench" in info.stdout and "model 'small_rotor'" in info.stdout
    with RunLog(mcap) as log:
        d = log.load()
    fz = d.clevis["blade"].values[:, 2]
    assert len(fz) == 181                              # t = 0 and every step of 2 ms to 0.36 s
    scale = np.abs(fz).max()
    assert abs(fz.max() - row.clevis_blade_fz_N_max) <= 1e-9 * scale
    assert abs(fz.min() - row.clevis_blade_fz_N_min) <= 1e-9 * scale
    harmonics = [row[f"clevis_blade_fz_N_{k}p"] for k in range(1, 5)]
    assert int(np.argmax(harmonics)) == 2


def test_harmonic_amplitudes_exact():
    """Reference: a signal that is a sum of harmonics of the azimuth (mean
    3, 1P amplitude 2, 3P amplitude 0.5, phases arbitrary) over 1.4
    revolutions of a non-uniform speed: amplitudes recovered to 1e-10; less
    than one revolution gives NaN."""
    t = np.linspace(0.0, 0.3, 400)
    psi = 2 * np.pi * 1.4 * (t / 0.3) ** 1.2
    v = 3.0 + 2.0 * np.cos(psi + 0.3) + 0.5 * np.sin(3 * psi - 1.0)
    amp = harmonic_amplitudes(psi, v, 4)
    np.testing.assert_allclose(amp, [2.0, 0.0, 0.5, 0.0], atol=1e-10)
    assert np.isnan(harmonic_amplitudes(psi[:200], v[:200], 4)).all()


def _records(out: Path) -> dict:
    recs = {}
    for f in (out / "cases").glob("*/record.json"):
        r = json.loads(f.read_text())
        recs[r["case"]] = r
    return recs


def _wait_records(out: Path, n: int, proc, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while len(list((out / "cases").glob("*/record.json"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "the sweep made no progress"
        time.sleep(0.05)


def _wait_reported(proc, n: int, timeout: float = 120.0) -> list[str]:
    """Read the driver's progress lines (stderr, not a terminal: one line per
    finished case, `... | <case> ok (...)`) until ``n`` distinct cases are
    reported; their names."""
    import re
    import threading

    names: list[str] = []
    seen = threading.Event()

    def read():
        for line in proc.stderr:
            m = re.search(r"\| (\S+) ok \(", line)
            if m and m.group(1) not in names:
                names.append(m.group(1))
                if len(names) >= n:
                    seen.set()
        seen.set()

    threading.Thread(target=read, daemon=True).start()
    assert seen.wait(timeout), "the sweep reported nothing"
    assert len(names) >= n, "the driver ended before it reported enough cases"
    return list(names)


def _children(pid: int) -> list[int]:
    import psutil
    try:
        return [c.pid for c in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _all_gone(pids: list[int], timeout: float = 20.0) -> bool:
    import psutil
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        if not alive:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.slow
def test_resume_after_sigint_and_sigkill(tmp_path):
    """Run 1 is stopped by Ctrl-C (SIGINT to the driver's whole process group,
    as a terminal sends it): exit 130, the table has every case once (ok or
    pending), the worker processes are gone.  Run 2 is killed with SIGKILL:
    its workers exit too.  Run 3 finishes: every case present exactly once,
    all ok, and no finished case was computed again (each record keeps the
    run that computed it, attempts = 1)."""
    speeds = [round(float(v), 3) for v in np.linspace(0.0, 44.506, 12)]
    f = _write(tmp_path / "resume.yaml", f"""
model: {BMR}
analysis: {{type: modes, modes: 4}}
grid:
  rotor.rotor_speed: {speeds}
""")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "bearingless_ros", "sweep", str(f), "--out", str(out), "--workers", "1"]
    p1 = _start(cmd, cwd=ROOT)
    try:
        _wait_records(out, 2, p1)
        kids = _children(p1.pid)
        assert kids, "the local cluster's worker processes"
        os.killpg(p1.pid, signal.SIGINT)
        _, err = p1.communicate(timeout=60)
    finally:
        if p1.poll() is None:
            _stop_group(p1)
    assert p1.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    assert _all_gone(kids), "worker processes left behind by Ctrl-C"
    df = pd.read_parquet(out / "cases.parquet")
    assert sorted(df.case) == sorted(f"grid_{k:04d}" for k in range(12))
    first = {n: r for n, r in _records(out).items() if r["status"] == "ok"}
    assert 2 <= len(first) < 12 and set(df[df.status == "ok"].case) == set(first)
    assert set(df.status) <= {"ok", "pending"}

    p2 = _start(cmd, cwd=ROOT)
    try:
        reported = _wait_reported(p2, 2)            # killed the moment it has said two cases are finished
        kids = _children(p2.pid)
        p2.kill()
        p2.wait(10)
    finally:
        _stop_group(p2)
    assert _all_gone(kids), "worker processes outlived the SIGKILLed driver"
    second = _records(out)
    assert len(second) < 12, "run 2 finished before it was killed"
    # nothing the killed driver reported as finished is lost: each such case has a complete record
    # (its files there at the sizes it names) of run 2
    from bearingless_ros.sweeps.store import SweepStore
    with SweepStore(out) as st:
        complete = {r["case"]: r for r in st.records().values()}
    assert len(reported) >= 2 and set(reported) <= set(complete), (reported, sorted(complete))
    assert all(complete[n]["run"] != first.get(n, {}).get("run") and complete[n]["status"] == "ok" for n in reported)

    p3 = _cli(*cmd[3:])
    assert p3.returncode == 0, p3.stderr
    assert f"{len(second)} of 12 cases already finished" in p3.stderr
    df = pd.read_parquet(out / "cases.parquet")
    assert sorted(df.case) == sorted(f"grid_{k:04d}" for k in range(12)) and (df.status == "ok").all()
    final = _records(out)
    assert len(final) == 12
    for name, rec in second.items():
        assert final[name]["run"] == rec["run"] and final[name]["finished"] == rec["finished"], name
    assert all(r["attempts"] == 1 for r in final.values())
    assert len({r["run"] for r in final.values()}) == 3
    man = json.loads((out / "sweep.json").read_text())
    assert [r.get("interrupted") for r in man["runs"]] == [True, False]     # the killed run wrote nothing


@pytest.mark.slow
def test_durable_writes_batched_and_torn_cases_rerun(tmp_path, monkeypatch):
    """Durability of the output directory (store.py): every result file,
    record and case directory written in a run is fsynced by the time the
    run returns, in batches (fewer syncs than cases) -- a machine crash can
    lose only the last batch; and a record that does not match its files (a
    result file truncated or missing, a torn record: what such a crash
    leaves) counts as not finished, so the rerun computes exactly those
    cases and leaves the others alone."""
    from bearingless_ros.sweeps import store as store_mod
    from bearingless_ros.sweeps.runner import run_sweep

    synced: list[Path] = []
    real = store_mod._fsync_path
    monkeypatch.setattr(store_mod, "_fsync_path", lambda p: (synced.append(Path(p)), real(p)))
    f = _write(tmp_path / "s.yaml", f"model: {SMALL}\nanalysis: {{type: static}}\n"
                                     "grid:\n  rotor.rotor_speed: [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]\n")
    out = tmp_path / "out"
    run = run_sweep(load_sweep(f), out, workers=1, progress=False, say=lambda line: None)
    assert run.counts["ok"] == 6
    written = [p for p in (out / "cases").rglob("*") if not p.name.startswith(".")]
    assert len(written) == 6 * 3                      # per case: its directory, result.json, record.json
    assert set(written) <= set(synced) and out / "cases" in synced
    assert 1 <= synced.count(out / "cases") < 6                 # one per batch
    first = _records(out)
    assert all(r["file_sizes"] == {n: (out / n).stat().st_size for n in r["files"]} for r in first.values())

    # what a crash before the batch's fsync can leave behind
    res1 = out / first["grid_0001"]["files"][0]
    res1.write_bytes(res1.read_bytes()[: res1.stat().st_size // 2])          # truncated result
    (out / first["grid_0002"]["files"][0]).unlink()                          # result never written
    rec3 = out / "cases" / first["grid_0003"]["key"][:16] / "record.json"
    rec3.write_text(rec3.read_text()[:200])                                  # torn record
    run2 = run_sweep(load_sweep(f), out, workers=1, progress=False, say=lambda line: None)
    assert run2.skipped == 3 and run2.computed == 3 and run2.counts["ok"] == 6
    again = _records(out)
    assert {n for n in again if again[n]["run"] != first[n]["run"]} == {"grid_0001", "grid_0002", "grid_0003"}
    for n in ("grid_0000", "grid_0004", "grid_0005"):
        assert again[n] == first[n]
    df = pd.read_parquet(out / "cases.parquet")
    assert (df.status == "ok").all() and len(df) == 6
    np.testing.assert_allclose(df.tip_blade_uz_m[1], first["grid_0001"]["results"]["tip_blade_uz_m"], rtol=1e-12)


def test_local_worker_writes_case_and_fails_cleanly(tmp_path):
    """`case.run_case_into` (what a local worker runs): the case's result
    file and record land in its directory, the record names the file with
    its size and equals what `run_case` computes (same results, 0
    tolerance: same code, same process); a directory that cannot be
    created fails the case with one line naming it, and never raises."""
    from bearingless_ros.sweeps.case import run_case, run_case_into

    f = _write(tmp_path / "s.yaml", f"model: {SMALL}\nanalysis: {{type: static}}\ngrid: {{rotor.rotor_speed: [10.0]}}\n")
    sweep = load_sweep(f)
    task = sweep.cases[0].task(sweep)
    d = tmp_path / "cases" / "abc"
    assert run_case_into(task, str(d), "r1", 3) == {"status": "ok"}
    rec = json.loads((d / "record.json").read_text())
    assert rec["run"] == "r1" and rec["attempts"] == 3 and rec["files"] == ["cases/abc/result.json"]
    assert rec["file_sizes"] == {"cases/abc/result.json": (d / "result.json").stat().st_size}
    assert rec["results"] == run_case(task)["results"]
    (tmp_path / "file").write_text("")
    bad = run_case_into(task, str(tmp_path / "file" / "abc"), "r1", 1)
    assert bad["status"] == "failed" and "cannot write the case's files to" in bad["error"], bad
    assert "\n" not in bad["error"]


BAD = {
    "unknown path": ("grid:\n  rotor.rotor_sped: [1.0, 2.0]\n", ["grid: rotor.rotor_sped", "unknown field"]),
    "unknown case path": ("cases:\n  - name: tipload\n    set:\n      beams[name=blad].point_loads[0].force: [0, 0, 1]\n",
                          ["case 'tipload'", "beams[name=blad]", "no item with name = 'blad'"]),
    "item out of range": ("cases:\n  - set:\n      snubbers[3].stiffness_translation: [1, 1, 1]\n",
                          ["case 'case_0'", "snubbers[3]", "no such item"]),
    "wrong type": ("grid:\n  rotor.rotor_speed: [10.0, fast]\n",
                   ["grid: rotor.rotor_speed[1] = fast", "model rotor.rotor_speed", "must be a number"]),
    "wrong vector type": ("cases:\n  - name: v\n    set:\n      snubbers[0].stiffness_translation: 5.0\n",
                          ["case 'v'", "snubbers[0].stiffness_translation", "must be a list of 3 numbers"]),
    "empty grid axis": ("grid:\n  rotor.rotor_speed: []\n", ["grid: rotor.rotor_speed", "empty list of values"]),
    "empty grid": ("grid: {}\n", ["grid", "empty grid"]),
    "nothing to sweep": ("", ["give a grid and/or a list of cases"]),
}


@pytest.mark.parametrize("what", list(BAD))
def test_bad_sweep_files_one_line_exit_2(tmp_path, what, capsys):
    """Each bad sweep file is refused before anything runs: exit 2, one line
    on stderr naming the file, the case or grid axis and the path; no
    output directory is created."""
    from bearingless_ros.cli import main

    body, needles = BAD[what]
    f = _write(tmp_path / "bad.yaml", f"model: {SNUBBER}\nanalysis: {{type: static}}\n{body}")
    code = main(["sweep", str(f), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"bearingless-rotor: sweep error: {f}: "), err
    for n in needles:
        assert n in err, (n, err)
    assert not (tmp_path / "out").exists()


def test_missing_base_model_cli(tmp_path):
    """A sweep whose base model file does not exist: one line, exit 2, from
    the installed command's code path (a subprocess)."""
    f = _write(tmp_path / "s.yaml", "model: nope.yaml\nanalysis: {type: static}\ngrid: {rotor.rotor_speed: [1.0]}\n")
    run = _cli("sweep", f, "--out", tmp_path / "out")
    assert run.returncode == 2
    assert run.stderr.strip() == f"bearingless-rotor: sweep error: {f}: model: nope.yaml: cannot read file (No such file or directory)"


def test_override_paths():
    """Paths parse into fields, indices and selectors; an override through a
    YAML anchor changes only the place it names; a missing mapping is
    created, a missing list item is an error naming the path."""
    assert parse_path("beams[name=blade].point_loads[0].force") == [
        ("field", "beams"), ("select", "name", "blade"), ("field", "point_loads"), ("index", 0), ("field", "force")]
    for bad in ("", "rotor..speed", "beams[", "beams[-1]", "beams[x]", "1rotor"):
        with pytest.raises(PathError):
            parse_path(bad)
    from bearingless_ros.configuration.model_config import read_yaml
    data = read_yaml(BMR)
    from bearingless_ros.sweeps.spec import _plain
    data = _plain(data)
    apply_override(data, MODEL_SCHEMA, parse_path("beams[name=flexbeam_1].sections[0].GJ"), 300.0)
    assert data["beams"][0]["sections"][0]["GJ"] == 300.0 and data["beams"][1]["sections"][0]["GJ"] == 250.0
    apply_override(data, MODEL_SCHEMA, parse_path("rotor.gravity[2]"), -9.81)
    assert data["rotor"]["gravity"] == [0.0, 0.0, -9.81]
    apply_override(data, MODEL_SCHEMA, parse_path("solver.tolerance"), 1e-9)
    assert data["solver"] == {"load_steps": 2, "tolerance": 1e-9}
    MODEL_SCHEMA.validate(data, "x", "")
    # through a sweep file: the anchored flexbeam sections of bo105_bmr are two places
    f = ROOT / "test" / "data" / "_anchor_sweep.yaml"
    try:
        f.write_text(f"model: {BMR}\nanalysis: {{type: static}}\ngrid:\n  beams[name=flexbeam_1].sections[0].GJ: [300.0]\n")
        case = load_sweep(f, build=False).cases[0]
    finally:
        f.unlink()
    from bearingless_ros.configuration.model_config import yaml_load
    merged = yaml_load(case.model_yaml)
    assert [b["sections"][0]["GJ"] for b in merged["beams"][:2]] == [300.0, 250.0]
    assert "extends" not in merged and "&" not in case.model_yaml
    with pytest.raises(PathError, match=r"beams\[7\]: no such item"):
        apply_override(data, MODEL_SCHEMA, parse_path("beams[7].name"), "x")
    with pytest.raises(PathError, match="unknown field"):
        apply_override(data, MODEL_SCHEMA, parse_path("beams[0].geometry.keypointz"), [])


def test_docs_sweeps_md_is_current():
    """docs/sweeps.md is generated from the validator; regenerate with
    `python tools/gen_config_docs.py` when this fails."""
    from bearingless_ros.sweeps.docs import sweeps_reference
    assert (ROOT / "docs" / "sweeps.md").read_text() == sweeps_reference()


def test_lower_layers_do_not_import_the_sweep_runner():
    """mechanics, analyses, configuration and the runtime import neither the
    sweeps adapter nor Dask."""
    pkg = ROOT / "bearingless_ros"
    files = [*pkg.glob("mechanics/*.py"), *pkg.glob("analyses/*.py"), *pkg.glob("configuration/*.py"),
             *pkg.glob("rotor/*.py")]
    for f in files:
        for node in ast.walk(ast.parse(f.read_text())):
            # a relative import (``from .distributed import``) is the package's own module, not Dask's
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else \
                [f"{'.' * node.level}{node.module or ''}"] if isinstance(node, ast.ImportFrom) else []
            for n in names:
                assert "sweeps" not in n and not n.startswith(("dask", "distributed")), (f, n)


def test_documented_dask_config_is_the_local_clusters():
    """The Dask config file docs/sweeps.md gives for a cluster of one's own
    (``--scheduler``), read the way Dask reads a config file, sets every
    setting the runner gives its local cluster to the same value (the
    profiler off, the housekeeping intervals, no MALLOC_TRIM_THRESHOLD_ from
    the nanny); exact equality of each value."""
    import re

    import dask
    import yaml

    from bearingless_ros.sweeps.runner import _CLUSTER_CONFIG, _WORKER_ENVIRON

    text = (ROOT / "docs" / "sweeps.md").read_text()
    block = re.search(r"```yaml\n(.*?)```", text[text.index("For a cluster of your own"):], re.S).group(1)
    documented = yaml.safe_load("\n".join(line[2:] for line in block.splitlines()))
    expected = {**_CLUSTER_CONFIG, **_WORKER_ENVIRON}
    assert expected["distributed.worker.profile.enabled"] is False
    with dask.config.set(documented):
        for key, value in expected.items():
            assert dask.config.get(key) == value, key
    flat = {}

    def walk(node, prefix):
        for k, v in node.items():
            walk(v, f"{prefix}{k}.") if isinstance(v, dict) else flat.setdefault(f"{prefix}{k}", v)
    walk(documented, "")
    assert flat == expected                 # nothing documented that the runner does not set


# ------------------------------------------------------------------ sweep files: same limits as model files
TABLE1 = ROOT / "config" / "table1_cantilever.yaml"


def _refused(capsys, f: Path, out: Path) -> str:
    """The one stderr line of a sweep refused with exit 2 before anything ran."""
    from bearingless_ros.cli import main

    code = main(["sweep", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    return err.strip()


def test_sweep_file_not_utf8_is_a_sweep_error(tmp_path, capsys):
    """D6: a sweep file that is not UTF-8 is one `sweep error` line (exit 2)
    from the model files' parser, not a UnicodeDecodeError traceback."""
    f = tmp_path / "garbage.yaml"
    f.write_bytes(b"mod\xabel: x\n" + bytes(range(128, 256)))
    assert _refused(capsys, f, tmp_path / "out") == \
        f"bearingless-rotor: sweep error: {f}: not UTF-8 text (line 1: byte b'\\xab')"


def test_sweep_file_size_and_alias_limits(tmp_path, capsys):
    """D7: a sweep file has the model files' limits: at most 1 MiB, at most
    500 000 values (every use of an alias counted: an alias bomb is refused
    at once), one line each, exit 2."""
    from bearingless_ros.configuration.model_config import MAX_FILE_BYTES, MAX_VALUES

    body = f"model: {TABLE1}\nanalysis: {{type: static}}\ngrid: {{rotor.rotor_speed: [0.0]}}\n"
    big = _write(tmp_path / "big.yaml", body + ("# " + "x" * 98 + "\n") * 30_000)
    size = big.stat().st_size
    assert size > MAX_FILE_BYTES
    assert _refused(capsys, big, tmp_path / "out") == (
        f"bearingless-rotor: sweep error: {big}: file is {size} bytes; model, scenario and sweep files may "
        f"have at most {MAX_FILE_BYTES} bytes (1 MiB)")
    # 10^6 values from 6 levels of 10 aliases (the tester's had 9 levels: 10^9 values, hung)
    levels = ["k0: &a0 [1,1,1,1,1,1,1,1,1,1]"]
    levels += [f"k{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 6)]
    bomb = _write(tmp_path / "bomb.yaml", body + "cases:\n  - name: c\n    set:\n      name: {"
                  + ", ".join(levels) + "}\n")
    t0 = time.monotonic()
    assert _refused(capsys, bomb, tmp_path / "out") == (
        f"bearingless-rotor: sweep error: {bomb}: more than {MAX_VALUES} values (every use of a YAML alias counts)")
    assert time.monotonic() - t0 < 10


def test_workers_out_of_range_is_an_argument_error(tmp_path, capsys):
    """D8: `--workers` above the allowed range (at most 4 per core this
    process may use, and at most 256) is an argparse error (exit 2) naming
    the range, before any cluster starts or the output directory is made;
    `run_sweep` refuses it too."""
    from bearingless_ros.cli import build_parser, main
    from bearingless_ros.sweeps.runner import MAX_WORKERS, WORKERS_PER_CORE, ClusterError, local_cores, \
        max_local_workers, run_sweep

    assert (MAX_WORKERS, WORKERS_PER_CORE) == (256, 4)
    assert max_local_workers() == min(256, 4 * local_cores())
    f = _write(tmp_path / "s.yaml", f"model: {TABLE1}\nanalysis: {{type: static}}\ngrid: {{rotor.rotor_speed: [0.0]}}\n")
    out = tmp_path / "out"
    for bad in ("100000", str(max_local_workers() + 1), "0"):
        with pytest.raises(SystemExit) as exc:
            main(["sweep", str(f), "--out", str(out), "--workers", bad])
        err = capsys.readouterr().err
        assert exc.value.code == 2
        assert err.strip().splitlines()[-1] == (
            f"bearingless-rotor sweep run: error: argument --workers: must be 1 .. {max_local_workers()} "
            f"(at most {WORKERS_PER_CORE} per core of the {local_cores()} this process may use, and at most "
            f"{MAX_WORKERS}), got {bad}"), err
        assert not out.exists()
    with pytest.raises(ClusterError, match=rf"workers: must be 1 \.\. {max_local_workers()} "):
        run_sweep(load_sweep(f, build=False), out, workers=100000)
    assert not out.exists()
    sub = build_parser()._subparsers._group_actions[0].choices["sweep"]._subparsers._group_actions[0].choices["run"]
    assert f"at most {WORKERS_PER_CORE} per core, and at most {MAX_WORKERS}" in " ".join(sub.format_help().split())


def test_bad_scheduler_address_prompt_clean_exit(tmp_path):
    """D9: a `--scheduler` that is not an address (here: no port) is one
    line, exit 2, at once: no wait for the half-made client's close at exit
    and no `Exception ignored` after the message; no output directory."""
    f = _write(tmp_path / "s.yaml", f"model: {TABLE1}\nanalysis: {{type: static}}\ngrid: {{rotor.rotor_speed: [0.0]}}\n")
    t0 = time.monotonic()
    run = _cli("sweep", f, "--out", tmp_path / "out", "--scheduler", "notanaddress", timeout=120)
    wall = time.monotonic() - t0
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip() == ("bearingless-rotor: cannot connect to the Dask scheduler at notanaddress: missing "
                                  "port number in address 'notanaddress' (give HOST:PORT, e.g. tcp://host:8786)"), \
        run.stderr
    assert wall < 15, wall
    assert not (tmp_path / "out").exists()
    from bearingless_ros.sweeps.runner import check_scheduler_address
    for good in ("tcp://head:8786", "head:8786", "tls://[::1]:8786", "ws://10.0.0.1:80"):
        check_scheduler_address(good)
    for bad, why in (("tcp://head:99999", "port 99999 out of range 1 .. 65535"), ("tcp://head:0", "port 0 out of range"),
                     ("tcp://head:x", "port 'x' is not a number"), ("tcp://:8786", "no host"),
                     ("foo://head:1", "unknown address scheme 'foo'"), ("", "missing port number")):
        with pytest.raises(Exception, match=why) as exc:
            check_scheduler_address(bad)
        assert type(exc.value).__name__ == "ClusterError"


def test_half_made_client_is_closed(monkeypatch):
    """D9: a client whose connection fails inside Dask's constructor (here
    the address check is bypassed, so Dask itself refuses the address) is
    closed at once: nothing is left for its ``__del__`` to time out on at
    exit (the tester's 20 s wait and `Exception ignored ... TimeoutError`)."""
    import gc

    from distributed import Client

    from bearingless_ros.sweeps import runner

    def clients():
        return [o for o in gc.get_objects() if isinstance(o, Client)]
    before = {id(c) for c in clients()}
    monkeypatch.setattr(runner, "check_scheduler_address", lambda address: None, raising=False)
    with pytest.raises(runner.ClusterError, match="missing port number"):
        runner._start("notanaddress", None, ("static",), print)
    made = [c for c in clients() if id(c) not in before]
    assert made and all(c.status == "closed" for c in made), [c.status for c in made]


SOURCES = {
    "bad base model": ("model.yaml", "EI_flap: 50.0", "EI_flap: -5", "grid: {rotor.rotor_speed: [0.0]}\n",
                       "model: model.yaml: beams[0].section.EI_flap: must be >= 1e-12, <= 1e+18 N m^2, got -5"),
    "bad sweep set": ("model.yaml", None, None, "set: {rotor: 5}\ngrid: {rotor.rotor_speed: [0.0]}\n",
                      "set: model rotor: must be a mapping"),
    "bad case set": ("model.yaml", None, None, "cases:\n  - name: c\n    set: {rotor.rotor_speed: fast}\n",
                     "case 'c' (cases[0]): set: model rotor.rotor_speed: must be a number, got 'fast'"),
    "duplicate name": ("model.yaml", None, None, "cases:\n  - name: c1\n    set: {rotor.rotor_speed: 1.0}\n"
                       "  - name: c1\n    set: {rotor.rotor_speed: 2.0}\n",
                       "case 'c1' (cases[1]): duplicate case name (also cases[0])"),
    "name of a grid case": ("model.yaml", None, None, "grid: {rotor.rotor_speed: [1.0, 2.0]}\n"
                            "cases:\n  - name: grid_0001\n    set: {rotor.rotor_speed: 3.0}\n",
                            "case 'grid_0001' (cases[0]): duplicate case name (also the grid's case 1: "
                            "rotor.rotor_speed = 2)"),
}


@pytest.mark.parametrize("what", list(SOURCES))
def test_sweep_errors_name_their_source(tmp_path, what, capsys):
    """D11: an error is pinned on what is at fault: a bad base model is the
    model file's error (file, field, range) before any case; a bad `set`
    names the sweep's or the case's `set`; cases are cases[k] as in the file."""
    model, old, new, body, expected = SOURCES[what]
    text = TABLE1.read_text()
    if old is not None:
        assert old in text
        text = text.replace(old, new)
    _write(tmp_path / model, text)
    f = _write(tmp_path / "s.yaml", f"model: {model}\nanalysis: {{type: static}}\n{body}")
    err = _refused(capsys, f, tmp_path / "out")
    assert err.startswith(f"bearingless-rotor: sweep error: {f}: {expected}"), err


def test_bad_base_model_through_extends_names_the_parent(tmp_path, capsys):
    """D11: a base model whose bad value comes from the file it extends is
    reported as `load_config` reports it: the parent, as extended by the
    model, with the field and the range."""
    _write(tmp_path / "parent.yaml", TABLE1.read_text().replace("EI_flap: 50.0", "EI_flap: -5"))
    _write(tmp_path / "child.yaml", "extends: parent.yaml\ndescription: child\n")
    f = _write(tmp_path / "s.yaml", "model: child.yaml\nanalysis: {type: static}\ngrid: {rotor.rotor_speed: [0.0]}\n")
    assert _refused(capsys, f, tmp_path / "out") == (
        f"bearingless-rotor: sweep error: {f}: model: child.yaml: {tmp_path / 'parent.yaml'} (extended by "
        f"{tmp_path / 'child.yaml'}): beams[0].section.EI_flap: must be >= 1e-12, <= 1e+18 N m^2, got -5")


@pytest.mark.slow
def test_another_sweep_into_the_same_folder_is_said(tmp_path):
    """A second, different sweep run into the folder of a first one: said on
    stderr (its table and sweep.json now describe the second; the first's
    run history is not carried over), and the first's finished cases stay:
    running it again there reuses them (content-addressed case records)."""
    out = tmp_path / "out"

    def one_case(name: str, speed: float) -> Path:
        return _write(tmp_path / f"{name}.yaml", f"name: {name}\nmodel: {SNUBBER}\nanalysis: {{type: static}}\n"
                                                 f"grid:\n  rotor.rotor_speed: [{speed}]\n")
    a, b = one_case("first", 40.0), one_case("second", 41.0)
    run = _cli("sweep", a, "--out", out, "--workers", "1", "--quiet")
    assert run.returncode == 0 and "another sweep" not in run.stderr, run.stderr
    run = _cli("sweep", b, "--out", out, "--workers", "1", "--quiet")
    assert run.returncode == 0, run.stderr
    assert "held the results of another sweep ('first')" in run.stderr, run.stderr
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["sweep"]["name"] == "second" and len(manifest["runs"]) == 1
    run = _cli("sweep", a, "--out", out, "--workers", "1", "--quiet")
    assert run.returncode == 0 and "('second')" in run.stderr and "1 of 1 cases already finished" in run.stderr


@pytest.mark.slow
def test_simulate_sweep_of_the_shipped_air_model(tmp_path):
    """A time-run sweep on the shipped BO-105/BMR file (built-in aerodynamics),
    as docs/sweeps.md shows one: every case ok, with the rotor's air values
    as columns (``aero_thrust_N_mean`` ..., their units in the name) next to
    the structural ones.  Every case failed before (the two-part names
    ``aero/thrust`` of the air values had no column name), while a model
    without air passed."""
    _write(tmp_path / "hover.yaml", "name: hover\nrotor_speed: [[0.0, 44.506]]\n")
    f = _write(tmp_path / "air.yaml", f"""
model: {ROOT / 'config' / 'bo105_bmr.yaml'}
scenario: hover.yaml
analysis: {{type: simulate, duration: 0.02, dt: 3.92e-4, statistics_from: 0.0}}
grid:
  rotor.rotor_speed: [44.506]
""")
    out = tmp_path / "out"
    run = _cli("sweep", f, "--out", out, "--workers", "1", "--quiet")
    assert run.returncode == 0, run.stderr
    df = pd.read_parquet(out / "cases.parquet")
    assert list(df.status) == ["ok"], df.error.tolist()
    for c in ("aero_thrust_N_mean", "aero_torque_Nm_rms", "aero_power_W_max", "aero_induced_velocity_m_per_s_1p",
              "tip_blade_uz_m_mean"):
        assert c in df.columns, c
    assert df.aero_thrust_N_mean.iloc[0] > 0.0


class _DaskCluster:
    """A real `dask scheduler` on 127.0.0.1 (a random port) and `dask worker`
    processes (single-threaded, no nanny), each in its own session with its
    log in a file; ``kill_scheduler`` / ``kill_workers`` send SIGKILL."""

    def __init__(self, tmp: Path, tag: str) -> None:
        self.tmp, self.tag = tmp, tag
        self.dask = Path(sys.executable).parent / "dask"
        self.procs: list = []
        self.workers: list = []
        sched_file = tmp / f"scheduler-{tag}.json"
        self.scheduler = self._popen([str(self.dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                      "--no-dashboard", "--scheduler-file", str(sched_file)], "scheduler")
        t0 = time.monotonic()
        while not (sched_file.exists() and sched_file.stat().st_size):
            assert self.scheduler.poll() is None and time.monotonic() - t0 < 60, "the scheduler did not start"
            time.sleep(0.1)
        self.address = json.loads(sched_file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:")

    def _popen(self, args, name):
        log = open(self.tmp / f"{self.tag}-{name}.log", "w")
        proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=ENV, start_new_session=True)
        log.close()
        self.procs.append(proc)
        return proc

    def add_workers(self, n: int) -> None:
        for _ in range(n):
            self.workers.append(self._popen([str(self.dask), "worker", self.address, "--nthreads", "1",
                                             "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"],
                                            f"worker{len(self.workers)}"))

    def wait_for_workers(self, n: int) -> None:
        from distributed import Client
        with Client(self.address, timeout="30s") as c:
            c.wait_for_workers(n, timeout=120)

    def kill_scheduler(self) -> None:
        self.scheduler.kill()
        self.scheduler.wait(10)

    def kill_workers(self) -> None:
        for w in self.workers:
            w.kill()
            w.wait(10)

    def __enter__(self) -> "_DaskCluster":
        return self

    def __exit__(self, *exc) -> None:
        for p in reversed(self.procs):
            _stop_group(p)


def _driver(cmd, err: Path):
    """The sweep command in its own session, stderr to the file ``err``
    (read while it runs)."""
    with open(err, "w") as fh:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=fh, text=True, env=ENV, cwd=ROOT,
                                start_new_session=True)


def _wait_for(cond, proc, what: str, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert proc.poll() is None, f"the driver ended before {what}: {proc.communicate()}"
        assert time.monotonic() - t0 < timeout, f"no {what} in {timeout} s"
        time.sleep(0.05)


def _static_grid(tmp: Path, n_speeds: int) -> Path:
    """``2 n_speeds`` static cases of the BO-105 BMR (0.1 - 1 s each here)."""
    speeds = [round(float(v), 4) for v in np.linspace(0.0, 44.506, n_speeds)]
    return _write(tmp / "grid_static.yaml", f"""
name: lose_it
model: {BMR}
analysis: {{type: static}}
grid:
  rotor.rotor_speed: {speeds}
  solver.load_steps: [1, 2]
""")


def _lost_line(err: str, address: str, total: int) -> tuple[int, int]:
    """The one line a sweep that lost its scheduler ends with; (done, not run)."""
    import re
    lines = [ln for ln in err.splitlines() if "scheduler" in ln and "to run on" not in ln]
    assert len(lines) == 1, err
    m = re.fullmatch(rf"bearingless-rotor: lost the Dask scheduler at {re.escape(address)}; (\d+) of {total} "
                     r"cases done, (\d+) not run; rerun the same command to go on", lines[0])
    assert m, lines[0]
    return int(m.group(1)), int(m.group(2))


@pytest.mark.slow
def test_sweep_that_loses_its_scheduler_stops_cleanly_and_resumes(tmp_path):
    """The scheduler of a `--scheduler` sweep is SIGKILLed once six cases
    are on disk: the driver ends with exit 2 and one line naming the
    scheduler and the counts (no traceback, no Dask log), the cases it had
    not finished are pending in the table and sweep.json (not failed: their
    futures were only cancelled by the lost connection), and a rerun on a
    fresh cluster runs exactly those and finishes the sweep."""
    f = _static_grid(tmp_path, 24)
    out = tmp_path / "out"
    err = tmp_path / "driver1.err"
    with _DaskCluster(tmp_path, "first") as cluster:
        cluster.add_workers(2)
        cluster.wait_for_workers(2)
        cmd = [sys.executable, "-m", "bearingless_ros", "sweep", str(f), "--out", str(out),
               "--scheduler", cluster.address]
        drv = _driver(cmd, err)
        try:
            _wait_for(lambda: len(list((out / "cases").glob("*/record.json"))) >= 6, drv, "six records")
            cluster.kill_scheduler()
            stdout, _ = drv.communicate(timeout=60)
        finally:
            _stop_group(drv)
    text = err.read_text()
    assert drv.returncode == 2, text
    assert "Traceback" not in text and "distributed." not in text and "Error" not in text, text
    progress = [ln for ln in text.splitlines() if " | grid_" in ln]
    assert all(" ok (" in ln for ln in progress), progress
    others = [ln for ln in text.splitlines() if " | grid_" not in ln]
    assert len(others) == 2 and others[0] == f"sweep 'lose_it': 48 case(s) to run on 2 worker(s) (scheduler " \
        f"{cluster.address})", text
    done, not_run = _lost_line(text, cluster.address, 48)
    df = pd.read_parquet(out / "cases.parquet")
    ok = set(df[df.status == "ok"].case)
    assert done == len(ok) >= 6 and not_run == 48 - done >= 1, (done, not_run)
    assert set(df.status) == {"ok", "pending"} and (df[df.status == "pending"].error == "").all()
    first = _records(out)
    assert set(first) == ok and all(r["status"] == "ok" for r in first.values())
    man = json.loads((out / "sweep.json").read_text())
    assert man["counts"] == {"cases": 48, "ok": done, "failed": 0, "pending": not_run}
    assert {c["case"] for c in man["cases"] if c["status"] == "pending"} == set(df.case) - ok
    assert man["runs"][-1]["scheduler_lost"] is True and man["runs"][-1]["interrupted"] is False

    with _DaskCluster(tmp_path, "second") as cluster:
        cluster.add_workers(2)
        cluster.wait_for_workers(2)
        rerun = _cli("sweep", f, "--out", out, "--scheduler", cluster.address, "--quiet")
    assert rerun.returncode == 0, rerun.stderr
    assert f"{done} of 48 cases already finished" in rerun.stderr and f"{not_run} case(s) to run" in rerun.stderr
    df = pd.read_parquet(out / "cases.parquet")
    assert len(df) == 48 and (df.status == "ok").all()
    final = _records(out)
    assert all(final[n]["run"] == r["run"] and final[n]["attempts"] == 1 for n, r in first.items())
    assert all(r["attempts"] == 1 for r in final.values()) and len({r["run"] for r in final.values()}) == 2


@pytest.mark.slow
def test_scheduler_lost_before_any_case_ran(tmp_path):
    """The scheduler is SIGKILLed while the driver waits for its first
    worker: the same one line (0 cases done, every one not run), exit 2, and
    the table lists every case as pending (not "has no workers (waited
    30 s)" after a second, as before)."""
    f = _static_grid(tmp_path, 3)
    out = tmp_path / "out"
    err = tmp_path / "driver.err"
    from distributed import Client

    with _DaskCluster(tmp_path, "empty") as cluster:
        drv = _driver([sys.executable, "-m", "bearingless_ros", "sweep", str(f), "--out", str(out),
                       "--scheduler", cluster.address], err)
        try:
            with Client(cluster.address, timeout="30s") as watcher:     # the driver's client registered
                ours = {watcher.id, "fire-and-forget"}
                _wait_for(lambda: set(watcher.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.clients)))
                          - ours, drv, "the driver's client at the scheduler")
            cluster.kill_scheduler()
            drv.communicate(timeout=60)
        finally:
            _stop_group(drv)
    text = err.read_text()
    assert drv.returncode == 2 and "Traceback" not in text and "distributed." not in text, text
    assert _lost_line(text, cluster.address, 6) == (0, 6)
    assert text.strip().splitlines() == [
        f"bearingless-rotor: lost the Dask scheduler at {cluster.address}; 0 of 6 cases done, 6 not run; "
        "rerun the same command to go on"]
    df = pd.read_parquet(out / "cases.parquet")
    assert len(df) == 6 and (df.status == "pending").all()
    assert json.loads((out / "sweep.json").read_text())["counts"]["pending"] == 6


@pytest.mark.slow
def test_sweep_waits_while_its_scheduler_has_no_workers(tmp_path):
    """Every worker of a `--scheduler` sweep is SIGKILLed mid-sweep, the
    scheduler stays: the scheduler keeps the cases for workers to come, and
    the driver says so in one line (it was silent, its progress frozen);
    a worker started then finishes the sweep, said in one line too."""
    f = _static_grid(tmp_path, 24)
    out = tmp_path / "out"
    err = tmp_path / "driver.err"
    with _DaskCluster(tmp_path, "starved") as cluster:
        cluster.add_workers(2)
        cluster.wait_for_workers(2)
        drv = _driver([sys.executable, "-m", "bearingless_ros", "sweep", str(f), "--out", str(out),
                       "--scheduler", cluster.address], err)
        try:
            _wait_for(lambda: len(list((out / "cases").glob("*/record.json"))) >= 4, drv, "four records")
            cluster.kill_workers()
            _wait_for(lambda: "has no workers left" in err.read_text(), drv, "no-workers line", timeout=60)
            n_before = len(list((out / "cases").glob("*/record.json")))
            assert n_before < 48
            cluster.add_workers(1)
            stdout, _ = drv.communicate(timeout=300)
        finally:
            _stop_group(drv)
    text = err.read_text()
    assert drv.returncode == 0, text
    assert "Traceback" not in text and "distributed." not in text, text
    said = [ln for ln in text.splitlines() if " | grid_" not in ln and "to run on" not in ln]
    assert len(said) == 2, text
    assert said[0].startswith(f"the Dask scheduler at {cluster.address} has no workers left (") and \
        f"`dask worker {cluster.address} --nthreads 1`" in said[0], said[0]
    assert said[1] == f"the Dask scheduler at {cluster.address} has 1 worker(s) again: the sweep goes on"
    df = pd.read_parquet(out / "cases.parquet")
    assert len(df) == 48 and (df.status == "ok").all()


def test_the_shipped_sweep_files_are_those_the_docs_show():
    """docs/sweeps.md shows the shipped sweep files as they are (the YAML of
    each block equals its file's, parsed), and each loads, validates and
    builds every case (``load_sweep``): a user can run the page's commands
    as written.  Reference: the files themselves; case counts by hand (3 x 2
    grid + 1 case, 2 x 2 grid, 3 advance ratios)."""
    import re

    import yaml

    from bearingless_ros.sweeps import load_sweep

    doc = (ROOT / "docs" / "sweeps.md").read_text()
    blocks = [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", doc, flags=re.S)]
    for name, n_cases in (("snubber_study", 7), ("gust_study", 4), ("trim_study", 3)):
        path = ROOT / "config" / "sweeps" / f"{name}.yaml"
        shipped = yaml.safe_load(path.read_text())
        assert shipped in blocks, f"docs/sweeps.md does not show {path.name} as it is"
        assert f"sweep config/sweeps/{name}.yaml --out" in doc
        assert len(load_sweep(path).cases) == n_cases
