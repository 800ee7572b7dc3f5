"""The flood budget of the node's input intake (``ros.intake.FloodBudget``),
alone: a hand-driven wall clock and pacing, references by hand from
docs/ros.md (``input_budget``): unlimited unless, over the last half second,
taking inputs used more than the budget's share of the wall time *and* the
node is more than a publish period behind its target; then the share of a
publish period, in wall time at the pacing."""
from __future__ import annotations

import math

import pytest

from bearingless_ros.ros.intake import FloodBudget
from bearingless_ros.ros.pacing import Pacer

PERIOD = 0.01               # s, a publish period at 100 Hz


class _World:
    def __init__(self, pacing: float = 1.0) -> None:
        self.wall = 0.0
        self.clock = 0.0
        self.pacing = pacing

    def parts(self, share: float = 0.5, use_sim_time: bool = False) -> tuple[Pacer, FloodBudget]:
        pacer = Pacer(0.001, use_sim_time=use_sim_time, epoch=0.0, ros_time_s=lambda: self.clock,
                      pacing=lambda: self.pacing, monotonic=lambda: self.wall)
        pacer.start()
        return pacer, FloodBudget(share, pacer, monotonic=lambda: self.wall)


def test_a_flood_behind_the_pacing_gets_a_share_of_a_period():
    w = _World(pacing=0.5)
    pacer, flood = w.parts(share=0.5)
    w.wall = 2.0                                  # target 1.0 s at pacing 0.5; the rotor at 0.5 s: behind
    flood.spent(1.2)                              # 1.2 s of the 2 s window taking inputs: 60 % > 50 %
    assert flood.limit(1.0, PERIOD, 0.5) == pytest.approx(0.5 * PERIOD / 0.5, rel=1e-12)   # 10 ms of wall
    assert flood.between_ticks(0.5, PERIOD) == pytest.approx(0.01, rel=1e-12)


def test_a_burst_or_a_node_on_time_takes_everything():
    w = _World()
    pacer, flood = w.parts(share=0.5)
    w.wall = 1.0
    flood.spent(0.4)                              # 40 % of the window: a burst, not a flood
    assert flood.limit(1.0, PERIOD, 0.5) == math.inf
    w.wall = 2.0
    flood.spent(0.9)                              # 90 % of the next window: a flood ...
    assert flood.limit(2.0, PERIOD, 1.995) == math.inf      # ... but 5 ms behind, less than a period
    assert flood.limit(math.inf, PERIOD, 0.0) == math.inf   # as fast as possible: no target to keep
    assert flood.limit(2.0, PERIOD, 0.5) == pytest.approx(0.5 * PERIOD, rel=1e-12)


def test_the_share_is_measured_over_half_a_second_windows():
    w = _World()
    pacer, flood = w.parts(share=0.5)
    flood.spent(0.3)
    w.wall = 0.4                                  # the window is not over: the share before (0) counts
    assert flood.limit(0.4, PERIOD, 0.0) == math.inf
    w.wall = 0.5                                  # 0.3 of 0.5 s = 60 %
    assert flood.limit(0.5, PERIOD, 0.0) == pytest.approx(0.5 * PERIOD, rel=1e-12)
    w.wall = 1.0                                  # nothing taken in the next window: 0 %
    assert flood.limit(1.0, PERIOD, 0.0) == math.inf
    flood.spent(0.4)
    w.wall = 1.5                                  # 0.4 of this window's 0.5 s: 80 % (not 0.7 of 1.5 s)
    assert flood.limit(1.5, PERIOD, 0.0) == pytest.approx(0.5 * PERIOD, rel=1e-12)


def test_clock_driven_runs_have_no_budget():
    w = _World()
    pacer, flood = w.parts(share=0.5, use_sim_time=True)
    w.clock = 100.0
    assert pacer.target_time(0.0) == 0.0          # the first /clock
    w.clock, w.wall = 105.0, 1.0                  # 5 s behind /clock, a flood: still everything
    flood.spent(1.0)
    assert flood.limit(5.0, PERIOD, 0.0) == math.inf
