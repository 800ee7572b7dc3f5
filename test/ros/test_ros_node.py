"""The ROS 2 node (issue 5), with real DDS and real processes.

The node runs as a separate process (``python -m bearingless_ros.ros.node``
or the colcon-installed executable); this test process is a second rclpy
participant that publishes inputs and subscribes to the outputs.  Every run
uses its own ROS_DOMAIN_ID, discovery is limited to localhost, and
ROS_PYTHON_CHECK_FIELDS=1 is set in both processes.
"""
from __future__ import annotations

import atexit
import itertools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from testkit import ROOT, require_marker

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy", reason="the ROS 2 Python wheels are part of the test venv (make test)")

from builtin_interfaces.msg import Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import AccelStamped, PoseArray, TwistStamped, WrenchStamped  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
def _free_domains():
    """ROS domain ids (10 .. 101: on Linux keep them <= 101) that no other
    process on this machine holds: each is claimed with an exclusive lock
    on a file in the temporary directory, held while this process lives, so
    that test runs going on side by side (two worktrees, a benchmark) never
    share a domain and see each other's nodes.  Starts at an offset of the
    pid so that runs rarely probe the same ids."""
    import fcntl
    import tempfile

    held = {}
    start = os.getpid() % 92
    for i in itertools.count():
        d = 10 + (start + i) % 92
        if d in held:                       # ours from a round before (its nodes are long gone)
            yield d
            continue
        if i and i % 92 == 0 and not held:
            time.sleep(0.5)                 # every id is another run's: wait for one to be freed
        f = open(os.path.join(tempfile.gettempdir(), f"bearingless_ros_test_domain_{d}.lock"), "a")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        held[d] = f                         # released when the process exits
        yield d


_DOMAINS = _free_domains()


def _env(domain: int) -> dict:
    return {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "ROS_PYTHON_CHECK_FIELDS": "1", "PYTHONUNBUFFERED": "1"}


_STARTED: list[subprocess.Popen] = []


@atexit.register
def _stop_leftovers() -> None:
    """A node a failed test left running would publish into later runs that
    draw the same domain id: end every node this test process started."""
    for proc in _STARTED:
        if proc.poll() is None:
            proc.kill()


def kill_once_recorded(proc: subprocess.Popen, rec: Path, min_bytes: int, timeout: float = 180.0,
                       poll: float = 0.2) -> None:
    """SIGKILL the node once its recording ``rec`` holds ``min_bytes`` (or
    after ``timeout`` s), leaving an unfinished file."""
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and (not rec.exists() or rec.stat().st_size < min_bytes):
            time.sleep(poll)
    finally:
        proc.kill()
        proc.communicate()


def start_node(domain: int, *params: str, exe: list[str] | None = None, ns: str = "",
               env: dict | None = None) -> subprocess.Popen:
    require_marker("ros", "starts a node")
    cmd = (exe or [sys.executable, "-m", "bearingless_ros.ros.node"]) + ["--ros-args"]
    for p in params:
        cmd += ["-p", p]
    if ns:
        cmd += ["-r", f"__ns:={ns}"]
    proc = subprocess.Popen(cmd, env={**_env(domain), **(env or {})}, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _STARTED.append(proc)
    return proc


class Peer:
    """The test's own rclpy participant (its own context and domain)."""

    def __init__(self, domain: int, ns: str = "") -> None:
        require_marker("ros", "opens an rclpy participant")
        os.environ["ROS_PYTHON_CHECK_FIELDS"] = "1"
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = rclpy.Context()
        rclpy.init(args=[], context=self.ctx, domain_id=domain)   # not sys.argv: a caller's NAME:=VALUE is not a remap rule
        self.node = rclpy.create_node("test_peer", context=self.ctx)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.ns = ns
        self.msgs: dict[str, list] = {}
        self.pubs = {}
        self.qos = qos

    def sub(self, topic, msg_type, qos=None):
        self.msgs[topic] = []
        self.node.create_subscription(msg_type, topic, self.msgs[topic].append, qos or self.qos)

    def pub(self, topic, msg_type):
        self.pubs[topic] = self.node.create_publisher(msg_type, topic, self.qos)
        return self.pubs[topic]

    def spin(self, seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
            if until is not None and until():
                return True
        return until is None

    def wait_for_subscribers(self, topic, n=1, timeout=20.0):
        return self.spin(timeout, lambda: self.pubs[topic].get_subscription_count() >= n)

    def wait_for_node(self, proc, topic, timeout=180.0):
        """Wait until the node subscribes to ``topic``; on failure report
        what the node process said (and whether it died).  This is this
        peer's side of the match only (see ``wait_until_node_hears``)."""
        if self.spin(timeout, lambda: self.pubs[topic].get_subscription_count() >= 1 or proc.poll() is not None) \
                and proc.poll() is None:
            return
        _node_failed(proc, f"node not discovered on {topic}")

    def wait_until_node_hears(self, proc, node="/rotor_node", timeout=60.0):
        """Wait until the node's subscriptions have matched every publisher
        this peer created so far, so that a message sent once from then on
        reaches the node.

        A publisher's subscription count is this side's match only.  In DDS
        the node's reader matches the publisher when the node's participant
        processes this participant's announcement of it, which can come
        later (the node process busy starting up), and a volatile reader
        skips what was written before it matched (a CI run lost a one-off
        hub/twist that way).  This participant announces its writers in the
        order they were created, on one reliable discovery stream that the
        node's participant takes in order, so a request that reaches the
        node from a writer created after the inputs' proves that the node
        has matched all of them (its readers exist by then: it answers
        services once it spins).  The request is a parameter-service call
        (it changes nothing and counts as no input); it is sent again until
        one is answered (a request or a reply can be lost the same way).
        This peer's own matches (``wait_for_subscribers``) are checked first
        for every publisher in ``pubs``."""
        from rcl_interfaces.srv import ListParameters
        for topic in self.pubs:
            if not self.wait_for_subscribers(topic):
                _node_failed(proc, f"node not discovered on {topic}")
        cli = self.node.create_client(ListParameters, f"{node}/list_parameters")
        try:
            end = time.monotonic() + timeout
            while time.monotonic() < end and proc.poll() is None:
                fut = cli.call_async(ListParameters.Request())
                if self.spin(1.0, lambda: fut.done() or proc.poll() is not None) and fut.done():
                    return
                cli.remove_pending_request(fut)
        finally:
            self.node.destroy_client(cli)
        _node_failed(proc, f"no answer from {node}/list_parameters within {timeout:g} s")

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _node_failed(proc: subprocess.Popen, what: str):
    """End the node (SIGINT if alive) and raise ``what`` with whether it was
    alive, its exit code and the tails of its output."""
    alive = proc.poll() is None
    if alive:
        proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    raise AssertionError(f"{what} (alive: {alive}, exit {proc.returncode})\n"
                         f"stdout: {out[-2000:]}\nstderr: {err[-3000:]}")


def _clock(t: float) -> Clock:
    ns = int(round(t * 1e9))
    return Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9))


def _clock_ticks(peer, clock, topics, n: int) -> None:
    """Publish /clock at 1.0 + 0.01 k s for k = 1..n and wait after each
    until every topic in ``topics`` has a message stamped with it."""
    def seen(ns):
        return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[t]) for t in topics)
    for k in range(1, n + 1):
        clock.publish(_clock(1.0 + 0.01 * k))
        assert peer.spin(60.0, lambda: seen(1_000_000_000 + 10_000_000 * k)), k


def _finish(proc: subprocess.Popen, sig=signal.SIGINT, timeout=30.0) -> tuple[int, str, str]:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err


def _fail_with_node_output(peer, proc, exc: AssertionError):
    """Close the peer, end the node and raise ``exc`` again with the node's
    exit code and the tails of its output (what a failing node test needs)."""
    peer.close()
    code, out, err = _finish(proc)
    raise AssertionError(f"{exc}\nnode exit {code}\nstdout: {out[-3000:]}\nstderr: {err[-3000:]}") from None


def _mcap_messages(path: Path):
    """All messages of a recording through rosbags (independent reader)."""
    from rosbags.highlevel import AnyReader
    out = {}
    with AnyReader([Path(path)]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
        topics = {c.topic: c.msgtype for c in reader.connections}
    return out, topics


def _ns(stamp) -> int:
    return stamp.sec * 10**9 + stamp.nanosec


def decode_cloud(msg) -> np.ndarray:
    """A PointCloud2 as a numpy structured array built from its own field
    table (names, offsets, datatypes), independent of the node's encoder."""
    types = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8", PointField.INT32: "i4", PointField.UINT32: "u4"}
    order = ">" if msg.is_bigendian else "<"
    dt = np.dtype({"names": [f.name for f in msg.fields],
                   "formats": [order + types[f.datatype] for f in msg.fields],
                   "offsets": [f.offset for f in msg.fields], "itemsize": msg.point_step})
    assert all(f.count == 1 for f in msg.fields) and msg.height == 1
    assert msg.row_step == msg.point_step * msg.width and len(msg.data) == msg.row_step
    return np.frombuffer(bytes(msg.data), dtype=dt, count=msg.width)


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def _same_rotation(q, q_ref) -> float:
    """Distance between unit quaternions up to sign (q and -q are one rotation)."""
    return min(np.abs(q - q_ref).max(), np.abs(q + q_ref).max())


def check_outputs_against_snapshot(msgs, snap, stamp_ns, tol=1e-9, markers=None):
    """Every state topic of one publication (header stamp ``stamp_ns``)
    equals the runtime snapshot ``snap``: poses (positions, orientations),
    section_loads (decoded; position, arc length, internal force and moment
    = mean of the adjacent elements' solver values, hub frame), clevis and
    hub wrenches (force and moment, frame names), and, when given, the
    markers (reference line and nodes of every beam).  ``msgs`` maps topic
    -> list of received messages.  Absolute tolerance ``tol`` (m, N, N m)
    times max(1, magnitude)."""
    def one(topic):
        found = [m for m in msgs[topic] if _ns(m.header.stamp) == stamp_ns]
        assert len(found) == 1, (topic, stamp_ns, len(found))
        return found[0]

    def close(a, b):
        return np.abs(np.asarray(a) - np.asarray(b)).max() <= tol * max(1.0, np.abs(b).max())
    for name, b in snap.beams.items():
        pa = one(f"/beams/{name}/poses")
        assert pa.header.frame_id == "rotor_hub" and len(pa.poses) == len(b.points)
        pos = np.array([[p.position.x, p.position.y, p.position.z] for p in pa.poses])
        quat = np.array([[p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z] for p in pa.poses])
        assert close(pos, b.points), (name, np.abs(pos - b.points).max())
        assert max(_same_rotation(q, r) for q, r in zip(quat, b.orientations)) <= tol, name
        cloud = one(f"/beams/{name}/section_loads")
        assert cloud.header.frame_id == "rotor_hub"
        assert [f.name for f in cloud.fields] == ["x", "y", "z", "s", "fx", "fy", "fz", "mx", "my", "mz"]
        assert all(f.datatype == PointField.FLOAT64 for f in cloud.fields)
        rows = decode_cloud(cloud)
        assert len(rows) == len(b.points)
        xyz = np.column_stack([rows["x"], rows["y"], rows["z"]])
        f = np.column_stack([rows["fx"], rows["fy"], rows["fz"]])
        m = np.column_stack([rows["mx"], rows["my"], rows["mz"]])
        # docs/ros.md: per node, the mean of the two adjacent elements; ends take their element's value
        fe, me = b.forces_hub, b.moments_hub
        f_ref = np.vstack([fe[:1], 0.5 * (fe[:-1] + fe[1:]), fe[-1:]])
        m_ref = np.vstack([me[:1], 0.5 * (me[:-1] + me[1:]), me[-1:]])
        assert close(xyz, b.points) and close(rows["s"], b.s), name
        assert close(f, f_ref) and close(m, m_ref), (name, np.abs(f - f_ref).max(), np.abs(m - m_ref).max())
        if markers is not None:
            mk = [k for k in markers.markers if k.ns == name]
            assert sorted(k.type for k in mk) == sorted([Marker.LINE_STRIP, Marker.SPHERE_LIST]), name
            for k in mk:
                assert k.header.frame_id == "rotor_hub" and _ns(k.header.stamp) == stamp_ns
                assert close(np.array([[p.x, p.y, p.z] for p in k.points]), b.points), name
    n_clevis = 0
    for loads in snap.clevis.values():
        for beam, ld in loads.items():
            w = one(f"/clevis/{beam}/wrench")
            end = "root" if ld.point == 0 else "tip"
            assert w.header.frame_id == f"{beam}/{end}/hub_aligned", w.header.frame_id
            assert close(_vec(w.wrench.force), ld.force) and close(_vec(w.wrench.torque), ld.moment), beam
            n_clevis += 1
    for beam, ld in snap.hub.items():
        w = one(f"/hub/{beam}/wrench")
        assert w.header.frame_id == f"{beam}/root/hub_aligned"
        assert close(_vec(w.wrench.force), ld.force) and close(_vec(w.wrench.torque), ld.moment), beam
    return n_clevis


def _diag_values(peer, stamp_ns=None) -> dict | None:
    """Key/values of the last /diagnostics message (with header stamp
    ``stamp_ns`` when given) the peer received, or None."""
    for d in reversed(peer.msgs.get("/diagnostics", [])):
        if stamp_ns is None or _ns(d.header.stamp) == stamp_ns:
            return {kv.key: kv.value for kv in d.status[0].values}
    return None


def _small_runtime(initial_speed=0.0, command=None, **options):
    """The batch twin of a node on SMALL with the node's defaults (docs/ros.md)."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.rotor import RotorRuntime
    system, _, so = build_system(load_config(SMALL))
    opts = {"rho_inf": 0.5, "tolerance": 1e-7, "convergence": "predicted", **options}
    rt = RotorRuntime(system, 0.001, rotor_acceleration=0.5 * np.pi * 20.0 / 1.0, max_rotor_speed=30.0,
                      initial_speed=initial_speed, options=TimeOptions(**opts), static_options=so)
    if command is not None and command != initial_speed:
        rt.command_rotor_speed(command)
    return rt


# ----------------------------------------------------------------------- tests
STATE_TOPICS = ([f"/beams/{b}/{k}" for b in ("flexbeam_1", "flexbeam_2", "torque_tube", "blade")
                 for k in ("poses", "section_loads")]
                + [f"/clevis/{b}/wrench" for b in ("flexbeam_1", "flexbeam_2", "torque_tube", "blade")]
                + [f"/hub/{b}/wrench" for b in ("flexbeam_1", "flexbeam_2")])


# hub motion of the batch-equivalence test, rotor_shaft components: (linear, angular)
HUB_TWIST = ((5.0, 0.0, -1.0), (0.1, 0.3, 0.0))          # m/s, rad/s
HUB_ACCEL = ((0.0, 2.0, -6.0), (0.0, 1.5, 0.0))          # m/s^2, rad/s^2


def test_node_follows_clock_and_matches_the_batch_solver(tmp_path):
    """Driven by /clock from this process, the node applies an injected dead
    tip load, a follower load (force and moment in the section frame of
    blade/node_3, turning with it), a speed command and hub motion (a
    hub/twist and a hub/accel in the non-rotating shaft frame: fuselage
    velocity, pitch/roll rate, acceleration and pitch acceleration, turned
    into the rotating hub frame at the rotor azimuth).  Every publication
    (10 ms ticks over 0.1 s) of every state topic -- poses with
    orientations, section_loads decoded, all clevis and hub wrenches with
    moments, markers, hub/rotor_speed -- equals a batch integration of the
    same inputs (same dt, same solver settings) to 1e-9 (m, N, N m), one
    message per topic per tick."""
    follower_f, follower_m = (0.0, 4.0, 15.0), (2.0, 0.0, 0.0)
    # batch first: same model, same inputs applied from t = 0, same step and solver settings
    rt = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    rt.set_load("blade/tip/hub_aligned", (0, 0, 40.0), (0, 0, 0))
    rt.set_load("blade/node_3", follower_f, follower_m)
    rt.command_rotor_speed(22.0)
    rt.set_hub_twist(HUB_TWIST[0], HUB_TWIST[1])
    rt.set_hub_accel(HUB_ACCEL[0], HUB_ACCEL[1])
    snaps = []
    for k in range(1, 11):
        rt.advance(0.01 * k)
        snaps.append(rt.snapshot())
        assert snaps[-1].time == pytest.approx(0.01 * k, abs=1e-12)
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      f"record_path:={rec}", "convergence:=checked", "newton_tolerance:=1e-10",
                      "rho_inf:=0.6", "markers_rate:=100.0",
                      "diagnostics_rate:=20.0")
    peer = Peer(domain)
    try:
        for topic in STATE_TOPICS:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/markers", MarkerArray)
        peer.sub("/hub/rotor_speed", Float64)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        load = peer.pub("/load", WrenchStamped)
        speed = peer.pub("/rotor_speed", Float64)
        twist = peer.pub("/hub/twist", TwistStamped)
        accel = peer.pub("/hub/accel", AccelStamped)
        peer.wait_for_node(proc, "/load")
        assert peer.wait_for_subscribers("/clock")
        assert peer.wait_for_subscribers("/hub/twist") and peer.wait_for_subscribers("/hub/accel")
        # every input below is sent once: the node's readers must have matched this peer's writers
        peer.wait_until_node_hears(proc)
        # sim time 0 = the first clock value the node sees: repeat it until the
        # node reports (diagnostics are published in wall time while waiting)
        # at that stamp, so that a clock message lost to discovery cannot shift it
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        w = WrenchStamped()
        w.header.frame_id = "blade/tip/hub_aligned"
        w.wrench.force.z = 40.0
        load.publish(w)
        w = WrenchStamped()
        w.header.frame_id = "blade/node_3"             # follower: section-frame components
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = follower_f
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = follower_m
        load.publish(w)
        speed.publish(Float64(data=22.0))
        tw = TwistStamped()
        tw.header.frame_id = "rotor_shaft"
        (tw.twist.linear.x, tw.twist.linear.y, tw.twist.linear.z), (tw.twist.angular.x, tw.twist.angular.y,
                                                                    tw.twist.angular.z) = HUB_TWIST
        twist.publish(tw)
        ac = AccelStamped()
        ac.header.frame_id = "rotor_shaft"
        (ac.accel.linear.x, ac.accel.linear.y, ac.accel.linear.z), (ac.accel.angular.x, ac.accel.angular.y,
                                                                    ac.accel.angular.z) = HUB_ACCEL
        accel.publish(ac)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_inputs") == "5"), \
            _diag_values(peer)

        def seen(t):
            ns = int(round(t * 1e9))
            return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[topic]) for topic in STATE_TOPICS)
        for k in range(1, 11):                         # 0.1 s of simulated time in 10 ms ticks
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: seen(1.0 + 0.01 * k)), (k, {t: [_ns(m.header.stamp) for m in v][-3:] for t, v in peer.msgs.items() if v and hasattr(v[0], "header")})
        # hub/rotor_speed has no header: wait for the final value (the other topics have arrived)
        assert peer.spin(10.0, lambda: len(peer.msgs["/hub/rotor_speed"]) >= 10
                         and abs(peer.msgs["/hub/rotor_speed"][-1].data - snaps[-1].rotor_speed) < 1e-12
                         and any(_ns(m.markers[0].header.stamp) == 1_100_000_000 for m in peer.msgs["/markers"])), \
            ([m.data for m in peer.msgs["/hub/rotor_speed"]], snaps[-1].rotor_speed)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    ticks = [1_000_000_000 + 10_000_000 * k for k in range(1, 11)]
    for topic in STATE_TOPICS:
        stamps = sorted(_ns(m.header.stamp) for m in peer.msgs[topic])
        # one message per tick; at most one more: the initial state, stamped before the first /clock
        assert stamps[-10:] == ticks and len(stamps) <= 11 and all(s < ticks[0] for s in stamps[:-10]), topic

    markers = {_ns(m.markers[0].header.stamp): m for m in peer.msgs["/markers"]}
    assert set(ticks) <= set(markers)                       # markers_rate 100 Hz: every tick
    for snap, ns in zip(snaps, ticks):
        n_clevis = check_outputs_against_snapshot(peer.msgs, snap, ns, markers=markers[ns])
    assert n_clevis == 4
    # hub/rotor_speed: the last ten values, in order (reliable, one publisher)
    speeds = [snap.rotor_speed for snap in snaps]
    got = [m.data for m in peer.msgs["/hub/rotor_speed"][-10:]]
    assert np.allclose(got, speeds, rtol=0, atol=1e-12) and speeds[-1] > 20.0
    # the loads did act: the dead load lifts the tip (against a twin without it)
    last = next(m for m in peer.msgs["/beams/blade/poses"] if _ns(m.header.stamp) == ticks[-1])
    unloaded = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    unloaded.set_load("blade/node_3", follower_f, follower_m)
    unloaded.command_rotor_speed(22.0)
    unloaded.set_hub_twist(HUB_TWIST[0], HUB_TWIST[1])
    unloaded.set_hub_accel(HUB_ACCEL[0], HUB_ACCEL[1])
    unloaded.advance(0.1)
    assert last.poses[-1].position.z - unloaded.snapshot().beams["blade"].points[-1, 2] > 1e-3
    # a follower load is not the same as the dead load of the same components
    other = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    other.set_load("blade/tip/hub_aligned", (0, 0, 40.0), (0, 0, 0))
    other.set_load("blade/node_3/hub_aligned", follower_f, follower_m)
    other.command_rotor_speed(22.0)
    other.set_hub_twist(HUB_TWIST[0], HUB_TWIST[1])
    other.set_hub_accel(HUB_ACCEL[0], HUB_ACCEL[1])
    other.advance(0.1)
    pts = np.array([[p.position.x, p.position.y, p.position.z] for p in last.poses])
    assert np.abs(pts - other.snapshot().beams["blade"].points).max() > 1e-6
    # and the hub motion did act: without it the tip is elsewhere
    still = _small_runtime(20.0, None, tolerance=1e-10, convergence="checked", rho_inf=0.6)
    still.set_load("blade/tip/hub_aligned", (0, 0, 40.0), (0, 0, 0))
    still.set_load("blade/node_3", follower_f, follower_m)
    still.command_rotor_speed(22.0)
    still.advance(0.1)
    assert np.abs(pts - still.snapshot().beams["blade"].points).max() > 1e-4
    # the recording has the inputs and outputs, readable by rosbags
    msgs, topics = _mcap_messages(rec)
    assert topics["/load"] == "geometry_msgs/msg/WrenchStamped"
    assert len(msgs["/load"]) == 2 and len(msgs["/rotor_speed"]) == 1
    assert topics["/hub/twist"] == "geometry_msgs/msg/TwistStamped" and len(msgs["/hub/twist"]) == 1
    assert topics["/hub/accel"] == "geometry_msgs/msg/AccelStamped" and len(msgs["/hub/accel"]) == 1
    assert _vec(msgs["/hub/accel"][0][1].accel.angular).tolist() == list(HUB_ACCEL[1])
    assert len(msgs["/beams/blade/poses"]) == 11        # the initial state and ten ticks


def test_bad_inputs_are_rejected_counted_and_the_run_continues(tmp_path):
    """NaN, inf, absurd magnitudes (forces, and moments above
    `max_load_moment`), unknown frames and bad speed commands are rejected
    with a warning, counted on /diagnostics, and the node keeps publishing; a
    moment at the limit is accepted; the recording stays readable."""
    domain = next(_DOMAINS)
    rec = tmp_path / "bad.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", f"record_path:={rec}",
                      "diagnostics_rate:=20.0", "max_load_moment:=50.0")
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        peer.sub("/beams/blade/poses", PoseArray)
        load = peer.pub("/load", WrenchStamped)
        speed = peer.pub("/rotor_speed", Float64)
        peer.wait_for_node(proc, "/load")
        assert peer.wait_for_subscribers("/rotor_speed")
        peer.wait_until_node_hears(proc)                 # the burst below is sent once and counted exactly
        nan, inf = float("nan"), float("inf")
        bad_loads = [("blade/tip", (nan, 0, 0), (0, 0, 0)), ("blade/tip", (0, inf, 0), (0, 0, 0)),
                     ("blade/tip", (0, 0, 1e12), (0, 0, 0)), ("nonsense/tip", (0, 0, 1.0), (0, 0, 0)),
                     ("blade/node_99", (0, 0, 1.0), (0, 0, 0)), ("", (1, 0, 0), (0, 0, 0)),
                     ("blade/tip", (0, 0, 1.0), (0, nan, 0)), ("blade/tip", (0, 0, -inf), (0, 0, 0)),
                     ("blade/tip/hub_aligned", (0, 0, 1.0), (0, 0, 60.0))]     # |M| > max_load_moment 50
        accepted = ("blade/tip/hub_aligned", (0, 0, 1.0), (30.0, 0, 40.0))    # |M| = 50 N m: at the limit
        for frame, f, m in (*bad_loads, accepted):
            w = WrenchStamped()
            w.header.frame_id = frame
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f)
            w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = (float(v) for v in m)
            load.publish(w)
        for v in (float("nan"), float("inf"), -5.0, 1e6):
            speed.publish(Float64(data=v))
        n_before = len(peer.msgs["/beams/blade/poses"])

        def counted():
            for d in peer.msgs["/diagnostics"]:
                vals = {kv.key: kv.value for kv in d.status[0].values}
                if int(vals["rejected_inputs"]) >= 13 and int(vals["received_inputs"]) >= 14:
                    return True
            return False
        assert peer.spin(30.0, counted), [kv for d in peer.msgs["/diagnostics"][-1:] for kv in d.status[0].values]
        assert peer.spin(10.0, lambda: len(peer.msgs["/beams/blade/poses"]) > n_before + 5)
        last = peer.msgs["/diagnostics"][-1].status[0]
        vals = {kv.key: kv.value for kv in last.values}
        assert int(vals["rejected_load"]) == 9 and int(vals["rejected_rotor_speed"]) == 4
        assert int(vals["received_inputs"]) == 14 and int(vals["solver_failures"]) == 0
        assert last.level == b"\x01" or last.level == 1            # WARN
        assert float(vals["rotor_speed_rad_s"]) == pytest.approx(20.0)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    assert "unknown load target 'nonsense/tip'" in err and "valid targets" in err
    assert "non-finite" in err and "|M| <= 50 N m" in err
    msgs, _ = _mcap_messages(rec)
    assert len(msgs["/load"]) == 10 and len(msgs["/rotor_speed"]) == 4


@pytest.mark.slow
def test_a_burst_of_signals_and_a_signal_at_start_end_cleanly(tmp_path):
    """Signals as a supervisor sends them: SIGINT, SIGTERM and SIGINT again
    20 ms apart while the node runs end it with exit code 0, its summary, no
    traceback on stderr (a signal landing as an exception inside rclpy's
    executor once left a half-built Task that printed one at exit) and a
    finished recording; a SIGINT during start-up (before the first tick)
    ends it without a traceback too."""
    from bearingless_ros.logs import RunLog

    domain = next(_DOMAINS)
    rec = tmp_path / "burst.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", f"record_path:={rec}", "time_step:=0.001")
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        assert peer.spin(180.0, lambda: len(peer.msgs["/beams/blade/poses"]) >= 10)
    finally:
        peer.close()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGINT):
        if proc.poll() is None:
            proc.send_signal(sig)
        time.sleep(0.02)
    code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err and "Exception ignored" not in err, err[-3000:]
    assert "recorded" in out
    with RunLog(rec) as log:
        assert log.finished
    # during start-up: importing (quiet_start's handler), then building the node while numba loads its
    # kernels (main's: an exception raised in the handler there could land in a ctypes callback of the
    # code generator, which printed it, swallowed it and let the node start)
    for wait in (0.5, 1.0, 1.5):
        early = start_node(next(_DOMAINS), f"config_file:={SMALL}")
        time.sleep(wait)
        code, out, err = _finish(early)
        assert "Traceback" not in err and "Exception ignored" not in err and code in (0, 2), (wait, code, err[-3000:])


def test_a_signal_once_the_recording_is_open_finishes_it(tmp_path):
    """A SIGINT that arrives while the node is still being built but its
    recording file is already open (the publishers and the first state come
    after it) ends the node with exit code 0, no traceback, and a *finished*
    recording (footer and summary, ``RunLog.finished``), not a file cut off
    where the start-up stopped, and not a process killed by the signal.  A
    burst (SIGINT, SIGTERM, SIGINT 2 ms apart) is sent as soon as the file
    appears; the four-blade model makes the stretch after it long enough for
    the burst to land in it (signals that come later end a running node,
    which finishes its file too)."""
    from bearingless_ros.logs import RunLog

    rec = tmp_path / "early.mcap"
    proc = start_node(next(_DOMAINS), f"config_file:={ROOT / 'config' / 'bo105_rotor.yaml'}",
                      f"record_path:={rec}", "pacing:=1.0")
    t0 = time.monotonic()
    while not rec.exists() and proc.poll() is None and time.monotonic() - t0 < 180.0:
        time.sleep(0.001)
    assert rec.exists(), "the node never opened its recording"
    for sig in (signal.SIGINT, signal.SIGTERM):           # as a supervisor's burst: more signals follow
        proc.send_signal(sig)
        time.sleep(0.002)
    code, out, err = _finish(proc)
    # (before: the second signal raised KeyboardInterrupt inside the recorder's start, which removed the
    # file, and the process died by SIGINT after main had returned: exit -2, no recording)
    assert code == 0 and "Traceback" not in err and "Exception ignored" not in err, (code, err[-3000:])
    assert "recorded" in out, out[-2000:]
    with RunLog(rec) as log:
        assert log.finished, "the recording was left unfinished"


def test_incompatible_endpoints_are_named_once(tmp_path):
    """The node's publishers and subscriptions carry no rclpy event handlers
    (each was a waitable of every executor round trip); it names another
    node's endpoint that cannot exchange messages with it itself, once each,
    as rclpy's default handlers did: a TRANSIENT_LOCAL subscription of a
    VOLATILE topic, a subscription of another type, a BEST_EFFORT publisher
    of a RELIABLE input.  A compatible subscription is not named.  Reference:
    ``rclpy.qos.qos_check_compatible`` and the endpoints' types on the graph."""
    from rclpy.qos import DurabilityPolicy
    from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks

    domain = next(_DOMAINS)
    peer = Peer(domain)
    quiet_sub = SubscriptionEventCallbacks(use_default_callbacks=False)    # (the peer's own warnings off)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    peer.node.create_subscription(Float64, "/hub/rotor_speed", lambda m: None, latched, event_callbacks=quiet_sub)
    peer.node.create_subscription(WrenchStamped, "/beams/blade/poses", lambda m: None, 10, event_callbacks=quiet_sub)
    peer.sub("/clevis/flexbeam_1/wrench", WrenchStamped)                 # compatible
    lossy = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    peer.node.create_publisher(Float64, "/rotor_speed", lossy,
                               event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "time_step:=0.001")
    try:
        assert peer.spin(180.0, lambda: len(peer.msgs["/clevis/flexbeam_1/wrench"]) >= 5), "no state from the node"
        peer.spin(3.0)                       # every topic checked (8 every 0.25 s) after discovery
    finally:
        peer.close()
    code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err[-3000:]
    warned = [ln for ln in err.splitlines() if "no messages pass between it and this node" in ln]
    latched_w = [ln for ln in warned if "subscription of /hub/rotor_speed (node /test_peer)" in ln]
    typed_w = [ln for ln in warned if "subscription of /beams/blade/poses (node /test_peer) has type "
               "geometry_msgs/msg/WrenchStamped, not geometry_msgs/msg/PoseArray" in ln]
    lossy_w = [ln for ln in warned if "publisher of /rotor_speed (node /test_peer)" in ln]
    assert len(latched_w) == 1 and "QoS incompatible" in latched_w[0], warned
    assert len(typed_w) == 1 and len(lossy_w) == 1 and "QoS incompatible" in lossy_w[0], warned
    assert len(warned) == 3, warned                 # not the compatible one, nothing twice
    assert "New subscription discovered" not in err and "New publisher discovered" not in err, err[-2000:]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_signal_mid_run_leaves_a_finished_recording(tmp_path, sig):
    """SIGINT, SIGTERM or SIGHUP while running: the node exits cleanly and the MCAP
    file is finished (summary and footer) and readable end to end, by
    rosbags and by RunLog (the same poses)."""
    from mcap.reader import make_reader
    domain = next(_DOMAINS)
    rec = tmp_path / "sig.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", f"record_path:={rec}", "time_step:=0.001")
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        assert peer.spin(180.0, lambda: len(peer.msgs["/beams/blade/poses"]) >= 20)
    finally:
        peer.close()
    code, out, err = _finish(proc, sig)
    assert code == 0, err
    assert "recorded" in out
    with open(rec, "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics.message_count > 20
    msgs, topics = _mcap_messages(rec)
    n_poses = summary.statistics.channel_message_counts[
        next(c.id for c in summary.channels.values() if c.topic == "/beams/blade/poses")]
    assert len(msgs["/beams/blade/poses"]) == n_poses
    # and the package's own log reader reads it as a finished run, the same messages
    from bearingless_ros.logs import RunLog
    with RunLog(rec) as log:
        assert log.finished
        d = log.load()
    assert len(d.nodes["blade"].time) == n_poses
    sent = np.array([[[p.position.x, p.position.y, p.position.z] for p in m.poses] for _, m in msgs["/beams/blade/poses"]])
    assert np.array_equal(d.nodes["blade"].values, sent)


def test_sigkill_leaves_recoverable_chunks(tmp_path):
    """A node killed with SIGKILL leaves an unfinished file; `recover`
    rewrites its complete chunks into a file rosbags reads."""
    from bearingless_ros.recording import recover
    domain = next(_DOMAINS)
    rec = tmp_path / "killed.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.0", f"record_path:={rec}", "time_step:=0.001",
                      "publish_rate:=200.0")
    kill_once_recorded(proc, rec, 3_000_000)
    assert rec.stat().st_size > 1_000_000
    out = tmp_path / "recovered.mcap"
    info = recover(rec, out)
    assert info["truncated"] and info["messages"] > 100
    msgs, _ = _mcap_messages(out)
    assert sum(len(v) for v in msgs.values()) == info["messages"]


def _set_double(peer, cli, name: str, value: float):
    """Set a double parameter of the node through its SetParameters client
    ``cli``; the result.  wait_for_service is this client's side of the
    matches only: the node's request reader or its reply writer may match it
    later and the request or the reply is lost, so the request is sent again
    until one is answered (setting the same value twice is one change)."""
    req = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))])
    for _ in range(12):
        fut = cli.call_async(req)
        if peer.spin(5.0, fut.done):
            return fut.result().results[0]
        cli.remove_pending_request(fut)
    raise AssertionError(f"no reply to setting {name} in 60 s")


@pytest.mark.slow
def test_pacing_changed_at_run_time_goes_on_from_where_it_was(tmp_path):
    """`pacing` set at run time applies from then on: the pacing target
    goes on from where it was, at the new rate.  (It was elapsed wall time
    x the new pacing: raising 0.25 -> 1.0 after ~4 s made the target jump
    ~3 s ahead, reported as a lag the node could not keep up with; lowering
    1.0 -> 0.1 put the target seconds behind the state, and the node stopped
    stepping until it caught up.)  After 8 s at 0.25 the old rule's jump
    is a lag of 6 s; the small rotor steps at ~5 x real time on an idle
    machine, and a loaded one (load average 8 on 2 cores) has shown lags
    up to 2 s, hence the bound of 3 s between the two."""
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.25", "time_step:=0.001", "diagnostics_rate:=20.0")
    peer = Peer(domain)

    def sim_time() -> float:
        return float((_diag_values(peer) or {}).get("simulated_time_s", "0"))
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        cli = peer.node.create_client(SetParameters, "/rotor_node/set_parameters")
        assert cli.wait_for_service(timeout_sec=180.0)
        assert peer.spin(120.0, lambda: sim_time() >= 2.0)          # ~8 s of wall time at 0.25
        assert _set_double(peer, cli, "pacing", 1.0).successful
        t1 = sim_time()
        # 1.5 s of simulated time at the new pacing: the old target's 6 s jump would be in max_lag_s
        # by then.  Late cycles are not asserted: on a loaded machine they count the machine, not the rule.
        assert peer.spin(120.0, lambda: sim_time() >= t1 + 1.5)
        vals = _diag_values(peer)
        assert float(vals["max_lag_s"]) < 3.0, vals
        assert _set_double(peer, cli, "pacing", 0.1).successful
        t0 = sim_time()
        # at 0.1 x real time 2 s of wall time give 0.2 s; the old rule stalled for tens of seconds
        assert peer.spin(2.0, lambda: sim_time() > t0 + 0.05), (t0, sim_time())
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err


@pytest.mark.slow
def test_parameters_are_range_checked(tmp_path):
    """Out-of-range parameters: at start the node refuses with a one-line
    error naming the parameter (exit 2); at run time rcl rejects the change."""
    domain = next(_DOMAINS)
    bad = start_node(domain, f"config_file:={SMALL}", "time_step:=5.0")
    out, err = bad.communicate(timeout=180.0)
    code = bad.returncode
    assert code == 2 and "time_step" in err and "Traceback" not in err
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "time_step:=0.001")
    peer = Peer(domain)
    try:
        cli = peer.node.create_client(SetParameters, "/rotor_node/set_parameters")
        assert cli.wait_for_service(timeout_sec=180.0)

        def set_param(name, value):
            return _set_double(peer, cli, name, value)
        r = set_param("pacing", 500.0)
        assert not r.successful
        assert set_param("pacing", 2.0).successful
        r = set_param("time_step", 0.002)
        assert not r.successful and "read-only" in r.reason.lower()
    finally:
        peer.close()
        code, _, err = _finish(proc)
    assert code == 0, err


@pytest.mark.slow
def test_namespaced_nodes_and_duration(tmp_path):
    """Two single-blade rotors as two nodes in their own namespaces (not
    `blade_<k>`: the log reader takes that segment as the blade prefix of an
    N-bladed rotor, docs/logs.md), with different speed programmes (spin-up
    from rest; 20 -> 15 rad/s): each ends its run by
    itself at `duration` (exit 0 without a signal, summary printed); each
    namespace's final poses and clevis loads equal its own batch run (1e-9),
    and its recording, with namespaced topics, reads back in RunLog (the
    namespace found by itself) with that final state."""
    from bearingless_ros.logs import RunLog
    domain = next(_DOMAINS)
    rec = {ns: tmp_path / f"{ns}.mcap" for ns in ("rotor_1", "rotor_2")}
    common = (f"config_file:={SMALL}", "pacing:=0.025", "duration:=0.1", "time_step:=0.001",
              "newton_tolerance:=1e-10", "convergence:=checked")
    # the peer first: the runs last 4 s of wall time whatever it does, and a participant that misses
    # the other's first announcements waits ~3 s for the next
    peer = Peer(domain)
    for ns in ("rotor_1", "rotor_2"):
        peer.sub(f"/{ns}/beams/blade/poses", PoseArray)
        peer.sub(f"/{ns}/clevis/flexbeam_1/wrench", WrenchStamped)
    procs = {"rotor_1": start_node(domain, *common, f"record_path:={rec['rotor_1']}", ns="/rotor_1"),
             "rotor_2": start_node(domain, *common, f"record_path:={rec['rotor_2']}", "initial_rotor_speed:=20.0",
                                   "rotor_speed_command:=15.0", ns="/rotor_2")}
    try:
        peer.spin(120.0, lambda: all(p.poll() is not None for p in procs.values()))
    finally:
        peer.close()
    results = {}
    try:
        for ns, proc in procs.items():
            try:
                out, err = proc.communicate(timeout=60.0)    # no signal: `duration` must end it
            except subprocess.TimeoutExpired:
                code, out, err = _finish(proc)
                raise AssertionError(f"{ns} did not end by itself at duration (exit after SIGINT {code})\n"
                                     f"{err[-2000:]}")
            assert proc.returncode == 0, err
            assert "simulated 0.1 s" in out and "tip displacement" in out, out
            results[ns] = out
    finally:                                             # never leave a node running (it would publish into
        for proc in procs.values():                      # later tests that reuse the domain id)
            if proc.poll() is None:
                _finish(proc)
    runtimes = {"rotor_1": _small_runtime(0.0, 20.0, tolerance=1e-10, convergence="checked"),
                "rotor_2": _small_runtime(20.0, 15.0, tolerance=1e-10, convergence="checked")}
    finals = {}
    for ns, rt in runtimes.items():
        rt.advance(0.1)
        snap = finals[ns] = rt.snapshot()
        poses = peer.msgs[f"/{ns}/beams/blade/poses"]
        assert len(poses) >= 2, ns                       # 4 s of wall time: discovery leaves most
        assert all(m.header.frame_id == "rotor_hub" for m in poses)
        last = poses[-1]                                 # reliable, one publisher: in order; the final state
        pts = np.array([[p.position.x, p.position.y, p.position.z] for p in last.poses])
        assert np.abs(pts - snap.beams["blade"].points).max() < 1e-9, ns
        w = peer.msgs[f"/{ns}/clevis/flexbeam_1/wrench"][-1]
        assert w.header.stamp == last.header.stamp
        f = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
        assert np.abs(f - snap.clevis["clevis"]["flexbeam_1"].force).max() < 1e-9 * np.abs(f).max()
        with RunLog(rec[ns]) as log:
            assert log.namespace == f"/{ns}" and f"/{ns}/beams/blade/poses" in log.topics
            d = log.load()
        # stamps are wall epoch + simulated time in float seconds (resolution ~2.4e-7 s at 1.8e9 s)
        assert d.nodes["blade"].time[-1] == pytest.approx(0.1, abs=1e-6)
        assert np.abs(d.nodes["blade"].values[-1] - snap.beams["blade"].points).max() < 1e-9
        assert d.rotor_speed.values[-1] == pytest.approx(rt.rotor_speed, abs=1e-12)
    # the two programmes differ, so each namespace got its own node's state
    assert np.abs(finals["rotor_1"].beams["blade"].points - finals["rotor_2"].beams["blade"].points).max() > 1e-4


@pytest.mark.slow
def test_publish_clock_makes_the_node_the_time_source(tmp_path):
    """With `publish_clock` the node publishes /clock with the simulated time
    from 0 at every state publication, and stamps its messages with it."""
    domain = next(_DOMAINS)
    peer = Peer(domain)                 # before the node: its run lasts 4 s whatever the peer does
    peer.sub("/clock", Clock)
    peer.sub("/beams/blade/poses", PoseArray)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.025", "duration:=0.1", "time_step:=0.001",
                      "publish_clock:=true", "publish_rate:=100.0")
    try:
        peer.spin(120.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    clocks = [_ns(c.clock) for c in peer.msgs["/clock"]]
    assert len(clocks) >= 3 and clocks == sorted(clocks)
    assert clocks[-1] == 100_000_000                       # 0.1 s of simulated time, from 0
    assert all(c % 10_000_000 == 0 for c in clocks)          # at the 10 ms publications
    stamps = {_ns(m.header.stamp) for m in peer.msgs["/beams/blade/poses"]}
    assert stamps and stamps <= set(clocks) | {0}


def _refused(case: str, proc: subprocess.Popen) -> str:
    """The stderr of a node that is to refuse to start (``case`` names it in
    the failure when it runs instead)."""
    try:
        return proc.communicate(timeout=180.0)[1]
    except subprocess.TimeoutExpired:
        code, out, err = _finish(proc)
        raise AssertionError(f"{case}: the node did not refuse to start\n{err[-2000:]}") from None


def test_bad_config_file_and_parameters_exit_2(tmp_path):
    """A missing model file, a model file with a bad field, and an
    out-of-range `rho_inf` (range [0, 1]): the node refuses with a one-line
    error naming what was wrong, exit 2, no traceback."""
    domain = next(_DOMAINS)
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.read_text().replace("EA: 5.0e7", "EA: -5.0e7"))
    cases = {"missing": ((f"config_file:={tmp_path / 'nope.yaml'}",), ["nope.yaml", "cannot read file"]),
             "bad field": ((f"config_file:={bad}",), [str(bad), "beams[3].section.EA"]),
             # with `duration`, a node that wrongly accepted it would end by itself, exit 0
             "rho_inf": ((f"config_file:={SMALL}", "rho_inf:=1.5", "duration:=0.01", "pacing:=0.0"), ["rho_inf"])}
    procs = {k: start_node(domain, *params) for k, (params, _) in cases.items()}
    for k, proc in procs.items():
        err = _refused(k, proc)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert proc.returncode == 2, (k, proc.returncode, err[-2000:])
        assert "Traceback" not in err and len(lines) == 1, (k, err[-2000:])
        assert all(text in lines[0] for text in cases[k][1]), (k, lines[0])


@pytest.mark.slow
def test_conflicting_parameters_and_bad_ros_arguments_exit_2(tmp_path):
    """Start-up refusals, each exit 2 with one line of the node's own and no
    traceback (rcl may add its own log lines for ROS arguments):
    parameters that cannot work together (the node would wait for ever:
    use_sim_time with publish_clock, a publish period shorter than the time
    step; a start speed above max_rotor_speed); ROS arguments rcl cannot
    parse (a missing params file, a bad remap); a record_path that must not
    be written: a device file (the recorder used to remove it when it could
    not start), an existing file that is no recording (e.g. the model file),
    a trailing slash.  Every file named there is left as it was."""
    import stat

    domain = next(_DOMAINS)
    model = tmp_path / "model.yaml"
    model.write_text(SMALL.read_text())
    notes = tmp_path / "notes.txt"
    notes.write_text("keep me\n")
    dev = tmp_path / "dev_null"
    os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    base = (f"config_file:={model}", "duration:=0.05", "pacing:=0.0")
    cases = {
        "sim time and clock": ((*base, "use_sim_time:=true", "publish_clock:=true"), "exclude each other"),
        "publish period": ((*base, "publish_rate:=1000.0", "time_step:=0.01"), "at most 100 Hz"),
        "start speed": ((*base, "initial_rotor_speed:=100.0", "max_rotor_speed:=50.0"), "exceeds max_rotor_speed"),
        "device": ((*base, f"record_path:={dev}"), "not a regular file"),
        "model file": ((*base, f"record_path:={model}"), "is the model file"),
        "other file": ((*base, f"record_path:={notes}"), "not an MCAP recording"),
        "folder": ((*base, f"record_path:={tmp_path / 'newdir'}/"), "must name a file"),
    }
    procs = {k: start_node(domain, *params) for k, (params, _) in cases.items()}
    cmd = [sys.executable, "-m", "bearingless_ros.ros.node", "--ros-args"]
    for k, extra in {"params file": ["--params-file", str(tmp_path / "nope.yaml")],
                     "remap": ["-r", "__ns:=bad//ns"]}.items():
        procs[k] = subprocess.Popen(cmd + extra, env=_env(domain), cwd=ROOT, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
        _STARTED.append(procs[k])
        cases[k] = ((), "rotor_node: bad ROS arguments")
    for k, proc in procs.items():
        err = _refused(k, proc)
        own = [ln for ln in err.splitlines() if ln.startswith("rotor_node:")]
        assert proc.returncode == 2 and "Traceback" not in err, (k, proc.returncode, err[-2000:])
        assert len(own) == 1 and cases[k][1] in own[0], (k, err[-2000:])
    assert stat.S_ISCHR(dev.stat().st_mode) and notes.read_text() == "keep me\n"
    assert model.read_text() == SMALL.read_text() and not (tmp_path / "newdir").exists()


def test_unknown_parameters_and_as_fast_as_possible_runs(tmp_path):
    """A mistyped parameter is named with the closest one (ROS itself ignores
    it silently).  ``pacing`` 0 with a ``duration`` runs as fast as it can:
    no lag to report (the time left to the duration is not a lag), so no
    late cycles and no "cannot keep up" warning.  A recording at a path
    that holds an earlier recording replaces it, with a warning."""
    from bearingless_ros.logs import RunLog

    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    for k in range(2):
        proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.0", "duration:=1.0", "time_step:=0.001",
                          "duraton:=5.0", f"record_path:={rec}")
        out, err = proc.communicate(timeout=180.0)
        assert proc.returncode == 0, err
        assert "unknown parameter 'duraton' ignored (did you mean 'duration'?)" in err, err
        assert "late publish cycle" not in out and "cannot keep up" not in err + out, out
        assert ("replacing the earlier recording" in err) == (k == 1), err
        with RunLog(rec) as log:
            assert log.finished and len(log.load().tip["blade"].time) == 101


def test_halved_step_is_a_warning_and_the_run_goes_on(tmp_path):
    """A sudden 50 kN tip load with a 10 ms step: that step's Newton
    iteration fails and the integrator halves it, and the halves converge.
    /diagnostics (one per step, stepped by /clock) reports WARN with
    substeps_last_step > 1 and no solver failure for that step, OK with one
    substep before and after it."""
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.01", "publish_rate:=100.0",
                      "diagnostics_rate:=100.0")
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        peer.wait_until_node_hears(proc)                 # the load below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)

        def at(k):
            return _diag_values(peer, 1_000_000_000 + 10_000_000 * k)
        clock.publish(_clock(1.01))
        assert peer.spin(30.0, lambda: at(1) is not None)
        w = WrenchStamped()
        w.header.frame_id = "blade/tip/hub_aligned"
        w.wrench.force.z = 5.0e4
        load.publish(w)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_inputs") == "1")
        for k in (2, 3):
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: at(k) is not None), k
        level = {k: next(d.status[0].level for d in reversed(peer.msgs["/diagnostics"])
                         if _ns(d.header.stamp) == 1_000_000_000 + 10_000_000 * k) for k in (1, 2, 3)}
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    as_int = {k: v[0] if isinstance(v, (bytes, bytearray)) else int(v) for k, v in level.items()}
    assert as_int == {1: 0, 2: 1, 3: 0}, (as_int, at(2))
    assert int(at(1)["substeps_last_step"]) == 1 and int(at(3)["substeps_last_step"]) == 1
    assert int(at(2)["substeps_last_step"]) > 1, at(2)
    assert all(int(at(k)["solver_failures"]) == 0 for k in (1, 2, 3))
    assert int(at(3)["steps"]) == 3 and float(at(3)["simulated_time_s"]) == pytest.approx(0.03)


def test_solver_trouble_never_kills_the_node(tmp_path):
    """A load the solver cannot follow (9e8 N at the tip, within
    ``max_load_force``): the batch it was to enter is taken again without
    it, so the node goes on stepping and publishing; /diagnostics reports
    the event as ERROR once (naming the rejected target, counted as
    ``rejected_load_diverged``), then WARN (a rejected input); the load in
    effect at the end is the one before it.  Reference: docs/ros.md (Solver
    trouble)."""
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "time_step:=0.001", "max_load_force:=1e9",
                      "diagnostics_rate:=20.0")
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        peer.sub("/beams/blade/poses", PoseArray)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        assert peer.spin(30.0, lambda: len(peer.msgs["/beams/blade/poses"]) > 5)
        peer.wait_until_node_hears(proc)                 # the load below is sent once
        w = WrenchStamped()
        w.header.frame_id = "blade/tip/hub_aligned"
        w.wrench.force.z = 9e8
        load.publish(w)

        def level(n):
            return any(d.status[0].level in (n, bytes([n])) for d in peer.msgs["/diagnostics"])
        assert peer.spin(60.0, lambda: level(2)), "no ERROR on /diagnostics"
        err = next(d for d in peer.msgs["/diagnostics"] if d.status[0].level in (2, b"\x02")).status[0]
        assert "diverged" in err.message and "blade/tip/hub_aligned rejected" in err.message, err.message
        n_poses = len(peer.msgs["/beams/blade/poses"])
        assert peer.spin(30.0, lambda: len(peer.msgs["/beams/blade/poses"]) > n_poses + 50), "stopped publishing"
        last = peer.msgs["/diagnostics"][-1].status[0]
        assert last.level in (1, b"\x01"), last.message                     # WARN: an input was rejected
        vals = {kv.key: kv.value for kv in last.values}
        assert vals["rejected_load_diverged"] == "1" and int(vals["solver_failures"]) >= 1
        assert proc.poll() is None                            # still alive
    finally:
        peer.close()
        code, out, stderr = _finish(proc)
    assert code == 0, stderr
    assert "Traceback" not in stderr
    assert "load blade/tip/hub_aligned F [0.0, 0.0, 20.0] N" in out, out       # the load before it, in effect
    events = [ln for ln in stderr.splitlines() if "solver failure" in ln]       # the log's line for the event
    assert events and "blade/tip/hub_aligned rejected" in events[0], stderr


def test_a_node_that_cannot_keep_up_says_so_and_where_the_time_went(tmp_path):
    """Paced at 30 x real time, the BO-105/BMR (about 5 x real time on one
    core here) cannot keep up: /diagnostics reports WARN "lagging", late
    publish cycles, the maximum lag, and the forensics of the latest cycle
    (reference: the node's own figures, consistent among themselves): it was
    published no later than the maximum lag, its ticks' parts (inputs,
    stepping, publishing) add up to no more than the tick, and stepping took
    a part of it.  The exit summary repeats the line."""
    import re

    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={ROOT / 'config' / 'bo105_bmr.yaml'}", "pacing:=30.0",
                      "initial_rotor_speed:=44.506", "rotor_speed_command:=44.506", "duration:=20.0",
                      "diagnostics_rate:=20.0")
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        assert peer.spin(180.0, lambda: any("lagging" in d.status[0].message for d in peer.msgs["/diagnostics"])
                         or proc.poll() is not None)
        last = next(d for d in reversed(peer.msgs["/diagnostics"]) if "lagging" in d.status[0].message)
        values = {kv.key: kv.value for kv in last.status[0].values}
    finally:
        peer.close()
        code, out, err = _finish(proc, timeout=120.0)
    assert code == 0 and "Traceback" not in err, err[-2000:]
    assert last.status[0].level == b"\x01" or last.status[0].level == 1
    assert int(values["late_publish_cycles"]) > 0 and float(values["max_lag_s"]) > 0.01
    line = values["worst_late_cycle"]
    m = re.match(r"published ([\d.]+) ms after its time \(t = [\d.e+-]+ s\): ([\d.]+) ms of wall time between the "
                 r"timer tick before and this one \(([\d.]+) ms of it taking inputs, (-?[\d.]+) ms waiting for a CPU, "
                 r"([\d.]+) ms collecting garbage\); this tick until then: "
                 r"inputs ([\d.]+) ms, stepping ([\d.]+) ms, publishing ([\d.]+) ms \((-?[\d.]+) ms of it waiting "
                 r"for a CPU, ([\d.]+) ms collecting garbage; of the publishing, DDS ([\d.]+) ms, recording "
                 r"([\d.]+) ms; of the stepping, snapshots ([\d.]+) ms; its batches factored the Newton matrix "
                 r"(\d+) times and cut back (\d+) steps\); the tick before: (.*)$", line)
    assert m, line
    lag, gap, between, gap_wait, gap_gc, inputs, stepping, publishing, tick_wait, tick_gc, t_dds, t_rec, t_snap = (
        float(v) for v in m.groups()[:13])
    assert t_dds + t_rec <= publishing + 0.3, line      # parts of that tick's publishing
    assert t_snap <= stepping + 0.3, line               # the snapshots of the batch that tick collected
    assert lag <= float(values["max_lag_s"]) * 1e3 + 0.1, (line, values["max_lag_s"])
    assert 0.0 <= between <= gap + 0.1, line
    # waits and collections are parts of the wall time they are reported in (schedstat counts in ns)
    assert 0.0 <= gap_wait <= gap + 0.1 and 0.0 <= gap_gc <= gap + 0.1, line
    assert 0.0 <= tick_wait and 0.0 <= tick_gc, line
    before = {k: float(v) for k, v in re.findall(r"(\w+) ([\d.]+) ms", m.group(16))}
    if before:                                   # "none" when the late cycle was the first tick's
        assert set(before) == {"inputs", "stepping", "publishing", "total"}, m.group(7)
        assert before["inputs"] + before["stepping"] + before["publishing"] <= before["total"] + 0.3
    assert max(before.get("stepping", 0.0), stepping) > 0.5, line       # a BO-105 batch takes milliseconds
    assert "late publish cycle(s); the latest published" in out
    # the mean cost of a publish cycle: its parts are the node's own sums (no recorder here: recording 0)
    m = re.search(r"per publish cycle \(mean of (\d+)\): inputs ([\d.]+) ms, stepping ([\d.]+) ms \((?:on the "
                  r"stepping thread, )?the snapshots ([\d.]+) ms of it\), publishing ([\d.]+) ms \(serialising "
                  r"(-?[\d.]+) ms, DDS ([\d.]+) ms, recording ([\d.]+) ms\); main thread CPU ([\d.]+) ms", out)
    assert m, out[-3000:]
    cycles = int(m.group(1))
    inputs, stepping, snapshots, publishing, serialising, dds, recording, cpu = (float(v) for v in m.groups()[1:])
    assert 1 <= cycles <= 20.0 * 100 + 2, out[-2000:]
    # nothing but /diagnostics is listened to and nothing is recorded: no topic of a cycle is encoded or handed
    # to DDS (docs/ros.md, Rates), but the state's snapshots are still taken
    assert stepping > 0.5 and 0.0 < snapshots < stepping and dds == 0.0 and recording == 0.0, m.group(0)
    assert serialising >= -0.01 and abs(serialising + dds + recording - publishing) <= 0.02, m.group(0)
    assert 0.0 < cpu, m.group(0)
    m = re.search(r"outside the node's work: (\d+) garbage collections \(longest ([\d.]+) ms, ([\d.]+) ms in all\); "
                  r"the main thread waited ([\d.]+) s for a CPU", out)
    assert m, out[-3000:]
    assert float(m.group(2)) <= float(m.group(3)) + 0.01 and (int(m.group(1)) > 0 or float(m.group(3)) == 0.0)
    assert float(m.group(4)) >= 0.0         # a run-queue wait: none at all on an idle machine
