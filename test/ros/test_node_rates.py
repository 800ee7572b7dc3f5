"""Rate groups at a subscriber (issue 27, part 2), with real DDS and a
separate node process driven by /clock from this test process.

Reference: docs/ros.md (Publications, Rates): the state topics go out at
every publish slot k / publish_rate, the detail topics at k / detail_rate,
the markers at k / markers_rate, all in simulated time; a topic nobody
listens to is not encoded unless the node records, counted on /diagnostics
as ``skipped_unsubscribed``.  The expected counts are the slots of the
simulated time the clock gives, counted by hand.
"""
from __future__ import annotations

import pytest

from testkit import ROOT
from test_ros_node import Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output, _finish, _mcap_messages, \
    _ns, start_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, Vector3Stamped, WrenchStamped  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

PITCH = ROOT / "test" / "data" / "small_rotor_pitch.yaml"     # two blades with pitch links
NODE = ("use_sim_time:=true", "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0", "time_step:=0.001",
        "publish_rate:=100.0")
S = 1_000_000_000                                             # ns per s; simulated time 0 is stamped 1 s

STATE = {"/blade_0/beams/blade/poses": PoseArray, "/blade_1/hub/flexbeam_1/wrench": WrenchStamped}
DETAIL = {"/blade_0/beams/blade/section_loads": PointCloud2, "/blade_1/pitch_link/pitch_link/wrench": WrenchStamped,
          "/hub/swashplate": Vector3Stamped}


def _stamp(msg) -> int:
    return _ns(msg.markers[0].header.stamp) if isinstance(msg, MarkerArray) else _ns(msg.header.stamp)


def test_each_topic_reaches_a_subscriber_at_its_groups_rate():
    """publish_rate 100 Hz, detail_rate and markers_rate at their defaults (10 Hz).  Once every
    subscription of this peer has had a message (the node matched it), the clock jumps by 1 s: in
    that second the state topics bring the 100 slots 0.01 s apart, the detail topics and the markers
    the 10 slots 0.1 s apart, each slot once."""
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={PITCH}", *NODE)
    peer = Peer(domain)
    subs = {**STATE, **DETAIL, "/markers": MarkerArray}
    try:
        for topic, typ in subs.items():
            peer.sub(topic, typ)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        peer.wait_for_node(proc, "/clock")
        peer.wait_until_node_hears(proc)
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, S) is not None)

        def has(ns):
            return all(any(_stamp(m) == ns for m in peer.msgs[t]) for t in subs)
        # every 0.1 s every group goes out: on to the next such slot until each topic has brought one
        start = None
        for j in range(1, 60):
            clock.publish(_clock(1.0 + 0.1 * j))
            if peer.spin(3.0, lambda: has(S + j * S // 10)):
                start = S + j * S // 10
                break
        assert start is not None, {t: len(v) for t, v in peer.msgs.items()}
        end = start + S
        clock.publish(_clock(end / S))
        assert peer.spin(60.0, lambda: has(end)), {t: sorted(_stamp(m) for m in v)[-2:] for t, v in peer.msgs.items()}
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err

    def window(topic):
        return sorted(s for s in (_stamp(m) for m in peer.msgs[topic]) if start < s <= end)
    for topic in STATE:
        assert window(topic) == [start + k * S // 100 for k in range(1, 101)], topic
    for topic in (*DETAIL, "/markers"):
        assert window(topic) == [start + k * S // 10 for k in range(1, 11)], topic


def _expected(recorded: bool) -> tuple[dict, int]:
    """Per output channel with an encoder: the messages due over simulated 0 .. 1 s (the initial
    state at 0 and the 100 slots after it: state 101, detail and markers 11), and their sum."""
    from bearingless_ros import topics
    from bearingless_ros.configuration.model_config import build_system, load_config
    system = build_system(load_config(PITCH))[0]
    layout = topics.RotorLayout.of(system, 2)
    per_group = {topics.STATE_RATE: 101, topics.DETAIL_RATE: 11, topics.MARKERS_RATE: 11}
    due = {"/" + ch.name: per_group[ch.topic.rate] for ch in topics.expand(layout, topics.OUTPUTS)
           if ch.topic.encode is not None}
    return due, sum(due.values())


@pytest.mark.parametrize("record", [False, True])
def test_an_unsubscribed_unrecorded_topic_is_never_encoded(tmp_path, record):
    """Nothing but /diagnostics listened to; the clock goes from simulated 0 to 1 s.  Without a
    recording ``skipped_unsubscribed`` at the report of 1 s is every message due by then (101 slots
    of the state, 11 of the detail and markers, per channel): none was encoded.  With one it is 0, and
    the recording holds each topic at its group's rate."""
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, f"config_file:={PITCH}", *NODE, *((f"record_path:={rec}",) if record else ()))
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        peer.wait_for_node(proc, "/clock")
        peer.wait_until_node_hears(proc)
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, S) is not None)
        clock.publish(_clock(2.0))
        assert peer.spin(60.0, lambda: _diag_values(peer, 2 * S) is not None)
        first = next(d for d in peer.msgs["/diagnostics"] if _ns(d.header.stamp) == 2 * S)
        values = {kv.key: kv.value for kv in first.status[0].values}
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    due, total = _expected(record)
    assert float(values["simulated_time_s"]) == pytest.approx(1.0, abs=1e-9), values["simulated_time_s"]
    assert int(values["skipped_unsubscribed"]) == (0 if record else total), (values["skipped_unsubscribed"], total)
    if record:
        msgs, _ = _mcap_messages(rec)
        assert {t: len(msgs.get(t, [])) for t in due} == due
