"""What /diagnostics says, and when (docs/ros.md, "Diagnostics").

``DiagnosticsSchedule`` decides when a report is due and takes the
runtime's part of it (``RuntimeView``) between batches; ``Diagnostics``
turns that view and the node's own figures into the status's level,
message and key/values (and logs each solver event once);
``worst_late_cycle`` and ``cycle_costs`` describe where the wall time went.
The node serialises and publishes the result.  No ROS here.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

__all__ = ["Diagnostics", "DiagnosticsSchedule", "RuntimeView", "cycle_costs", "record_condition",
           "runtime_view", "worst_late_cycle"]

_RANK = {"OK": 0, "WARN": 1, "ERROR": 2}


@dataclass(frozen=True)
class RuntimeView:
    """What /diagnostics reports of the runtime, taken between batches."""

    status: object              # rotor.RuntimeStatus
    time: float                 # simulated s
    rotor_speed: float          # rad/s
    pitch: tuple                # (theta0, theta1c, theta1s) rad
    pending: int                # loads waiting for the next step
    pending_airloads: int
    hub: dict                   # ``hub_values``


def runtime_view(rt) -> RuntimeView:
    """The runtime's part of a report (only between batches)."""
    return RuntimeView(status=rt.status, time=rt.time, rotor_speed=float(rt.rotor_speed),
                       pitch=tuple(float(v) for v in rt.pitch), pending=rt.pending_inputs,
                       pending_airloads=rt.pending_airloads, hub=hub_values(rt))


def hub_values(rt) -> dict:
    """The hub motion in effect (``rotor_shaft`` components) and the rotor
    azimuth, as /diagnostics values."""
    v, a, w, al = rt.hub_motion()
    out = {"rotor_azimuth_rad": float(rt.azimuth % (2.0 * math.pi))}
    for name, vec in (("hub_velocity", v), ("hub_acceleration", a), ("hub_body_rate", w),
                      ("hub_body_acceleration", al)):
        out[name] = "[" + ", ".join(f"{float(c):.6g}" for c in vec) + "]"
    return out


class DiagnosticsSchedule:
    """When /diagnostics is due: in simulated time on the slots
    k / diagnostics_rate, and at least as often in wall time, so that a
    stalled (diverged), slow or clock-waiting run still reports.  Only a
    report due in simulated time moves the slots on (a wall-time report,
    e.g. while /clock stands still, leaves them alone).

    ``rate_hz``: diagnostics_rate; ``dt``: the time step (s);
    ``next_slot(slot, period, t)``: the publish schedule's rule
    (``Pacer.next_slot``)."""

    def __init__(self, rate_hz: float, dt: float, next_slot: Callable[[float, float, float], float]) -> None:
        self.period = 1.0 / rate_hz
        self._dt = dt
        self._next_slot = next_slot
        self.next_sim = 0.0                     # the next slot (simulated s)
        self._last_wall = time.monotonic()      # when the last report was taken (steady wall s)
        self.view: RuntimeView | None = None    # taken, not sent yet

    def take_if_due(self, t: float, rt) -> None:
        """If a report is due at simulated time ``t``, take the runtime's
        part of it now (``runtime_view(rt)``, between batches: its counts
        are settled) for ``pop``, which sends it after the slot's release
        with the node's own figures of that cycle."""
        if self.view is not None:
            return
        sim_due = t + 0.5 * self._dt >= self.next_sim
        if sim_due or time.monotonic() - self._last_wall >= self.period:
            self.view = runtime_view(rt)
            if sim_due:
                self.next_sim = self._next_slot(self.next_sim, self.period, t)
            self._last_wall = time.monotonic()

    def pop(self) -> RuntimeView | None:
        """The view taken and not sent yet (None if none), handed over once."""
        view, self.view = self.view, None
        return view


def record_condition(rec, fault_at: float) -> tuple[str, str]:
    """(level, message) of the recording ``rec`` (None: not recording):
    ERROR while a recording that was asked for is not being written, WARN
    once it has resumed after a fault (some messages are missing), else OK;
    ``fault_at``: the simulated time of the last fault (s)."""
    if rec is None or not rec.error:
        return "OK", ""
    if not rec.recording:
        state = "paused, resumes into a new split when writing works again" if rec.resume and not rec.closed \
            else "stopped"
        return "ERROR", f"recording {state} (fault at t = {fault_at:.6g} s): {rec.error}"
    return "WARN", (f"recording resumed into {rec.path} after {rec.faults} fault(s); {rec.lost} message(s) "
                    f"were not recorded (last fault: {rec.error})")


class Diagnostics:
    """The content of each /diagnostics status from the runtime's view and
    the node's figures, read from the node's parts: ``counts``
    (``InputCounts``), ``pacer`` (``Pacer``), ``forensics``
    (``TickForensics``, its ``pauses`` too) and ``audit`` (``GraphAudit``).
    ``name``: the node's fully qualified name; ``log``: its logger;
    ``publish_period``: s; ``pitch_links``: the rotor has pitch links (the
    pitch controls are reported)."""

    def __init__(self, *, name: str, log, publish_period: float, pitch_links: bool, counts, pacer, forensics,
                 audit) -> None:
        self.name = name
        self.log = log
        self.publish_period = publish_period
        self.pitch_links = pitch_links
        self.counts = counts
        self.pacer = pacer
        self.forensics = forensics
        self.audit = audit
        self.start: dict = {}             # how the run started (``trim_start.start_trimmed``'s values)
        self.failures_reported = 0        # solver failures in the reports so far
        self._stall_logged = False        # a stall was logged (``_log_solver_events``)
        self._stall_retries = 0           # failed retries since (not logged one by one)

    def _log_solver_events(self, st, t: float) -> None:
        """One log line per solver event since the last report (docs/ros.md,
        "Solver failures"): the failures and what was done about them, a
        stall when it starts, and the first step after it."""
        log = self.log
        new = st.failures - self.failures_reported
        stalled = st.level == "ERROR"
        if stalled and self._stall_logged:
            self._stall_retries += new              # the retries of a stall are not new events
        elif new > 0:
            more = f" ({new} since the last report; the last one)" if new > 1 else ""
            log.error(f"at t = {t:.6g} s: solver failure{more}: {st.last_recovery or st.last_error}")
        if stalled and not self._stall_logged:
            log.error(f"at t = {t:.6g} s: {st.message}")
            self._stall_retries = 0
        elif self._stall_logged and not stalled:
            log.info(f"at t = {t:.6g} s: stepping again (after {self._stall_retries} failed retries)")
        self._stall_logged = stalled

    def report(self, view: RuntimeView, *, t: float, stepping_wall: float, overloads: int, recorder,
               record_fault_at: float, skipped: int = 0) -> tuple[str, str, dict]:
        """(level, message, key/values) of one status: every condition that
        holds, the worst first, and the figures.  ``t``: the node's
        simulated time (s); ``stepping_wall``: wall s spent stepping so far;
        ``overloads``: batches that left inputs waiting; ``recorder``: the
        ``SplitRecorder`` or None, ``record_fault_at``: the simulated time
        of its last fault (s); ``skipped``: messages of due topics not
        encoded, nobody listening and no recording (``PublishCycle.skipped``)."""
        st = view.status
        counts, pacer, pauses = self.counts, self.pacer, self.forensics.pauses
        rejected = counts.per_input(st)
        by_reason = counts.by_reason(st)
        rej = sum(rejected.values())
        # every condition that holds, the worst first: (level, text)
        conditions = [(st.level, st.message)] if st.level != "OK" else []
        self._log_solver_events(st, t)
        if st.failures > self.failures_reported and st.level != "ERROR":
            # a failure since the last report that the runtime has recovered
            # from (input rejected, ramp stopped): report it once as ERROR
            conditions.append(("ERROR", st.last_recovery or f"solver failure: {st.last_error}"))
        self.failures_reported = st.failures
        conditions.append(record_condition(recorder, record_fault_at))  # the run goes on, but not all is kept
        if pacer.lag > self.publish_period:
            conditions.append(("WARN", f"lagging {pacer.lag:.3g} s behind the pacing target (more than one "
                                       "publish period): the node cannot keep up"))
        if rej:
            conditions.append(("WARN", f"{rej} input message(s) rejected"))
        duplicates = self.audit.duplicates
        if duplicates:
            conditions.append(("WARN", f"{duplicates} other node(s) named {self.name} "
                                       "on the graph: their topics mix with this node's"))
        conditions = sorted((c for c in conditions if c[0] != "OK"), key=lambda c: -_RANK[c[0]])
        level = conditions[0][0] if conditions else "OK"
        message = "; ".join(text for _, text in conditions) if conditions else "running"
        received = counts.received
        rec = recorder
        values = {
            "simulated_time_s": float(view.time), "rotor_speed_rad_s": view.rotor_speed,
            "newton_iterations": st.last_iterations, "residual": float(st.last_residual), "steps": st.steps,
            "substeps_last_step": st.substeps, "cutback_steps": st.cutbacks, "solver_failures": st.failures,
            "real_time_factor": float(pacer.real_time_factor(t)),
            "stepping_real_time_factor": float(view.time / stepping_wall) if stepping_wall else 0.0,
            "lag_s": float(pacer.lag), "max_lag_s": float(pacer.max_lag),
            "max_lag_at_simulated_s": float(pacer.max_lag_at), "late_publish_cycles": self.forensics.late_cycles,
            "worst_late_cycle": worst_late_cycle(self.forensics.worst),
            "cpu_wait_s": float(pauses.cpu_wait_s()), "gc_collections": pauses.gc_count,
            "gc_longest_s": float(pauses.gc_max_s),
            "received_inputs": sum(received.values()), "received_load": received["load"],
            "received_load_cloud": counts.load_clouds,
            "received_rotor_speed": received["rotor_speed"], "input_overload_batches": overloads,
            "received_swashplate": received["swashplate"], "rejected_swashplate": rejected["swashplate"],
            **({f"pitch_{k}_rad": v for k, v in zip(("theta0", "theta1c", "theta1s"), view.pitch)}
               if self.pitch_links else {}),
            "applied_load": st.applied_inputs, "superseded_load": st.superseded_inputs, "pending_load": view.pending,
            "received_airloads": received["airloads"], "applied_airloads": st.applied_airloads,
            "superseded_airloads": st.superseded_airloads, "pending_airloads": view.pending_airloads,
            "rejected_inputs": rej, "rejected_rotor_speed": rejected["rotor_speed"],
            "rejected_load": rejected["load"], "rejected_airloads": rejected["airloads"],
            "received_hub_twist": received["hub_twist"], "received_hub_accel": received["hub_accel"],
            "rejected_hub_twist": rejected["hub_twist"], "rejected_hub_accel": rejected["hub_accel"],
            **view.hub,
            **{f"rejected_{kind}_{reason}": n for (kind, reason), n in sorted(by_reason.items())},
            "last_error": st.last_error, "last_recovery": st.last_recovery,
            "duplicate_nodes": duplicates,
            "recording": bool(rec is not None and rec.recording),
            "record_error": rec.error if rec is not None else "",
            "record_file": str(rec.path) if rec is not None and rec.recording else "",
            "record_files": len(rec.files) if rec is not None else 0,
            "record_faults": rec.faults if rec is not None else 0,
            "recorded_messages": rec.messages if rec is not None else 0,
            "record_lost_messages": rec.lost if rec is not None else 0,
            **self.start,
            "skipped_unsubscribed": skipped,
        }
        return level, message, values


def worst_late_cycle(w) -> str:
    """Where the wall time went around the cycle published latest after
    its time (``profiling.LateCycle``; empty when none was late): the wall
    time since the timer tick before, inputs taken between ticks, and the
    parts of the tick that published it and of the one before."""
    if w is None:
        return ""

    def ms(v):
        return f"{v * 1e3:.1f} ms"

    tp = w.tick_publishing

    def tick(d):
        return ", ".join(f"{k} {ms(v)}" for k, v in d.items()) or "none"
    return (f"published {ms(w.lag_s)} after its time (t = {w.at_s:.6g} s): {ms(w.gap_s)} of wall time "
            f"between the timer tick before and this one ({ms(w.between_s)} of it taking inputs, "
            f"{ms(w.gap_wait_s)} waiting for a CPU, {ms(w.gap_gc_s)} collecting garbage); "
            f"this tick until then: {tick(w.tick)} ({ms(w.tick_wait_s)} of it waiting for a CPU, "
            f"{ms(w.tick_gc_s)} collecting garbage; of the publishing, DDS {ms(tp['messages'])}, "
            f"recording {ms(tp['recording'])}; of the stepping, snapshots {ms(tp['snapshots'])}; its "
            f"batches factored the Newton matrix {w.tick_solver[0]} times and cut back "
            f"{w.tick_solver[1]} steps); the tick before: {tick(w.previous)}")


def cycle_costs(cost: dict, cycles: int, cpu_s: float, overlap_stepping: bool) -> str:
    """Where the wall time of a publish cycle went, on average over the
    run (``cost``: {part: s} summed over ``cycles`` cycles): taking inputs
    (at the ticks and between them, recording them included), stepping
    (the batches on the stepping thread, the snapshots of the state they
    end at included; it overlaps the main thread's publishing and inputs),
    and publishing (serialising, handing the bytes to DDS, recording them);
    and the CPU time ``cpu_s`` of the node's main thread (the one that
    holds the GIL for its Python)."""
    c, n = cost, max(cycles, 1)

    def ms(v):
        return f"{v / n * 1e3:.2f} ms"
    serialising = c["publishing"] - c["messages"] - c["recording"]
    return (f"per publish cycle (mean of {cycles}): inputs {ms(c['inputs'])}, stepping {ms(c['stepping'])} "
            f"({'on the stepping thread, ' if overlap_stepping else ''}the snapshots "
            f"{ms(c['snapshots'])} of it), publishing "
            f"{ms(c['publishing'])} (serialising {ms(serialising)}, DDS {ms(c['messages'])}, recording "
            f"{ms(c['recording'])}); main thread CPU {ms(cpu_s)}")
