"""The node's publish cycle: every topic of the rotor's state at a publish
slot, and the /diagnostics reports.

A cycle sends the catalogue's output channels of the rotor in their order
(``topics.expand``), each channel's bytes made by its topic's encoder from
the state (``stepping.RotorState``), all stamped with the state's time
(``Pacer.epoch`` + simulated time); the markers go out at their own rate
(``markers_rate``, simulated time).  The bytes go through
``endpoints.Endpoints.publish`` (published and recorded).  No rclpy here.
"""
from __future__ import annotations

import time
from typing import Callable

from .. import codec, topics

__all__ = ["PublishCycle"]


class PublishCycle:
    """The outputs of a rotor node.

    ``endpoints``: the node's ``Endpoints`` (their ``outputs``); ``pacer``:
    its ``Pacer`` (the stamps' epoch); ``dt``: the time step (s);
    ``markers_rate``: Hz of simulated time; ``next_slot(slot, period)``: the
    next slot after ``slot`` on the schedule k * period (``Pacer.next_slot``
    at the node's time); ``cost``: the cycle's costs (``publishing``: s,
    summed); ``status_name``, ``model_name``: the /diagnostics status's name
    and hardware id."""

    def __init__(self, endpoints, *, pacer, dt: float, markers_rate: float,
                 next_slot: Callable[[float, float], float], cost: dict, status_name: str, model_name: str) -> None:
        self._endpoints = endpoints
        # what a cycle sends: every output but /diagnostics (``diagnostics``), which has no encoder
        self._channels = [ch for ch in endpoints.outputs if ch.topic.encode is not None]
        self._pacer = pacer
        self._half_dt = 0.5 * dt
        self._markers_period = 1.0 / markers_rate
        self._next_slot = next_slot
        self._cost = cost
        self._status_name = status_name
        self._model_name = model_name
        self.cycles = 0                  # cycles sent
        self.published_at = None         # the simulated time of the last cycle sent (s)
        self.last_snapshot = None        # the first blade's snapshot in it
        self.next_markers = 0.0          # the markers' next slot (s)

    def send(self, state) -> None:
        """Send (and record) every topic of ``state``."""
        p0 = time.perf_counter()
        self.published_at = state.time
        ns = codec.stamp_ns(self._pacer.epoch + state.time)
        self.cycles += 1
        markers = state.time + self._half_dt >= self.next_markers
        publish = self._endpoints.publish
        for ch in self._channels:       # every topic of the rotor, in the catalogue's order (``topics.expand``)
            if markers or ch.topic.rate is not topics.MARKERS_RATE:
                publish(ch.name, ch.topic.encode(state, ch, ns), ns)
        self.last_snapshot = next(s for s in state.snapshots if s is not None)
        if markers:
            self.next_markers = self._next_slot(self.next_markers, self._markers_period)
        self._cost["publishing"] += time.perf_counter() - p0     # the parts above are inside this span

    def diagnostics(self, t: float, level: str, message: str, values: dict) -> None:
        """/diagnostics: one status of ``level``, ``message`` and ``values``
        (``Diagnostics.report``) stamped at simulated time ``t`` (s); not a
        part of the cycle's costs."""
        ns = codec.stamp_ns(self._pacer.epoch + t)
        self._endpoints.publish(topics.DIAGNOSTICS.name(),
                                codec.diagnostics(self._status_name, self._model_name, level, message, values, ns),
                                ns, cost={"messages": 0.0, "recording": 0.0})
