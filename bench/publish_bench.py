"""Publish-cycle benchmark (issue 9, part 2): serialising what the node publishes.

``config/bo105_bmr.yaml`` (one blade: four beams) at 425 RPM, Δt = 0.392 ms,
50 ms after the steady state with a 150 N tip step, so every array holds a
vibrating state.  One publish cycle is what the node's ``PublishCycle.send``
(``ros/publishing.py``) serialises at 100 Hz: every beam's poses and section loads, every clevis and
hub wrench, and the rotor speed; markers (10 Hz), diagnostics (2 Hz) and
/clock are timed separately.  The results come from
``RotorRuntime.snapshot()``, as in the node.

Old path: ``messages.py`` builds rclpy message objects and
``rclpy.serialization.serialize_message`` serialises them, with
``ROS_PYTHON_CHECK_FIELDS`` unset (production) and set to 1 (the tests'
setting; rclpy reads it at import, so each setting runs in its own process).
New path: the catalogue's encoders (``topics``, as ``PublishCycle.send``
runs them) write the CDR bytes from the arrays (``codec``), with the stamp
in ns computed once per cycle.  For scale: the snapshot itself, and publishing
the cycle's bytes with rclpy (no subscriber) plus writing them to an
``McapRecorder``.  Median µs over 300 cycles after 20 warm-up cycles, one core.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

import common
import numpy as np

CFG = common.ROOT / "config" / "bo105_bmr.yaml"
OMEGA = 44.506
DT = 2 * np.pi / OMEGA / 360
REPEAT, WARMUP = 300, 20


def _state():
    """Runtime of the blade 50 ms into a tip-load step, and its snapshot."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.rotor import RotorRuntime
    system, _, so = build_system(load_config(CFG))
    rt = RotorRuntime(system, DT, initial_speed=OMEGA, static_options=so,
                      options=TimeOptions(rho_inf=0.5, tolerance=1e-7, convergence="predicted"))
    rt.set_load("blade/tip/hub_aligned", (0, 0, 150.0), (0, 0, 0))
    rt.advance(0.05)
    return rt, rt.snapshot()


def _channels(rt):
    """The topics of one publish cycle of this bench (``topics.expand``, the node's order)."""
    from bearingless_ros import topics
    cycle = (topics.POSES, topics.SECTION_LOADS, topics.CLEVIS_WRENCH, topics.HUB_WRENCH, topics.HUB_ROTOR_SPEED)
    return [ch for ch in topics.expand(topics.RotorLayout.of(rt.system), topics.OUTPUTS) if ch.topic in cycle]


def _diag_values(rt):
    return {"simulated_time_s": float(rt.time), "rotor_speed_rad_s": float(rt.rotor_speed), "newton_iterations": 2,
            "residual": 3.2e-8, "steps": 1234, "substeps_last_step": 1, "solver_failures": 0,
            "real_time_factor": 1.23, "stepping_real_time_factor": 1.85, "rejected_inputs": 0,
            "rejected_rotor_speed": 0, "rejected_load": 0, "received_inputs": 17, "dropped_inputs": 0,
            "last_error": ""}


def child() -> dict:
    """Timings in this process (its ROS_PYTHON_CHECK_FIELDS setting)."""
    common.pin_to_one_core()
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    from bearingless_ros import codec, topics
    from bearingless_ros.ros import messages as conv

    rt, snap = _state()
    channels = _channels(rt)
    wrenches = [(ch.name, (snap.clevis[ch.group] if ch.topic is topics.CLEVIS_WRENCH else snap.hub)[ch.element],
                 ch.frame) for ch in channels if ch.topic in (topics.CLEVIS_WRENCH, topics.HUB_WRENCH)]
    state = topics.RotorState(rt.time, float(rt.rotor_speed), tuple(rt.pitch), [snap])
    t = 1.7e9 + rt.time                                 # an epoch stamp, as the node without sim time uses
    diag = _diag_values(rt)
    name = "/rotor_node: solver"

    def old_cycle():
        out = []
        for b in snap.beams.values():
            out.append(serialize_message(conv.pose_array(b, t)))
            out.append(serialize_message(conv.section_loads(b, t)))
        for _, ld, frame in wrenches:
            out.append(serialize_message(conv.wrench(ld.force, ld.moment, t, frame)))
        out.append(serialize_message(Float64(data=float(rt.rotor_speed))))
        return out

    def new_cycle():
        ns = codec.stamp_ns(t)
        return [ch.topic.encode(state, ch, ns) for ch in channels]

    old, new = old_cycle(), new_cycle()
    assert [len(x) for x in old] == [len(x) for x in new]   # same messages (bytes equal: test/codec/test_wire.py)
    us = lambda fn: common.timeit(fn, repeat=REPEAT, warmup=WARMUP)["median"] * 1e6   # noqa: E731
    res = {
        "messages_per_cycle": len(new), "bytes_per_cycle": sum(len(x) for x in new),
        "beams": len(snap.beams),
        "cycle_old_us": us(old_cycle), "cycle_new_us": us(new_cycle),
        "markers_old_us": us(lambda: serialize_message(conv.markers(snap.beams, t))),
        "markers_new_us": us(lambda: codec.marker_array(codec.stamp_ns(t), topics.HUB_FRAME, snap.beams)),
        "diagnostics_old_us": us(lambda: serialize_message(conv.diagnostics(name, "bo105_bmr", "OK", "running",
                                                                            diag, t))),
        "diagnostics_new_us": us(lambda: codec.diagnostics(name, "bo105_bmr", "OK", "running", diag,
                                                           codec.stamp_ns(t))),
        "clock_old_us": us(lambda: serialize_message(conv.clock(t))),
        "clock_new_us": us(lambda: codec.clock(codec.stamp_ns(t))),
        "snapshot_us": us(rt.snapshot),
    }
    res.update(_publish_and_record(new, channels, us))
    return res


def _publish_and_record(cycle, channels, us) -> dict:
    """Cost of handing one cycle's bytes to rclpy publishers (no subscriber,
    a domain of its own) and to an McapRecorder."""
    import importlib

    import rclpy

    from bearingless_ros.recording import McapRecorder

    def message_class(type_name):
        pkg, _, cls = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.msg"), cls)
    topics = [(ch.name, message_class(ch.topic.type_name), ch.topic.type_name) for ch in channels]
    rclpy.init(args=[], domain_id=int(os.environ.get("PUBLISH_BENCH_DOMAIN", "91")))
    node = rclpy.create_node("publish_bench")
    pubs = [node.create_publisher(cls, name, 10) for name, cls, _ in topics]
    with tempfile.TemporaryDirectory() as d:
        rec = McapRecorder(os.path.join(d, "bench.mcap"))
        for name, _, type_name in topics:
            rec.topic(name, type_name)
        names = [name for name, _, _ in topics]
        ns = [0]

        def publish():
            for p, data in zip(pubs, cycle):
                p.publish(data)

        def record():
            ns[0] += 10_000_000
            for name, data in zip(names, cycle):
                rec.write(name, data, ns[0])

        out = {"publish_bytes_us": us(publish), "record_bytes_us": us(record)}
        rec.close()
    node.destroy_node()
    rclpy.try_shutdown()
    return out


def run() -> dict:
    """``{setting: timings}`` for ROS_PYTHON_CHECK_FIELDS unset and 1, each in its own process."""
    out = {}
    for label, value in (("check_fields_unset", None), ("check_fields_1", "1")):
        env = dict(os.environ)
        env.pop("ROS_PYTHON_CHECK_FIELDS", None)
        if value is not None:
            env["ROS_PYTHON_CHECK_FIELDS"] = value
        proc = subprocess.run([sys.executable, __file__, "--child"], env=env, capture_output=True, text=True,
                              timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"publish bench child ({label}) failed:\n{proc.stderr}")
        out[label] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


if __name__ == "__main__":
    if "--child" in sys.argv:
        print(json.dumps(child()))
        sys.exit(0)
    print(common.machine())
    res = run()
    first = res["check_fields_unset"]
    print(f"one publish cycle of {CFG.name}: {first['messages_per_cycle']} messages, {first['bytes_per_cycle']} bytes, "
          f"{first['beams']} beams; median µs of {REPEAT}")
    for label, r in res.items():
        print(f"ROS_PYTHON_CHECK_FIELDS {label.removeprefix('check_fields_')}:")
        common.print_values(r)
