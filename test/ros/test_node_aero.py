"""The node publishes the built-in aerodynamics (issue 13): per blade
`aero/wrench` (the air-load resultant on the blade) and `aero/inflow` (v_i,
lambda, mu; with Pitt-Peters inflow its three states v_0, v_s, v_c), and
the rotor's `aero/rotor` (thrust, torque, power), recorded and listed by
`log info`."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from test_ros_node import _clock_ticks, SMALL, Peer, _DOMAINS, _clock, _diag_values, _finish, _mcap_messages, _ns, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402


def _model(tmp_path, inflow="momentum"):
    """SMALL as a two-bladed rotor with air on the blade (chord 0.1 m, 0.15
    rad pitch, linear airfoil) and uniform momentum (or Pitt-Peters) inflow."""
    m = {"extends": str(SMALL), "rotor": {"blades": 2},
         "aerodynamics": {"air_density": 1.225, "inflow": inflow, "beams": [
             {"beam": "blade", "stations": [{"s": 0.0, "chord": 0.1, "twist": 0.15}, {"s": 1.6, "chord": 0.1,
                                                                                      "twist": 0.15}],
              "airfoil": {"lift_slope": 5.7, "drag_coefficient": 0.01, "moment_coefficient": -0.01}}]}}
    p = tmp_path / "air.yaml"
    p.write_text(yaml.safe_dump(m))
    return p


@pytest.mark.slow
@pytest.mark.parametrize("inflow", ["momentum", "pitt_peters"])
def test_aero_topics_are_published_recorded_and_logged(tmp_path, inflow):
    """Driven by /clock with a hub velocity of 6 m/s along shaft x (forward
    flight, mu ~ 0.15), every tick's `blade_<k>/aero/wrench` and
    `blade_<k>/aero/inflow` equal the runtime's own `Snapshot.aero` of blade
    k at that time (the API run with the same inputs, step and solver
    settings: hub_force, hub_moment, v_i, lambda, mu, or with `inflow:
    pitt_peters` the states v_0, v_s, v_c with a non-zero longitudinal one
    in forward flight; 1e-9), the wrench's z
    force is the blade's thrust and minus its z moment the torque
    (`AeroState`) and the force the blade-frame element forces turned by
    Rz(psi_k) into `rotor_hub`, `aero/rotor` is the two blades' summed thrust, torque and
    power (1e-9), the frames are `rotor_hub`, and the recording holds the
    topics (rosbags reads them all; `log info` lists them)."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.rotor import RotorRuntime

    model = _model(tmp_path, inflow)
    rt = RotorRuntime.from_config(load_config(model), 0.001, rotor_acceleration=0.5 * np.pi * 20.0 / 1.0,
                                  max_rotor_speed=30.0, initial_speed=20.0,
                                  options=TimeOptions(rho_inf=0.6, tolerance=1e-10, convergence="checked"))
    rt.set_hub_twist((6.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    snaps = []
    for k in range(1, 7):
        rt.advance(0.01 * k)
        snaps.append([rt.snapshot(b) for b in range(2)])
    a0, a1 = snaps[-1][0].aero, snaps[-1][1].aero
    if inflow == "pitt_peters":           # the wake skew's longitudinal gradient (6 m/s along shaft x)
        assert a0.inflow_states[0] > 0 and abs(a0.inflow_states[2]) > 1e-3 * a0.inflow_states[0]
    assert a0.thrust > 1.0 and a0.advance_ratio > 0.1 and abs(a0.thrust - a1.thrust) > 1e-3 * a0.thrust
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, f"config_file:={model}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10", "rho_inf:=0.6",
                      "diagnostics_rate:=20.0")
    topics = [f"/blade_{b}/aero/{t}" for b in range(2) for t in ("wrench", "inflow")] + ["/aero/rotor"]
    peer = Peer(domain)
    try:
        for t in topics:
            peer.sub(t, WrenchStamped if t.endswith("wrench") else Vector3Stamped)
        peer.sub("/diagnostics", __import__("diagnostic_msgs.msg", fromlist=["DiagnosticArray"]).DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        twist = peer.pub("/hub/twist", TwistStamped)
        peer.wait_for_node(proc, "/hub/twist")
        assert peer.wait_for_subscribers("/clock")
        peer.wait_until_node_hears(proc)                 # the twist below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        m = TwistStamped()
        m.header.frame_id = "rotor_shaft"
        m.twist.linear.x = 6.0
        twist.publish(m)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_inputs") == "1")
        _clock_ticks(peer, clock, topics, 6)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err[-3000:]
    for k, blades in enumerate(snaps, start=1):
        ns = 1_000_000_000 + 10_000_000 * k
        rotor = np.zeros(3)
        for b, snap in enumerate(blades):
            a = snap.aero
            wr = next(m for m in peer.msgs[f"/blade_{b}/aero/wrench"] if _ns(m.header.stamp) == ns)
            inf = next(m for m in peer.msgs[f"/blade_{b}/aero/inflow"] if _ns(m.header.stamp) == ns)
            f = np.array([wr.wrench.force.x, wr.wrench.force.y, wr.wrench.force.z])
            t = np.array([wr.wrench.torque.x, wr.wrench.torque.y, wr.wrench.torque.z])
            assert np.allclose(f, a.hub_force, rtol=1e-9, atol=1e-9) and np.allclose(t, a.hub_moment, rtol=1e-9,
                                                                                      atol=1e-9), (b, k)
            assert f[2] == pytest.approx(a.thrust, rel=1e-9) and -t[2] == pytest.approx(a.torque, rel=1e-9)
            got = np.array([inf.vector.x, inf.vector.y, inf.vector.z])
            want = (a.inflow_states if inflow == "pitt_peters"
                    else [a.induced_velocity, a.inflow_ratio, a.advance_ratio])
            assert np.allclose(got, want, rtol=1e-9, atol=1e-12)
            assert wr.header.frame_id == inf.header.frame_id == "rotor_hub"
            rotor += (a.thrust, a.torque, a.power)
            # rotor_hub: the blade-frame element forces (Snapshot.aero.force) turned by Rz(psi_k), psi_1 = pi
            c, s = np.cos(snap.azimuth), np.sin(snap.azimuth)
            assert np.allclose(f, np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ a.force.sum(axis=0), rtol=1e-9,
                               atol=1e-9)
        r = next(m for m in peer.msgs["/aero/rotor"] if _ns(m.header.stamp) == ns)
        assert np.allclose([r.vector.x, r.vector.y, r.vector.z], rotor, rtol=1e-9), k
        assert r.header.frame_id == "rotor_hub"
    msgs, types = _mcap_messages(rec)
    assert types["/aero/rotor"] == types["/blade_1/aero/inflow"] == "geometry_msgs/msg/Vector3Stamped"
    assert types["/blade_0/aero/wrench"] == "geometry_msgs/msg/WrenchStamped"
    assert len(msgs["/aero/rotor"]) == len(msgs["/blade_1/aero/wrench"]) == 7     # initial state + 6 ticks
    info = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], capture_output=True,
                          text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    for t in topics:
        assert t in info.stdout, info.stdout
