"""The node's batches of steps (``ros.stepping.BatchStepper``), alone, on a
stand-in runtime that records what it is asked and steps a fixed time step:
references by hand (the batch's end, its steps, the state at a slot)."""
from __future__ import annotations

import threading
from types import SimpleNamespace

import pytest

from bearingless_ros.ros.stepping import MAX_BATCH_STEPS, BatchStepper, rotor_state

DT = 0.001                  # s


class _Runtime:
    """Steps of ``DT`` up to ``t_end`` (at most ``max_steps``); ``fail``:
    raised by the next ``advance`` instead (a signal landing in it)."""

    def __init__(self, n_blades: int = 2) -> None:
        self.time, self.dt, self.n_blades = 0.0, DT, n_blades
        self.blade_indices = tuple(range(n_blades))          # every blade (RotorRuntime.blade_indices)
        self.rotor_speed, self.pitch = 44.5, (0.1, 0.0, 0.0)
        self.blades = [SimpleNamespace(integrator=SimpleNamespace(entering_kernel=None),
                                       status=SimpleNamespace(factorizations=3 * k + 1, cutbacks=k))
                       for k in range(n_blades)]
        self.calls: list = []
        self.threads: list = []
        self.fail: BaseException | None = None

    def advance(self, t_end, max_steps, retry):
        self.calls.append((t_end, max_steps, retry))
        self.threads.append(threading.current_thread().name)
        for b in self.blades:
            if b.integrator.entering_kernel is not None:
                b.integrator.entering_kernel()
        if self.fail is not None:
            raise self.fail
        n = min(max_steps, int(round((t_end - self.time) / DT)))
        self.time += n * DT
        return n

    def snapshot(self, k):
        return ("snapshot", k, self.time)


@pytest.mark.parametrize("overlap", [False, True])
def test_a_batch_steps_to_its_end_and_takes_the_state_at_the_slot(overlap):
    rt = _Runtime()
    cost = {"snapshots": 0.0}
    stepper = BatchStepper(rt, overlap, cost)
    try:
        stepper.launch(0.010, 0.010)             # to the slot at 10 ms: 10 steps of 1 ms
        parts = {"stepping": 0.0}
        assert stepper.collect(parts) == 10
        assert stepper.job is None and rt.time == pytest.approx(0.010, abs=1e-12)
        assert rt.calls[0][:2] == (0.010, MAX_BATCH_STEPS)
        assert parts["stepping"] > 0.0 and stepper.wall == parts["stepping"]
        state = stepper.take_ready()             # taken at the end of the batch, on its thread
        assert state is not None and state.time == rt.time
        assert state.snapshots == [("snapshot", 0, state.time), ("snapshot", 1, state.time)]
        assert state.rotor_speed == 44.5 and state.pitch == (0.1, 0.0, 0.0)
        assert stepper.take_ready() is None      # handed over once
        stepper.launch(0.015, 0.020)             # ends before the next slot: no state taken
        assert stepper.collect({"stepping": 0.0}) == 5
        assert stepper.take_ready() is None
        assert rt.threads[0].startswith("stepping") == overlap
        assert stepper.solver_counts() == (1 + 4, 0 + 1)
    finally:
        stepper.close()


def test_a_signal_in_a_batch_on_the_main_thread_leaves_none_in_flight():
    """A KeyboardInterrupt (the second stop signal) raised while a batch
    steps on the main thread leaves no batch in flight: closing the node
    must not wait for one that never ends (it did: the process hung)."""
    rt = _Runtime()
    stepper = BatchStepper(rt, False, {"snapshots": 0.0})
    rt.fail = KeyboardInterrupt()
    with pytest.raises(KeyboardInterrupt):
        stepper.launch(0.010, 0.010)
    assert stepper.job is None
    closer = threading.Thread(target=stepper.close, daemon=True)
    closer.start()
    closer.join(5.0)
    assert not closer.is_alive(), "closing waited for a batch that never ends"


def test_rotor_state_is_every_blade_now():
    rt = _Runtime(n_blades=3)
    rt.time = 0.25
    s = rotor_state(rt)
    assert (s.time, s.rotor_speed, s.pitch) == (0.25, 44.5, (0.1, 0.0, 0.0))
    assert [snap[1] for snap in s.snapshots] == [0, 1, 2]
