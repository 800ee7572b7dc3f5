"""Hub (fuselage) motion through a real node (issue 12): hub/twist, hub/accel.

The node runs as a separate process (test_ros_node.start_node); this test
process publishes the inputs.  Reference: docs/ros.md (topics, frame
``rotor_shaft``, range parameters, rejection reasons) and what this process
sent — counts exact, the recording holds every accepted and rejected (well
formed) message as sent, and ``log info/export/plot`` show the series.
"""
from __future__ import annotations

import math

import pytest

from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import AccelStamped, PoseArray, TwistStamped  # noqa: E402


def _twist(frame, lin, ang, cls=TwistStamped):
    m = cls()
    m.header.frame_id = frame
    body = m.twist if cls is TwistStamped else m.accel
    body.linear.x, body.linear.y, body.linear.z = (float(v) for v in lin)
    body.angular.x, body.angular.y, body.angular.z = (float(v) for v in ang)
    return m


def test_bad_hub_motion_is_rejected_counted_and_the_run_goes_on(tmp_path):
    """Non-finite values, magnitudes beyond ``max_hub_velocity``,
    ``max_body_rate``, ``max_hub_acceleration``, ``max_body_acceleration``
    and a frame other than ``rotor_shaft`` are rejected with a warning and
    counted per input and reason on /diagnostics (``rejected_hub_twist_*``,
    ``rejected_hub_accel_*``); the good ones take effect (the diagnostics
    report the hub motion in effect) and the node keeps publishing; the
    recording holds every message as sent and ``log info``/``export``/``plot``
    show the hub motion series."""
    from bearingless_ros.cli import main
    from bearingless_ros.logs import RunLog

    domain = next(_DOMAINS)
    rec = tmp_path / "hub.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", f"record_path:={rec}",
                      "diagnostics_rate:=20.0", "max_body_rate:=1.0", "max_hub_velocity:=50.0",
                      "max_hub_acceleration:=30.0", "max_body_acceleration:=5.0")
    peer = Peer(domain)
    nan, inf = math.nan, math.inf
    bad_twists = [("rotor_shaft", (nan, 0, 0), (0, 0, 0)), ("rotor_shaft", (0, 0, 0), (0, inf, 0)),
                  ("rotor_shaft", (60.0, 0, 0), (0, 0, 0)), ("rotor_shaft", (0, 0, 0), (0, 1.2, 0)),
                  ("rotor_hub", (1.0, 0, 0), (0, 0.1, 0)), ("", (1.0, 0, 0), (0, 0.1, 0))]
    bad_accels = [("rotor_shaft", (0, 0, -inf), (0, 0, 0)), ("rotor_shaft", (0, 0, 31.0), (0, 0, 0)),
                  ("rotor_shaft", (0, 0, 0), (6.0, 0, 0)), ("base_link", (0, 0, 1.0), (0, 0, 0))]
    good_twist = ("rotor_shaft", (3.0, 0.0, 0.0), (0.0, 0.25, 0.0))
    good_accel = ("rotor_shaft", (0.0, 0.0, 2.0), (0.0, 0.0, 0.0))
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        peer.sub("/beams/blade/poses", PoseArray)
        tw = peer.pub("/hub/twist", TwistStamped)
        ac = peer.pub("/hub/accel", AccelStamped)
        peer.wait_for_node(proc, "/hub/twist")
        assert peer.wait_for_subscribers("/hub/accel")
        peer.wait_until_node_hears(proc)                 # every message below is sent once and counted
        for m in (*bad_twists, good_twist):
            tw.publish(_twist(*m))
        for m in (*bad_accels, good_accel):
            ac.publish(_twist(*m, cls=AccelStamped))
        n_before = len(peer.msgs["/beams/blade/poses"])

        def counted():
            for d in peer.msgs["/diagnostics"]:
                vals = {kv.key: kv.value for kv in d.status[0].values}
                if int(vals.get("received_hub_twist", 0)) >= 7 and int(vals.get("received_hub_accel", 0)) >= 5:
                    return True
            return False
        assert peer.spin(30.0, counted), [kv for d in peer.msgs["/diagnostics"][-1:] for kv in d.status[0].values]
        assert peer.spin(10.0, lambda: len(peer.msgs["/beams/blade/poses"]) > n_before + 5)
        vals = {kv.key: kv.value for kv in peer.msgs["/diagnostics"][-1].status[0].values}
        assert int(vals["rejected_hub_twist"]) == 6 and int(vals["rejected_hub_accel"]) == 4
        assert int(vals["rejected_hub_twist_non_finite"]) == 2 and int(vals["rejected_hub_twist_out_of_range"]) == 2
        assert int(vals["rejected_hub_twist_wrong_frame"]) == 2
        assert int(vals["rejected_hub_accel_non_finite"]) == 1 and int(vals["rejected_hub_accel_out_of_range"]) == 2
        assert int(vals["rejected_hub_accel_wrong_frame"]) == 1
        assert int(vals["rejected_inputs"]) == 10 and int(vals["solver_failures"]) == 0
        assert vals["hub_velocity"] == "[3, 0, 0]" and vals["hub_body_rate"] == "[0, 0.25, 0]"
        assert vals["hub_acceleration"] == "[0, 0, 2]"
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    assert "rejected hub_twist (wrong_frame)" in err and "rotor_shaft" in err
    assert "hub motion: 7 hub/twist, 5 hub/accel received" in out
    assert "body rate [0.0, 0.25, 0.0] rad/s" in out
    # the recording: every well-formed message as sent, and the log tools show the series
    with RunLog(rec) as log:
        d = log.load()
    assert len(d.hub_twist) == 7 and len(d.hub_accel) == 5
    assert d.hub_twist_frames[-1] == "rotor_shaft" and list(d.hub_twist.values[-1]) == [3.0, 0, 0, 0, 0.25, 0]
    assert list(d.hub_accel.values[-1]) == [0, 0, 2.0, 0, 0, 0]
    frame = d.to_frame("hub_motion")
    assert list(frame["source"]).count("twist") == 7 and list(frame["source"]).count("accel") == 5
    assert main(["log", "export", str(rec), "--csv", str(tmp_path / "csv")]) == 0
    assert (tmp_path / "csv" / "hub_hub_motion.csv").read_text().count("\n") == 1 + 12
    assert main(["log", "plot", str(rec), "--out", str(tmp_path / "plots")]) == 0
    assert (tmp_path / "plots" / "hub_hub_motion.png").stat().st_size > 10_000
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["log", "info", str(rec)]) == 0
    info = buf.getvalue()
    assert "7 hub twist, 5 hub accel" in info and "hub twist wy" in info and "/hub/accel" in info
