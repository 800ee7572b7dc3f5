"""Input abuse never stops the node (issue 14), with real DDS and separate processes.

One node (test/data/small_rotor.yaml, paced at real time, recording on) gets
floods of valid and invalid messages on every subscription — ``load`` and
``rotor_speed`` at 10 kHz each, for 3 s (the issue asks for 10 s: 3 s keeps
the suite fast and already holds ~15 times the node's input queue per
topic; bench/abuse_bench.py runs the full 10 s on config/bo105_bmr.yaml and
measures the lag) — with values at and just beyond the limits, tiny
(subnormal) values, malformed bytes, stamps far in the past and future and
out of range, publishers (and whole participants) that come and go, and a
second node of the same name on the graph.

Reference: what this test sent, per kind and reason, against what the node
counts on /diagnostics (``rejected_<input>_<reason>``) and in its exit
summary, and what its recording holds (every message received except the
malformed ones, which no reader could decode).  Exact, up to the messages the
middleware did not deliver (sent - received, counted here and allowed
for per reason).  Not asserted here (timing, machine dependent): the lag;
see bench/abuse_bench.py.
"""
from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

RATE = 10_000          # messages per second per topic
SECONDS = 3.0
MAX_FORCE = 500.0      # N: max_load_force of the node in this test (a limit the small rotor can carry)
MAX_MOMENT = 200.0     # N m
MAX_SPEED = 30.0       # rad/s: the node's max_rotor_speed (1.5 x nominal)


def _wrench(frame: str, f, m=(0.0, 0.0, 0.0), sec: int = 0, nsec: int = 0) -> bytes:
    w = WrenchStamped()
    w.header.frame_id = frame
    w.header.stamp.sec, w.header.stamp.nanosec = sec, nsec
    (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) = f
    (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = m
    return serialize_message(w)


def _load_pool(rng) -> list[tuple[str, bytes]]:
    """(reason, CDR bytes) of the load messages, ``accepted`` for valid ones."""
    stamps = [(0, 0), (2**31 - 1, 999_999_999), (-2**31, 0), (1, 4_294_967_295), (1_700_000_000, 5)]
    targets = ["blade/tip/hub_aligned", "blade/node_3", "flexbeam_1/tip", "torque_tube/node_1/hub_aligned"]
    pool = []
    for i in range(100):
        sec, nsec = stamps[i % len(stamps)]
        pool.append(("accepted", _wrench(targets[i % 4], (0.0, 0.0, float(rng.uniform(-30, 30))), sec=sec, nsec=nsec)))
    above = math.nextafter(MAX_FORCE, math.inf)
    pool += [
        ("accepted", _wrench("blade/tip/hub_aligned", (MAX_FORCE, 0.0, 0.0))),                 # at the limit
        ("accepted", _wrench("blade/tip", (0.0, MAX_FORCE * 0.6, MAX_FORCE * 0.8))),           # |F| at the limit
        ("accepted", _wrench("blade/node_2", (5e-324, -0.0, 1e-308), (5e-324, -5e-324, 0.0))),  # subnormal
        ("accepted", _wrench("blade/node_4", (0.0, 0.0, 0.0), (0.0, 0.0, MAX_MOMENT))),
        ("over_limit", _wrench("blade/tip", (above, 0.0, 0.0))),
        ("over_limit", _wrench("blade/tip", (0.0, 0.0, 0.0), (0.0, math.nextafter(MAX_MOMENT, 1e9), 0.0))),
        ("over_limit", _wrench("blade/tip", (1e308, 1e308, 0.0))),
        ("non_finite", _wrench("blade/tip", (math.nan, 0.0, 0.0))),
        ("non_finite", _wrench("blade/tip", (0.0, math.inf, 0.0))),
        ("non_finite", _wrench("blade/tip", (0.0, 0.0, 0.0), (-math.inf, 0.0, 0.0))),
        ("malformed", b"\x00\x01\x00\x00\x07"),                                              # truncated
        ("malformed", b"\x00\x01\x00\x00" + bytes(rng.integers(0, 256, 13, dtype=np.uint8))),
        ("malformed", b"\x01\x02\x03"),                                                      # not even a header
    ]
    for i in range(12):                       # unknown targets, every one a different frame id
        pool.append(("unknown_target", _wrench(f"nowhere_{i}_{rng.integers(1 << 30)}/tip", (0.0, 0.0, 1.0))))
    pool += [("unknown_target", _wrench("blade/node_99", (0.0, 0.0, 1.0))),
             ("unknown_target", _wrench("", (0.0, 0.0, 1.0))),
             ("unknown_target", _wrench("blade/tip/hub_aligned/extra", (0.0, 0.0, 1.0)))]
    return pool


def _speed_pool(rng) -> list[tuple[str, bytes]]:
    pool = [("accepted", serialize_message(Float64(data=float(20.0 + rng.uniform(-0.5, 0.5))))) for _ in range(40)]
    pool += [
        ("accepted", serialize_message(Float64(data=MAX_SPEED))),
        ("accepted", serialize_message(Float64(data=5e-324))),
        ("out_of_range", serialize_message(Float64(data=math.nextafter(MAX_SPEED, 1e9)))),
        ("out_of_range", serialize_message(Float64(data=-5e-324))),
        ("out_of_range", serialize_message(Float64(data=-1e308))),
        ("non_finite", serialize_message(Float64(data=math.nan))),
        ("non_finite", serialize_message(Float64(data=math.inf))),
        ("malformed", b"\x00\x01\x00\x00\x00\x00"),
        ("malformed", b"\xff"),
    ]
    return pool


def _rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def _status(peer, model="small_rotor"):
    """The last /diagnostics status of the node under test (the second node
    of the same name runs another model)."""
    for d in reversed(peer.msgs["/diagnostics"]):
        if d.status[0].hardware_id == model:
            return d.status[0]
    return None


def _diag(peer) -> dict:
    st = _status(peer)
    return {} if st is None else {kv.key: kv.value for kv in st.values}


def _level(peer) -> int:
    lvl = _status(peer).level
    return lvl[0] if isinstance(lvl, (bytes, bytearray)) else int(lvl)


@pytest.mark.slow
def test_floods_limits_stamps_and_a_second_node_of_the_same_name(tmp_path):
    domain = next(_DOMAINS)
    rec = tmp_path / "abuse.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "time_step:=0.001",
                      "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0", f"record_path:={rec}",
                      f"max_load_force:={MAX_FORCE}", f"max_load_moment:={MAX_MOMENT}", f"max_rotor_speed:={MAX_SPEED}",
                      "diagnostics_rate:=10.0", "rotor_acceleration:=100.0")
    twin = None
    peer = Peer(domain)
    rng = np.random.default_rng(14)
    loads, speeds = _load_pool(rng), _speed_pool(rng)
    sent = {("load", r): 0 for r, _ in loads} | {("rotor_speed", r): 0 for r, _ in speeds}
    rss = []
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pl = peer.node.create_publisher(WrenchStamped, "/load", qos)
        ps = peer.node.create_publisher(Float64, "/rotor_speed", qos)
        peer.pubs["/load"] = pl
        peer.sub("/diagnostics", DiagnosticArray)
        peer.wait_for_node(proc, "/load")
        assert peer.spin(30.0, lambda: bool(_diag(peer)))
        # a second node named rotor_node (another model, so that its /diagnostics can be told apart)
        twin = start_node(domain, f"config_file:={ROOT / 'test' / 'data' / 'small_rotor_3.yaml'}", "pacing:=1.0",
                          "time_step:=0.001")
        assert peer.spin(120.0, lambda: _diag(peer).get("duplicate_nodes") == "1" or twin.poll() is not None), \
            "the node did not notice the other node of its name"
        warned = _level(peer) >= 1 and "other node(s) named /rotor_node" in _status(peer).message
        _finish(twin)
        assert peer.spin(30.0, lambda: _diag(peer).get("duplicate_nodes") == "0"), "the other node did not go"
        rss.append(_rss_mb(proc.pid))
        t0 = time.monotonic()
        frame, per = 0, RATE // 100
        k_load = k_speed = 0
        comers = 0
        while frame < 100 * SECONDS:           # 10 ms frames; slower where this process cannot send that fast
            for _ in range(per):
                r, data = loads[k_load % len(loads)]
                pl.publish(data)
                sent[("load", r)] += 1
                k_load += 1
                r, data = speeds[k_speed % len(speeds)]
                ps.publish(data)
                sent[("rotor_speed", r)] += 1
                k_speed += 1
            frame += 1
            if frame % 25 == 0:               # a publisher that comes, sends and goes
                extra = peer.node.create_publisher(WrenchStamped, "/load", qos)
                for j in range(10):
                    extra.publish(_wrench("blade/node_5", (0.0, 0.0, float(j))))
                    sent[("load", "accepted")] += 1
                peer.spin(0.002)
                peer.node.destroy_publisher(extra)
                comers += 1
            if frame in (100, 200):           # a whole participant that comes and goes
                other = Peer(domain)
                op = other.node.create_publisher(Float64, "/rotor_speed", qos)
                other.spin(0.3, lambda: op.get_subscription_count() >= 2)
                for j in range(10):
                    op.publish(Float64(data=20.0))
                    sent[("rotor_speed", "accepted")] += 1
                other.spin(0.05)
                other.close()
            if frame == 50:
                rss.append(_rss_mb(proc.pid))     # after the first half second of flood
            while True:
                peer.executor.spin_once(timeout_sec=max(0.0, t0 + 0.01 * frame - time.monotonic()))
                if time.monotonic() >= t0 + 0.01 * frame:
                    break
        rss.append(_rss_mb(proc.pid))
        flood_s = time.monotonic() - t0
        # let the node take what is queued: two of its reports in a row after the flood with the same
        # counts (one report alone may predate its draining the queues on a loaded machine)
        seen = len(peer.msgs["/diagnostics"])

        def drained():
            new = [d.status[0] for d in peer.msgs["/diagnostics"][seen:]]
            counts = [tuple(kv.value for kv in st.values if kv.key.startswith("received_"))
                      for st in new if st.hardware_id == "small_rotor"][-2:]
            return len(counts) == 2 and counts[0] == counts[1]
        assert peer.spin(120.0, drained), "the node's input counts did not settle after the flood"
        rss.append(_rss_mb(proc.pid))
        assert proc.poll() is None, "the node died"
        last = _diag(peer)
    finally:
        peer.close()
        if twin is not None:
            _finish(twin)
        code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err[-3000:]
    assert warned and "other node(s) named /rotor_node on the graph" in err
    assert comers == 12
    print(f"flood: {2 * RATE * SECONDS:.0f} messages in {flood_s:.2f} s; node RSS {rss} MB; "
          f"max lag {last['max_lag_s']} s, {last['input_overload_batches']} overloaded batches")
    # ---- every message counted once, every rejection by its reason
    for kind in ("load", "rotor_speed"):
        n_sent = sum(n for (k, _), n in sent.items() if k == kind)
        received = int(last[f"received_{kind}"])
        undelivered = n_sent - received          # what the middleware dropped (queue full while the node was behind)
        assert 0 <= undelivered < n_sent, (kind, n_sent, received)
        rejected = 0
        for (k, reason), n in sent.items():
            if k != kind or reason == "accepted":
                continue
            got = int(last[f"rejected_{kind}_{reason}"])
            assert max(1, n - undelivered) <= got <= n, (kind, reason, n, got, undelivered)
            rejected += got
        for reason in ("no_such_blade", "diverged"):
            assert last[f"rejected_{kind}_{reason}"] == "0", (kind, reason)
        assert int(last[f"rejected_{kind}"]) == rejected
    received = int(last["received_load"])
    assert int(last["applied_load"]) + int(last["superseded_load"]) + int(last["pending_load"]) \
        + int(last["rejected_load"]) == received
    # ---- the log: at most one warning per input and reason per second
    warnings = re.findall(r"rejected (load|rotor_speed) \((\w+)\)", err)
    assert len(warnings) <= 10 * (flood_s + 20), len(warnings)
    assert {r for _, r in warnings} >= {"over_limit", "non_finite", "malformed", "unknown_target", "out_of_range"}
    # ---- memory bounded: no growth with the flood beyond the input queues' worth
    assert rss[-1] - rss[1] < 20.0, rss
    # ---- the recording holds every message received, the rejected ones too, and reads back completely
    from rosbags.highlevel import AnyReader
    counts = {}
    with AnyReader([rec]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic in ("/load", "/rotor_speed"):
                counts[conn.topic] = counts.get(conn.topic, 0) + 1
    well_formed = {k: int(last[f"received_{k}"]) - int(last[f"rejected_{k}_malformed"]) for k in ("load", "rotor_speed")}
    assert counts == {"/load": well_formed["load"], "/rotor_speed": well_formed["rotor_speed"]}
    from bearingless_ros.logs import RunLog
    with RunLog(rec) as log:
        run = log.load()
    assert len(run.loads) == well_formed["load"]
    assert "rejected by reason: load malformed" in out
