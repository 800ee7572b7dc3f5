"""A model that diverges (an absurd load) in the command line (issue 14).

Reference: the documented exit codes (bearingless_ros/cli.py, README):
``static``, ``modes`` and ``simulate`` of a model the solver cannot carry
end with exit 1 and one line on stderr saying what failed and how far it
got — never a traceback, never results of a state that is not the one
asked for.  A simulation that diverges mid-run reports and writes the
history up to the last good step (also exit 1).  The node's side is in
test_runtime.py, test_rotor_blades.py and test_ros_node.py.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def absurd(tmp_path_factory):
    """The small rotor with 1e12 N on the blade tip (valid by the file's
    rules, far beyond what the beams carry)."""
    d = tmp_path_factory.mktemp("absurd")
    p = d / "absurd.yaml"
    p.write_text(SMALL.read_text().replace("force: [0.0, 0.0, 20.0]", "force: [0.0, 0.0, 1.0e12]"))
    assert "1.0e12" in p.read_text()
    return p


def _one_line(r) -> str:
    assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bearingless-rotor: "), r.stderr
    return lines[0]


def test_static_of_a_diverging_model(absurd, tmp_path):
    r = _cli("static", absurd, "--json", tmp_path / "out.json", cwd=tmp_path)
    line = _one_line(r)
    assert "static solve of 'small_rotor' did not converge" in line and "reached load factor 0 of 1" in line
    assert "tip displacement" not in r.stdout and not (tmp_path / "out.json").exists()


def test_modes_of_a_diverging_model(absurd, tmp_path):
    r = _cli("modes", absurd, "--rpm", "0,100", "--out", tmp_path / "m", cwd=tmp_path)
    line = _one_line(r)
    assert "modes of 'small_rotor' failed: steady state at 0 rad/s did not converge" in line
    assert not (tmp_path / "m").exists() or not any((tmp_path / "m").iterdir())


def test_simulate_of_a_model_that_cannot_start(absurd, tmp_path):
    r = _cli("simulate", absurd, "--dt", "0.001", "--duration", "0.02", "--json", tmp_path / "h.json", cwd=tmp_path)
    line = _one_line(r)
    assert "simulation of 'small_rotor' cannot start: initial steady state did not converge" in line
    assert r.stdout == "" and not (tmp_path / "h.json").exists()


def test_simulate_that_diverges_mid_run(tmp_path):
    """A 1e9 N step at t = 5 ms: the history up to the last good step is
    reported and written (4 steps of 1 ms), exit 1, one error line."""
    sc = tmp_path / "step.yaml"
    sc.write_text("name: absurd_step\nrotor_speed: [[0.0, 20.0]]\nloads:\n"
                  "  - {beam: blade, at: end, force: [0.0, 0.0, 1.0e9], profile: step, start: 0.005}\n")
    r = _cli("simulate", SMALL, "--scenario", sc, "--dt", "0.001", "--duration", "0.02", "--json",
             tmp_path / "h.json", cwd=tmp_path)
    line = _one_line(r)
    assert "the simulation diverged: time step from t = 0.00" in line and "results up to t = 0.004 s" in line
    assert "4 steps of 0.001 s to t = 0.004 s" in r.stdout
    hist = json.loads((tmp_path / "h.json").read_text())
    assert hist["time"][-1] == pytest.approx(0.004) and hist["steps"] == 4
