"""One rotor across processes over DDS (issue 27, item 4): nodes with the
``blades`` parameter, each stepping some of the rotor's blades.

Reference: the same four-bladed rotor in one node process.  With nothing
but the parameters driving it (a speed ramp from the steady state, the
model's tip loads, pacing 0, a fixed duration) every run is deterministic,
so the recordings of two nodes with blades [0, 1] and [2, 3] must hold the
one-process recording's poses and clevis loads at every common stamp (the
stamps are simulated time: ``publish_clock``), to 1e-12; each process's
file only its own blades.  A bad ``blades`` is refused in one line, exit 2.
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import _DOMAINS, _STARTED, _env, _mcap_messages

pytestmark = [pytest.mark.ros, pytest.mark.slow]

pytest.importorskip("rclpy")

FOUR = ROOT / "test" / "data" / "small_rotor_4.yaml"
PARAMS = (f"config_file:={FOUR}", "pacing:=0.0", "duration:=0.3", "time_step:=0.001", "publish_clock:=true",
          "initial_rotor_speed:=20.0", "rotor_speed_command:=22.0")


def _node(domain: int, *params: str, name: str = "rotor_node") -> subprocess.Popen:
    cmd = [sys.executable, "-m", "bearingless_ros.ros.node", "--ros-args", "-r", f"__node:={name}"]
    for p in params:
        cmd += ["-p", p]
    proc = subprocess.Popen(cmd, env=_env(domain), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    _STARTED.append(proc)
    return proc


def _wait(procs) -> list:
    out = []
    for proc in procs:
        try:
            o, e = proc.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            proc.kill()
            o, e = proc.communicate()
        out.append((proc.returncode, o, e))
    return out


def _values(msg) -> np.ndarray:
    if hasattr(msg, "poses"):
        return np.array([[p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.x,
                          p.orientation.y, p.orientation.z] for p in msg.poses])
    w = msg.wrench
    return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])


def _by_stamp(messages: dict, topic: str) -> dict:
    return {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: _values(m) for _, m in messages.get(topic, [])}


def test_two_node_processes_publish_the_one_process_rotor(tmp_path):
    whole_rec, recs = tmp_path / "whole.mcap", [tmp_path / "part0.mcap", tmp_path / "part1.mcap"]
    procs = [_node(next(_DOMAINS), *PARAMS, f"record_path:={whole_rec}")]
    domain = next(_DOMAINS)
    procs += [_node(domain, *PARAMS, f"blades:={blades}", f"record_path:={rec}", name=f"rotor_node_{i}")
              for i, (blades, rec) in enumerate((("[0, 1]", recs[0]), ("[3, 2]", recs[1])))]
    results = _wait(procs)
    for code, out, err in results:
        assert code == 0, err[-3000:]
    assert "this node steps blades [2, 3]" in results[2][2] + results[2][1]
    whole, _ = _mcap_messages(whole_rec)
    parts = [_mcap_messages(r)[0] for r in recs]
    beams = ("flexbeam_1", "flexbeam_2", "torque_tube", "blade")
    compared = 0
    for i, blades in enumerate(((0, 1), (2, 3))):
        others = {k for k in range(4) if k not in blades}
        assert not [t for t in parts[i] if any(t.startswith(f"/blade_{k}/") for k in others)]
        for k in blades:
            for topic in [f"/blade_{k}/beams/{b}/poses" for b in beams] + [
                    f"/blade_{k}/clevis/{b}/wrench" for b in beams]:
                ref, got = _by_stamp(whole, topic), _by_stamp(parts[i], topic)
                assert len(ref) >= 30 and set(got) == set(ref), topic
                for s, v in ref.items():
                    assert np.abs(got[s] - v).max() <= 1e-12 * max(np.abs(v).max(), 1.0), (topic, s)
                    compared += 1
    assert compared >= 2 * 2 * 8 * 30
    # the rotor-level state and /clock come from the node with blade 0 only
    assert "/hub/rotor_speed" in parts[0] and "/clock" in parts[0]
    assert "/hub/rotor_speed" not in parts[1] and "/clock" not in parts[1]
    # the blades differ (the speed ramp acts on each at its own azimuth): the comparison is not trivial
    tip = [_by_stamp(whole, f"/blade_{k}/beams/blade/poses") for k in range(4)]
    last = max(tip[0])
    assert np.abs(tip[0][last][-1, :3] - tip[2][last][-1, :3]).max() > 0.1


@pytest.mark.parametrize("blades, message", [
    ("[0, 4]", "parameter blades [0, 4]: blade 4 is not one of the rotor's blades 0..3"),
    ("[1, 1]", "parameter blades [1, 1]: blade 1 is given twice"),
])
def test_a_bad_blade_set_is_refused_in_one_line(blades, message):
    proc = _node(next(_DOMAINS), f"config_file:={FOUR}", f"blades:={blades}")
    (code, out, err), = _wait([proc])
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"rotor_node: {message}"), err
    assert "Traceback" not in err
