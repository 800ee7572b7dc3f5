"""The node publishes every axial damper's state (issue 12): `dampers/<name>/state`
(stroke, rate, tension) and `dampers/<name>/wrench` (its load on its first point),
recorded and shown by `log info/export/plot`."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from test_ros_node import _clock_ticks, SMALL, Peer, _DOMAINS, _clock, _diag_values, _finish, _mcap_messages, _ns, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import Vector3Stamped, WrenchStamped  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402


def _model(tmp_path):
    """SMALL with an elastomeric-like axial lag damper from the blade root to a
    hub point ahead of it, and a second one between two blade nodes."""
    m = {"extends": str(SMALL),
         "dampers": [{"name": "lag", "point_a": {"beam": "blade", "at": "start"}, "hub_point": [0.3, 0.25, 0.0],
                      "stiffness": 2.0e4, "damping": 300.0},
                     {"name": "inner", "point_a": {"beam": "blade", "at": 2},
                      "point_b": {"beam": "blade", "at": 4}, "stiffness": 1.0e3, "damping": 50.0}]}
    p = tmp_path / "damped.yaml"
    p.write_text(yaml.safe_dump(m))
    return p


@pytest.mark.slow
def test_damper_state_is_published_recorded_and_logged(tmp_path):
    """Driven by /clock with a tip load that makes the blade lag and flap,
    every tick's `dampers/<name>/state` equals the runtime's own damper state
    at that time (the API run with the same inputs, same step and solver
    settings; reference `StructuralSystem.damper_states`) to 1e-9, the wrench
    is the tension along the line of the points (|F| = |T|, moment zero), the
    state is the tension law T = K s + c s_dot (1e-9 relative), and the
    recording holds both topics, is read completely by rosbags and RunLog,
    and `log info` lists each damper's stroke, rate and tension."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.logs import RunLog
    from bearingless_ros.rotor import RotorRuntime

    model = _model(tmp_path)
    system, _, so = build_system(load_config(model))
    rt = RotorRuntime(system, 0.001, rotor_acceleration=0.5 * np.pi * 20.0 / 1.0, max_rotor_speed=30.0,
                      initial_speed=20.0, options=TimeOptions(rho_inf=0.6, tolerance=1e-10, convergence="checked"),
                      static_options=so)
    rt.set_load("blade/tip/hub_aligned", (0.0, 60.0, 40.0), (0, 0, 0))
    snaps = []
    for k in range(1, 9):
        rt.advance(0.01 * k)
        snaps.append(rt.snapshot())
    assert set(snaps[-1].dampers) == {"lag", "inner"}
    assert abs(snaps[-1].dampers["lag"].rate) > 1e-4           # the dampers do move
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, f"config_file:={model}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10", "rho_inf:=0.6",
                      "diagnostics_rate:=20.0")
    topics = [f"/dampers/{d}/{k}" for d in ("lag", "inner") for k in ("state", "wrench")]
    peer = Peer(domain)
    try:
        for t in topics:
            peer.sub(t, Vector3Stamped if t.endswith("state") else WrenchStamped)
        peer.sub("/diagnostics", __import__("diagnostic_msgs.msg", fromlist=["DiagnosticArray"]).DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        assert peer.wait_for_subscribers("/clock")
        peer.wait_until_node_hears(proc)                 # the load below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        w = WrenchStamped()
        w.header.frame_id = "blade/tip/hub_aligned"
        w.wrench.force.y, w.wrench.force.z = 60.0, 40.0
        load.publish(w)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_inputs") == "1")
        _clock_ticks(peer, clock, topics, 8)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err[-3000:]
    for k, snap in enumerate(snaps, start=1):
        ns = 1_000_000_000 + 10_000_000 * k
        for name, want in snap.dampers.items():
            st = next(m for m in peer.msgs[f"/dampers/{name}/state"] if _ns(m.header.stamp) == ns)
            wr = next(m for m in peer.msgs[f"/dampers/{name}/wrench"] if _ns(m.header.stamp) == ns)
            got = np.array([st.vector.x, st.vector.y, st.vector.z])
            assert np.allclose(got, [want.stroke, want.rate, want.tension], rtol=1e-9, atol=1e-12), (name, k)
            f = np.array([wr.wrench.force.x, wr.wrench.force.y, wr.wrench.force.z])
            assert np.allclose(f, want.load.force, rtol=1e-9, atol=1e-9)
            assert abs(np.linalg.norm(f) - abs(want.tension)) <= 1e-9 * max(1.0, abs(want.tension))
            assert (wr.wrench.torque.x, wr.wrench.torque.y, wr.wrench.torque.z) == (0.0, 0.0, 0.0)
            assert wr.header.frame_id == st.header.frame_id == ("blade/root/hub_aligned" if name == "lag"
                                                                 else "blade/node_2/hub_aligned")
    # the tension law of the shipped damper parameters
    for name, (K, c) in {"lag": (2.0e4, 300.0), "inner": (1.0e3, 50.0)}.items():
        d = snaps[-1].dampers[name]
        assert d.tension == pytest.approx(K * d.stroke + c * d.rate, rel=1e-9)
    # the recording: both topics every tick, read by rosbags and RunLog, listed by log info
    msgs, types = _mcap_messages(rec)
    assert types["/dampers/lag/state"] == "geometry_msgs/msg/Vector3Stamped"
    assert len(msgs["/dampers/lag/state"]) == len(msgs["/dampers/inner/wrench"]) == 9     # initial state + 8 ticks
    with RunLog(rec) as log:
        d = log.load()
    assert set(d.damper) == {"lag", "inner"}
    s = d.damper["lag"]
    assert s.values.shape == (9, 3)
    assert np.allclose(s.values[-1], [snaps[-1].dampers["lag"].stroke, snaps[-1].dampers["lag"].rate,
                                      snaps[-1].dampers["lag"].tension], rtol=1e-9, atol=1e-12)
    info = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], capture_output=True,
                          text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    for name in ("lag", "inner"):
        for q in ("stroke (m)", "rate (m/s)", "tension (N)"):
            assert f"damper {name} {q}" in info.stdout, info.stdout
