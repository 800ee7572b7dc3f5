"""The node's pacing (``ros.pacing.Pacer``), alone: a hand-driven wall
clock, /clock and ``pacing`` parameter, and references worked out by hand
from t_target = t_anchor + (wall - wall_anchor) x pacing."""
from __future__ import annotations

import math

import pytest

from bearingless_ros.ros.pacing import Pacer

DT = 0.000392               # s, the node's default time step


class _World:
    """The pacer's surroundings, set by the test: steady wall time (s), the
    ROS clock (s; 0 = no /clock yet), the ``pacing`` parameter."""

    def __init__(self, wall: float = 100.0, pacing: float = 1.0) -> None:
        self.wall = wall
        self.clock = 0.0
        self.pacing = pacing

    def pacer(self, *, use_sim_time: bool = False, epoch: float = 0.0) -> Pacer:
        return Pacer(DT, use_sim_time=use_sim_time, epoch=epoch, ros_time_s=lambda: self.clock,
                     pacing=lambda: self.pacing, monotonic=lambda: self.wall)


def test_the_wall_clock_target_runs_from_the_start_at_the_pacing():
    w = _World(wall=100.0, pacing=0.5)
    p = w.pacer()
    w.wall = 103.0                          # construction is not the start: the first tick is
    p.start()
    assert p.started and p.wall0 == 103.0
    assert p.target_time(0.0) == 0.0
    w.wall = 107.0
    assert p.target_time(0.0) == pytest.approx(2.0, abs=1e-12)        # 4 s x 0.5
    assert p.wall_elapsed() == pytest.approx(4.0, abs=1e-12)
    assert p.real_time_factor(1.0) == pytest.approx(0.25, abs=1e-12)  # 1 s simulated in 4 s


def test_a_pacing_change_goes_on_from_the_target_where_it_was():
    w = _World(wall=0.0, pacing=0.25)
    p = w.pacer()
    p.start()
    p.target_time(0.0)                      # the pacing is read: 0.25 from wall 0
    w.wall = 4.0
    assert p.target_time(0.9) == pytest.approx(1.0, abs=1e-12)
    w.pacing = 1.0                          # raised at wall 4 s: the target goes on from 1.0 s
    assert p.target_time(0.9) == pytest.approx(1.0, abs=1e-12)        # not 4 s x 1.0
    w.wall = 7.0
    assert p.target_time(3.0) == pytest.approx(4.0, abs=1e-12)        # 1.0 + 3 s x 1.0 (not 7.0)
    w.pacing = 0.1                          # lowered at wall 7 s (read at the next tick): from 4.0 s at 0.1
    assert p.target_time(3.0) == pytest.approx(4.0, abs=1e-12)
    w.wall = 9.0
    assert p.target_time(3.9) == pytest.approx(4.2, abs=1e-12)        # 4.0 + 2 s x 0.1 (not 0.9)


def test_as_fast_as_possible_and_back_from_where_the_rotor_is():
    w = _World(wall=10.0, pacing=0.0)
    p = w.pacer()
    p.start()
    assert p.target_time(0.0) == math.inf
    w.wall = 12.0
    assert p.target_time(5.0) == math.inf
    w.pacing = 2.0                          # paced again: from the simulated time reached, 5 s
    assert p.target_time(5.0) == pytest.approx(5.0, abs=1e-12)
    w.wall = 13.5
    assert p.target_time(5.5) == pytest.approx(8.0, abs=1e-12)        # 5 + 1.5 s x 2
    assert p.refresh_target(math.inf, 0.0, 5.5) == math.inf           # an infinite target stays so
    assert p.target_now(5.5, 6.0) == 6.0                              # at most the duration
    assert p.refresh_target(7.0, 0.0, 5.5) == pytest.approx(8.0, abs=1e-12)   # the target now


def test_clock_time_counts_from_the_first_clock():
    w = _World()
    p = w.pacer(use_sim_time=True)
    p.start()
    assert p.target_time(0.0) is None       # no /clock yet
    w.clock = 1700.25
    assert p.target_time(0.0) == 0.0 and p.epoch == 1700.25       # the stamps' epoch is the first /clock
    w.clock = 1700.75
    w.pacing = 5.0                          # ignored with /clock
    assert p.target_time(0.0) == pytest.approx(0.5, abs=1e-9)
    assert p.refresh_target(0.5, 0.0, 0.0) == 0.5                 # /clock's target is not refreshed


def test_slots_land_on_the_schedule_and_restart_after_falling_behind():
    p = _World().pacer()
    # 0.01 s = 25.5 steps: the slots stay at k x 0.01 s, not at whole numbers of steps
    assert p.next_slot(0.01, 0.01, 0.0100) == pytest.approx(0.02, abs=1e-15)
    assert p.next_slot(0.02, 0.01, 0.0200 + 0.4 * DT) == pytest.approx(0.03, abs=1e-15)
    # the next slot is not more than half a step ahead (the rotor is a period behind): from now
    assert p.next_slot(0.02, 0.01, 0.0300 - 0.4 * DT) == pytest.approx(0.0400 - 0.4 * DT, abs=1e-15)
    assert p.next_slot(0.02, 0.01, 0.0300 - 0.6 * DT) == pytest.approx(0.03, abs=1e-15)
    # more than a period behind (t = 0.05 s, slot 0.02 s): from now, no burst of slots
    assert p.next_slot(0.02, 0.01, 0.05) == pytest.approx(0.06, abs=1e-15)


def test_lag_keeps_the_worst_and_when():
    p = _World().pacer()
    assert p.note_lag(1.0, 0.8) == pytest.approx(0.2, abs=1e-15)
    assert (p.max_lag, p.max_lag_at) == (pytest.approx(0.2, abs=1e-15), 0.8)
    assert p.note_lag(2.0, 1.9) == pytest.approx(0.1, abs=1e-15)     # smaller: the worst stays
    assert (p.max_lag, p.max_lag_at) == (pytest.approx(0.2, abs=1e-15), 0.8)
    p.settle_lag(2.0, 1.5)
    assert p.lag == pytest.approx(0.5, abs=1e-15) and p.max_lag_at == 1.5
    p.settle_lag(2.0, 2.1)                  # ahead of the target: no lag
    assert p.lag == 0.0 and p.max_lag == pytest.approx(0.5, abs=1e-15)
