"""Point loads over the load topic (and ``RotorRuntime.set_load``) on targets
where the model file has its own point load: the input is added to the model
file's load of the same target (same node, same kind: follower or dead),
never replacing it; a newer input replaces only the previous input.

Reference: the model file with its loads changed to the sums (built here
from the YAML, no ``set_load``), integrated through ``Integrator`` from the
runtime's (the node's) own steady start, with the loads of the start (the
original file's) going linearly to the sums over the first step, as an
input's do.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.results import beam_results, clevis_loads, hub_reactions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.system import Inputs
from bearingless_ros.rotor import RotorRuntime, Snapshot

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
DT = 1e-3

# the model file's loads on the blade: SMALL's dead 20 N at the tip, and a follower load on node 3 added here
FILE_NODE3 = ((0.0, 4.0, 10.0), (2.0, 0.0, 0.0))
# the inputs on those two targets (the tip's after a first one that it supersedes)
TIP_FIRST = ((0.0, 0.0, 1000.0), (0.0, 0.0, 0.0))
TIP = ((0.0, 8.0, 40.0), (0.0, 0.0, 3.0))
NODE3 = ((0.0, -2.0, 6.0), (1.0, 0.0, 0.0))
# their sums, by hand (exact in binary): the twin file's loads
SUM_TIP = ((0.0, 8.0, 60.0), (0.0, 0.0, 3.0))
SUM_NODE3 = ((0.0, 2.0, 16.0), (3.0, 0.0, 0.0))


def _model(tip, node3) -> dict:
    """SMALL with the blade's point loads: ``tip`` dead at the end, ``node3`` follower at point 3."""
    data = copy.deepcopy(yaml.safe_load(SMALL.read_text()))
    blade = next(b for b in data["beams"] if b["name"] == "blade")
    blade["point_loads"] = [{"at": "end", "force": list(tip[0]), "moment": list(tip[1])},
                            {"at": 3, "force": list(node3[0]), "moment": list(node3[1]), "follower": True}]
    return data


def model_files(tmp_path):
    """(the model file with its own loads, its twin with the loads set to the sums)."""
    paths = []
    for name, data in (("model.yaml", _model(((0.0, 0.0, 20.0), (0.0, 0.0, 0.0)), FILE_NODE3)),
                       ("twin.yaml", _model(SUM_TIP, SUM_NODE3))):
        p = tmp_path / name
        p.write_text(yaml.safe_dump(data, sort_keys=False))
        paths.append(p)
    return paths


def twin_integrator(twin, start: Integrator) -> tuple:
    """The twin file's system and an ``Integrator`` on it from ``start``'s
    state and loads; ``run(dt, n, None, loads)`` with the twin's loads."""
    sys_b, _, _ = build_system(load_config(twin))
    loads = list(sys_b.point_loads)
    ref = Integrator(sys_b, start.x, start.xdot, start.q_ref, Inputs(rotor_speed=20.0), start.loads, 0.0,
                     start.options)
    return sys_b, loads, ref


def twin_snapshot(sys_b, ref) -> Snapshot:
    states = sys_b.point_states(ref.x, ref.q_ref)
    return Snapshot(ref.t, ref.inputs.rotor_speed, beam_results(sys_b, ref.x, ref.q_ref, states),
                    clevis_loads(sys_b, ref.x, ref.q_ref, states), hub_reactions(sys_b, ref.x, ref.q_ref, states))


def _plain(loads) -> list:
    return sorted((ld.beam, ld.point, ld.follower, *map(float, ld.force), *map(float, ld.moment)) for ld in loads)


def test_an_input_load_adds_to_the_model_files_load_on_its_target(tmp_path):
    """A dead input on blade/tip/hub_aligned and a follower input on
    blade/node_3, targets where the model file has a dead and a follower
    load: the loads in effect are the sums, exactly those of the twin file
    whose loads are the sums, and the time run equals the twin's from the
    same steady start (1e-10 m on the points, relative 1e-10 on the clevis
    and hub loads).  The tip's first input, superseded before a step, leaves
    no trace.  A zero input gives back the model file's load (not zero)."""
    model, twin = model_files(tmp_path)
    rt = RotorRuntime.from_config(load_config(model), DT, initial_speed=20.0,
                                  options=TimeOptions(rho_inf=0.6, tolerance=1e-11, convergence="checked"))
    sys_b, twin_loads, ref = twin_integrator(twin, rt.integrator)
    file_loads = _plain(rt.loads)
    rt.set_load("blade/tip/hub_aligned", *TIP_FIRST)
    rt.set_load("blade/tip/hub_aligned", *TIP)           # replaces the first input, not the file's load
    rt.set_load("blade/node_3", *NODE3)
    assert rt.status.superseded_inputs == 1 and rt.input_load_count == 2
    assert _plain(rt.loads) == _plain(twin_loads)
    assert _plain(rt.blades[0].input_loads.values()) == [("blade", 3, True, *NODE3[0], *NODE3[1]),
                                                         ("blade", 6, False, *TIP[0], *TIP[1])]
    for k in range(1, 6):
        rt.advance(0.01 * k)
        ref.run(DT, 10, None, twin_loads)
        snap, want = rt.snapshot(), twin_snapshot(sys_b, ref)
        assert snap.time == pytest.approx(ref.t, abs=1e-12)
        for name, b in want.beams.items():
            assert np.abs(snap.beams[name].points - b.points).max() <= 1e-10, name
        for beam, ld in want.clevis["clevis"].items():
            got = snap.clevis["clevis"][beam]
            assert np.abs(got.force - ld.force).max() <= 1e-10 * np.abs(ld.force).max(), beam
            assert np.abs(got.moment - ld.moment).max() <= 1e-10 * max(np.abs(ld.moment).max(), 1.0), beam
        for beam, ld in want.hub.items():
            assert np.abs(snap.hub[beam].force - ld.force).max() <= 1e-10 * np.abs(ld.force).max(), beam
    # a zero input on the tip: the model file's own 20 N is what acts there again
    rt.set_load("blade/tip/hub_aligned", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    rt.set_load("blade/node_3", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert _plain(rt.loads) == file_loads and rt.input_load_count == 2
    rt.close()


@pytest.mark.ros
def test_node_load_topic_adds_to_the_model_files_loads(tmp_path):
    """Driven by /clock, the node on the model file with a dead tip load
    and a follower load on blade/node_3 takes three WrenchStamped on
    ``load``: blade/tip/hub_aligned twice (the second supersedes the first
    before a step) and blade/node_3.  Every publication of every state topic
    over 0.1 s equals the twin file's (loads = the sums) integration from
    the node's own steady start (check_outputs_against_snapshot, 1e-10 m, N,
    N m times max(1, magnitude)); /diagnostics counts 2 applied and 1
    superseded; the exit summary says the two topic loads add to the model
    file's and lists each target's sum and its parts."""
    pytest.importorskip("rclpy")
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2
    from test_ros_node import (STATE_TOPICS, Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output, _finish,
                               _ns, check_outputs_against_snapshot, start_node)
    model, twin = model_files(tmp_path)
    start = RotorRuntime.from_config(load_config(model), DT, initial_speed=20.0,
                                     options=TimeOptions(rho_inf=0.6, tolerance=1e-10, convergence="checked"))
    sys_b, twin_loads, ref = twin_integrator(twin, start.integrator)
    start.close()
    snaps = []
    for _ in range(10):
        ref.run(DT, 10, None, twin_loads)
        snaps.append(twin_snapshot(sys_b, ref))
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={model}", "use_sim_time:=true", "initial_rotor_speed:=20.0",
                      "rotor_speed_command:=20.0", "time_step:=0.001", "publish_rate:=100.0",
                      "convergence:=checked", "newton_tolerance:=1e-10", "rho_inf:=0.6", "diagnostics_rate:=20.0",
                      "detail_rate:=100.0")          # section loads at every slot: the test compares every slot
    peer = Peer(domain)
    try:
        for topic in STATE_TOPICS:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        assert peer.wait_for_subscribers("/clock")
        peer.wait_until_node_hears(proc)                 # each load below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        for frame, (f, m) in (("blade/tip/hub_aligned", TIP_FIRST), ("blade/tip/hub_aligned", TIP),
                              ("blade/node_3", NODE3)):
            w = WrenchStamped()
            w.header.frame_id = frame
            (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) = f
            (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = m
            load.publish(w)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_load") == "3"), _diag_values(peer)

        def seen(t):
            ns = int(round(t * 1e9))
            return all(any(_ns(m.header.stamp) == ns for m in peer.msgs[topic]) for topic in STATE_TOPICS)
        for k in range(1, 11):
            clock.publish(_clock(1.0 + 0.01 * k))
            assert peer.spin(60.0, lambda: seen(1.0 + 0.01 * k)), k
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("applied_load") == "2"), _diag_values(peer)
        vals = _diag_values(peer)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    assert vals["superseded_load"] == "1" and vals["rejected_load"] == "0", vals
    for k, snap in enumerate(snaps, start=1):
        assert check_outputs_against_snapshot(peer.msgs, snap, 1_000_000_000 + 10_000_000 * k, tol=1e-10) == 4
    assert "point loads: 2 load topic load(s) in effect, each added to the model file's point load" in out, out
    assert ("load blade/tip/hub_aligned F [0.0, 8.0, 60.0] N  M [0.0, 0.0, 3.0] N m = model file "
            "F [0.0, 0.0, 20.0] N  M [0.0, 0.0, 0.0] N m + topic F [0.0, 8.0, 40.0] N  M [0.0, 0.0, 3.0] N m") in out, out
    assert ("load blade/node_3 F [0.0, 2.0, 16.0] N  M [3.0, 0.0, 0.0] N m = model file "
            "F [0.0, 4.0, 10.0] N  M [2.0, 0.0, 0.0] N m + topic F [0.0, -2.0, 6.0] N  M [1.0, 0.0, 0.0] N m") in out, out


def test_two_file_loads_on_one_target_both_act(tmp_path):
    """A model file with two dead loads on the blade tip (12 N and 8 N)
    starts and steps as SMALL with its one 20 N there (the runtime kept only
    the last of them): the same loads in effect, the same steady start and
    states after 20 ms (bit for bit: the same sum reaches the solver)."""
    data = copy.deepcopy(yaml.safe_load(SMALL.read_text()))
    blade = next(b for b in data["beams"] if b["name"] == "blade")
    blade["point_loads"] = [{"at": "end", "force": [0.0, 0.0, 12.0]}, {"at": 6, "force": [0.0, 0.0, 8.0]}]
    two = tmp_path / "two.yaml"
    two.write_text(yaml.safe_dump(data, sort_keys=False))
    rts = [RotorRuntime.from_config(load_config(p), DT, initial_speed=20.0) for p in (two, SMALL)]
    assert _plain(rts[0].loads) == _plain(rts[1].loads) == [("blade", 6, False, 0.0, 0.0, 20.0, 0.0, 0.0, 0.0)]
    assert np.array_equal(rts[0].integrator.x, rts[1].integrator.x)
    for rt in rts:
        rt.set_load("blade/tip/hub_aligned", (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
        rt.advance(0.02)
    assert np.array_equal(rts[0].integrator.x, rts[1].integrator.x)
    for rt in rts:
        rt.close()
