"""Loads in bulk over DDS (issue 27): the node, a separate process, takes a
``loads`` PointCloud2 per frame; this process is the stack.

Reference: ``RotorRuntime.set_load``, the same loads one by one, run through
the API from the node's own steady start (the per-target ``load`` path);
and what this process sent (counts by reason, clouds as sent).
"""
from __future__ import annotations

import numpy as np
import pytest

from test_bulk_loads import INDEX, TARGETS, WRENCH, _one_by_one, bad_load_clouds, load_cloud
from test_ros_node import (SMALL, STATE_TOPICS, Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output, _finish,
                           _mcap_messages, _ns, _small_runtime, check_outputs_against_snapshot, start_node)

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from bearingless_ros import codec  # noqa: E402


def _bad_clouds() -> dict:
    """reason -> [(CDR bytes, loads it counts as)] of clouds the node must
    reject whole (max_load_force 500 N, max_bulk_loads 16)."""
    idx = np.array(INDEX)
    over, nan = np.array(WRENCH), np.array(WRENCH)
    over[2, 2] = 500.001
    nan[4, 4] = np.nan
    at_decoding = bad_load_clouds()
    return {
        "bad_layout": [(d, 1) for d in at_decoding["bad_layout"]],
        "malformed": [(d, 1) for d in at_decoding["malformed"]],
        "unknown_target": [(codec.load_cloud(0, TARGETS[:3] + ["blade/node_99"], idx, WRENCH), 5),
                           (codec.load_cloud(0, TARGETS, [0, 1, 2, 4, 1], WRENCH), 5),
                           (codec.load_cloud(0, [], [0] * 5, WRENCH), 5)],
        "non_finite": [(codec.load_cloud(0, TARGETS, idx, nan), 5)],
        "over_limit": [(codec.load_cloud(0, TARGETS, idx, over), 5),
                       (codec.load_cloud(0, TARGETS[:1], [0] * 17, np.zeros((17, 6))), 17)],
    }


def test_loads_in_bulk_over_dds_equal_the_same_loads_one_by_one(tmp_path):
    """Driven by /clock, the node on the small rotor takes two frames of
    loads as ``loads`` clouds (one target twice in each; the second frame
    after five publications), after a series of bad clouds (every reason)
    and an empty one.  Every publication of every state topic over 0.1 s
    equals the API run with the same loads sent one by one with
    ``set_load`` (1e-12); the bad clouds change nothing, are counted per
    load by reason, and the counts add up as for ``load`` on /diagnostics
    and in the exit summary; the clouds are recorded (the malformed ones
    not) and the log reader has one load per point."""
    frames = [WRENCH, WRENCH * np.array([0.5, -1.0, 2.0, 1.0, 0.25, -0.5])]
    rt = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    api = []
    for k in range(1, 11):
        if k in (1, 6):
            _one_by_one(rt, TARGETS, INDEX, frames[k // 6])
        rt.advance(0.01 * k)
        api.append(rt.snapshot())
    rt.close()
    bad = _bad_clouds()
    n_bad = sum(n for v in bad.values() for _, n in v)
    n_clouds = sum(len(v) for v in bad.values()) + 3             # the bad ones, the empty one, two frames
    domain = next(_DOMAINS)
    rec = tmp_path / "bulk.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10",
                      "rho_inf:=0.6", "diagnostics_rate:=20.0", "max_load_force:=500.0", "max_bulk_loads:=16")
    peer = Peer(domain)
    try:
        for topic in STATE_TOPICS:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        loads = peer.pub("/loads", PointCloud2)
        peer.wait_for_node(proc, "/loads")
        peer.wait_until_node_hears(proc)                 # each cloud below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        for msgs in bad.values():
            for data, _ in msgs:
                loads.publish(data)
        loads.publish(codec.load_cloud(0, TARGETS, [], np.zeros((0, 6))))
        loads.publish(serialize_message(load_cloud(TARGETS, INDEX, frames[0])))     # rclpy's bytes

        def counted(clouds, n):
            v = _diag_values(peer) or {}
            return v.get("received_load_cloud") == str(clouds) and v.get("received_load") == str(n)
        assert peer.spin(30.0, lambda: counted(n_clouds - 1, n_bad + 5)), _diag_values(peer)

        def seen(t):
            ns = int(round(t * 1e9))
            return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[topic]) for topic in STATE_TOPICS)
        for k in range(1, 11):
            if k == 6:
                loads.publish(codec.load_cloud(0, TARGETS, INDEX, frames[1]))
                assert peer.spin(30.0, lambda: counted(n_clouds, n_bad + 10)), _diag_values(peer)
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: seen(1.0 + 0.01 * k)), k
        assert peer.spin(30.0, lambda: _diag_values(peer, 1_100_000_000) is not None)
        vals = _diag_values(peer, 1_100_000_000)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    ticks = [1_000_000_000 + 10_000_000 * k for k in range(1, 11)]
    for snap, ns in zip(api, ticks):
        check_outputs_against_snapshot(peer.msgs, snap, ns, tol=1e-12)
    # counted per load, as the same loads on `load` would be
    for reason, msgs in bad.items():
        assert vals[f"rejected_load_{reason}"] == str(sum(n for _, n in msgs)), (reason, vals)
    assert vals["rejected_load"] == str(n_bad) and vals["received_load"] == str(n_bad + 10)
    assert vals["applied_load"] == "8" and vals["superseded_load"] == "2" and vals["pending_load"] == "0"
    assert vals["received_load_cloud"] == str(n_clouds)
    assert (f"inputs: {n_bad + 10} loads received: 8 applied, 2 superseded by a newer load on the same target "
            f"before a step, 0 pending, {n_bad} rejected") in out, out
    assert f"loads clouds: {n_clouds} received" in out
    assert "rejected load (unknown_target)" in err and "rejected load (bad_layout): load cloud lacks" in err
    assert "point loads: 4 load topic load(s) in effect" in out
    # recorded as received (not the malformed bytes); the log reader has one load per point
    msgs, topics = _mcap_messages(rec)
    assert topics["/loads"] == "sensor_msgs/msg/PointCloud2"
    assert len(msgs["/loads"]) == n_clouds - len(bad["malformed"])
    from bearingless_ros.logs import RunLog
    with RunLog(rec) as log:
        data = log.load()
    rows = [(ld.frame_id, *ld.force, *ld.moment) for ld in data.loads]
    assert len(rows) == 15 + 5 + 22 + 10             # every point of the well-formed clouds, rejected or not
    assert rows[-10:] == [(TARGETS[k], *w) for f in frames for k, w in zip(INDEX, f.tolist())]
