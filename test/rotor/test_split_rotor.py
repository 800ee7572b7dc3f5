"""One rotor across processes (issue 27, item 4): a runtime of a subset of
the rotor's blades (``RotorRuntime(blades=...)``).

Reference: the same rotor stepped whole in one runtime.  With the hub
motion prescribed (here a body rate and a hub acceleration set before the
first step, the same in every runtime) nothing couples the blades, so blade
k of a subset must step exactly as blade k of the whole rotor: poses and
clevis loads equal to 1e-12 (relative to each quantity's magnitude; in fact
bit for bit).  The blades carry different loads, so that a subset that
stepped another blade's state would fail.
"""
from __future__ import annotations

import numpy as np
import pytest

from bearingless_ros.configuration.model_config import load_config
from bearingless_ros.rotor import InputError, RotorRuntime
from bearingless_ros.rotor.arrangement import blade_set

from testkit import ROOT

FOUR = ROOT / "test" / "data" / "small_rotor_4.yaml"
DT = 1e-3
TOL = 1e-12


def _runtime(blades=None) -> RotorRuntime:
    rt = RotorRuntime.from_config(load_config(FOUR), DT, initial_speed=20.0, blades=blades)
    rt.set_hub_twist((0.0, 0.0, 0.0), (0.05, -0.03, 0.0))
    rt.set_hub_accel((1.0, 0.5, -2.0), (0.2, 0.1, 0.0))
    rt.command_rotor_speed(22.0)
    for k in rt.blade_indices:               # a different tip load on each blade
        rt.set_load("blade/tip", (0.0, 0.0, 10.0 * k), (0.0, 0.0, 0.0), blade=k)
    return rt


def _close(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-30))


def test_blade_subsets_step_as_the_whole_rotor():
    whole = _runtime()
    parts = [_runtime((0, 1)), _runtime([3, 2])]
    assert parts[1].blade_indices == (2, 3) and parts[1].n_blades == 4
    assert [b.azimuth for b in parts[1].blades] == [whole.blades[2].azimuth, whole.blades[3].azimuth]
    for t in (0.05, 0.1, 0.15):             # several batches
        whole.advance(t)
        for p in parts:
            p.advance(t)
        for p in parts:
            assert p.time == whole.time
            for k in p.blade_indices:
                a, b = p.snapshot(k), whole.snapshot(k)
                for name, beam in b.beams.items():
                    assert _close(a.beams[name].points, beam.points) <= TOL, (k, name)
                    assert _close(a.beams[name].orientations, beam.orientations) <= TOL, (k, name)
                for group, loads in b.clevis.items():
                    for name, ld in loads.items():
                        got = a.clevis[group][name]
                        assert _close(got.force, ld.force) <= TOL and _close(got.moment, ld.moment) <= TOL
    # the blades differ (their loads do): a subset that stepped another blade's state would fail above
    tips = [whole.snapshot(k).beams["blade"].displacements[-1, 2] for k in range(4)]
    assert min(abs(a - b) for i, a in enumerate(tips) for b in tips[i + 1:]) > 1e-4
    for rt in (whole, *parts):
        rt.close()


def test_a_blade_of_another_subset_is_refused_and_counted():
    rt = _runtime((2, 3))
    with pytest.raises(InputError, match=r"blade 0 is not stepped here; this runtime steps blades \[2, 3\] of "
                                         r"the rotor's 0..3"):
        rt.set_load("blade/tip", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), blade=0)
    with pytest.raises(InputError, match="not stepped here"):
        rt.snapshot(1)
    assert rt.status.rejected_inputs == 1
    assert rt.blade_prefix(3) == "blade_3/"
    rt.close()


@pytest.mark.parametrize("blades, message", [
    ([], "no blades given; the rotor has blades 0..3"),
    ([0, 4], "blade 4 is not one of the rotor's blades 0..3"),
    ([-1], "blade -1 is not one of the rotor's blades 0..3"),
    ([1, 1], "blade 1 is given twice"),
    ([True], "blade True is not one of"),
    ([0.0], "blade 0.0 is not one of"),
])
def test_bad_blade_sets_are_refused_in_one_line(blades, message):
    with pytest.raises(ValueError) as e:
        blade_set(blades, 4)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match=message.split(";")[0]):
        RotorRuntime.from_config(load_config(FOUR), DT, blades=blades)


def test_a_rotor_inflow_refuses_a_subset(tmp_path):
    """``inflow_coupling: rotor`` couples every blade: a subset cannot hold it (one line)."""
    p = tmp_path / "air.yaml"
    p.write_text(f"extends: {ROOT / 'config' / 'bo105_rotor.yaml'}\naerodynamics:\n  inflow_coupling: rotor\n")
    with pytest.raises(ValueError, match=r"inflow_coupling rotor couples every blade's inflow, so blades \[0, 1\] "
                                         r"of 4 cannot be stepped apart"):
        RotorRuntime.from_config(load_config(p), 3.92e-4, initial_speed=44.5, blades=[0, 1])


# ------------------------------------------------------------------ the rotor-level sums from one place
def _decoded(encode, state, ch):
    from bearingless_ros import codec
    return codec.read_wrench_stamped(encode(state, ch, 7))


def test_rotor_sums_equal_the_whole_rotor_node():
    """``ros.rotor_sums.RotorSums`` fed each blade's published ``aero/wrench`` and ``hub/<beam>/wrench``
    (their bytes, as a node of a split rotor sends them) gives the whole rotor's ``aero/rotor`` (1e-12
    relative) and the hub reactions about the hub centre: the reference is numpy's sum over the
    snapshots' reactions with each beam's root taken from the solved pose (force 1e-12; moment 1e-9: the
    solved root is off the clamped point by the joint's Newton residual, ~1e-11 m, times 19 kN)."""
    pytest.importorskip("rclpy")
    from bearingless_ros import codec, topics
    from bearingless_ros.ros.rotor_sums import RotorSums, hub_roots
    from bearingless_ros.ros.stepping import rotor_state

    rt = RotorRuntime.from_config(load_config(ROOT / "config" / "bo105_rotor.yaml"), 3.92e-4, initial_speed=44.506)
    rt.set_load("blade/tip", (0.0, 0.0, 300.0), (0.0, 0.0, 0.0), blade=1)
    rt.advance(0.01)
    state = rotor_state(rt)
    layout = topics.RotorLayout.of(rt.system, 4, rotor_sums=True)
    hub = topics.expand(layout, (topics.HUB_WRENCH,))
    aero = topics.expand(layout, (topics.AERO_WRENCH,))
    sums = RotorSums(hub, hub_roots(rt.system, 4), aero, nb=rt.system.aerodynamics.blades)
    sums.rotor_speed = codec.read_float64(topics.HUB_ROTOR_SPEED.encode(state, None, 7))
    outs = []
    for ch in aero + hub:
        stamp, _, f, m = _decoded(ch.topic.encode, state, ch)
        outs.append(sums.add(ch.name, stamp, f, m))
    # each sum once its kind's last blade message is in, not before
    assert all(o == (None, None) for o in outs[:len(aero) - 1] + outs[len(aero):-1])
    assert outs[len(aero) - 1][0] is None and outs[-1][1] is None
    rotor, (force, moment) = outs[len(aero) - 1][1], outs[-1][0]
    whole = topics.expand(topics.RotorLayout.of(rt.system, 4), (topics.AERO_ROTOR,))[0]
    ref = codec.read_vector3_stamped(whole.topic.encode(state, whole, 7))[2]
    assert _close(rotor, ref) <= 1e-12
    ref_f, ref_m = np.zeros(3), np.zeros(3)
    for k in range(4):
        snap = rt.snapshot(k)
        for beam, ld in snap.hub.items():
            root = snap.beams[beam].points[0]
            ref_f += ld.force
            ref_m += ld.moment + np.cross(root, ld.force)
    assert _close(force, ref_f) <= 1e-12 and _close(moment, ref_m) <= 1e-9
    assert abs(force[2]) > 1e3                         # the blades' centrifugal and air loads reach the hub
    assert sums.published == 1 and sums.published_aero == 1 and sums.dropped == 0
    rt.close()
