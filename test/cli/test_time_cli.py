"""Command lines of the dynamics issue: `modes` (fan plot) and `simulate`
(scenario files), and the predicted-convergence mode of the integrator."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.results import Probe
from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
from bearingless_ros.configuration.scenario import load_scenario
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.system import Inputs

from testkit import ROOT

ROTATING = {
    "name": "rotating_cantilever",
    "beams": [{
        "name": "blade",
        "geometry": {"keypoints": [[0, 0, 0], [1, 0, 0]], "elements": 30},
        "section": {"EA": 1e10, "GA2": 1e10, "GA3": 1e10, "GJ": 1.0, "EI_flap": 1.0, "EI_lag": 3.0,
                    "mass_per_length": 1.0},
        "start": "clamped",
    }],
}


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *args], capture_output=True, text=True,
                          cwd=ROOT)


@pytest.mark.slow
def test_modes_cli_writes_fan_plot_table_and_json(tmp_path):
    """`modes --rpm` sweeps the speed; the first flap frequency at
    Omega = 6 rad/s (57.3 RPM) is the rotating-beam value 7.3604 (1 %)."""
    cfg = tmp_path / "rot.yaml"
    cfg.write_text(yaml.safe_dump(ROTATING))
    rpm = 6.0 * 60 / (2 * np.pi)
    proc = _cli("modes", str(cfg), "--rpm", f"0,{rpm:.6f}", "--modes", "4", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    stem = tmp_path / "rotating_cantilever_modes"
    png = (tmp_path / "rotating_cantilever_modes_fan.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    rows = list(csv.DictReader(open(f"{stem}.csv")))
    assert {r["kind"] for r in rows} >= {"flap", "lag"}
    flap = [float(r["frequency_hz"]) for r in rows if r["kind"] == "flap" and float(r["rpm"]) > 1]
    assert 2 * np.pi * min(flap) == pytest.approx(7.3604, rel=1e-2)
    data = json.loads(open(f"{stem}.json").read())
    assert len(data["modes"]) == len(rows) == 8


@pytest.mark.slow
def test_modes_cli_rejects_bad_rpm(tmp_path):
    cfg = tmp_path / "rot.yaml"
    cfg.write_text(yaml.safe_dump(ROTATING))
    for bad in ("0:100", "100:0:10", "-5,10", "a:b:c"):
        proc = _cli("modes", str(cfg), "--rpm", bad)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, bad
    for bad in ("0", "101", "100000"):           # 1 .. 100, as a sweep's `modes`
        proc = _cli("modes", str(cfg), "--modes", bad)
        assert proc.returncode == 2 and "--modes" in proc.stderr and "Traceback" not in proc.stderr, bad


@pytest.mark.slow
def test_simulate_cli_with_scenario_writes_csv_and_json(tmp_path):
    """A load step on the spinning rotor: the run finishes, the CSV has a time
    column, units in the names, and the tip moves after the step."""
    scen = tmp_path / "s.yaml"
    scen.write_text(yaml.safe_dump({
        "name": "step", "rotor_speed": [[0.0, 44.506]], "include_model_loads": True,
        "loads": [{"beam": "blade", "at": "end", "force": [0.0, 0.0, 300.0], "profile": "step", "start": 0.004}],
    }))
    out_csv, out_json = tmp_path / "h.csv", tmp_path / "h.json"
    proc = _cli("simulate", str(ROOT / "config" / "bo105_bmr.yaml"), "--duration", "0.02", "--dt", "3.92e-4",
                "--scenario", str(scen), "--csv", str(out_csv), "--json", str(out_json))
    assert proc.returncode == 0, proc.stderr
    assert "real-time factor" in proc.stdout
    rows = list(csv.DictReader(open(out_csv)))
    assert rows[0]["time_s"] == "0" and "tip_blade_z_m" in rows[0] and "clevis_flexbeam_1_fx_N" in rows[0]
    z = np.array([float(r["tip_blade_z_m"]) for r in rows])
    assert z[-1] - z[0] > 1e-4
    d = json.loads(out_json.read_text())
    assert len(d["time"]) == len(rows) and d["series"]["tip/blade/z"][-1] == pytest.approx(z[-1])


@pytest.mark.parametrize("value", ["1.5", "-0.2", "nan"])
def test_simulate_rejects_rho_inf_outside_unit_interval(value):
    """`--rho-inf` must be in [0, 1]: exit 2 naming the option, no traceback."""
    proc = _cli("simulate", str(ROOT / "config" / "three_beam.yaml"), "--duration", "0.01", "--dt", "1e-3",
                "--rho-inf", value)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--rho-inf" in proc.stderr and value in proc.stderr, proc.stderr


def test_simulate_default_spin_up_runs(tmp_path):
    proc = _cli("simulate", str(ROOT / "config" / "three_beam.yaml"), "--duration", "0.01", "--dt", "1e-3")
    assert proc.returncode == 0, proc.stderr
    assert "scenario 'spin_up'" in proc.stdout


@pytest.mark.parametrize("bad,field", [
    ({"loads": [{"beam": "bladee", "at": "end", "force": [0, 0, 1]}]}, "loads[0].beam"),
    ({"rotor_speed": [[0.0, 1.0], [0.0, 2.0]]}, "rotor_speed"),
    ({"loads": [{"beam": "blade", "at": "end", "profile": "square"}]}, "loads[0].profile"),
    ({"loads": [{"beam": "blade", "s": 1.234}]}, "loads[0].s"),
])
def test_bad_scenario_is_a_clear_error(tmp_path, bad, field):
    system, _, _ = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError) as exc:
        load_scenario(p, system)
    assert str(p) in str(exc.value) and field in str(exc.value)
    proc = _cli("simulate", str(ROOT / "config" / "bo105_bmr.yaml"), "--dt", "1e-3", "--duration", "0.01",
                "--scenario", str(p))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_predicted_convergence_matches_checked():
    """`predicted` (rate-based acceptance) stays within 100 tolerances
    (1e-6 at tolerance 1e-8) of the `checked` run over one revolution at
    1 deg steps, every unknown in its scaled units (observed 8.3e-7 with the
    batch-stepping integrator, 1.05e-7 with the one before it: both runs
    stop each step somewhere below the tolerance and the differences
    accumulate over the 360 steps)."""
    system, _, static_options = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    Om = 44.506
    dt = 2 * np.pi / Om / 360

    def load(t):
        return [PointLoad("blade", 20, np.array([0.0, 0.0, 100 + 60 * np.sin(Om * t)]))]

    base = Integrator.from_steady(system, Inputs(Om), loads=load(0.0), static_options=static_options)
    probe = Probe(system)
    out = {}
    for mode in ("checked", "predicted"):
        integ = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads,
                           options=TimeOptions(tolerance=1e-8, convergence=mode))
        hist = []
        for k in range(360):
            integ.step(dt, loads=load((k + 1) * dt))
            hist.append(integ.x.copy())
        out[mode] = np.array(hist)
    diff = np.abs(out["checked"] - out["predicted"]) / system.col_scale
    assert diff.max() < 100 * 1e-8, diff.max()
    tip = system.layout("blade").point_cols[20][2]
    assert np.ptp(out["checked"][:, tip]) > 1e-3          # the blade did move
