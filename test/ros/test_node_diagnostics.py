"""The /diagnostics schedule of the node, with real DDS and a separate node
process driven by /clock from this test process.

Reference: docs/ros.md (Publications): /diagnostics goes out at
``diagnostics_rate`` in simulated time, and at least as often in wall time.
"""
from __future__ import annotations

import pytest

from test_ros_node import SMALL, Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output, _finish, _ns, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402


@pytest.mark.slow
def test_reports_stay_on_the_simulated_time_schedule_while_the_clock_stands_still():
    """While /clock stands still the node reports by the wall-time rule
    (every 1/diagnostics_rate s of wall time); those reports leave the
    simulated-time schedule k / diagnostics_rate alone.  With a 2 Hz rate,
    after several wall-time reports at simulated time 0, the clock jumps to
    0.6 s: the node steps through 0.5 s, where a report is due, and sends
    one stamped there (simulated_time_s 0.5, 50 steps of 10 ms).  (Each
    wall-time report used to move the schedule on by a period, so the
    report at 0.5 s was never sent and later ones came from the wall rule
    alone, stamped wherever the node happened to be.)"""
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.01", "publish_rate:=100.0",
                      "diagnostics_rate:=2.0")
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        peer.wait_for_node(proc, "/clock")
        peer.wait_until_node_hears(proc)                 # the jump below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)

        def at(ns):
            return [d for d in peer.msgs["/diagnostics"] if _ns(d.header.stamp) == ns]
        # the clock stands still: reports by the wall rule only (0.5 s of wall time apart)
        assert peer.spin(60.0, lambda: len(at(1_000_000_000)) >= 4), len(at(1_000_000_000))
        clock.publish(_clock(1.6))
        # the node stands at 0.6 s from then on: a report stamped there comes by the wall rule at the latest
        assert peer.spin(60.0, lambda: _diag_values(peer, 1_600_000_000) is not None), \
            sorted({_ns(d.header.stamp) for d in peer.msgs["/diagnostics"]})
        slot = _diag_values(peer, 1_500_000_000)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    stamps = sorted({_ns(d.header.stamp) for d in peer.msgs["/diagnostics"]})
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    assert slot is not None, f"no report at the simulated-time slot 0.5 s; stamps (ns) {stamps}"
    assert float(slot["simulated_time_s"]) == pytest.approx(0.5, abs=1e-12) and slot["steps"] == "50", slot
