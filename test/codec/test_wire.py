"""Direct CDR writers and readers (bearingless_ros/codec/messages.py).

Reference: rclpy's own serialisation, ``rclpy.serialization.serialize_message``
of the message that the same-named conversion in ``messages.py`` builds from
the same inputs (with ``ROS_PYTHON_CHECK_FIELDS=1``).  Tolerance: exact bytes.
Fast-CDR leaves alignment padding unwritten (stale heap bytes), so the
reference runs in a subprocess whose allocations are zero-filled
(test/rclpy_reference.py explains and checks this); the writers write zero
padding.  Round trip: the writer's bytes deserialised by
``rclpy.serialization.deserialize_message`` and serialised again give the
same bytes, and (without NaNs) a message equal to the reference one.

Inputs are randomised: sizes 0, 1, 2, 3, 7 and 31 rows, frame ids of 0 to 8
bytes (the header string then ends at every offset modulo 8) and multi-byte
UTF-8, stamps on and next to second boundaries and at epoch times, and
floats that are negative, zero of either sign, NaN, infinite, huge and
subnormal.
"""
from __future__ import annotations

import os
import pickle
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from bearingless_ros import codec, topics

from testkit import ROOT

SIZES = (0, 1, 2, 3, 7, 31)
FRAMES = ["", "a", "ab", "abc", "abcd", "blade/t", "rotor_hu", "rotor_hub", "blade/tip/hub_aligned", "é/∂x"]
TIMES = (0.0, 1.0, 2.0 - 4e-10, 1.9999999994, 3.0000000004, 123.456789012, 1.7e9 + 0.25, 1_712_345_678.123456)
SPECIAL = np.array([0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 1.7976931348623157e308, -1e300, 5e-324, -2.5e-310])


def _floats(rng, shape, special=True):
    """Random floats over many magnitudes, both signs; with ``special``,
    about one in five entries is a special value."""
    x = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 7, size=shape)
    if special:
        mask = rng.random(shape) < 0.2
        x[mask] = rng.choice(SPECIAL, size=int(mask.sum()))
    return x


def _has_nan(*arrays) -> bool:
    return any(np.isnan(np.asarray(a, dtype=float)).any() for a in arrays)


def reference(cases):
    """Run ``cases`` ``(builder, kwargs, data, frame)`` through
    test/rclpy_reference.py; returns its results."""
    env = dict(os.environ)
    tun = "glibc.malloc.tcache_count=0:glibc.malloc.perturb=255"
    env["GLIBC_TUNABLES"] = f"{env['GLIBC_TUNABLES']}:{tun}" if env.get("GLIBC_TUNABLES") else tun
    env["ROS_PYTHON_CHECK_FIELDS"] = "1"
    proc = subprocess.run([sys.executable, str(ROOT / "test" / "rclpy_reference.py")], input=pickle.dumps(cases),
                          capture_output=True, env=env, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")
    return pickle.loads(proc.stdout)


def check(cases, skip_equality):
    """Every case's writer bytes equal the reference and survive the round
    trip; unless ``skip_equality`` (NaNs never compare equal) the
    deserialised message also equals the reference message."""
    results = reference(cases)
    assert len(results) == len(cases)
    for (builder, kwargs, data, frame), res, skip in zip(cases, results, skip_equality):
        where = f"{builder} case {kwargs!r:.300} frame {frame!r}"
        assert res[0] != "error", f"{where}: {res[1]}"
        ref, again, equal = res
        assert type(data) is bytes
        if data != ref:
            first = next((i for i, (a, b) in enumerate(zip(data, ref)) if a != b), min(len(data), len(ref)))
            pytest.fail(f"{where}: {len(data)} bytes vs reference {len(ref)}, first difference at byte {first}:\n"
                        f"  codec {data[max(0, first - 8):first + 16].hex()}\n"
                        f"  rclpy {ref[max(0, first - 8):first + 16].hex()}")
        assert again == data, f"{where}: deserialise + serialise changed the bytes"
        if not skip:
            assert equal, f"{where}: deserialised message differs from the reference message"


def _beam(rng, n, special=True):
    """A BeamResult-like object with n points (n - 1 elements)."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if special and n:
        q[rng.integers(0, n)] = SPECIAL[rng.integers(0, len(SPECIAL), size=4)]
    m = max(n - 1, 0)
    return SimpleNamespace(points=_floats(rng, (n, 3), special), orientations=q,
                           s=np.sort(np.abs(_floats(rng, (n,), False))), forces_hub=_floats(rng, (m, 3), special),
                           moments_hub=_floats(rng, (m, 3), special))


def test_stamp_rounding_is_shared():
    """messages.stamp and the writers' stamp_ns give the same (sec, nanosec)."""
    from bearingless_ros.ros import messages
    for t in TIMES:
        ts = messages.stamp(t)
        assert (ts.sec, ts.nanosec) == codec.split_stamp(codec.stamp_ns(t)), t
    assert codec.split_stamp(codec.stamp_ns(2.0 - 4e-10)) == (2, 0)
    assert codec.split_stamp(codec.stamp_ns(1.9999999994)) == (1, 999_999_999)


def test_pose_array(rng):
    cases, nan = [], []
    for i, n in enumerate(SIZES * 3):
        beam = _beam(rng, n, special=i % 3 != 0)
        frame = FRAMES[i % len(FRAMES)]
        t = TIMES[i % len(TIMES)]
        data = codec.pose_array(codec.stamp_ns(t), frame, beam.points, beam.orientations)
        cases.append(("pose_array", {"beam": beam, "t": t}, data, frame))
        nan.append(_has_nan(beam.points, beam.orientations))
    check(cases, nan)


def test_wrench_stamped(rng):
    cases, nan = [], []
    for i in range(40):
        f, m = _floats(rng, 3, special=i % 2 == 1), _floats(rng, 3, special=i % 2 == 1)
        frame, t = FRAMES[i % len(FRAMES)], TIMES[i % len(TIMES)]
        args = (f, m) if i % 4 else (list(f), tuple(m))        # plain sequences too
        data = codec.wrench_stamped(codec.stamp_ns(t), frame, *args)
        cases.append(("wrench", {"force": f, "moment": m, "t": t, "frame": frame}, data, None))
        nan.append(_has_nan(f, m))
    check(cases, nan)


def test_section_loads_of_beam_results(rng):
    """The table of a BeamResult-like object (topics.section_table) in a cloud
    equals messages.section_loads of the same object."""
    cases = []
    for i, n in enumerate((2, 3, 7, 31) * 3):
        beam = _beam(rng, n, special=i % 2 == 1)
        frame, t = FRAMES[i % len(FRAMES)], TIMES[i % len(TIMES)]
        data = codec.section_loads(codec.stamp_ns(t), frame, topics.section_table(beam))
        cases.append(("section_loads", {"beam": beam, "t": t}, data, frame))
    check(cases, [False] * len(cases))    # the floats travel as uint8 data: equal even with NaNs


def test_section_loads_any_table(rng):
    cases = []
    for i, n in enumerate(SIZES * 2):
        table = _floats(rng, (n, 10), special=i % 2 == 1)
        frame, t = FRAMES[i % len(FRAMES)], TIMES[i % len(TIMES)]
        data = codec.section_loads(codec.stamp_ns(t), frame, table)
        cases.append(("section_cloud", {"table": table, "t": t, "frame": frame}, data, None))
    check(cases, [False] * len(cases))


def test_float64_and_clock(rng):
    values = list(SPECIAL) + list(_floats(rng, 20, special=False)) + [3, np.float64(2.5)]
    cases = [("float64", {"value": v}, codec.float64(v), None) for v in values]
    nan = [bool(np.isnan(v)) for v in values]
    for t in TIMES:
        cases.append(("clock", {"t": t}, codec.clock(codec.stamp_ns(t)), None))
        nan.append(False)
    check(cases, nan)


def test_marker_array(rng):
    cases, nan = [], []
    names = ["blade", "flexbeam_1", "tt", "x", "torque_tube", "abcdefg", "é"]
    for i in range(16):
        k = i % 8                                   # up to 7 beams: the 6 colours cycle
        beams = {names[(i + j) % len(names)]: _beam(rng, SIZES[(i + j) % 6], special=i % 2 == 1) for j in range(k)}
        t = TIMES[i % len(TIMES)]
        width = float(abs(_floats(rng, (), special=False))) if i % 3 else 0.02
        ns = codec.stamp_ns(t)
        data = (codec.marker_array(ns, topics.HUB_FRAME, beams, width) if i % 3
                else codec.marker_array(ns, topics.HUB_FRAME, beams))   # default width
        cases.append(("markers", {"beams": beams, "t": t, "line_width": width}, data, None))
        _check_markers(data, beams, t, width)
    # messages.markers keeps the colours as Python floats in float32 fields, so
    # the deserialised message (float32-rounded colours) never compares equal
    # to it; _check_markers compares the content instead
    check(cases, [True] * len(cases))


def _check_markers(data, beams, t, width):
    """Round trip: the deserialised markers hold the inputs."""
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import Marker, MarkerArray
    msg = deserialize_message(data, MarkerArray)
    assert len(msg.markers) == 2 * len(beams)
    sec, nanosec = codec.split_stamp(codec.stamp_ns(t))
    for k, (name, beam) in enumerate(beams.items()):
        for mid, (kind, scale) in enumerate(((Marker.LINE_STRIP, width), (Marker.SPHERE_LIST, 2 * width))):
            m = msg.markers[2 * k + mid]
            assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (sec, nanosec, topics.HUB_FRAME)
            assert (m.ns, m.id, m.type, m.action) == (name, mid, kind, Marker.ADD)
            assert (m.scale.x, m.scale.y, m.scale.z) == (scale, scale, scale)
            colour = np.float32(codec.COLOURS[k % len(codec.COLOURS)] + (1.0,))
            assert np.array_equal(np.float32([m.color.r, m.color.g, m.color.b, m.color.a]), colour)
            pts = np.array([[p.x, p.y, p.z] for p in m.points]).reshape(-1, 3)
            assert np.array_equal(pts, beam.points, equal_nan=True)
            assert m.pose.orientation.w == 1.0 and not m.colors and not m.text and not m.uv_coordinates


def test_diagnostics(rng):
    cases = []
    for i in range(24):
        values = {f"key_{j}" * (j % 3): v for j, v in enumerate(
            [float(x) for x in _floats(rng, i % 5, special=True)] + [i, -7, "text é", True, np.float64(1.5)][: i % 6])}
        level = ("OK", "WARN", "ERROR")[i % 3]
        name, hw, message = FRAMES[i % len(FRAMES)] + ": solver", FRAMES[(i + 3) % len(FRAMES)], "x" * (i % 9)
        t = TIMES[i % len(TIMES)]
        data = codec.diagnostics(name, hw, level, message, values, codec.stamp_ns(t))
        cases.append(("diagnostics", {"name": name, "hardware_id": hw, "level": level, "message": message,
                                      "values": values, "t": t}, data, None))
    check(cases, [False] * len(cases))   # values are strings: NaN compares as "nan"


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="points must have shape"):
        codec.pose_array(0, "f", np.zeros((3, 2)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match="2 rows but quat_wxyz has 3"):
        codec.pose_array(0, "f", np.zeros((2, 3)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match="moment must have 3 components"):
        codec.wrench_stamped(0, "f", (1, 2, 3), (1, 2))
    with pytest.raises(ValueError, match="table must have shape"):
        codec.section_loads(0, "f", np.zeros((4, 9)))
    with pytest.raises(ValueError, match="level must be one of"):
        codec.diagnostics("n", "h", "FINE", "m", {}, 0)
    with pytest.raises(ValueError, match="NUL"):
        codec.wrench_stamped(0, "a\0b", (1, 2, 3), (1, 2, 3))
    with pytest.raises(ValueError, match="int32 seconds"):
        codec.clock(2**31 * 1_000_000_000)
    with pytest.raises(TypeError):
        codec.clock(1.5)
    with pytest.raises(TypeError, match="expected a str"):
        codec.wrench_stamped(0, 7, (1, 2, 3), (1, 2, 3))
    from bearingless_ros.ros import messages
    with pytest.raises(ValueError, match="section-load table must have shape"):
        messages.section_cloud(np.zeros((10, 9)), 0.0)


def test_empty_sequences_as_lists():
    assert codec.pose_array(5, "f", [], []) == codec.pose_array(5, "f", np.zeros((0, 3)), np.zeros((0, 4)))
    assert codec.section_loads(5, "f", []) == codec.section_loads(5, "f", np.zeros((0, 10)))


# ---------------------------------------------------------------------- readers: where a message ends
READ_FRAMES = ["", "a", "ab", "abc", "abcd", "abcde", "abcdef", "abcdefg", "abcdefgh", "rotor_shaft", "é/∂x"]


def _input_messages():
    """``(reader, rosbags type name, what a valid read raises or None, CDR bytes)`` of
    every input type: rclpy's ``serialize_message`` (little endian) with frame ids
    of 0 to 8 bytes and more (the header string then ends at every offset
    modulo 8), airload and bulk load clouds whose data holds every length modulo
    4, a cloud that is not an airload (a load) table, and the same messages big-endian (rosbags'
    serialiser: rclpy writes little endian only)."""
    from geometry_msgs.msg import AccelStamped, TwistStamped, Vector3Stamped, WrenchStamped
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64
    from test_airloads import airload_cloud

    out = []
    for frame in READ_FRAMES:
        for reader, cls in ((codec.read_wrench_stamped, WrenchStamped), (codec.read_twist_stamped, TwistStamped),
                            (codec.read_accel_stamped, AccelStamped), (codec.read_vector3_stamped, Vector3Stamped)):
            m = cls()
            m.header.frame_id = frame
            m.header.stamp.sec, m.header.stamp.nanosec = 17, 999_999_999
            out.append((reader, f"geometry_msgs/msg/{cls.__name__}", None, serialize_message(m)))
        n = 3
        s, f, mo = np.linspace(0.0, 1.0, n), np.arange(3.0 * n).reshape(n, 3), -np.arange(3.0 * n).reshape(n, 3)
        for kw in (dict(), dict(row_pad=1), dict(row_pad=2), dict(row_pad=3), dict(big=True, row_pad=5)):
            out.append((codec.read_airloads, "sensor_msgs/msg/PointCloud2", None,
                        serialize_message(airload_cloud(s, f, mo, frame, **kw))))
        out.append((codec.read_airloads, "sensor_msgs/msg/PointCloud2", None,
                    serialize_message(airload_cloud([], np.zeros((0, 3)), np.zeros((0, 3)), frame))))
        out.append((codec.read_airloads, "sensor_msgs/msg/PointCloud2", codec.LayoutError,
                    serialize_message(airload_cloud(s, f, mo, frame, names=["s", "fx", "fy", "fz", "mx", "my"],
                                                    offsets=[0, 8, 16, 24, 32, 40]))))
        from test_bulk_loads import load_cloud
        idx, w = [0, 2, 1], np.arange(18.0).reshape(3, 6)
        for kw in (dict(), dict(row_pad=1), dict(row_pad=3), dict(big=True, row_pad=2)):
            out.append((codec.read_load_cloud, "sensor_msgs/msg/PointCloud2", None,
                        serialize_message(load_cloud(["a/tip", "b/root", "c/node_1"], idx, w, frame=frame, **kw))))
        out.append((codec.read_load_cloud, "sensor_msgs/msg/PointCloud2", codec.LayoutError,
                    serialize_message(load_cloud([], idx, w, frame=frame, datatypes=[8] * 7))))
    for v in (0.0, -1.5, float("inf")):
        out.append((codec.read_float64, "std_msgs/msg/Float64", None, serialize_message(Float64(data=v))))
    ts = _rosbags_typestore()
    out += [(reader, name, raises, bytes(ts.serialize_cdr(ts.deserialize_cdr(data, name), name, little_endian=False)))
            for reader, name, raises, data in list(out)]
    return out


def _rosbags_typestore():
    typesys = pytest.importorskip("rosbags.typesys")
    return typesys.get_typestore(typesys.Stores.ROS2_JAZZY)


def _read(reader, data):
    """What ``reader`` makes of ``data``: its result, or the WireError class."""
    try:
        return reader(data)
    except codec.LayoutError:
        return codec.LayoutError
    except codec.WireError:
        return codec.WireError


def _same(a, b) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    return a == b or (a != a and b != b)


def test_readers_end_where_the_message_ends():
    """Every input reader takes the bytes rclpy (and rosbags, big endian)
    serialise, and the same bytes followed by the padding a CDR serialiser may
    add at the end — up to the next multiple of 4 bytes, of any content (XCDR
    pads the payload to 4; Fast-CDR leaves padding as the buffer held it) —
    with the same result; one byte more, and anything longer (64 zero bytes:
    an exploratory tester's WrenchStamped), is a WireError (not a
    LayoutError: such bytes are not recorded).  Reference: rosbags'
    deserialiser (the reader a recording is checked with): whatever the
    readers take, it takes (it allows 3 bytes after the end, aligned or not)."""
    ts = _rosbags_typestore()
    for reader, name, raises, data in _input_messages():
        where = f"{reader.__name__} of {len(data)} bytes {data[:24].hex()}..."
        want = _read(reader, data)
        assert want is raises if raises else not isinstance(want, type), f"{where}: {want}"
        allowed = (len(data) + 3) & ~3                 # the end, padded to a multiple of 4
        for extra in (*range(0, 9), 64):
            for fill in (b"\x00", b"\xff"):
                longer = data + fill * extra
                got = _read(reader, longer)
                if len(longer) <= allowed:
                    assert _same(got, want), f"{where} + {extra} x {fill.hex()}: {got}"
                    ts.deserialize_cdr(longer, name)   # rosbags takes it too
                else:
                    assert got is codec.WireError, f"{where} + {extra} x {fill.hex()}: {got}"
