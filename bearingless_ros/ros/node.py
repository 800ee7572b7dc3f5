"""The ``rotor_node`` executable: a topic-driven bearingless-rotor simulation.

    ros2 run bearingless_ros rotor_node --ros-args --params-file config/rotor_node.yaml

The node is a thin adapter around ``rotor.RotorRuntime``: input messages
are taken as CDR bytes (every one waiting, before each batch of steps) and
turned into inputs, a timer advances the simulation in batches of at most a
publish period and publishes its state as CDR bytes written by ``codec``.
Every topic comes from the catalogue (``topics``): its name, type, QoS and
encoder or decoder.  A model with ``rotor.blades: N > 1`` is one node with
per-blade topics under ``blade_<k>/``, or (``blades``) several nodes, each
stepping and publishing some of the blades under the same names.  Topic
names are relative (a node can run in a namespace).  See docs/ros.md for
topics, frames and parameters.

``RotorNode`` wires the parts of ``ros/``, one job each: ``parameters``,
``pacing``, ``endpoints`` (publishers and subscriptions from the
catalogue), ``inputs`` (the input handlers), ``intake`` (the flood budget),
``stepping``, ``publishing`` (the publish cycle), ``diagnostics``,
``input_counts``, ``profiling``, ``graph_audit``, ``record_policy`` and
``summary``; ``lifecycle`` owns the process (``main``).
"""
from __future__ import annotations

import math
import sys
import time

from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.node import Node

from .. import topics
from ..configuration.model_config import load_config
from ..recording import SplitRecorder
from .diagnostics import Diagnostics, DiagnosticsSchedule, RuntimeView, cycle_costs, runtime_view
from .endpoints import Endpoints
from .graph_audit import GraphAudit
from .input_counts import InputCounts
from .inputs import InputHandlers
from .intake import FloodBudget
from .lifecycle import Stop, run_node
from .pacing import Pacer
from .parameters import PARAMETERS, default_config, read_settings, rotor_speeds  # noqa: F401
from .profiling import Pauses, TickForensics
from .publishing import PublishCycle
from .record_policy import open_recording
from .runtime_setup import build_runtime
from .stepping import BatchStepper, rotor_state
from .stepping import RotorState as _State
from .summary import exit_summary
from .trim_start import read_trim_settings, start_trimmed

__all__ = ["RotorNode", "main", "default_config"]


class RotorNode(Node):
    """ROS 2 node running a ``RotorRuntime`` (see module docstring)."""

    def __init__(self, stop: Stop | None = None, **kwargs) -> None:
        """``stop``: the process's ``lifecycle.Stop`` (a signal once the
        recording is open finishes it), or None; ``kwargs``: rclpy's ``Node``."""
        super().__init__("rotor_node", **kwargs)
        settings = self.settings = read_settings(self)
        self.config_path = settings.config_path
        cfg = load_config(self.config_path)
        speeds = rotor_speeds(settings, cfg.data["rotor"])
        trim = read_trim_settings(self)             # initial_state: trim (ros/trim_start.py)
        # the parameters by name, for the topics' code (read from ``settings`` elsewhere)
        p = settings.as_dict()
        self.runtime = build_runtime(settings, cfg, speeds, trim.wanted)
        stepped = self.runtime.blade_indices
        # trimmed before the clock starts: the runtime in the trimmed periodic state, each blade at its azimuth
        start = start_trimmed(self.runtime, cfg, trim, speeds.command, self.get_logger()) if trim.wanted else {}
        system = self.runtime.system
        self.n_blades = self.runtime.n_blades
        # where the wall time of the publish cycles goes (s, summed): the exit summary's "per cycle" line
        self._cost = {"inputs": 0.0, "stepping": 0.0, "publishing": 0.0, "snapshots": 0.0, "messages": 0.0,
                      "recording": 0.0}
        # a batch runs on the main thread, or (overlap_stepping) on the stepping thread while the main thread
        # publishes the state before it (``_on_timer``); the node reads the time of the last finished batch, ``_t``
        self._stepper = BatchStepper(self.runtime, settings.overlap_stepping, self._cost)
        self._t = self.runtime.time
        command = speeds.command
        if command != self.runtime.rotor_speed:
            self.runtime.command_rotor_speed(command)
        self.model_name = cfg.name
        self.p = p
        self.recorder: SplitRecorder | None = None
        self._record_fault_at = 0.0
        if settings.record_path:
            self.recorder = open_recording(settings, model_name=cfg.name, node_name=self.get_fully_qualified_name(),
                                           log=self.get_logger(), notify=self._on_record_fault, stop=stop,
                                           start=start)
        # per-blade topics: blade_<k>/... when the rotor has more than one blade
        self._prefixes = [self.runtime.blade_prefix(k) for k in self.runtime.blade_indices]
        # the pacing target, the publish slots, the lag; the stamps' epoch: 0 with /clock (published or
        # followed: with use_sim_time the first /clock's time), else the wall time now
        self._pacer = Pacer(self.runtime.dt, use_sim_time=settings.use_sim_time,
                            epoch=(0.0 if (settings.publish_clock or settings.use_sim_time)
                                   else settings.start_time or time.time()),
                            ros_time_s=lambda: self.get_clock().now().nanoseconds * 1e-9,
                            pacing=lambda: self.get_parameter("pacing").value,
                            start_at=0.0 if settings.use_sim_time else settings.start_time)
        self._flood = FloodBudget(settings.input_budget, self._pacer)    # inputs taken while behind: a share
        # inputs received and rejected; the input handlers count into ``received`` and ``reject``
        self._counts = InputCounts(self.get_logger().warning)
        # every topic of this rotor, from the catalogue (each connection's wrench in its node's hub-aligned frame)
        layout = topics.RotorLayout.of(system, self.n_blades, clock=p["publish_clock"], stepped=stepped)
        self._pitch_links = bool(layout.pitch_links)
        self._io = Endpoints(self, layout, params=p, recorder=self.recorder,
                             handler=InputHandlers(self.runtime, self._counts).for_channel, cost=self._cost,
                             pacer=self._pacer, flood=self._flood, sim_time=lambda: self._t,
                             publish_period=settings.publish_period)
        self._out = PublishCycle(self._io, pacer=self._pacer, dt=self.runtime.dt, publish_rate=settings.publish_rate,
                                 detail_rate=settings.detail_rate, markers_rate=settings.markers_rate,
                                 next_slot=self._pacer.next_slot, cost=self._cost,
                                 status_name=f"{self.get_fully_qualified_name()}: solver", model_name=cfg.name)
        # other nodes of this name, and endpoints that cannot match this node's (the intake node's are its own)
        self._audit = GraphAudit(self, self._io.endpoints, self._io.helpers)
        self._pauses = Pauses()                              # CPU waits and collections, for the forensics
        self._next_pub = 0.0
        self._cpu0 = time.thread_time()
        # where the wall time went around each tick, and the latest-published late cycle
        self._forensics = TickForensics(self._pauses, self._cost, self._stepper.solver_counts)
        self._diag_schedule = DiagnosticsSchedule(settings.diagnostics_rate, self.runtime.dt, self._pacer.next_slot)
        self._diagnostics = Diagnostics(name=self.get_fully_qualified_name(), log=self.get_logger(),
                                        publish_period=settings.publish_period, pitch_links=self._pitch_links,
                                        counts=self._counts, pacer=self._pacer, forensics=self._forensics,
                                        audit=self._audit)
        self._diagnostics.start = start
        self.done = False
        self._publish_all()                      # the initial (steady) state at t = 0
        self._cost.update(dict.fromkeys(self._cost, 0.0))   # the cycle costs are those of the run's ticks
        self._out.cycles = 0
        self._next_pub = settings.publish_period
        # the stepping timer runs on the steady wall clock; simulated time is
        # read inside (a ROS-time timer would only fire as /clock advances)
        self._timer = None
        self._start_timer()
        self.get_logger().info(
            f"model {cfg.name!r} ({self.n_blades} blade(s) of {system.n} unknowns"
            + (f"; this node steps blades {list(stepped)}" if len(stepped) < self.n_blades else "")
            + f") from {self.config_path}; "
            f"dt {settings.time_step:g} s, speed command {command:g} rad/s; publishing at {settings.publish_rate:g} Hz"
            + (f"; recording to {settings.record_path}" if self.recorder else ""))

    def _start_timer(self) -> None:
        """The stepping timer: every 2 ms (at most the publish period).  Paced
        by the wall clock the node steps one batch per publish slot, a slot
        ahead, and the tick that finds the clock past the slot publishes it,
        so the state goes out within 2 ms of its time; the ticks between
        cost an executor round trip each and keep the input queues drained
        (a 10 ms tick let a burst of 4 000 loads overflow the 1 000-deep
        input queue even with the drain on arrival: 3 648 of 4 000
        received)."""
        self._timer = self.create_timer(min(0.002, self.settings.publish_period), self._on_timer,
                                        clock=RclClock(clock_type=ClockType.STEADY_TIME))

    def destroy_node(self) -> None:
        io = getattr(self, "_io", None)
        if io is not None:
            io.destroy()                # the intake node
        super().destroy_node()

    def _on_record_fault(self, level: str, text: str) -> None:
        """The recorder's notices: a fault of the disk never stops the node;
        it is logged here and reported on /diagnostics (docs/ros.md, Recording)."""
        log = self.get_logger()
        if level == "error":
            self._record_fault_at = self._t
            log.error(f"at t = {self._t:.6g} s: {text}; the simulation and publishing go on")
        else:
            log.warning(f"at t = {self._t:.6g} s: {text}")

    # ------------------------------------------------------------------ stepping
    def _next_slot(self, slot: float, period: float) -> float:
        """The next slot after ``slot`` on the schedule k * period (``Pacer.next_slot``)."""
        return self._pacer.next_slot(slot, period, self._t)

    def _on_timer(self) -> None:
        """The stepping timer's tick.

        Paced by the wall clock the node steps a whole publish period ahead
        (a co-simulation macro step: the inputs received by the
        communication point t_k act over (t_k, t_k+1]) and releases the
        state of t_k+1 when the clock reaches it; one compiled batch per
        period; the batch takes the snapshots of the state it ends at too.
        At a slot the node sends the state of the slot, then takes the
        inputs waiting and steps the next batch; with ``overlap_stepping`` it
        takes the inputs and starts the batch on the stepping thread (the
        blades on theirs) first, sends the state meanwhile, then waits for
        the batch.  Driven by /clock (or as fast as possible) it steps up to
        the clock."""
        if self.done:
            return
        pacer = self._pacer
        if not pacer.started:                # pacing starts with the first tick, not at construction
            pacer.start()
            self._pauses.reset()             # what start-up took (model, compile, gc.freeze) is not the run's
        target = pacer.target_time(self._t)
        if target is None:
            return
        duration = self.settings.duration
        paced = math.isfinite(target)         # a pacing target (wall clock or /clock): a lag to report
        if duration > 0:
            target = min(target, duration)    # (as fast as possible with a duration: no lag, only time left)
        tick0 = time.monotonic()
        parts = {"inputs": 0.0, "stepping": 0.0, "publishing": 0.0}
        between, self._io.between = self._io.between, 0.0
        forensics = self._forensics
        forensics.begin(tick0, between)
        budget_end = tick0 + 0.02                       # stay responsive to callbacks
        period = self.settings.publish_period
        ahead = math.isfinite(target) and not self.settings.use_sim_time
        half = 0.5 * self.runtime.dt
        stalled = False
        while time.monotonic() < budget_end:
            collected = self._stepper.job is not None
            if collected:
                # the batch steps (the state before it has gone out meanwhile): wait for its end here,
                # not in the executor, whose round trip per arriving input would cost more CPU than
                # taking them all at once after it
                stalled = self._stepper.collect(parts) == 0
                self._t = self.runtime.time
            target = pacer.refresh_target(target, duration, self._t)
            if collected:
                if paced:
                    pacer.settle_lag(target, self._t)
                self._diag_schedule.take_if_due(self._t, self.runtime)   # the runtime is between batches now
            due = self._t + half >= self._next_pub
            if due and ahead and target + half < self._next_pub:
                w0 = time.monotonic()
                self._io.drain(self._flood.limit(target, period, self._t))
                parts["inputs"] += time.monotonic() - w0
                break                                    # hold it until its time
            if due:
                # the state of the slot is there and its time has come: the inputs received by now
                # act on the next batch, which steps while this state goes out
                state = self._stepper.take_ready()
                if state is None:
                    state = self._state()                # (a batch that did not end at the slot)
                self._next_pub = self._next_slot(self._next_pub, period)
                overlap = self.settings.overlap_stepping
                if overlap and not stalled:
                    self._launch(target, duration, ahead, parts)     # it steps while the state goes out
                w0 = time.monotonic()
                self._publish_all(state)
                parts["publishing"] += time.monotonic() - w0
                if not overlap and not stalled:
                    self._launch(target, duration, ahead, parts)     # the state went out at its time first
                if paced:
                    behind = pacer.note_lag(pacer.target_now(self._t, duration), self._t)
                    if behind > period:
                        forensics.late(behind, self._t, parts)   # published more than a period after its time
                self._send_diagnostics()                 # with this cycle's lag and late count
                continue
            w0 = time.monotonic()
            self._io.drain(self._flood.limit(target, period, self._t))   # also with nothing to step (before /clock)
            parts["inputs"] += time.monotonic() - w0
            if stalled or not self._launch(target, duration, ahead, parts, drain=False):
                break                                    # up to the clock (or at the end), or stalled
        if self._stepper.job is None:                   # (with overlap_stepping a batch may be in flight)
            if paced:
                pacer.settle_lag(target, self._t)
            self._diag_schedule.take_if_due(self._t, self.runtime)
        self._send_diagnostics()
        if (self._stepper.job is None and duration > 0 and self._t + half >= duration
                and (not ahead or target + half >= duration)):
            if self._out.published_at != self._t:      # the final state, once
                self._publish_all(self._state())
            self._publish_diagnostics()
            self.done = True
        if self.recorder is not None:
            self.recorder.poll()                        # file deleted? resume a paused recording (record_split)
        self._audit.poll()
        forensics.end(parts)

    def _send_diagnostics(self) -> None:
        """Send the report taken when it was due (``DiagnosticsSchedule``), if any."""
        if self._diag_schedule.view is not None:
            self._publish_diagnostics(self._diag_schedule.pop())

    def _launch(self, target: float, duration: float, ahead: bool, parts: dict, drain: bool = True) -> bool:
        """Start the batch up to the next slot (paced: a slot ahead; else up
        to the clock too), after taking every input waiting (they act on it;
        ``drain`` False: just taken); False when there is nothing to step."""
        t_next = self._next_pub if ahead else min(target, self._next_pub)
        if duration > 0:
            t_next = min(t_next, duration)
        if self._t + 0.5 * self.runtime.dt > t_next:
            return False
        if drain:
            w0 = time.monotonic()
            self._io.drain(self._flood.limit(target, self.settings.publish_period, self._t))  # every input that arrived
            parts["inputs"] += time.monotonic() - w0
        self._stepper.launch(t_next, self._next_pub, self._out.plan(self._next_pub))
        return True

    def _state(self) -> _State:
        """The rotor's state now, every blade's snapshot as its slot's rate
        groups need it (only between batches)."""
        return rotor_state(self.runtime, self._out.plan(self.runtime.time))

    # ------------------------------------------------------------------ outputs
    def _publish_all(self, state: _State | None = None) -> None:
        """Send (and record) every topic of ``state`` (default: the state now,
        its snapshots taken here; only between batches)."""
        if state is None:
            w0 = time.perf_counter()
            state = self._state()
            self._cost["snapshots"] += time.perf_counter() - w0
        self._out.send(state)

    def real_time_factor(self) -> float:
        return self._pacer.real_time_factor(self._t)

    def _publish_diagnostics(self, view: RuntimeView | None = None) -> None:
        """/diagnostics: the runtime's ``view`` (default: taken now, between
        batches) and the node's own figures (``Diagnostics.report``)."""
        view = runtime_view(self.runtime) if view is None else view
        level, message, values = self._diagnostics.report(
            view, t=self._t, stepping_wall=self._stepper.wall, overloads=self._io.overloads, recorder=self.recorder,
            record_fault_at=self._record_fault_at, skipped=self._out.skipped)
        self._out.diagnostics(view.time, level, message, values)

    def summary(self) -> str:
        """The exit summary (``summary.exit_summary``)."""
        wait = getattr(self, "_cpu_wait_total", None)           # (measured when the node closed)
        cycles = self._out.cycles
        costs = (cycle_costs(self._cost, cycles, time.thread_time() - self._cpu0,
                             self.settings.overlap_stepping) if cycles else "")
        return exit_summary(self.runtime, snapshot=self._out.last_snapshot, model_name=self.model_name,
                            wall_s=self._pacer.wall_elapsed(), real_time_factor=self.real_time_factor(),
                            counts=self._counts, forensics=self._forensics, cycle_costs=costs,
                            cpu_wait_s=self._pauses.cpu_wait_s() if wait is None else wait,
                            pitch_links=self._pitch_links, prefixes=self._prefixes, recorder=self.recorder)

    def close(self) -> None:
        """Finish the batch in flight, the recording (summary and footer), and
        stop the stepping threads."""
        self._stepper.close()
        self._t = self.runtime.time
        if self.recorder is not None:
            err = self.recorder.close()     # never raises for the disk; a failure to finish is logged
            if err:
                self.get_logger().error(err)
        self.runtime.close()
        self._cpu_wait_total = self._pauses.cpu_wait_s()
        self._pauses.close()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``rotor_node``: ``lifecycle.run_node`` (SIGINT, SIGTERM
    and SIGHUP end it cleanly; exit status 0, 2 for what it refuses, 3 for
    a start trim that cannot meet its targets)."""
    return run_node(RotorNode, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
