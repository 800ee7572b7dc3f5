"""The node's publish cycle: the topics of the rotor's state at a publish
slot, and the /diagnostics reports.

A cycle sends the catalogue's output channels of the rotor in their order
(``topics.expand``) whose rate group is due at the slot (``rates``: the
state group at every slot, the detail group at ``detail_rate``, the
markers at ``markers_rate``, simulated time), each channel's bytes made by
its topic's encoder from the state (``stepping.RotorState``), all stamped
with the state's time (``Pacer.epoch`` + simulated time).  A channel that
no subscriber listens to is not encoded unless the node records
(``skipped``, on /diagnostics as ``skipped_unsubscribed``); one recorded
but not listened to is recorded without being handed to DDS.  The bytes go
through ``endpoints.Endpoints.publish``.  No rclpy here.
"""
from __future__ import annotations

import time
from typing import Callable

from .. import codec, topics
from .rates import RateSchedule

__all__ = ["PublishCycle"]


class PublishCycle:
    """The outputs of a rotor node.

    ``endpoints``: the node's ``Endpoints`` (their ``outputs``); ``pacer``:
    its ``Pacer`` (the stamps' epoch); ``dt``: the time step (s);
    ``publish_rate``, ``detail_rate``, ``markers_rate``: Hz of simulated
    time; ``next_slot(slot, period, t)``: the next slot after ``slot`` on
    the schedule k * period (``Pacer.next_slot``); ``cost``: the cycle's
    costs (``publishing``: s, summed); ``status_name``, ``model_name``: the
    /diagnostics status's name and hardware id."""

    def __init__(self, endpoints, *, pacer, dt: float, publish_rate: float, detail_rate: float, markers_rate: float,
                 next_slot: Callable[[float, float, float], float], cost: dict, status_name: str,
                 model_name: str) -> None:
        self._endpoints = endpoints
        # what a cycle sends: every output but /diagnostics (``diagnostics``), which has no encoder
        self._channels = [ch for ch in endpoints.outputs if ch.topic.encode is not None]
        self._detail_names = [ch.name for ch in self._channels if ch.topic.rate is topics.DETAIL_RATE]
        self._pacer = pacer
        self.schedule = RateSchedule({topics.DETAIL_RATE: detail_rate, topics.MARKERS_RATE: markers_rate},
                                     publish_rate=publish_rate, dt=dt, next_slot=next_slot)
        self._cost = cost
        self._status_name = status_name
        self._model_name = model_name
        self.cycles = 0                  # cycles sent
        self.skipped = 0                 # messages of due topics not encoded: no subscriber, not recorded
        self.published_at = None         # the simulated time of the last cycle sent (s)
        self.last_snapshot = None        # the first blade's snapshot in it

    def plan(self, t: float) -> tuple[frozenset, bool]:
        """The rate groups of the slot at simulated time ``t`` (s;
        ``RateSchedule.groups_at``) and whether its state must carry the
        detail (``rotor.Snapshot.detail``): the detail group is due and a
        detail topic is recorded or listened to."""
        groups = self.schedule.groups_at(t)
        if topics.DETAIL_RATE not in groups or not self._detail_names:
            return groups, False
        if self._endpoints.recorder is not None:
            return groups, True
        heard = self._endpoints.listened()
        return groups, any(heard[name] for name in self._detail_names)

    def send(self, state) -> None:
        """Send (and record) the topics of ``state`` that are due
        (``state.groups``, decided when it was taken; None: ``plan``)."""
        p0 = time.perf_counter()
        self.published_at = state.time
        ns = codec.stamp_ns(self._pacer.epoch + state.time)
        self.cycles += 1
        groups = state.groups if state.groups is not None else self.plan(state.time)[0]
        detail = all(s.detail for s in state.snapshots if s is not None)     # (None: another process's blade)
        recorded = self._endpoints.recorder is not None
        heard = self._endpoints.listened()
        publish = self._endpoints.publish
        for ch in self._channels:       # every topic of the rotor, in the catalogue's order (``topics.expand``)
            group = ch.topic.rate
            if group not in groups:
                continue
            listened = heard[ch.name]
            # (a detail topic first listened to after the state was taken goes out from the next detail slot)
            if not (listened or recorded) or (group is topics.DETAIL_RATE and not detail):
                self.skipped += 1
                continue
            publish(ch.name, ch.topic.encode(state, ch, ns), ns, send=listened)
        self.last_snapshot = next(s for s in state.snapshots if s is not None)
        self._cost["publishing"] += time.perf_counter() - p0     # the parts above are inside this span

    def diagnostics(self, t: float, level: str, message: str, values: dict) -> None:
        """/diagnostics: one status of ``level``, ``message`` and ``values``
        (``Diagnostics.report``) stamped at simulated time ``t`` (s); not a
        part of the cycle's costs."""
        ns = codec.stamp_ns(self._pacer.epoch + t)
        self._endpoints.publish(topics.DIAGNOSTICS.name(),
                                codec.diagnostics(self._status_name, self._model_name, level, message, values, ns),
                                ns, cost={"messages": 0.0, "recording": 0.0})
