"""The node's batches of steps: on the main thread, or on a stepping
thread of their own while the main thread publishes the state before them
(``overlap_stepping``).

A batch advances the runtime to the end of the next publish period (a
co-simulation macro step) and, when it ends at a publish slot, takes the
snapshots of that state on the same thread, so that the main thread sends
them without touching the runtime.  The node starts a batch (``launch``)
only between batches and reads the runtime's state only once the batch in
flight has been collected (``collect``).  No ROS here.
"""
from __future__ import annotations

import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

__all__ = ["BatchStepper", "RotorState", "rotor_state"]

#: most steps of one batch (a batch ends at the next slot before that)
MAX_BATCH_STEPS = 200
#: wall s between two batches that retry a stalled (diverged) runtime
RETRY_S = 0.5


@dataclass
class RotorState:
    """What a publish cycle sends: the rotor's state at one time, taken on
    the stepping thread when the batch that reached it ended."""

    time: float                   # s
    rotor_speed: float            # rad/s
    pitch: tuple                  # (theta0, theta1c, theta1s) rad
    snapshots: list               # rotor.Snapshot per blade of the rotor (None: stepped by another process)
    groups: frozenset | None = None   # the rate groups it goes out with (``rates``); None: decided when sent


def rotor_state(rt, plan: tuple | None = None) -> RotorState:
    """The state of the runtime ``rt`` now, the snapshot of every blade it
    steps, by the rotor's index (None: a blade another process steps; ``rt``
    must not step meanwhile); ``plan``: (rate groups, detail) of its slot
    (``PublishCycle.plan``): with detail False the snapshots leave out what
    only the detail topics need (``rotor.Snapshot.detail``).  None: all."""
    groups, detail = (None, True) if plan is None else plan
    snapshots = [None] * rt.n_blades
    for k in rt.blade_indices:
        snapshots[k] = rt.snapshot(k) if detail else rt.snapshot(k, detail=False)
    return RotorState(rt.time, float(rt.rotor_speed), tuple(float(v) for v in rt.pitch), snapshots, groups)


class BatchStepper:
    """Batches of steps of the runtime ``rt``; ``overlap``: on a thread of
    their own; ``cost``: the publish cycle's costs ({part: s}), into whose
    "snapshots" the batches' snapshot time goes."""

    def __init__(self, rt, overlap: bool, cost: dict) -> None:
        self.runtime = rt
        self.overlap = overlap
        self._cost = cost
        self.wall = 0.0                    # wall s spent stepping so far
        self.job: Future | None = None     # the batch in flight
        self._ready: RotorState | None = None   # the state the last batch ended at, when that is a slot
        self._last_retry = time.monotonic()
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="stepping")
        # set when a blade's batch enters its compiled loop: the main thread, which holds the GIL while it
        # publishes, waits for that before it starts (else the batch's Python part waits for the publishing)
        self._in_kernel = threading.Event()
        for b in rt.blades:
            b.integrator.entering_kernel = self._in_kernel.set

    def launch(self, t_end: float, slot: float, plan: tuple | None = None) -> None:
        """Start the batch to ``t_end`` (s; ``slot``: the next publish slot,
        ``plan``: its rate groups and detail, ``rotor_state``).  A stalled
        runtime is retried at most every ``RETRY_S`` of wall time."""
        retry = time.monotonic() - self._last_retry > RETRY_S
        if retry:
            self._last_retry = time.monotonic()
        if self.overlap:
            self._in_kernel.clear()
            self.job = self._pool.submit(self._batch, t_end, retry, slot, plan)
            self._in_kernel.wait(0.002)
        else:                                   # on this thread, now: a batch that has ended
            # (the job is set once it has its result: a signal's KeyboardInterrupt raised in the batch
            # leaves none in flight, which closing would wait for in vain)
            result = self._batch(t_end, retry, slot, plan)
            self.job = Future()
            self.job.set_result(result)

    def _batch(self, t_end: float, retry: bool, slot: float, plan: tuple | None) -> tuple:
        """(stepping thread) Step to ``t_end``; at a publish slot take the
        state's snapshots too.  Returns (steps, state or None, wall s,
        snapshot wall s)."""
        w0 = time.monotonic()
        rt = self.runtime
        steps = rt.advance(t_end, max_steps=MAX_BATCH_STEPS, retry=retry)
        state, snap_s = None, 0.0
        if steps and rt.time + 0.5 * rt.dt >= slot:
            w1 = time.perf_counter()
            state = rotor_state(rt, plan)
            snap_s = time.perf_counter() - w1
        return steps, state, time.monotonic() - w0, snap_s

    def collect(self, parts: dict) -> int:
        """The batch in flight, once it has ended (waits for it): its state
        and costs (its wall time into ``parts["stepping"]``); the runtime's
        time is then the batch's end.  Returns its steps."""
        job, self.job = self.job, None
        steps, state, wall, snap_s = job.result()
        self.wall += wall
        parts["stepping"] += wall
        self._cost["snapshots"] += snap_s
        if state is not None:
            self._ready = state
        return steps

    def take_ready(self) -> RotorState | None:
        """The state the last batch took at its end if that is the state now
        (None otherwise), handed over once (only between batches)."""
        ready, self._ready = self._ready, None
        return ready if ready is not None and ready.time == self.runtime.time else None

    def solver_counts(self) -> tuple[int, int]:
        """Factorisations and cut-back steps of all blades so far."""
        blades = self.runtime.blades
        return (sum(b.status.factorizations for b in blades), sum(b.status.cutbacks for b in blades))

    def close(self) -> None:
        """Wait for the batch in flight and stop the stepping thread."""
        try:
            if self.job is not None:
                self.collect({"stepping": 0.0})
        finally:
            self._pool.shutdown(wait=True)
