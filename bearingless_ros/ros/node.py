"""The ``rotor_node`` executable: a topic-driven bearingless-rotor simulation.

    ros2 run bearingless_ros rotor_node --ros-args --params-file config/rotor_node.yaml

The node is a thin adapter around ``runtime.RotorRuntime``: input messages
are taken as CDR bytes (every one waiting, before each batch of steps) and
turned into inputs, a timer advances the simulation in batches of at most a
publish period and publishes its state as CDR bytes written by ``wire``.  A
model with ``rotor.blades: N > 1`` is one node with per-blade topics under
``blade_<k>/``.  Topic names are relative (a node can run in a namespace).
See docs/ros.md for topics, frames and parameters.
"""
from __future__ import annotations

import gc
import math
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from ..analyses.dynamics import TimeOptions
from ..configuration.model_config import ConfigError, load_config
from ..recording import McapRecorder, Qos
from ..runtime import InputError, RotorRuntime
from . import messages as conv
from . import wire

__all__ = ["RotorNode", "main", "default_config"]


def default_config() -> str:
    """The shipped BO-105/BMR model, from the package share (or the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        p = Path(get_package_share_directory("bearingless_ros")) / "config" / "bo105_bmr.yaml"
        if p.exists():
            return str(p)
    except Exception:  # noqa: BLE001 - not installed through ament: use the source tree
        pass
    return str(Path(__file__).resolve().parents[2] / "config" / "bo105_bmr.yaml")


def _float(desc, lo, hi, read_only=True, step=0.0):
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=desc, read_only=read_only,
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=float(step))])


def _int(desc, lo, hi, read_only=True):
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, description=desc, read_only=read_only,
                               integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)])


def _str(desc, read_only=True, constraints=""):
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=desc, read_only=read_only,
                               additional_constraints=constraints)


def _bool(desc, read_only=True):
    return ParameterDescriptor(type=ParameterType.PARAMETER_BOOL, description=desc, read_only=read_only)


PARAMETERS = {
    # name: (default, descriptor)
    "config_file": ("", _str("model YAML (docs/config.md); empty = the shipped config/bo105_bmr.yaml")),
    "time_step": (3.92e-4, _float("integrator time step (s)", 1e-6, 0.1)),
    "publish_rate": (100.0, _float("rate of the state topics in simulated time (Hz)", 0.1, 1000.0)),
    "diagnostics_rate": (2.0, _float("rate of /diagnostics in simulated time (Hz)", 0.1, 100.0)),
    "markers_rate": (10.0, _float("rate of the markers topic in simulated time (Hz)", 0.1, 1000.0)),
    "pacing": (1.0, _float("simulated seconds per wall second; 0 = as fast as possible "
                           "(ignored with use_sim_time)", 0.0, 100.0, read_only=False)),
    "publish_clock": (False, _bool("act as the time source: publish /clock with the simulated time")),
    "duration": (0.0, _float("stop after this much simulated time (s); 0 = run until shut down", 0.0, 1e7)),
    "record_path": ("", _str("MCAP file recording everything published and received; empty = off")),
    "qos_depth": (10, _int("history depth of every publisher", 1, 10000)),
    "input_queue_depth": (1000, _int("history depth of the input subscriptions (load, rotor_speed): what "
                                     "arrives while the node steps waits here, and every message is applied",
                                     1, 100000)),
    "initial_rotor_speed": (0.0, _float("rotor speed of the initial steady state (rad/s)", 0.0, 1e4)),
    "rotor_speed_command": (-1.0, _float("initial speed command (rad/s); -1 = the model's nominal speed, "
                                         "i.e. spin up", -1.0, 1e4)),
    "rotor_acceleration": (0.0, _float("peak angular acceleration of speed ramps (rad/s^2); 0 = from the "
                                       "model's nominal speed and spin-up time", 0.0, 1e4)),
    "max_rotor_speed": (0.0, _float("largest accepted rotor_speed command (rad/s); 0 = 1.5 x nominal "
                                    "(or 100 rad/s)", 0.0, 1e4)),
    "max_load_force": (1e5, _float("largest accepted |force| on the load topic (N)", 0.0, 1e9)),
    "max_load_moment": (1e5, _float("largest accepted |moment| on the load topic (N m)", 0.0, 1e9)),
    "rho_inf": (0.5, _float("numerical dissipation of the integrator (spectral radius at infinity); "
                            "0.5 damps the high-frequency content that large transients excite", 0.0, 1.0)),
    "newton_tolerance": (1e-6, _float("scaled residual tolerance of each step", 1e-13, 1e-3)),
    "convergence": ("predicted", _str("'checked' or 'predicted' Newton convergence (docs/performance.md)",
                                      constraints="one of: checked, predicted")),
}


class RotorNode(Node):
    """ROS 2 node running a ``RotorRuntime`` (see module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("rotor_node", **kwargs)
        for name, (default, desc) in PARAMETERS.items():
            self.declare_parameter(name, default, desc)
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        if p["convergence"] not in ("checked", "predicted"):
            raise ValueError(f"parameter convergence must be 'checked' or 'predicted', got {p['convergence']!r}")
        self.config_path = p["config_file"] or default_config()
        cfg = load_config(self.config_path)
        rotor = cfg.data["rotor"]
        nominal = rotor["nominal_speed"]
        accel = p["rotor_acceleration"] or (0.5 * math.pi * nominal / rotor["spin_up_time"] if nominal > 0 else 20.0)
        max_speed = p["max_rotor_speed"] or (1.5 * nominal if nominal > 0 else 100.0)
        self.runtime = RotorRuntime.from_config(
            cfg, p["time_step"], rotor_acceleration=accel, max_rotor_speed=max_speed,
            max_force=p["max_load_force"], max_moment=p["max_load_moment"], initial_speed=p["initial_rotor_speed"],
            options=TimeOptions(rho_inf=p["rho_inf"], tolerance=p["newton_tolerance"], convergence=p["convergence"]))
        system = self.runtime.system
        self.n_blades = self.runtime.n_blades
        command = nominal if p["rotor_speed_command"] < 0 else p["rotor_speed_command"]
        if command != p["initial_rotor_speed"]:
            self.runtime.command_rotor_speed(command)
        self.model_name = cfg.name
        self.p = p
        self.use_sim_time = bool(self.get_parameter("use_sim_time").value)
        depth = int(p["qos_depth"])
        self.qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        self.recorder = None
        self._record_error = ""
        if p["record_path"]:
            import yaml
            from ..configuration.model_config import read_yaml
            self.recorder = McapRecorder(p["record_path"], metadata={
                "model": cfg.name, "config": self.config_path,
                "model_yaml": yaml.safe_dump(read_yaml(Path(self.config_path)), sort_keys=False),
                "node_parameters": yaml.safe_dump({k: v for k, v in p.items()}, sort_keys=False),
                "node": self.get_fully_qualified_name()})
        self._pubs = {}
        # per-blade topics: blade_<k>/... when the rotor has more than one blade
        self._prefixes = [self.runtime.blade_prefix(k) for k in range(self.n_blades)]
        self._clevis_beams = [m for c in system.clevises for m in (*c.members, c.master)]
        self._hub_beams = [j.slave for j in system.joints if j.role == "hub"]
        # each connection's wrench is in its node's hub-aligned frame
        frames = [(ref, conv.node_frame(ref.beam, ref.point, system.layout(ref.beam).beam.n_points, True))
                  for ref in (*self._clevis_beams, *self._hub_beams)]
        self._clevis_frames, self._hub_frames = frames[:len(self._clevis_beams)], frames[len(self._clevis_beams):]
        self._stamp_ns = 0
        self._published_at = None
        for pre in self._prefixes:
            for b in system.beams:
                self._publisher(f"{pre}beams/{b.name}/poses", PoseArray, "geometry_msgs/msg/PoseArray")
                self._publisher(f"{pre}beams/{b.name}/section_loads", PointCloud2, "sensor_msgs/msg/PointCloud2")
            for m in self._clevis_beams:
                self._publisher(f"{pre}clevis/{m.beam}/wrench", WrenchStamped, "geometry_msgs/msg/WrenchStamped")
            for ref in self._hub_beams:
                self._publisher(f"{pre}hub/{ref.beam}/wrench", WrenchStamped, "geometry_msgs/msg/WrenchStamped")
        self._publisher("hub/rotor_speed", Float64, "std_msgs/msg/Float64")
        self._publisher("markers", MarkerArray, "visualization_msgs/msg/MarkerArray")
        self._publisher("/diagnostics", DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray")
        if p["publish_clock"]:
            self._publisher("/clock", Clock, "rosgraph_msgs/msg/Clock")
        self.qos_in = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(p["input_queue_depth"]),
                                 reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        self._inputs = []
        self._taken_inputs: set[int] = set()
        self._sub("rotor_speed", Float64, "std_msgs/msg/Float64", self._on_rotor_speed)
        for k, pre in enumerate(self._prefixes):
            self._sub(f"{pre}load", WrenchStamped, "geometry_msgs/msg/WrenchStamped",
                      lambda data, k=k: self._on_load(data, k))
        self.rejected = {"rotor_speed": 0, "load": 0}
        self._warned: dict[str, float] = {}
        self.received = {"rotor_speed": 0, "load": 0}
        self._lag = 0.0
        self._max_lag = 0.0
        self._max_lag_at = 0.0
        self._late_cycles = 0
        self._wall0 = time.monotonic()
        self._spinning = False
        self._epoch = 0.0 if (p["publish_clock"] or self.use_sim_time) else time.time()
        self._clock0 = None
        self._next_pub = 0.0
        self._next_diag = 0.0
        self._next_markers = 0.0
        self._last_diag_wall = time.monotonic()
        self._stepping_wall = 0.0
        self._last_retry = time.monotonic()
        self.done = False
        self._publish_all()                      # the initial (steady) state at t = 0
        self._next_pub = 1.0 / p["publish_rate"]
        # the stepping timer runs on the steady wall clock; simulated time is
        # read inside (a ROS-time timer would only fire as /clock advances)
        self._timer = None
        self._start_timer()
        self.get_logger().info(
            f"model {cfg.name!r} ({self.n_blades} blade(s) of {system.n} unknowns) from {self.config_path}; dt {p['time_step']:g} s, "
            f"speed command {command:g} rad/s; publishing at {p['publish_rate']:g} Hz"
            + (f"; recording to {p['record_path']}" if self.recorder else ""))

    def _tick_period(self, pacing: float) -> float:
        """Wall seconds between timer ticks: paced by the wall clock, one tick
        per publish slot (the node steps a slot ahead and publishes on the
        tick); as fast as possible or driven by /clock, every 2 ms."""
        rate = self.p["publish_rate"]
        if self.use_sim_time or pacing <= 0.0:
            return min(0.002, 1.0 / rate)
        return 1.0 / (rate * pacing)

    def _start_timer(self) -> None:
        pacing = float(self.get_parameter("pacing").value)
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer_pacing = pacing
        self._timer = self.create_timer(self._tick_period(pacing), self._on_timer,
                                        clock=RclClock(clock_type=ClockType.STEADY_TIME))

    @property
    def subscriptions(self):
        """The subscriptions the executor waits on: all but the inputs, which
        the stepping loop takes itself before every batch (``_drain``), so
        that a stack's flood of inputs costs a take per message, not an
        executor round trip (wait set, handler, task) per message."""
        return (sub for sub in self._subscriptions if id(sub) not in self._taken_inputs)

    # ------------------------------------------------------------------ topics
    def _resolved(self, name: str) -> str:
        return self.resolve_topic_name(name)

    def _publisher(self, name, msg_type, type_name):
        pub = self.create_publisher(msg_type, name, self.qos)
        full = self._resolved(name)
        self._pubs[name] = (pub, full)
        if self.recorder:
            self.recorder.topic(full, type_name, Qos(reliable=True, depth=self.qos.depth))

    def _sub(self, name, msg_type, type_name, handler):
        """A raw (CDR bytes) input subscription: the bytes are recorded as
        they arrived and decoded by ``wire``.  ``_drain`` takes everything
        that is waiting before each batch of steps (on every timer tick);
        the executor does not wait on it (``subscriptions``)."""
        full = self._resolved(name)
        if self.recorder:
            self.recorder.topic(full, type_name, Qos(reliable=True, depth=self.qos_in.depth))

        def on_bytes(data, full=full):
            if self.recorder:
                self._record(full, data, wire.stamp_ns(self._stamp_seconds()))
            handler(data)

        sub = self.create_subscription(msg_type, name, on_bytes, self.qos_in, raw=True)
        self._inputs.append((sub, on_bytes))
        self._taken_inputs.add(id(sub))

    def _stamp_seconds(self) -> float:
        return self._epoch + self.runtime.time

    def _publish(self, name, data: bytes):
        """Publish CDR bytes (``wire``) and record the same bytes."""
        pub, full = self._pubs[name]
        pub.publish(data)
        if self.recorder:
            self._record(full, data, self._stamp_ns)

    def _record(self, full: str, data: bytes, stamp_ns: int) -> None:
        try:
            self.recorder.write(full, data, stamp_ns)
        except Exception as exc:  # noqa: BLE001 - disk full, file gone, ...: the run goes on
            self._recording_failed(exc)

    def _recording_failed(self, exc: Exception) -> None:
        """A recorder fault (disk full, file removed or unwritable, ...) stops
        the recording, never the simulation: the file is finished as far as
        it can be (its complete chunks stay readable; ``log recover`` rebuilds
        the rest), the fault is logged and reported as ERROR on /diagnostics."""
        rec, self.recorder = self.recorder, None
        self._record_error = (f"recording to {rec.path} stopped at t = {self.runtime.time:.6g} s after "
                              f"{rec.messages} messages: {type(exc).__name__}: {exc}")
        try:
            rec.close()
        except Exception as close_exc:  # noqa: BLE001
            self._record_error += (f"; the file could not be finished ({close_exc}); "
                                   f"`bearingless-rotor log recover {rec.path}` restores its complete chunks")
        self.get_logger().error(self._record_error + "; the simulation and publishing go on")

    def _drain(self) -> int:
        """Take every input message waiting in the subscriptions' queues
        (they fill while the node steps); returns how many."""
        n = 0
        for sub, on_bytes in self._inputs:
            with sub.handle:
                while True:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    on_bytes(taken[0])
                    n += 1
        return n

    # ------------------------------------------------------------------ inputs
    def _on_rotor_speed(self, data: bytes) -> None:
        self.received["rotor_speed"] += 1
        try:
            self.runtime.command_rotor_speed(wire.read_float64(data))
        except (InputError, wire.WireError) as exc:
            self.rejected["rotor_speed"] += 1
            self._warn(f"rejected rotor_speed: {exc}")

    def _on_load(self, data: bytes, blade: int = 0) -> None:
        self.received["load"] += 1
        try:
            _, frame, f, m = wire.read_wrench_stamped(data)
            self.runtime.set_load(frame, f, m, blade=blade)
        except (InputError, wire.WireError) as exc:
            self.rejected["load"] += 1
            self._warn(f"rejected load: {exc}")

    def _warn(self, text: str) -> None:
        """Warn once per second per distinct message (a flood of one bad input
        must not hide a different one)."""
        now = time.monotonic()
        if now - self._warned.get(text, -1e9) >= 1.0:
            self._warned[text] = now
            self.get_logger().warning(text)

    # ------------------------------------------------------------------ stepping
    def _target_time(self) -> float | None:
        if self.use_sim_time:
            now = self.get_clock().now().nanoseconds * 1e-9
            if self._clock0 is None:
                if now <= 0.0:
                    return None               # no /clock yet
                self._clock0 = now
                self._epoch = now
            return now - self._clock0
        pacing = float(self.get_parameter("pacing").value)
        if pacing <= 0.0:
            return math.inf
        return (time.monotonic() - self._wall0) * pacing

    def _next_slot(self, slot: float, period: float) -> float:
        """The next publication time on the fixed schedule k * period (s):
        publications land on the step nearest to each slot, so the rate is
        the parameter's on average even when the period is not a whole number
        of steps (0.01 s = 25.5 steps of 0.392 ms); after falling behind by
        more than a period the schedule restarts from now (no burst)."""
        slot += period
        if slot <= self.runtime.time + 0.5 * self.runtime.dt:
            slot = self.runtime.time + period
        return slot

    def _note_lag(self, target: float) -> float:
        """How far (s) simulated time is behind the pacing target ``target``;
        keeps the worst and when it was."""
        behind = target - self.runtime.time
        if behind > self._max_lag:
            self._max_lag, self._max_lag_at = behind, self.runtime.time
        return behind

    def _refresh_target(self, target: float, duration: float) -> float:
        """The pacing target now (it moves on while the node steps), so that
        the node does not trail wall time by a timer period."""
        if not math.isfinite(target) or self.use_sim_time:
            return target
        now = self._target_time()
        return min(now, duration) if duration > 0 else now

    def _on_timer(self) -> None:
        if self.done:
            return
        if float(self.get_parameter("pacing").value) != self._timer_pacing:
            self._start_timer()                 # pacing changed: ticks at the new slot period
        if not self._spinning:               # pacing starts with the first tick, not at construction
            self._spinning = True
            self._wall0 = time.monotonic()
        target = self._target_time()
        if target is None:
            return
        duration = self.p["duration"]
        if duration > 0:
            target = min(target, duration)
        budget_end = time.monotonic() + 0.02           # stay responsive to callbacks
        retry = time.monotonic() - self._last_retry > 0.5
        period = 1.0 / self.p["publish_rate"]
        # Paced by the wall clock, the node steps a whole publish period ahead
        # (a co-simulation macro step: the inputs received by the
        # communication point t_k act over (t_k, t_k+1]) and releases the
        # state of t_k+1 when the clock reaches it; one compiled batch per
        # period instead of one per timer tick.  Driven by /clock (or as fast
        # as possible) it steps up to the clock.
        ahead = math.isfinite(target) and not self.use_sim_time
        half = 0.5 * self.runtime.dt
        while time.monotonic() < budget_end:
            self._drain()                               # every input that arrived is used by the next step
            target = self._refresh_target(target, duration)
            if self.runtime.time + half >= self._next_pub:          # the state of the next slot is there
                if ahead and target + half < self._next_pub:
                    break                                # hold it until its time
                self._publish_all()
                if math.isfinite(target):
                    behind = self._note_lag(self._target_time())
                    if behind > period:
                        self._late_cycles += 1          # published more than a period after its time
                self._next_pub = self._next_slot(self._next_pub, period)
                continue
            t_next = self._next_pub if ahead else min(target, self._next_pub)
            if duration > 0:
                t_next = min(t_next, duration)
            if self.runtime.time + half > t_next:
                break                                   # up to the clock (or at the end)
            w0 = time.monotonic()
            steps = self.runtime.advance(t_next, max_steps=200, retry=retry)
            self._stepping_wall += time.monotonic() - w0
            if retry:
                self._last_retry = time.monotonic()
                retry = False
            if steps == 0:
                break                                   # stalled: wait for new inputs or a retry
        if math.isfinite(target):
            self._lag = max(0.0, self._note_lag(target))
        # in simulated time, and at least as often in wall time, so that a
        # stalled (diverged) or slow run still reports
        period_diag = 1.0 / self.p["diagnostics_rate"]
        if (self.runtime.time + 0.5 * self.runtime.dt >= self._next_diag
                or time.monotonic() - self._last_diag_wall >= period_diag):
            self._publish_diagnostics()
            self._next_diag = self._next_slot(self._next_diag, period_diag)
            self._last_diag_wall = time.monotonic()
        if duration > 0 and self.runtime.time + half >= duration and (not ahead or target + half >= duration):
            if self._published_at != self.runtime.time:      # the final state, once
                self._publish_all()
            self._publish_diagnostics()
            self.done = True

    # ------------------------------------------------------------------ outputs
    def _publish_all(self) -> None:
        self._published_at = self.runtime.time
        t = self._stamp_seconds()
        ns = self._stamp_ns = wire.stamp_ns(t)
        hub = wire.HUB_FRAME
        all_beams = {}
        for k, pre in enumerate(self._prefixes):
            snap = self.runtime.snapshot(k)
            for name, b in snap.beams.items():
                self._publish(f"{pre}beams/{name}/poses", wire.pose_array(ns, hub, b.points, b.orientations))
                self._publish(f"{pre}beams/{name}/section_loads", wire.section_loads(ns, hub, wire.section_table(b)))
                all_beams[f"{pre}{name}"] = b
            for loads in snap.clevis.values():
                for ref, frame in self._clevis_frames:
                    ld = loads[ref.beam]
                    self._publish(f"{pre}clevis/{ref.beam}/wrench", wire.wrench_stamped(ns, frame, ld.force, ld.moment))
            for ref, frame in self._hub_frames:
                ld = snap.hub[ref.beam]
                self._publish(f"{pre}hub/{ref.beam}/wrench", wire.wrench_stamped(ns, frame, ld.force, ld.moment))
            if k == 0:
                self.last_snapshot = snap
        self._publish("hub/rotor_speed", wire.float64(float(self.runtime.rotor_speed)))
        if self.runtime.time + 0.5 * self.runtime.dt >= self._next_markers:
            self._publish("markers", wire.marker_array(ns, all_beams))
            self._next_markers = self._next_slot(self._next_markers, 1.0 / self.p["markers_rate"])
        if self.p["publish_clock"]:
            self._publish("/clock", wire.clock(ns))

    def real_time_factor(self) -> float:
        wall = time.monotonic() - self._wall0
        return self.runtime.time / wall if wall > 0 else 0.0

    def _publish_diagnostics(self) -> None:
        st = self.runtime.status
        rej = sum(self.rejected.values())
        level = st.level
        message = st.message
        period = 1.0 / self.p["publish_rate"]
        if level == "OK" and self._lag > period:
            level, message = "WARN", (f"lagging {self._lag:.3g} s behind the pacing target (more than one "
                                      f"publish period): the node cannot keep up")
        elif level == "OK" and rej:
            level, message = "WARN", f"running; {rej} input message(s) rejected"
        if self._record_error:                  # the run goes on, but what it promised to keep is not kept
            level = "ERROR"
            message = self._record_error if st.level != "ERROR" else f"{message}; {self._record_error}"
        received = sum(self.received.values())
        pending = self.runtime.pending_inputs
        values = {
            "simulated_time_s": float(self.runtime.time), "rotor_speed_rad_s": float(self.runtime.rotor_speed),
            "newton_iterations": st.last_iterations, "residual": float(st.last_residual), "steps": st.steps,
            "substeps_last_step": st.substeps, "cutback_steps": st.cutbacks, "solver_failures": st.failures,
            "real_time_factor": float(self.real_time_factor()),
            "stepping_real_time_factor": float(self.runtime.time / self._stepping_wall) if self._stepping_wall else 0.0,
            "lag_s": float(self._lag), "max_lag_s": float(self._max_lag),
            "max_lag_at_simulated_s": float(self._max_lag_at), "late_publish_cycles": self._late_cycles,
            "received_inputs": received, "received_load": self.received["load"],
            "received_rotor_speed": self.received["rotor_speed"],
            "applied_load": st.applied_inputs, "superseded_load": st.superseded_inputs, "pending_load": pending,
            "rejected_inputs": rej, "rejected_rotor_speed": self.rejected["rotor_speed"],
            "rejected_load": self.rejected["load"], "last_error": st.last_error,
            "recording": bool(self.recorder is not None), "record_error": self._record_error,
        }
        self._stamp_ns = wire.stamp_ns(self._stamp_seconds())
        self._publish("/diagnostics", wire.diagnostics(f"{self.get_fully_qualified_name()}: solver", self.model_name,
                                                       level, message, values, self._stamp_ns))

    def summary(self) -> str:
        snap = getattr(self, "last_snapshot", None) or self.runtime.snapshot()
        lines = [f"simulated {self.runtime.time:.4g} s of {self.model_name!r} at "
                 f"{self.runtime.rotor_speed:.5g} rad/s in {time.monotonic() - self._wall0:.2f} s wall "
                 f"(real-time factor {self.real_time_factor():.2f}; {self.runtime.status.steps} steps, "
                 f"{self.runtime.status.failures} solver failures, {sum(self.rejected.values())} rejected inputs)"]
        for name, b in snap.beams.items():
            u = b.tip_displacement
            lines.append(f"  {name:14s} tip displacement [{u[0]: .5e}, {u[1]: .5e}, {u[2]: .5e}] m")
        for loads in snap.clevis.values():
            for name, ld in loads.items():
                f, m = ld.force, ld.moment
                lines.append(f"  clevis/{name:10s} F [{f[0]: .4e}, {f[1]: .4e}, {f[2]: .4e}] N  "
                             f"M [{m[0]: .4e}, {m[1]: .4e}, {m[2]: .4e}] N m")
        st = self.runtime.status
        lines.append(f"  inputs: {sum(self.received.values())} received ({self.received['load']} load, "
                     f"{self.received['rotor_speed']} rotor_speed), {st.applied_inputs} loads applied, "
                     f"{st.superseded_inputs} superseded by a newer load on the same target before a step, "
                     f"{self.runtime.pending_inputs} pending, {sum(self.rejected.values())} rejected")
        for k, pre in enumerate(self._prefixes):
            blade = self.runtime.blades[k]
            for (beam, point, follower), ld in sorted(blade._loads.items()):
                n = self.runtime.system.layout(beam).beam.n_points
                f, m = ld.force, ld.moment
                lines.append(f"  load {pre}{conv.node_frame(beam, point, n, not follower)} F "
                             f"{[float(v) for v in f]!r} N  M {[float(v) for v in m]!r} N m"
                             + (" (blade frame)" if blade.azimuth != 0.0 and not follower else ""))
        if self.recorder:
            lines.append(f"  recorded {self.recorder.messages} messages to {self.recorder.path}")
        if self._record_error:
            lines.append(f"  {self._record_error}")
        return "\n".join(lines)

    def close(self) -> None:
        """Finish the recording (summary and footer) and stop the stepping threads."""
        if self.recorder is not None:
            try:
                self.recorder.close()
            except Exception as exc:  # noqa: BLE001 - finishing failed (disk full): say so, exit cleanly
                self._recording_failed(exc)
        self.runtime.close()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``rotor_node`` (SIGINT and SIGTERM end it cleanly)."""
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = RotorNode()
        # the model, kernels and buffers live as long as the node: keep them out
        # of the cyclic collector's full passes (tens of ms each, a lag spike)
        gc.collect()
        gc.freeze()
        while rclpy.ok() and not node.done:
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:
        print(f"rotor_node: config error: {exc}", file=sys.stderr)
        status = 2
    except Exception as exc:  # parameter and model errors: one line, no traceback
        if not rclpy.ok():
            print(f"rotor_node: shut down while starting ({exc})", file=sys.stderr)
        elif type(exc).__name__ in ("InvalidParameterValueException", "ParameterNotDeclaredException",
                                  "InvalidParameterTypeException") or isinstance(exc, (ValueError, OSError)):
            print(f"rotor_node: {exc}", file=sys.stderr)
            status = 2
        else:
            raise
    finally:
        if node is not None:
            node.close()
            print(node.summary(), flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
