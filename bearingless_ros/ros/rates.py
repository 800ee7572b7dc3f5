"""Which rate groups of the topic catalogue go out at a publish slot
(``topics.RATE_GROUPS``; docs/ros.md, "Rates").

The state group goes out at every publish slot (``publish_rate``); the
detail group (``detail_rate``) and the markers (``markers_rate``) at the
publish slots that reach their own schedules k / rate of simulated time,
the rule the publish slots follow themselves (``Pacer.next_slot``: a slot is
met by the step nearest to it; after falling behind by more than a period a
schedule restarts from the time reached, without a burst).  /diagnostics
has a schedule of its own (``diagnostics.DiagnosticsSchedule``).

A slot's groups are decided once, when its state is taken (the batch that
reaches the slot needs to know whether to take the detail, see
``rotor.Snapshot.detail``), in the order of the slots; asking again for the
same slot gives the same answer.  No ROS here.
"""
from __future__ import annotations

from typing import Callable

from .. import topics

__all__ = ["RateSchedule", "ALWAYS"]

#: the groups of every publish slot
ALWAYS = frozenset({topics.STATE_RATE})


class RateSchedule:
    """The rate groups of each publish slot.

    ``rates``: {group: Hz of simulated time} of the groups with a schedule
    of their own (a rate at or above ``publish_rate`` Hz: every slot);
    ``publish_rate``: Hz; ``dt``: the time step (s); ``next_slot(slot,
    period, t)``: the schedules' rule (``Pacer.next_slot``)."""

    def __init__(self, rates: dict, *, publish_rate: float, dt: float,
                 next_slot: Callable[[float, float, float], float]) -> None:
        self._every = ALWAYS | {g for g, hz in rates.items() if hz >= publish_rate}
        self._periods = {g: 1.0 / hz for g, hz in rates.items() if hz < publish_rate}
        self._next = dict.fromkeys(self._periods, 0.0)     # each group's next slot (simulated s)
        self._half_dt = 0.5 * dt
        self._next_slot = next_slot
        self._decided: list[tuple[float, frozenset]] = []   # the last slots decided: (s, groups)

    def groups_at(self, t: float) -> frozenset:
        """The groups that go out with the state at simulated time ``t`` (s),
        the first time it is asked for that slot (a time within half a step
        of it); the schedules move on past it."""
        for when, groups in self._decided:
            if abs(t - when) <= self._half_dt:
                return groups
        due = set(self._every)
        for g, period in self._periods.items():
            if t + self._half_dt >= self._next[g]:
                due.add(g)
                self._next[g] = self._next_slot(self._next[g], period, t)
        groups = frozenset(due)
        # two slots are enough: a batch is launched for the next slot before the state of this one goes out
        self._decided = [(t, groups)] + self._decided[:1]
        return groups
