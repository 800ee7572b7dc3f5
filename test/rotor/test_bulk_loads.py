"""Loads in bulk (issue 27): many point loads of a blade in one message,
``RotorRuntime.set_loads`` and the ``loads`` PointCloud2 the node takes.
No ROS process here (test_node_bulk_loads.py runs the node over DDS).

References: the same loads given one by one with ``set_load`` on a twin
runtime (the per-target ``load`` path): the states must be the same (1e-12)
and so must the counts; rclpy's ``serialize_message`` for the codec's
decoder (the clouds built as rclpy messages, independent of the codec).
"""
from __future__ import annotations

import numpy as np
import pytest

from bearingless_ros import codec
from bearingless_ros.analyses.dynamics import TimeOptions
from bearingless_ros.configuration.model_config import load_config
from bearingless_ros.rotor import InputError, RotorRuntime
from bearingless_ros.rotor.inputs import cloud_targets

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
THREE = ROOT / "test" / "data" / "small_rotor_3.yaml"
DT = 1e-3
F64, U32, F32, I32 = 8, 6, 7, 5           # sensor_msgs/PointField datatypes

# a frame of loads: follower and dead ones, one target twice (the second supersedes the first)
TARGETS = ["blade/tip", "blade/node_3/hub_aligned", "flexbeam_1/tip", "torque_tube/node_2/hub_aligned"]
INDEX = [0, 1, 2, 3, 1]
WRENCH = np.array([[0.0, 8.0, 40.0, 0.0, 0.0, 3.0],
                   [1.0, -2.0, 6.0, 1.0, 0.0, 0.0],
                   [0.0, 0.0, -30.0, 0.0, 2.0, 0.0],
                   [5.0, 5.0, 5.0, 0.5, -0.5, 0.25],
                   [2.0, -4.0, 12.0, 0.0, 1.5, 0.0]])


def _runtime(path=SMALL, **kw) -> RotorRuntime:
    return RotorRuntime.from_config(load_config(path), DT, initial_speed=20.0, workers=1,
                                    options=TimeOptions(rho_inf=0.6, tolerance=1e-11, convergence="checked"), **kw)


def _one_by_one(rt, targets, index, wrench, blade=0) -> None:
    for k, w in zip(index, wrench):
        rt.set_load(targets[k], tuple(map(float, w[:3])), tuple(map(float, w[3:])), blade)


def _states_equal(a: RotorRuntime, b: RotorRuntime, tol=1e-12) -> None:
    for k in range(a.n_blades):
        sa, sb = a.snapshot(k), b.snapshot(k)
        assert sa.time == sb.time
        for name, beam in sb.beams.items():
            assert np.abs(sa.beams[name].points - beam.points).max() <= tol, (k, name)
            assert np.abs(sa.beams[name].forces_hub - beam.forces_hub).max() <= tol * max(
                1.0, np.abs(beam.forces_hub).max()), (k, name)
        for group, loads in sb.clevis.items():
            for beam, ld in loads.items():
                got = sa.clevis[group][beam]
                assert np.abs(got.force - ld.force).max() <= tol * max(1.0, np.abs(ld.force).max()), (k, beam)
                assert np.abs(got.moment - ld.moment).max() <= tol * max(1.0, np.abs(ld.moment).max()), (k, beam)
        for beam, ld in sb.hub.items():
            assert np.abs(sa.hub[beam].force - ld.force).max() <= tol * max(1.0, np.abs(ld.force).max()), (k, beam)


def _plain(loads) -> list:
    return sorted((ld.beam, ld.point, ld.follower, *map(float, ld.force), *map(float, ld.moment)) for ld in loads)


def _counts(rt) -> tuple:
    st = rt.status
    return st.applied_inputs, st.superseded_inputs, rt.pending_inputs, st.rejected_inputs, dict(st.rejected_by_reason)


# ----------------------------------------------------------------------- the runtime
@pytest.mark.parametrize("path, blade", [(SMALL, 0), (THREE, 2)])
def test_loads_in_bulk_equal_the_same_loads_one_by_one(path, blade):
    """Frames of loads through ``set_loads`` (index into a target list; and
    one load per target) and the same loads through ``set_load`` one by one
    on a twin runtime: the loads in effect, the counts (applied, superseded
    - a target twice in one set, and a target of an earlier set - pending)
    and every blade's state after each frame are the same (1e-12; dead loads
    on blade 2 of three turned by Rz(-240 deg) by the same code)."""
    bulk, single = _runtime(path), _runtime(path)
    try:
        for frame in range(4):
            w = WRENCH * (1.0 + 0.5 * frame)
            assert bulk.set_loads(TARGETS, w[:, :3], w[:, 3:], blade, index=INDEX) == len(INDEX)
            _one_by_one(single, TARGETS, INDEX, w, blade)
            if frame == 2:          # one load per target, no index, on top of the frame's: supersedes all of it
                bulk.set_loads(TARGETS, w[:4, :3] * 0.5, w[:4, 3:], blade)
                _one_by_one(single, TARGETS, range(4), np.column_stack([w[:4, :3] * 0.5, w[:4, 3:]]), blade)
            assert _plain(bulk.blades[blade].loads) == _plain(single.blades[blade].loads)
            assert _counts(bulk) == _counts(single)
            bulk.advance(0.01 * (frame + 1))
            single.advance(0.01 * (frame + 1))
            assert _counts(bulk) == _counts(single)
            _states_equal(bulk, single)
        st = bulk.status
        assert st.applied_inputs == 4 * 4 and st.superseded_inputs == 4 + 4 and st.rejected_inputs == 0
        plain = _runtime(path)
        plain.advance(0.04)
        assert np.abs(plain.snapshot(blade).beams["blade"].points
                      - bulk.snapshot(blade).beams["blade"].points).max() > 1e-6        # the loads did act
        plain.close()
        assert bulk.set_loads([], np.zeros((0, 3)), np.zeros((0, 3)), blade) == 0     # nothing, counted as nothing
        assert _counts(bulk) == _counts(single)
    finally:
        bulk.close()
        single.close()


def _bad_sets():
    """(reason, targets, index, force, moment, n counted) of refused sets."""
    f, m = WRENCH[:, :3], WRENCH[:, 3:]
    big = np.array(f)
    big[3] = [0.0, 300.0, 400.0]                        # |F| = 500.000... above 500? exactly 500: accepted
    over = np.array(f)
    over[2] = [0.0, 0.0, 500.001]
    nan = np.array(m)
    nan[4, 1] = np.nan
    inf = np.array(f)
    inf[0, 0] = -np.inf
    return [
        ("unknown_target", TARGETS[:3] + ["blade/node_7"], INDEX, f, m, 5),       # in the list, unused or not
        ("unknown_target", TARGETS[:3] + ["nose/tip"], [0, 1, 2, 0, 1], f, m, 5),
        ("unknown_target", TARGETS, [0, 1, 2, 4, 1], f, m, 5),                    # index beyond the list
        ("unknown_target", TARGETS, [0, 1, -1, 3, 1], f, m, 5),
        ("unknown_target", ["blade/tip;blade/node_3"], [0, 0, 0, 0, 0], f, m, 5),
        ("non_finite", TARGETS, INDEX, f, nan, 5),
        ("non_finite", TARGETS, INDEX, inf, m, 5),
        ("over_limit", TARGETS, INDEX, over, m, 5),
        ("over_limit", TARGETS, INDEX, f, m * 1e3, 5),
        ("over_limit", TARGETS, [0] * 17, np.zeros((17, 3)), np.zeros((17, 3)), 17),   # more than max_bulk_loads
        ("bad_layout", TARGETS, INDEX[:4], f, m, 5),
        ("bad_layout", TARGETS, INDEX, f[:, :2], m, 5),
        ("bad_layout", TARGETS, [0.0, 1.0, 2.0, 3.0, 1.0], f, m, 5),
    ], big


def test_a_bad_set_is_refused_whole_counted_per_load_and_changes_nothing():
    """Every refused set raises ``InputError`` with its reason, counts all
    of its loads as rejected for that reason (at least one) and changes
    nothing: the loads in effect, the pending ones and the state after the
    next step are those of a twin that was never sent them.  A set exactly
    at the limits is accepted."""
    limits = dict(max_force=500.0, max_moment=100.0, max_bulk_loads=16)
    rt, twin = _runtime(THREE, **limits), _runtime(THREE, **limits)
    try:
        for r in (rt, twin):                         # a load in effect and one pending before the bad sets
            r.set_load("blade/tip", (0.0, 0.0, 50.0), (0.0, 0.0, 0.0), 1)
            r.advance(0.005)
            r.set_load("blade/node_3/hub_aligned", (10.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1)
        bad, at_limit = _bad_sets()
        want: dict = {}
        for reason, targets, index, f, m, n in bad:
            with pytest.raises(InputError) as info:
                rt.set_loads(targets, f, m, 1, index=index)
            assert info.value.reason == reason, (reason, str(info.value))
            want[reason] = want.get(reason, 0) + n
            assert _plain(rt.blades[1].loads) == _plain(twin.blades[1].loads)
            assert rt.pending_inputs == twin.pending_inputs == 1
        with pytest.raises(InputError) as info:
            rt.set_loads(TARGETS, WRENCH[:, :3], WRENCH[:, 3:], 3, index=INDEX)      # no such blade
        assert info.value.reason == "no_such_blade"
        want["no_such_blade"] = 5
        st = rt.status
        assert st.rejected_by_reason == want and st.rejected_inputs == sum(want.values())
        assert st.applied_inputs == twin.status.applied_inputs and st.superseded_inputs == 0
        rt.advance(0.01)
        twin.advance(0.01)
        _states_equal(rt, twin, tol=0.0)
        # exactly at the limits: accepted (|F| = 500 N, |M| = 100 N m), as set_load takes it
        m = np.zeros((5, 3))
        m[0] = [0.0, 60.0, 80.0]
        assert rt.set_loads(TARGETS, at_limit, m, 1, index=INDEX) == 5
        _one_by_one(twin, TARGETS, INDEX, np.column_stack([at_limit, m]), 1)
        rt.advance(0.02)
        twin.advance(0.02)
        _states_equal(rt, twin)
    finally:
        rt.close()
        twin.close()


def test_cloud_targets():
    assert cloud_targets("blade/tip;blade/node_3/hub_aligned") == ["blade/tip", "blade/node_3/hub_aligned"]
    assert cloud_targets(" blade/tip ; flexbeam_1/root ") == ["blade/tip", "flexbeam_1/root"]
    assert cloud_targets("") == [] and cloud_targets("  ") == []
    assert cloud_targets("blade/tip;;blade/root") == ["blade/tip", "", "blade/root"]      # "" is unknown


# ----------------------------------------------------------------------- the codec, against rclpy
def load_cloud(targets, index, wrench, *, names=None, offsets=None, datatypes=None, point_step=None, big=False,
               height=1, row_pad=0, row_step=None, data_len=None, counts=None, frame=None):
    """A ``loads`` PointCloud2 in any layout (an rclpy message, built without the codec)."""
    from sensor_msgs.msg import PointCloud2, PointField
    index = np.asarray(index)
    wrench = np.asarray(wrench, dtype=float).reshape(-1, 6)
    cols = {"target": index, **{k: wrench[:, i] for i, k in enumerate(("fx", "fy", "fz", "mx", "my", "mz"))},
            "x": np.arange(len(index), dtype=float)}
    names = names or ["target", "fx", "fy", "fz", "mx", "my", "mz"]
    datatypes = datatypes or [U32 if k == "target" else F64 for k in names]
    size = {F64: 8, U32: 4, F32: 4, I32: 4}
    if offsets is None:                      # packed in order, each at its own alignment
        offsets, o = [], 0
        for t in datatypes:
            o = (o + size[t] - 1) // size[t] * size[t]
            offsets.append(o)
            o += size[t]
    item = max(o + size[t] for o, t in zip(offsets, datatypes))
    point_step = point_step or item
    n = len(index)
    width = n // height
    e = ">" if big else "<"
    code = {F64: "f8", U32: "u4", F32: "f4", I32: "i4"}
    first = [i for i, k in enumerate(names) if k not in names[:i]]
    dt = np.dtype({"names": [names[i] for i in first], "formats": [e + code[datatypes[i]] for i in first],
                   "offsets": [offsets[i] for i in first], "itemsize": max(point_step, item)})
    a = np.zeros(n, dt)
    for k in dt.names:
        a[k] = cols[k]
    rows = [b"".join(p.tobytes()[:point_step] for p in a[r * width:(r + 1) * width]) + bytes(row_pad)
            for r in range(height)]
    msg = PointCloud2(height=height if n else 0, width=width, is_bigendian=big, point_step=point_step,
                      row_step=row_step if row_step is not None else point_step * width + row_pad, is_dense=True)
    msg.header.frame_id = ";".join(targets) if frame is None else frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.fields = [PointField(name=k, offset=o, datatype=t, count=(counts or {}).get(k, 1))
                  for k, o, t in zip(names, offsets, datatypes)]
    data = b"".join(rows)
    msg.data = data if data_len is None else (data + bytes(max(0, data_len - len(data))))[:data_len]
    return msg


def _ser(msg) -> bytes:
    from rclpy.serialization import serialize_message
    return serialize_message(msg)


def test_codec_reads_rclpy_serialised_load_clouds():
    """``read_load_cloud`` of rclpy-serialised clouds: packed, with other
    fields, padding and permuted offsets, rows with padding (height 2), big
    endian (rosbags' serialiser), every frame-id length modulo 8: the
    targets and the wrench exactly as built; no points: empty arrays.  The
    log accessor ``load_cloud_values`` reads the same loads from the message
    rclpy deserialises and from the recording's schema decoder."""
    pytest.importorskip("rclpy")
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2
    idx = np.array(INDEX)
    layouts = [dict(),
               dict(names=["x", "target", "fx", "fy", "fz", "mx", "my", "mz"],
                    datatypes=[F64, U32, F64, F64, F64, F64, F64, F64], point_step=72),
               dict(offsets=[52, 0, 8, 16, 24, 32, 40], point_step=60),
               dict(height=1, row_pad=3)]
    for frame_pad in range(9):
        targets = TARGETS[:3] + ["torque_tube/node_2/hub_aligned" + " " * frame_pad]
        for kw in layouts:
            data = _ser(load_cloud(targets, idx, WRENCH, **kw))
            stamp, frame, target, wrench = codec.read_load_cloud(data)
            assert stamp == 12 * 10**9 + 345 and frame == ";".join(targets)
            assert target.dtype == np.int64 and np.array_equal(target, idx)
            assert wrench.shape == (5, 6) and np.array_equal(wrench, WRENCH), kw
            assert cloud_targets(frame) == TARGETS
    four = np.array([0, 1, 2, 3])
    stamp, _, target, wrench = codec.read_load_cloud(_ser(load_cloud(TARGETS, four, WRENCH[:4], height=2,
                                                                     row_pad=5)))
    assert np.array_equal(target, four) and np.array_equal(wrench, WRENCH[:4])
    ts = pytest.importorskip("rosbags.typesys")
    store = ts.get_typestore(ts.Stores.ROS2_JAZZY)
    name = "sensor_msgs/msg/PointCloud2"
    for big in (False, True):
        le = _ser(load_cloud(TARGETS, idx, WRENCH, big=big))
        be = bytes(store.serialize_cdr(store.deserialize_cdr(le, name), name, little_endian=False))
        for data in (le, be):
            _, frame, target, wrench = codec.read_load_cloud(data)
            assert np.array_equal(target, idx) and np.array_equal(wrench, WRENCH)
    _, frame, target, wrench = codec.read_load_cloud(_ser(load_cloud(TARGETS, [], np.zeros((0, 6)))))
    assert target.shape == (0,) and wrench.shape == (0, 6) and frame == ";".join(TARGETS)
    # the log accessor: rclpy's message and the schema decoder's
    data = _ser(load_cloud(TARGETS, idx, WRENCH, names=["x", "target", "fx", "fy", "fz", "mx", "my", "mz"],
                           datatypes=[F64, U32, F64, F64, F64, F64, F64, F64], point_step=72))
    want = [(TARGETS[k], tuple(w)) for k, w in zip(INDEX, WRENCH.tolist())]
    assert codec.load_cloud_values(deserialize_message(data, PointCloud2)) == want
    from bearingless_ros.recording.mcap_recorder import message_definition
    decode = codec.compile_schema(name, message_definition(name))
    assert codec.load_cloud_values(decode(data)) == want
    bad = _ser(load_cloud(TARGETS, idx, WRENCH, datatypes=[F64] * 7))
    assert codec.load_cloud_values(deserialize_message(bad, PointCloud2)) == []


def bad_load_clouds() -> dict:
    """reason -> CDR bytes of clouds the node rejects at decoding
    (``bad_layout``, ``malformed``): rclpy-serialised."""
    idx = np.array(INDEX)
    good = _ser(load_cloud(TARGETS, idx, WRENCH))
    return {
        "bad_layout": [
            _ser(load_cloud(TARGETS, idx, WRENCH, names=["target", "fx", "fy", "fz", "mx", "my"])),
            _ser(load_cloud(TARGETS, idx, WRENCH, datatypes=[I32] + [F64] * 6)),          # target not UINT32
            _ser(load_cloud(TARGETS, idx, WRENCH, datatypes=[F64] * 7)),                  # target a float
            _ser(load_cloud(TARGETS, idx, WRENCH, datatypes=[U32, F32] + [F64] * 5)),     # fx float32
            _ser(load_cloud(TARGETS, idx, WRENCH, counts={"fy": 2})),
            _ser(load_cloud(TARGETS, idx, WRENCH, offsets=[0, 2, 10, 18, 26, 34, 42])),   # target, fx overlap
            _ser(load_cloud(TARGETS, idx, WRENCH, row_step=8)),
            _ser(load_cloud(TARGETS, idx, WRENCH, data_len=100)),
            _ser(load_cloud(TARGETS, idx, WRENCH, names=["target", "fx", "fy", "fz", "mx", "my", "fx"])),
        ],
        "malformed": [b"\x00\x01\x00\x00\x07", good[:60], good + bytes(8), b"\xff"],
    }


def test_codec_rejects_clouds_that_are_not_load_tables():
    """Clouds without the fields, with a field of another datatype or count,
    overlapping or repeated fields or inconsistent steps: ``LayoutError``
    naming the problem (``bad_layout``, recorded); bytes that are not a
    PointCloud2: ``WireError`` (``malformed``).  An airload cloud is not a
    load table and a load cloud not an airload table; the airload decoder
    reads as before."""
    pytest.importorskip("rclpy")
    bad = bad_load_clouds()
    for data in bad["bad_layout"]:
        with pytest.raises(codec.LayoutError):
            codec.read_load_cloud(data)
    for data in bad["malformed"]:
        with pytest.raises(codec.WireError) as info:
            codec.read_load_cloud(data)
        assert not isinstance(info.value, codec.LayoutError)
    with pytest.raises(codec.LayoutError, match=r"load cloud lacks the field\(s\) mz \(needs uint32 target"):
        codec.read_load_cloud(bad["bad_layout"][0])
    with pytest.raises(codec.LayoutError, match="load field 'target' must be UINT32"):
        codec.read_load_cloud(bad["bad_layout"][1])
    from test_airloads import airload_cloud
    air = _ser(airload_cloud(np.array([0.0, 1.6]), np.zeros((2, 3)), np.ones((2, 3)), "rotor_hub"))
    with pytest.raises(codec.LayoutError, match="lacks the field"):
        codec.read_load_cloud(air)
    with pytest.raises(codec.LayoutError, match=r"airload cloud lacks the field\(s\) s"):
        codec.read_airloads(_ser(load_cloud(TARGETS, np.array(INDEX), WRENCH)))
    _, frame, s, f, m = codec.read_airloads(air)
    assert frame == "rotor_hub" and np.array_equal(s, [0.0, 1.6]) and np.array_equal(m, np.ones((2, 3)))


def test_codec_encoder_writes_what_rclpy_reads():
    """``codec.load_cloud`` (what a stack in Python sends without rclpy
    messages): rclpy deserialises it to the cloud built as an rclpy message
    (packed layout: target at 0, fx .. mz at 8 .. 48), and the decoder reads
    it back exactly."""
    pytest.importorskip("rclpy")
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2
    for n in (0, 1, 5):
        idx, w = INDEX[:n], WRENCH[:n]
        data = codec.load_cloud(12 * 10**9 + 345, TARGETS, idx, w)
        want = load_cloud(TARGETS, idx, w)
        want.height = 1                              # the encoder writes one row of width 0 for no loads
        assert deserialize_message(data, PointCloud2) == want
        stamp, frame, target, wrench = codec.read_load_cloud(data)
        assert (stamp, frame) == (12 * 10**9 + 345, ";".join(TARGETS))
        assert np.array_equal(target, idx) and np.array_equal(wrench, w)
    with pytest.raises(ValueError):
        codec.load_cloud(0, TARGETS, [0, 1], WRENCH)
