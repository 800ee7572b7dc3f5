"""Distributed airloads over topics (issue 13), with real DDS and a separate
node process.

References: the same loads given as ``distributed_loads`` in the model file
(test_airloads.model_with_distributed_loads), integrated here through the
API (``Integrator`` on the file's system) from the node's own steady start;
and what this test process sent (counts by reason, clouds as sent).
"""
from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import (SMALL, STATE_TOPICS, Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output, _finish,
                           _mcap_messages, _ns, _small_runtime, check_outputs_against_snapshot, decode_cloud, start_node)

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from test_airloads import (FLEX_F, FLEX_M, FLEX_RANGE, F32, _blade_follower, _write, airload_cloud,  # noqa: E402
                           model_with_distributed_loads)

THREE = ROOT / "test" / "data" / "small_rotor_3.yaml"


def _reference_snapshots(twin, rt, ticks):
    """The model-file twin integrated through the API from the runtime
    ``rt``'s steady start (the node's own start), one snapshot per tick of
    10 steps of 1 ms; the loads act from t = 0 as the node's airloads do from
    its first step."""
    from bearingless_ros.analyses.dynamics import Integrator
    from bearingless_ros.analyses.results import beam_results, clevis_loads, hub_reactions
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.mechanics.system import Inputs
    from bearingless_ros.rotor import Snapshot
    sys_b, _, _ = build_system(load_config(twin))
    integ = rt.integrator
    ref = Integrator(sys_b, integ.x, integ.xdot, integ.q_ref, Inputs(rotor_speed=20.0), sys_b.point_loads, 0.0,
                     integ.options)
    out = []
    for _ in range(ticks):
        ref.run(0.001, 10)
        states = sys_b.point_states(ref.x, ref.q_ref)
        out.append(Snapshot(ref.t, ref.inputs.rotor_speed, beam_results(sys_b, ref.x, ref.q_ref, states),
                            clevis_loads(sys_b, ref.x, ref.q_ref, states), hub_reactions(sys_b, ref.x, ref.q_ref,
                                                                                         states)))
    return out


@pytest.mark.slow
def test_topic_airloads_equal_model_file_distributed_loads(tmp_path):
    """Driven by /clock, the node takes a follower airload cloud on the blade
    (frame blade/section, linear in s, with an extra field) and a dead one on
    a range of flexbeam_1 (frame rotor_hub).  Every publication of every
    state topic over 0.1 s equals the API integration of the same loads given
    as ``distributed_loads`` in the model file (1e-9 m, N, N m, as
    check_outputs_against_snapshot), and the API run with
    ``RotorRuntime.set_airloads``; the clouds are recorded as received and
    ``log info`` lists them."""
    twin = _write(tmp_path, model_with_distributed_loads())
    rt = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    snaps = _reference_snapshots(twin, rt, 10)
    s_blade = np.linspace(0.0, 1.6, 5)
    f_blade, m_blade = _blade_follower(s_blade)
    clouds = {
        "/beams/blade/airloads": airload_cloud(s_blade, f_blade, m_blade, "blade/section",
                                               names=["s", "x", "fx", "fy", "fz", "mx", "my", "mz"],
                                               offsets=[0, 8, 16, 24, 32, 40, 48, 56]),
        "/beams/flexbeam_1/airloads": airload_cloud(np.array(FLEX_RANGE), np.array([FLEX_F] * 2),
                                                    np.array([FLEX_M] * 2), "rotor_hub"),
    }
    rt.set_airloads("blade", s_blade, f_blade, m_blade, "blade/section")
    rt.set_airloads("flexbeam_1", FLEX_RANGE, np.array([FLEX_F] * 2), np.array([FLEX_M] * 2), "rotor_hub")
    api = []
    for k in range(1, 11):
        rt.advance(0.01 * k)
        api.append(rt.snapshot())
    rt.close()
    domain = next(_DOMAINS)
    rec = tmp_path / "airloads.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10",
                      "rho_inf:=0.6", "diagnostics_rate:=20.0")
    peer = Peer(domain)
    try:
        for topic in STATE_TOPICS:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        for topic in clouds:
            peer.pub(topic, PointCloud2)
        peer.wait_for_node(proc, "/beams/blade/airloads")
        assert peer.wait_for_subscribers("/beams/flexbeam_1/airloads") and peer.wait_for_subscribers("/clock")
        peer.wait_until_node_hears(proc)                 # each cloud below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        for topic, msg in clouds.items():
            peer.pubs[topic].publish(msg)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_airloads") == "2"), \
            _diag_values(peer)

        def seen(t):
            ns = int(round(t * 1e9))
            return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[topic]) for topic in STATE_TOPICS)
        for k in range(1, 11):
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: seen(1.0 + 0.01 * k)), k
        # the report of the last tick (20 Hz of simulated time: one at t = 0.1 s), not one from before it
        assert peer.spin(30.0, lambda: _diag_values(peer, 1_100_000_000) is not None)
        vals = _diag_values(peer, 1_100_000_000)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    assert vals["rejected_airloads"] == "0" and vals["applied_airloads"] == "2"
    ticks = [1_000_000_000 + 10_000_000 * k for k in range(1, 11)]
    for snap, a, ns in zip(snaps, api, ticks):
        assert check_outputs_against_snapshot(peer.msgs, snap, ns) == 4
        check_outputs_against_snapshot(peer.msgs, a, ns)
    plain = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    plain.advance(0.1)
    last = next(m for m in peer.msgs["/beams/blade/poses"] if _ns(m.header.stamp) == ticks[-1])
    tip = np.array([last.poses[-1].position.x, last.poses[-1].position.y, last.poses[-1].position.z])
    assert np.abs(tip - plain.snapshot().beams["blade"].points[-1]).max() > 1e-4      # the airloads did act
    plain.close()
    assert "airloads: 2 received, 2 applied, 0 superseded, 0 pending, 0 rejected" in out
    assert "airloads beams/blade/airloads in blade/section: 5 points on s [0, 1.6] m" in out
    # recorded as received, readable by rosbags
    msgs, topics = _mcap_messages(rec)
    for topic, sent in clouds.items():
        assert topics[topic] == "sensor_msgs/msg/PointCloud2" and len(msgs[topic]) == 1
        got = msgs[topic][0][1]
        assert got.header.frame_id == sent.header.frame_id
        assert bytes(got.data) == bytes(sent.data)
        rows = decode_cloud(got)
        assert np.array_equal(rows["s"], decode_cloud(sent)["s"])
    info = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert info.returncode == 0, info.stderr
    assert re.search(r"/beams/blade/airloads\s+sensor_msgs/msg/PointCloud2\s+1 msgs", info.stdout), info.stdout
    assert "2 airload messages" in info.stdout


@pytest.mark.slow
def test_bad_airload_clouds_are_rejected_counted_and_the_run_goes_on(tmp_path):
    """On a 3-blade rotor (topics blade_<k>/beams/<beam>/airloads): clouds
    with a missing field, a float32 field, overlapping fields, inconsistent
    steps (bad_layout), bytes that are not a PointCloud2 (malformed), NaN
    (non_finite), stations decreasing, beyond the beam or single
    (out_of_range), |f| above max_airload_force or more points than
    max_airload_points (over_limit), another frame (unknown_frame) are
    rejected and counted by reason on /diagnostics, exactly as sent; the node
    keeps publishing; a cloud exactly at the limit is accepted and reaches its
    blade only; an empty cloud clears a beam's airloads; the well-formed
    messages are recorded, the malformed ones are not."""
    domain = next(_DOMAINS)
    rec = tmp_path / "bad_airloads.mcap"
    proc = start_node(domain, f"config_file:={THREE}", "pacing:=1.0", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", f"record_path:={rec}",
                      "diagnostics_rate:=20.0", "max_airload_force:=500.0", "max_airload_points:=16")
    z2 = np.zeros((2, 3))
    s2 = np.array([0.0, 1.6])

    def cloud(s=s2, f=z2, m=z2, frame="blade/section", **kw):
        return serialize_message(airload_cloud(np.asarray(s, float), np.asarray(f, float), np.asarray(m, float),
                                               frame, **kw))
    good = cloud(s=[0.0, 0.8, 1.6], f=[[0, 0, 300.0], [0, 0, 500.0], [0, 400.0, 300.0]], m=np.zeros((3, 3)))
    bad = {
        "bad_layout": [cloud(names=["s", "fx", "fy", "fz", "mx", "my"], offsets=[0, 8, 16, 24, 32, 40]),
                       cloud(datatypes=[F32] + [8] * 6, offsets=[0, 4, 12, 20, 28, 36, 44]),
                       cloud(offsets=[0, 8, 16, 24, 32, 36, 48], point_step=56),
                       cloud(row_step=8)],
        "malformed": [b"\x00\x01\x00\x00\x07", good[:60], b"\xff"],
        "non_finite": [cloud(f=[[0, 0, float("nan")], [0, 0, 0]])],
        "out_of_range": [cloud(s=[1.0, 0.5]), cloud(s=[0.0, 1.7]), cloud(s=[0.3], f=np.zeros((1, 3)),
                                                                     m=np.zeros((1, 3)))],
        "over_limit": [cloud(f=[[0, 0, 500.001], [0, 0, 0]]),
                       cloud(s=np.linspace(0, 1.6, 17), f=np.zeros((17, 3)), m=np.zeros((17, 3)))],
        "unknown_frame": [cloud(frame="blade/tip"), cloud(frame="torque_tube/section"), cloud(frame="")],
    }
    n_bad = sum(len(v) for v in bad.values())
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        peer.sub("/blade_1/beams/blade/poses", PoseArray)
        for topic in ("/blade_1/beams/blade/airloads", "/blade_2/beams/blade/airloads",
                      "/blade_0/beams/torque_tube/airloads"):
            peer.pub(topic, PointCloud2)
        peer.wait_for_node(proc, "/blade_1/beams/blade/airloads")
        for topic in peer.pubs:
            assert peer.wait_for_subscribers(topic)
        peer.wait_until_node_hears(proc)                 # every cloud below is sent once and counted
        for msgs in bad.values():
            for data in msgs:
                peer.pubs["/blade_1/beams/blade/airloads"].publish(data)
        peer.pubs["/blade_2/beams/blade/airloads"].publish(good)
        tt = "/blade_0/beams/torque_tube/airloads"
        peer.pubs[tt].publish(cloud(s=[0.0, 0.25], f=[[0, 0, 10.0]] * 2, frame="rotor_hub"))
        peer.pubs[tt].publish(cloud(s=[], f=np.zeros((0, 3)), m=np.zeros((0, 3)), frame="rotor_hub"))
        total = n_bad + 3

        def counted():
            v = _diag_values(peer) or {}
            return v.get("received_airloads") == str(total) and v.get("rejected_airloads") == str(n_bad) \
                and v.get("pending_airloads") == "0"
        assert peer.spin(60.0, counted), _diag_values(peer)
        n_before = len(peer.msgs["/blade_1/beams/blade/poses"])
        assert peer.spin(10.0, lambda: len(peer.msgs["/blade_1/beams/blade/poses"]) > n_before + 5)
        vals = _diag_values(peer)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    for reason, msgs in bad.items():
        assert vals[f"rejected_airloads_{reason}"] == str(len(msgs)), (reason, vals)
    assert vals["rejected_airloads_diverged"] == "0" and vals["rejected_load"] == "0"
    assert int(vals["applied_airloads"]) + int(vals["superseded_airloads"]) == 3
    assert "rejected airloads (bad_layout): airload cloud lacks the field(s) mz" in err
    assert "rejected airloads (unknown_frame)" in err and "rejected airloads (out_of_range)" in err
    assert "airloads blade_2/beams/blade/airloads in blade/section: 3 points on s [0, 1.6] m" in out
    assert "airloads blade_1/" not in out and "airloads blade_0/" not in out       # rejected; cleared
    msgs, _ = _mcap_messages(rec)
    assert len(msgs["/blade_1/beams/blade/airloads"]) == n_bad - len(bad["malformed"])
    assert len(msgs["/blade_2/beams/blade/airloads"]) == 1 and len(msgs[tt]) == 2
