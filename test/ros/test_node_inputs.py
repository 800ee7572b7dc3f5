"""No input lost (issue 9): the node applies every load message a stack sends.

A stack sends one ``load`` per target per frame, many targets on one topic,
from another process.  Reference: what this test process sent — the count
of messages, and per target the last message — against what the node says
it received and holds at the end (its exit summary prints every load in
effect with full float precision) and what its recording holds.  Tolerance:
exact (counts, and floats as sent).
"""
from __future__ import annotations

import re

import pytest
from mcap.reader import make_reader

from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

# 20 targets: every node of the blade and the flexbeam tips, dead and follower loads
TARGETS = ([f"blade/node_{k}/hub_aligned" for k in range(1, 7)] + [f"blade/node_{k}" for k in range(0, 6)]
           + ["flexbeam_1/tip", "flexbeam_2/tip", "flexbeam_1/tip/hub_aligned", "flexbeam_2/tip/hub_aligned",
              "torque_tube/node_1", "torque_tube/node_1/hub_aligned", "flexbeam_1/node_1", "flexbeam_2/node_2"])
ALIASES = {"blade/node_6/hub_aligned": "blade/tip/hub_aligned", "blade/node_0": "blade/root"}


def _value(i: int, j: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Force (N) and moment (N m) of message j on target i: small, distinct."""
    return (0.1 * i + 1e-3 * j, -0.05 * j / 7.0, 0.3 + i / 3.0 + j / 11.0), (1e-3 * j, 0.0, -1e-4 * i * j)


def _loads_in_effect(out: str) -> dict:
    """The load topic's load in effect per target, from the exit summary: a
    target with only a topic load shows it, one where the model file has a
    load too shows the sum ``= model file F .. + topic F ..`` (docs/ros.md)."""
    got = {}
    for m in re.finditer(r"^  load (\S+) F (\[.*?\]) N  M (\[.*?\]) N m (?:\(topic\)|= model file F \[.*?\] N  "
                         r"M \[.*?\] N m \+ topic F (\[.*?\]) N  M (\[.*?\]) N m)$", out, re.M):
        f, mo = (m.group(2), m.group(3)) if m.group(4) is None else (m.group(4), m.group(5))
        got[m.group(1)] = (tuple(eval(f)), tuple(eval(mo)))  # noqa: S307 - our own repr
    return got


@pytest.mark.slow
@pytest.mark.parametrize("overlap", ["false", "true"])
def test_every_load_message_is_applied(tmp_path, overlap):
    """20 targets x 200 messages sent as fast as this process can into a node
    paced at real time and publishing at 100 Hz: received = sent, nothing is
    rejected, applied + superseded = received, the recording holds every
    message, and the topic's load in effect on each target at the end is the
    last one sent to it (different targets never evict each other; on
    blade/tip/hub_aligned it adds to the model file's 20 N); with the
    batches stepping on the main thread (default) and on the stepping thread
    (``overlap_stepping``).  The node's input queue holds the whole burst
    (``input_queue_depth`` 4000, docs/ros.md: the queues hold that many
    messages between two drains): a burst at this rate (~20 000 messages/s)
    outruns the default 1000 in a 50 ms stall of the node, which a loaded
    2-core CI machine gave it once (3 226 of 4 000 received, 67 ms waiting
    for a CPU); what is tested is that every message that reaches the queue
    is taken and applied."""
    domain = next(_DOMAINS)
    rec = tmp_path / "inputs.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=8.0", "time_step:=0.001",
                      "publish_rate:=100.0", "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0",
                      f"record_path:={rec}", f"overlap_stepping:={overlap}", "input_queue_depth:=4000")
    peer = Peer(domain)
    n_msgs = 200
    sent = 0
    try:
        load = peer.node.create_publisher(WrenchStamped, "/load",
                                          QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                                     reliability=ReliabilityPolicy.RELIABLE))
        peer.pubs["/load"] = load
        peer.sub("/beams/blade/poses", PoseArray)
        peer.wait_for_node(proc, "/load")
        # a stack starts sending once the node runs (its first poses are out)
        assert peer.spin(60.0, lambda: len(peer.msgs["/beams/blade/poses"]) >= 3)
        # the poses say the node runs, not that its /load reader has matched this writer (received = sent below)
        peer.wait_until_node_hears(proc)
        for j in range(n_msgs):
            for i, target in enumerate(TARGETS):
                w = WrenchStamped()
                w.header.frame_id = target
                (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z), \
                    (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = _value(i, j)
                load.publish(w)
                sent += 1
        assert peer.spin(60.0, lambda: proc.poll() is not None), "node did not end by its duration"
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    assert sent == len(TARGETS) * n_msgs
    m = re.search(r"inputs: (\d+) loads received: (\d+) applied, (\d+) superseded"
                  r".*?, (\d+) pending, (\d+) rejected;", out)
    assert m, out
    received_load, applied, superseded, pending, rejected = map(int, m.groups())
    assert received_load == sent, out
    assert rejected == 0 and pending == 0, out
    assert applied + superseded == received_load, out
    assert applied >= len(TARGETS)
    got = _loads_in_effect(out)
    assert len(got) == len(TARGETS), out
    for i, target in enumerate(TARGETS):
        f, mo = _value(i, n_msgs - 1)
        assert got[ALIASES.get(target, target)] == (f, mo), target
    with open(rec, "rb") as fh:
        n_rec = sum(1 for _, ch, _ in make_reader(fh).iter_messages() if ch.topic == "/load")
    assert n_rec == sent


@pytest.mark.slow
def test_paced_node_releases_each_state_at_its_time():
    """Paced at real time, the node steps a publish slot ahead and holds the
    state until the wall clock reaches it: the poses arrive one per 10 ms
    slot (stamp = start epoch + simulated time), every slot once, and never
    faster than the wall clock: arrival time against stamp a line of slope
    at least 0.99 (a node that ignored its pacing would publish these 8 s in
    about 2).  Reference: the subscriber's wall clock.  Whether it also
    keeps up (slope 1, lag within a publish period) depends on the machine's
    load: that is measured by bench/realtime_bench.py (docs/performance.md,
    "Real time as a stack runs it"), not asserted here."""
    import time

    import numpy as np
    from geometry_msgs.msg import PoseArray

    domain = next(_DOMAINS)
    # 8 s: the node paces from its first tick (about 1.5 s after its start), the subscription
    # below matches after discovery: what comes before is not received.  The peer and its
    # subscription exist before the node starts (a participant that misses the other's first
    # announcements waits ~3 s for the next)
    peer = Peer(domain)
    got = []
    peer.node.create_subscription(PoseArray, "/beams/blade/poses",
                                  lambda m: got.append((time.time(), m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)),
                                  peer.qos)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=8.0", "time_step:=0.001",
                      "publish_rate:=100.0", "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0")
    try:
        assert peer.spin(60.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    assert len(got) > 400, f"{len(got)} poses in an 8 s run at 100 Hz"
    a = np.array(got)
    a = a[a[:, 1] >= a[0, 1] + 1.0]             # after discovery and the first second
    assert len(a) > 300
    stamps = np.round((a[:, 1] - a[0, 1]) / 0.01)
    assert len(set(stamps.tolist())) == len(stamps) and np.all(np.diff(stamps) == 1)   # every slot, once
    slope = np.polyfit(a[:, 1] - a[0, 1], a[:, 0] - a[0, 0], 1)[0]
    assert slope > 0.99, slope                  # held until its time: never ahead of the wall clock


def test_bytes_after_a_message_are_malformed_and_not_recorded(tmp_path):
    """On every input topic: a valid message, the same with the padding a CDR
    serialiser may add at the end (up to a multiple of 4 bytes), with one
    byte more and with 64 zero bytes more (an exploratory tester's
    WrenchStamped, which the node took and recorded, leaving a file rosbags
    could not decode).  Reference: what was sent.  The longer two are
    rejected as ``malformed`` (exactly, per input, on /diagnostics) and not
    recorded; the others are recorded, and rosbags decodes the whole
    recording (exact counts).  No longer rotor_speed: Fast DDS does not
    publish more bytes than a Float64 can hold (12).  Fast DDS itself pads
    what it delivers from another process to a multiple of 4 bytes (the
    cloud here, 313 bytes, arrives as 316): the padding that must pass."""
    import numpy as np
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped, TwistStamped, Vector3Stamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import Float64

    from test_airloads import airload_cloud
    from test_ros_node import _diag_values, _mcap_messages

    def stamped(cls, frame):
        m = cls()
        m.header.frame_id = frame
        return serialize_message(m)
    w = WrenchStamped()
    w.header.frame_id = "blade/tip"
    w.wrench.force.z = 1.0
    valid = {                                   # topic: (type, diagnostics name, bytes)
        "/load": (WrenchStamped, "load", serialize_message(w)),
        "/rotor_speed": (Float64, "rotor_speed", serialize_message(Float64(data=20.0))),
        "/swashplate": (Vector3Stamped, "swashplate", stamped(Vector3Stamped, "")),
        "/hub/twist": (TwistStamped, "hub_twist", stamped(TwistStamped, "rotor_shaft")),
        "/hub/accel": (AccelStamped, "hub_accel", stamped(AccelStamped, "rotor_shaft")),
        "/beams/blade/airloads": (PointCloud2, "airloads", serialize_message(airload_cloud(
            np.array([0.0, 0.8]), np.zeros((2, 3)), np.zeros((2, 3)), "blade/section"))),
    }
    assert len(valid["/beams/blade/airloads"][2]) % 4 != 0     # a cloud that ends off a 4-byte boundary
    sends, too_long = {}, {}
    for topic, (_, _, data) in valid.items():
        padded = (len(data) + 3) & ~3
        sends[topic] = [data, data + b"\xff" * (padded - len(data))]     # the same twice if it ends 4-aligned
        too_long[topic] = [data + bytes(padded - len(data) + 1), data + bytes(64)]
    # Fast DDS refuses to publish more than a bounded type's largest size (Float64: 12 bytes), so no
    # longer rotor_speed reaches the node this way (test_wire covers read_float64 on its own)
    too_long["/rotor_speed"] = []
    domain = next(_DOMAINS)
    rec = tmp_path / "trailing.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "time_step:=0.001",
                      "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0", f"record_path:={rec}",
                      "diagnostics_rate:=20.0")
    peer = Peer(domain)
    total = sum(len(v) for v in sends.values()) + sum(len(v) for v in too_long.values())
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        for topic, (cls, _, _) in valid.items():
            peer.pub(topic, cls)
        peer.wait_for_node(proc, "/load")
        peer.wait_until_node_hears(proc)                 # every message below is sent once and counted
        for topic, msgs in sends.items():
            for data in msgs + too_long[topic]:
                peer.pubs[topic].publish(data)
        assert peer.spin(60.0, lambda: (_diag_values(peer) or {}).get("received_inputs") == str(total)), \
            _diag_values(peer)
        vals = _diag_values(peer)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    # Fast DDS delivers another process's payload padded to a multiple of 4 bytes (77 bytes sent arrive as 80)
    assert re.search(r"rejected load \(malformed\): WrenchStamped: \d+ bytes, but the message ends at byte 76 ", err), err
    for topic, (_, kind, _) in valid.items():
        assert vals[f"rejected_{kind}_malformed"] == str(len(too_long[topic])), (kind, vals)
        assert vals[f"received_{kind}"] == str(len(sends[topic]) + len(too_long[topic])), (kind, vals)
    msgs, _ = _mcap_messages(rec)                        # rosbags decodes every recorded message
    for topic, sent in sends.items():
        assert len(msgs.get(topic, [])) == len(sent), topic
