"""The node's input handlers (``ros.inputs.InputHandlers``), alone, on a
stand-in runtime that records what it is asked: each input channel of a
two-blade rotor reaches its runtime call with the decoded values, bytes
that are not the topic's type are counted as ``malformed`` and not to be
recorded, and a runtime's refusal is counted by its reason.  References by
hand (the values encoded by ``codec``).  No ROS process."""
from __future__ import annotations

import numpy as np

from bearingless_ros import codec, topics
from bearingless_ros.ros.input_counts import InputCounts
from bearingless_ros.ros.inputs import InputHandlers
from bearingless_ros.rotor import InputError


class _Runtime:
    """Records every input call; ``refuse``: the reason it raises for a load."""

    def __init__(self) -> None:
        self.calls: list = []
        self.refuse: str | None = None

    def command_rotor_speed(self, value):
        self.calls.append(("rotor_speed", value))

    def command_pitch(self, th0, th1c, th1s):
        self.calls.append(("pitch", th0, th1c, th1s))

    def set_hub_twist(self, lin, ang, frame):
        self.calls.append(("twist", tuple(lin), tuple(ang), frame))

    def set_hub_accel(self, lin, ang, frame):
        self.calls.append(("accel", tuple(lin), tuple(ang), frame))

    def set_load(self, frame, f, m, blade):
        if self.refuse:
            raise InputError(f"refused: {self.refuse}", self.refuse)
        self.calls.append(("load", frame, tuple(f), tuple(m), blade))

    def set_airloads(self, beam, s, f, m, frame, blade):
        self.calls.append(("airloads", beam, len(s), frame, blade))


def _inputs():
    layout = topics.RotorLayout(blades=2, beams=(topics.Element("fb"), topics.Element("bl")))
    return {ch.name: ch for ch in topics.expand(layout, topics.INPUTS)}


def _handlers():
    rt, warned = _Runtime(), []
    counts = InputCounts(warned.append)
    return rt, counts, InputHandlers(rt, counts), warned


def test_each_input_channel_reaches_its_runtime_call():
    rt, counts, h, _ = _handlers()
    chans = _inputs()
    assert h.for_channel(chans["rotor_speed"])(codec.float64(44.5))
    assert h.for_channel(chans["swashplate"])(codec.vector3_stamped(0, "rotor_hub", (0.1, 0.02, -0.03)))
    assert h.for_channel(chans["hub/twist"])(codec.twist_stamped(0, "rotor_shaft", (1.0, 0, 0), (0, 0, 0.5)))
    assert h.for_channel(chans["hub/accel"])(codec.accel_stamped(0, "rotor_shaft", (0, 2.0, 0), (0, 0, 0)))
    assert h.for_channel(chans["blade_1/load"])(codec.wrench_stamped(0, "blade/tip", (0, 0, 150.0), (0, 0, 0)))
    assert rt.calls == [("rotor_speed", 44.5), ("pitch", 0.1, 0.02, -0.03),
                        ("twist", (1.0, 0.0, 0.0), (0.0, 0.0, 0.5), "rotor_shaft"),
                        ("accel", (0.0, 2.0, 0.0), (0.0, 0.0, 0.0), "rotor_shaft"),
                        ("load", "blade/tip", (0.0, 0.0, 150.0), (0.0, 0.0, 0.0), 1)]
    assert counts.received == {"load": 1, "rotor_speed": 1, "swashplate": 1, "hub_twist": 1, "hub_accel": 1,
                               "airloads": 0}
    assert not any(counts.at_arrival.values())


def test_bytes_that_are_not_the_type_are_malformed_and_not_recorded():
    rt, counts, h, warned = _handlers()
    chans = _inputs()
    assert not h.for_channel(chans["blade_0/load"])(b"\x00\x01\x00\x00nonsense")
    assert not h.for_channel(chans["rotor_speed"])(b"")
    assert rt.calls == []
    assert counts.at_arrival[("load", "malformed")] == 1 and counts.at_arrival[("rotor_speed", "malformed")] == 1
    assert len(warned) == 2 and warned[0].startswith("rejected load (malformed)")


def test_a_refused_input_is_counted_by_its_reason_and_recorded():
    rt, counts, h, _ = _handlers()
    rt.refuse = "non_finite"
    assert h.for_channel(_inputs()["blade_0/load"])(codec.wrench_stamped(0, "blade/tip", (0, 0, 1.0), (0, 0, 0)))
    assert counts.at_arrival[("load", "non_finite")] == 1 and rt.calls == []


def test_an_airload_table_goes_to_its_beam_and_blade():
    """A section-load cloud has every airload field (float64, count 1; more fields are allowed)."""
    rt, counts, h, _ = _handlers()
    table = np.zeros((3, len(codec.SECTION_FIELDS)))
    table[:, codec.SECTION_FIELDS.index("s")] = (0.0, 0.5, 1.0)
    table[:, codec.SECTION_FIELDS.index("fz")] = 10.0
    assert h.for_channel(_inputs()["blade_1/beams/bl/airloads"])(codec.section_loads(0, "bl/section", table))
    assert rt.calls == [("airloads", "bl", 3, "bl/section", 1)]
    assert counts.received["airloads"] == 1 and not any(counts.at_arrival.values())
