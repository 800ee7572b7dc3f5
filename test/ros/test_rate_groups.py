"""Rate groups of the node's outputs (issue 27, part 2), without rclpy: the
catalogue's groups, the slot schedule (``ros.rates.RateSchedule``), the
``detail_rate`` check, the publish cycle's rule "not listened to, not
recorded: not encoded" on a stand-in for the endpoints, and snapshots
without the detail that equal the full ones bit for bit.

References by hand: the issue's list of the groups; the slots k / rate of
simulated time (docs/ros.md, Rates)."""
from __future__ import annotations

import numpy as np
import pytest

from testkit import ROOT

from bearingless_ros import topics
from bearingless_ros.ros.parameters import _check_detail_rate, default_detail_rate
from bearingless_ros.ros.publishing import PublishCycle
from bearingless_ros.ros.rates import RateSchedule
from bearingless_ros.ros.stepping import rotor_state

PITCH = ROOT / "test" / "data" / "small_rotor_pitch.yaml"
DT = 0.001                       # s


def _next_slot(slot, period, t):
    """``Pacer.next_slot`` written out: the next k * period, restarted from t after falling behind."""
    slot += period
    return t + period if slot <= t + 0.5 * DT else slot


def test_each_topic_is_in_the_group_the_issue_lists():
    """state: poses, clevis and hub wrenches (and the rotor speed and /clock, which a stack steers or
    clocks by); detail: section loads, dampers, pitch links, aerodynamics, swashplate."""
    state = {"poses", "clevis", "hub", "hub_total", "hub_rotor_speed", "clock"}      # hub_total: a split rotor's sum
    detail = {"section_loads", "pitch_link", "damper_wrench", "damper", "aero", "inflow", "aero_rotor",
              "hub_swashplate"}
    got = {g: {t.key for t in topics.OUTPUTS if t.rate is g} for g in topics.RATE_GROUPS}
    assert got[topics.STATE_RATE] == state
    assert got[topics.DETAIL_RATE] == detail
    assert got[topics.MARKERS_RATE] == {"markers"} and got[topics.DIAGNOSTICS_RATE] == {"diagnostics"}
    assert (topics.DETAIL_RATE.parameter, topics.DETAIL_RATE.default_hz) == ("detail_rate", 10.0)
    assert (topics.STATE_RATE.parameter, topics.STATE_RATE.default_hz) == ("publish_rate", 100.0)


def _slots(schedule, times):
    return [schedule.groups_at(t) for t in times]


def test_the_detail_and_markers_go_out_on_their_own_slots():
    """publish_rate 100 Hz, detail_rate 10 Hz, markers_rate 20 Hz over 1 s of publish slots (the times
    the steps reach, off by rounding): state at each of the 101 slots, detail at t = 0, 0.1, ... 1.0
    (11), markers at every fifth slot (21)."""
    sched = RateSchedule({topics.DETAIL_RATE: 10.0, topics.MARKERS_RATE: 20.0}, publish_rate=100.0, dt=DT,
                         next_slot=_next_slot)
    times = [k * 0.01 + (1e-13 if k % 3 else -1e-13) for k in range(101)]
    groups = _slots(sched, times)
    assert all(topics.STATE_RATE in g for g in groups)
    assert [k for k, g in enumerate(groups) if topics.DETAIL_RATE in g] == list(range(0, 101, 10))
    assert [k for k, g in enumerate(groups) if topics.MARKERS_RATE in g] == list(range(0, 101, 5))


def test_a_slot_asked_again_gets_the_same_groups():
    """A batch asks for its slot when it is launched; the node asks again for the same slot when the
    batch did not take the state (its end before the slot): same answer, the schedule not moved on.
    The slot before it, asked after (the batch for the next slot is launched before this slot's state
    goes out), too."""
    sched = RateSchedule({topics.DETAIL_RATE: 10.0}, publish_rate=100.0, dt=DT, next_slot=_next_slot)
    first = sched.groups_at(0.0)
    assert topics.DETAIL_RATE in first
    assert sched.groups_at(0.0004) is first                  # within half a step: the same slot
    nxt = sched.groups_at(0.01)
    assert topics.DETAIL_RATE not in nxt
    assert sched.groups_at(0.0) is first and sched.groups_at(0.01) is nxt
    for k in range(2, 10):
        assert topics.DETAIL_RATE not in sched.groups_at(0.01 * k)
    assert topics.DETAIL_RATE in sched.groups_at(0.1)


def test_behind_the_schedule_restarts_without_a_burst():
    """After the slots 0.01 .. 0.29 were skipped (a stall), the detail goes out at the first slot
    reached (0.3) and then every 0.1 s from there, not at every slot until it has caught up."""
    sched = RateSchedule({topics.DETAIL_RATE: 10.0}, publish_rate=100.0, dt=DT, next_slot=_next_slot)
    sched.groups_at(0.0)
    times = [0.3 + 0.01 * k for k in range(21)]
    due = [round(t, 6) for t, g in zip(times, _slots(sched, times)) if topics.DETAIL_RATE in g]
    assert due == [0.3, 0.4, 0.5]


def test_a_rate_at_or_above_publish_rate_is_every_slot():
    sched = RateSchedule({topics.DETAIL_RATE: 100.0, topics.MARKERS_RATE: 1000.0}, publish_rate=100.0, dt=DT,
                         next_slot=_next_slot)
    assert all({topics.DETAIL_RATE, topics.MARKERS_RATE} <= g for g in _slots(sched, [0.01 * k for k in range(30)]))


@pytest.mark.parametrize("detail, publish, ok", [
    (10.0, 100.0, True), (20.0, 100.0, True), (25.0, 100.0, True), (50.0, 100.0, True), (100.0, 100.0, True),
    (200.0, 100.0, True), (10.0, 1000.0, True), (0.1, 1000.0, True), (30.0, 100.0, False), (40.0, 100.0, False),
    (10.0, 25.0, False), (10.0, 15.0, False)])
def test_detail_rate_must_divide_publish_rate(detail, publish, ok):
    if ok:
        _check_detail_rate(detail, publish)
        return
    with pytest.raises(ValueError) as exc:
        _check_detail_rate(detail, publish)
    msg = str(exc.value)
    assert "\n" not in msg and f"detail_rate {detail:g} Hz must divide publish_rate {publish:g} Hz" in msg


@pytest.mark.parametrize("publish, want", [(100.0, 10.0), (1000.0, 10.0), (25.0, 25.0 / 3), (15.0, 7.5),
                                           (10.0, 10.0), (5.0, 5.0), (0.1, 0.1), (30.0, 10.0)])
def test_the_default_detail_rate_divides_any_publish_rate(publish, want):
    """``detail_rate`` 0 (the default): the largest publish_rate / n at or
    below 10 Hz, which the check accepts."""
    got = default_detail_rate(publish)
    assert got == pytest.approx(want, rel=1e-12)
    _check_detail_rate(got, publish)


# ----------------------------------------------------------------------- the publish cycle
class _Endpoints:
    """What ``PublishCycle`` uses of ``endpoints.Endpoints``: the outputs, which have a subscriber,
    the recorder, and the messages published (name, sent to DDS)."""

    def __init__(self, outputs, heard=(), recorder=None):
        self.outputs = outputs
        self.recorder = recorder
        self.heard = {ch.name: ch.name in heard for ch in outputs}
        self.sent: list = []

    def listened(self):
        return self.heard

    def publish(self, name, data, ns, cost=None, send=True):
        assert isinstance(data, bytes) and data
        self.sent.append((name, send))


@pytest.fixture(scope="module")
def pitch_rotor():
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.rotor import RotorRuntime
    rt = RotorRuntime.from_config(load_config(PITCH), DT, initial_speed=20.0)
    rt.command_pitch(0.05, 0.01, -0.02)
    rt.advance(0.02)
    return rt


def _cycle(rt, endpoints, detail_rate=10.0):
    return PublishCycle(endpoints, pacer=type("P", (), {"epoch": 0.0})(), dt=DT, publish_rate=100.0,
                        detail_rate=detail_rate, markers_rate=10.0, next_slot=_next_slot,
                        cost={"publishing": 0.0}, status_name="n: solver", model_name="m")


def _outputs(rt):
    layout = topics.RotorLayout.of(rt.system, rt.n_blades)
    return topics.expand(layout, topics.OUTPUTS)


def test_only_what_is_listened_to_or_recorded_is_encoded(pitch_rotor):
    """Two blades with pitch links, publish 100 Hz, detail 10 Hz.  Listened to: blade 1's blade poses and
    its pitch link.  At t = 0 (every group due) those two go out and every other topic with an encoder
    is counted as skipped; at the next slot (state only) the poses alone, the pitch link not being due;
    with a recorder every due topic is encoded and recorded, only the listened ones handed to DDS."""
    rt = pitch_rotor
    outs = [ch for ch in _outputs(rt) if ch.topic.encode is not None]
    poses, link = "blade_1/beams/blade/poses", "blade_1/pitch_link/pitch_link/wrench"
    assert {poses, link} <= {ch.name for ch in outs}
    ep = _Endpoints(outs, heard={poses, link})
    cyc = _cycle(rt, ep)
    plan = cyc.plan(0.0)
    assert plan[1] is True                              # a detail topic is listened to: take the detail
    cyc.send(rotor_state(rt, plan))
    assert ep.sent == [(poses, True), (link, True)]
    assert cyc.skipped == len(outs) - 2
    state_only = [ch for ch in outs if ch.topic.rate is topics.STATE_RATE]
    plan = cyc.plan(0.01)
    assert plan[1] is False and topics.DETAIL_RATE not in plan[0]
    cyc.send(rotor_state(rt, plan))
    assert ep.sent[2:] == [(poses, True)]
    assert cyc.skipped == len(outs) - 2 + len(state_only) - 1

    rec = _Endpoints(outs, heard={poses}, recorder=object())
    cyc = _cycle(rt, rec)
    cyc.send(rotor_state(rt, cyc.plan(0.0)))
    assert rec.sent == [(ch.name, ch.name == poses) for ch in outs] and cyc.skipped == 0
    cyc.send(rotor_state(rt, cyc.plan(0.01)))
    assert rec.sent[len(outs):] == [(ch.name, ch.name == poses) for ch in state_only]


def test_no_detail_listened_to_takes_no_detail(pitch_rotor):
    """The detail group due, but none of its topics listened to and no recording: the state's
    snapshots leave the detail out, and a detail topic listened to only once the state was taken is
    skipped in that cycle (it goes out from the next detail slot)."""
    rt = pitch_rotor
    outs = [ch for ch in _outputs(rt) if ch.topic.encode is not None]
    ep = _Endpoints(outs, heard={"blade_0/beams/blade/poses"})
    cyc = _cycle(rt, ep)
    groups, detail = cyc.plan(0.0)
    assert topics.DETAIL_RATE in groups and detail is False
    state = rotor_state(rt, (groups, detail))
    assert not any(s.detail for s in state.snapshots) and state.snapshots[0].pitch_links == {}
    ep.heard["blade_0/pitch_link/pitch_link/wrench"] = True
    cyc.send(state)
    assert ep.sent == [("blade_0/beams/blade/poses", True)] and cyc.skipped == len(outs) - 1


def _same(a, b, path="snapshot"):
    """a and b equal bit for bit (arrays, numbers, dataclasses and dicts of them)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same(a[k], b[k], f"{path}[{k!r}]")
    elif hasattr(a, "__dataclass_fields__"):
        for k in a.__dataclass_fields__:
            _same(getattr(a, k), getattr(b, k), f"{path}.{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.array_equal(np.asarray(a), np.asarray(b)) and np.asarray(a).dtype == np.asarray(b).dtype, path
    else:
        assert a == b, path


def test_a_snapshot_without_the_detail_is_the_full_one_less_the_detail(pitch_rotor):
    """Blade 1 at psi = pi (turned into rotor_hub) and blade 0: beams, clevis and hub loads without the
    detail equal the full snapshot's bit for bit; pitch links, dampers and air loads are left out."""
    rt = pitch_rotor
    for k in range(rt.n_blades):
        full, lean = rt.snapshot(k), rt.snapshot(k, detail=False)
        assert full.detail and not lean.detail and full.pitch_links and lean.pitch_links == {}
        assert lean.dampers == {} and lean.aero is None
        for name in ("time", "rotor_speed", "blade", "azimuth", "beams", "clevis", "hub"):
            _same(getattr(lean, name), getattr(full, name), f"blade {k}.{name}")
