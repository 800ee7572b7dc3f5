"""Pitch control through the node (issue 12): the `swashplate` input and the
pitch-link outputs, with a real node in a separate process (test_ros_node.py's
harness: own ROS_DOMAIN_ID, localhost discovery).

Model: test/data/small_rotor_pitch.yaml (two blades, a pitch link on each
torque tube).  Reference: the batch ``RotorRuntime`` with the same inputs,
step and solver settings; tolerance 1e-9 (N, N m, rad).
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import _fail_with_node_output, _DOMAINS, Peer, _clock, _diag_values, _finish, _ns, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Vector3Stamped, WrenchStamped  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

PITCH_MODEL = ROOT / "test" / "data" / "small_rotor_pitch.yaml"
COMMAND = (0.05, 0.03, -0.02)                # rad: theta0, theta1c, theta1s
LINKS = [f"/blade_{k}/pitch_link/pitch_link/wrench" for k in range(2)]


def _twin():
    """The batch runtime of the node's run below (node defaults for pitch:
    max_pitch 0.35 rad, pitch_rate 1 rad/s)."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.rotor import RotorRuntime
    cfg = load_config(PITCH_MODEL)
    return RotorRuntime.from_config(cfg, 0.001, rotor_acceleration=0.5 * np.pi * 20.0, max_rotor_speed=30.0,
                                    initial_speed=20.0, max_pitch=0.35, pitch_rate=1.0, workers=1,
                                    options=TimeOptions(rho_inf=0.6, tolerance=1e-10, convergence="checked"))


def _vec(x, y, z) -> Vector3Stamped:
    v = Vector3Stamped()
    v.vector.x, v.vector.y, v.vector.z = x, y, z
    return v


def test_swashplate_commands_reach_the_solver_and_bad_ones_are_counted(tmp_path):
    """Driven by /clock, the node takes a NaN command (rejected: non_finite),
    one beyond max_pitch (rejected: out_of_range) and a valid one; every
    10 ms publication over 0.1 s of both blades' ``pitch_link/<name>/wrench``
    and of ``hub/swashplate`` equals the batch runtime given the valid
    command at t = 0 (to 1e-9 N, N m, rad); the diagnostics count the
    rejections by reason; the pitch ramp and the cyclic pitch did act (the
    blades' link loads differ and change); the recording holds the commands
    and ``log info``/``log export`` show the pitch-link loads and pitch."""
    rt = _twin()
    rt.command_pitch(*COMMAND)
    snaps, pitch = [], []
    for k in range(1, 11):
        rt.advance(0.01 * k)
        snaps.append([rt.snapshot(b) for b in range(2)])
        pitch.append(rt.pitch.copy())
    domain = next(_DOMAINS)
    rec = tmp_path / "pitch.mcap"
    proc = start_node(domain, f"config_file:={PITCH_MODEL}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10", "rho_inf:=0.6",
                      "diagnostics_rate:=20.0")
    peer = Peer(domain)
    try:
        for t in LINKS:
            peer.sub(t, WrenchStamped)
        peer.sub("/hub/swashplate", Vector3Stamped)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        swash = peer.pub("/swashplate", Vector3Stamped)
        peer.wait_for_node(proc, "/swashplate")
        assert peer.wait_for_subscribers("/clock")
        peer.wait_until_node_hears(proc)                 # the commands below are sent once and counted
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        swash.publish(_vec(math.nan, 0.0, 0.0))
        swash.publish(_vec(0.0, 1.0, 0.0))                  # beyond max_pitch = 0.35 rad
        swash.publish(_vec(*COMMAND))
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_swashplate") == "3"), \
            _diag_values(peer)

        def seen(t):
            ns = int(round(t * 1e9))
            return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[topic]) for topic in LINKS + ["/hub/swashplate"])
        for k in range(1, 11):
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: seen(1.0 + 0.01 * k)), k
        # the diagnostics of the last tick (20 Hz of simulated time: one at t = 0.1 s)
        assert peer.spin(10.0, lambda: _diag_values(peer, 1_100_000_000) is not None)
        diag = _diag_values(peer, 1_100_000_000)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    ticks = [1_000_000_000 + 10_000_000 * k for k in range(1, 11)]
    for b, topic in enumerate(LINKS):
        got = {_ns(m.header.stamp): m for m in peer.msgs[topic]}
        for snap, ns in zip(snaps, ticks):
            m, ld = got[ns], snap[b].pitch_links["pitch_link"]
            assert m.header.frame_id == "torque_tube/root/hub_aligned"
            w = m.wrench
            assert np.allclose([w.force.x, w.force.y, w.force.z], ld.force, rtol=0, atol=1e-9), (b, ns)
            assert np.allclose([w.torque.x, w.torque.y, w.torque.z], ld.moment, rtol=0, atol=1e-9), (b, ns)
    got = {_ns(m.header.stamp): m.vector for m in peer.msgs["/hub/swashplate"]}
    for p, ns in zip(pitch, ticks):
        assert np.allclose([got[ns].x, got[ns].y, got[ns].z], p, rtol=0, atol=1e-12)
    # the cosine ramp (peak 1 rad/s: pi/2 x 0.05 rad / 1 rad/s = 78.5 ms) is on its way at 40 ms, done at 100 ms
    assert 0.0 < pitch[3][0] < COMMAND[0] and np.allclose(pitch[-1], COMMAND, rtol=0, atol=1e-15)
    f = [np.array([s[b].pitch_links["pitch_link"].force for s in snaps]) for b in range(2)]
    assert np.abs(f[0][-1] - f[0][0]).max() > 1.0 and np.abs(np.abs(f[0][-1]) - np.abs(f[1][-1])).max() > 1.0
    assert diag["rejected_swashplate_non_finite"] == "1" and diag["rejected_swashplate_out_of_range"] == "1", diag
    assert diag["rejected_swashplate"] == "2", diag
    assert "swashplate: 3 commands received, 2 rejected" in out, out
    info = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], capture_output=True,
                          text=True, cwd=ROOT)
    assert info.returncode == 0, info.stderr
    for text in ("/swashplate", "/hub/swashplate", "pitch_link blade_1/pitch_link fz", "pitch theta0",
                 "3 swashplate commands"):
        assert text in info.stdout, (text, info.stdout)
    exp = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "export", str(rec), "--csv",
                          str(tmp_path / "csv")], capture_output=True, text=True, cwd=ROOT)
    assert exp.returncode == 0, exp.stderr
    import csv
    rows = list(csv.DictReader(open(tmp_path / "csv" / "pitch_pitch_link.csv")))
    assert {r["blade"] for r in rows} == {"0", "1"} and len(rows) >= 20
    rows = list(csv.DictReader(open(tmp_path / "csv" / "pitch_pitch.csv")))
    assert sum(r["source"] == "command" for r in rows) == 3      # as received, the rejected ones included
