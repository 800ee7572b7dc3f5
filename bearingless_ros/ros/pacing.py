"""Pacing: where simulated time should be now, the publish slots, the lag.

A ``Pacer`` knows nothing of ROS: it is given the ROS clock (``/clock`` with
``use_sim_time``), the current ``pacing`` parameter and a steady wall clock
as callables, and the simulated time the rotor has reached as an argument.
Paced by the wall clock the target is

    t_target = t_anchor + (wall - wall_anchor) * pacing

where the anchor is the start of the run, and moves to (t_target, wall)
whenever ``pacing`` changes at run time, so that a change goes on from
where the target was (no jump: a lower pacing would stop the node until the
target caught up, a higher one would look like a lag).  Driven by /clock
the target is the clock's time since its first message.  ``pacing`` 0 is
as fast as possible: the target is infinite.
"""
from __future__ import annotations

import math
import time
from typing import Callable, NamedTuple

__all__ = ["Pacer"]


class _Anchor(NamedTuple):
    """Where the wall-clock target runs from."""

    sim_s: float            # simulated time at the anchor (s)
    wall_s: float           # steady wall time at the anchor (s)
    pacing: float | None    # the pacing since then (None: not read yet)


class Pacer:
    """The pacing target, the publish slots and the lag behind the target.

    ``dt``: the time step (s); ``use_sim_time``: the target is /clock;
    ``epoch``: the stamp of simulated time 0 (s; with /clock it becomes the
    clock's first time); ``ros_time_s()``: the ROS clock now (s; 0 before the
    first /clock); ``pacing()``: the ``pacing`` parameter now;
    ``monotonic()``: the steady wall clock (s); ``start_at``: the wall-clock
    time (s since 1970) that is simulated time 0 (0: the first tick; the
    nodes of a rotor split over processes share one)."""

    def __init__(self, dt: float, *, use_sim_time: bool, epoch: float, ros_time_s: Callable[[], float],
                 pacing: Callable[[], float], monotonic: Callable[[], float] = time.monotonic,
                 start_at: float = 0.0) -> None:
        self.dt = dt
        self.start_at = float(start_at)
        self.use_sim_time = use_sim_time
        self.epoch = epoch
        self._ros_time_s = ros_time_s
        self._pacing = pacing
        self._monotonic = monotonic
        self._clock0: float | None = None       # the first /clock time (s)
        self.started = False                     # the run has begun (``start``)
        self.wall0 = monotonic()                 # when it began (s, steady wall clock)
        self._anchor = _Anchor(0.0, self.wall0, None)
        self.lag = 0.0                           # s behind the target when the last batch ended
        self.max_lag = 0.0                       # the worst lag so far (s) ...
        self.max_lag_at = 0.0                    # ... and the simulated time it was seen at (s)

    def start(self) -> None:
        """The run begins now (the first timer tick, not the construction),
        or at ``start_at``: before it the target is negative (the node steps
        one slot ahead and holds it), after it the node is behind."""
        self.started = True
        self.wall0 = self._monotonic() + ((self.start_at - time.time()) if self.start_at else 0.0)
        self._anchor = _Anchor(0.0, self.wall0, None)

    def pacing(self) -> float:
        """The ``pacing`` parameter now (simulated s per wall s)."""
        return float(self._pacing())

    def target_time(self, t: float) -> float | None:
        """Where simulated time should be now (s); ``math.inf`` as fast as
        possible, None before the first /clock.  ``t``: the simulated time
        reached (the anchor of a change from pacing 0)."""
        if self.use_sim_time:
            now = self._ros_time_s()
            if self._clock0 is None:
                if now <= 0.0:
                    return None               # no /clock yet
                self._clock0 = now
                self.epoch = now
            return now - self._clock0
        pacing = float(self._pacing())
        now = self._monotonic()
        sim0, wall0, p0 = self._anchor
        if p0 is None:
            self._anchor = _Anchor(sim0, wall0, pacing)
        elif pacing != p0:
            sim0 = sim0 + (now - wall0) * p0 if p0 > 0.0 else t
            wall0 = now
            self._anchor = _Anchor(sim0, wall0, pacing)
        if pacing <= 0.0:
            return math.inf
        return sim0 + (now - wall0) * pacing

    def target_now(self, t: float, duration: float) -> float:
        """``target_time`` now, at most ``duration`` (s; 0 = no end)."""
        now = self.target_time(t)
        return min(now, duration) if duration > 0 else now

    def refresh_target(self, target: float, duration: float, t: float) -> float:
        """The wall-clock target now (it moves on while the node steps), so
        that the node does not trail wall time by a timer period; ``target``
        as it is when it is infinite or /clock's."""
        if not math.isfinite(target) or self.use_sim_time:
            return target
        now = self.target_time(t)
        return min(now, duration) if duration > 0 else now

    def next_slot(self, slot: float, period: float, t: float) -> float:
        """The next publication time on the fixed schedule k * period (s):
        publications land on the step nearest to each slot, so the rate is
        the parameter's on average even when the period is not a whole number
        of steps (0.01 s = 25.5 steps of 0.392 ms); after falling behind by
        more than a period the schedule restarts from ``t`` (no burst)."""
        slot += period
        if slot <= t + 0.5 * self.dt:
            slot = t + period
        return slot

    def note_lag(self, target: float, t: float) -> float:
        """How far (s) simulated time ``t`` is behind the target ``target``;
        keeps the worst and when it was."""
        behind = target - t
        if behind > self.max_lag:
            self.max_lag, self.max_lag_at = behind, t
        return behind

    def settle_lag(self, target: float, t: float) -> None:
        """``lag``: how far ``t`` is behind ``target`` once a batch has ended (>= 0)."""
        self.lag = max(0.0, self.note_lag(target, t))

    def wall_elapsed(self) -> float:
        """Wall seconds since the run began."""
        return self._monotonic() - self.wall0

    def real_time_factor(self, t: float) -> float:
        """Simulated seconds ``t`` per wall second since the run began."""
        wall = self._monotonic() - self.wall0
        return t / wall if wall > 0 else 0.0
