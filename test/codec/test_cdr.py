"""Schema-compiled CDR decoder (bearingless_ros/codec/schema.py).

Reference: an independent CDR implementation, rosbags' typestore for ROS 2
Jazzy.  Every message type it knows (162: geometry, sensor, diagnostic,
visualization, rcl_interfaces, ... messages) is filled with random values —
random sequence lengths including empty ones, so the alignment rules are
exercised — serialised by rosbags in little- and big-endian CDR, and decoded
from its ``ros2msg`` definition text; every field must come back exactly
(floats bit for bit).
"""
from __future__ import annotations

import numpy as np
import pytest

from bearingless_ros.codec.schema import CdrError, Unsupported, compile_schema, to_rows

rosbags_typesys = pytest.importorskip("rosbags.typesys")
TS = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
_NP = {"bool": "?", "byte": "i1", "char": "u1", "int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2",
       "int32": "i4", "uint32": "u4", "int64": "i8", "uint64": "u8", "float32": "f4", "float64": "f8"}


def _value(rng, base):
    if base == "string":
        return "".join(rng.choice(list("abcxyz _/éü∂")) for _ in range(int(rng.integers(0, 6))))
    dt = np.dtype(_NP[base])
    if dt.kind == "f":
        return dt.type(rng.normal() * 10.0 ** int(rng.integers(-3, 4))).item()
    if dt.kind == "b":
        return bool(rng.integers(0, 2))
    info = np.iinfo(dt)
    return int(rng.integers(info.min, info.max, dtype=dt, endpoint=True))


def _array(rng, base, n):
    if base == "string":
        return [_value(rng, base) for _ in range(n)]
    return np.array([_value(rng, base) for _ in range(n)], dtype=_NP[base])


def _instance(rng, name):
    _, fields = TS.fielddefs[name]
    values = {}
    for fname, (kind, detail) in fields:
        if kind == 1:                                   # BASE: (type, string bound)
            v = _value(rng, detail[0])
            values[fname] = v[: detail[1]] if detail[0] == "string" and detail[1] else v
        elif kind == 2:                                 # NAME: nested message
            values[fname] = _instance(rng, detail)
        else:                                           # ARRAY (fixed n) or SEQUENCE (bound, 0 = none)
            (sub_kind, sub), n = detail
            if kind == 4:
                n = int(rng.integers(0, min(n, 3) if n else 4))
            if sub_kind == 1:
                values[fname] = _array(rng, sub[0], n)
            else:
                values[fname] = [_instance(rng, sub) for _ in range(n)]
    return TS.types[name](**values)


def _same_base(mine, ref, base, path):
    if base == "byte":                                  # rosbags: int8; here (and mcap-ros2): uint8 (IDL octet)
        assert type(mine) is int and mine == ref % 256, (path, mine, ref)
    elif base in ("float32", "float64"):
        assert type(mine) is float and np.float64(mine).tobytes() == np.float64(ref).tobytes(), (path, mine, ref)
    else:
        assert mine == ref and type(mine) is type(ref), (path, mine, ref)


def _equal(mine, ref, name, path):
    """``mine`` (decoded here) equals the rosbags message ``ref`` of type
    ``name``, field by field, exactly."""
    consts, fields = TS.fielddefs[name]
    if isinstance(mine, np.void):                       # an element of a structured array
        names = list(mine.dtype.names)
        get = mine.__getitem__
    else:
        names = list(mine._fields)
        get = lambda f: getattr(mine, f)               # noqa: E731
        for cname, ctype, value in consts:              # constants are class attributes
            assert getattr(type(mine), cname) == (value % 256 if ctype == "byte" else value), (path, cname)
    assert names == [f for f, _ in fields], path
    for fname, (kind, detail) in fields:
        a, b, where = get(fname), getattr(ref, fname), f"{path}.{fname}"
        if isinstance(a, np.ndarray) and a.ndim == 0:
            a = a[()]
        if kind == 1:
            _same_base(a.item() if isinstance(a, np.generic) else a, b, detail[0], where)
        elif kind == 2:
            _equal(a, b, detail, where)
        else:
            (sub_kind, sub), _ = detail
            assert len(a) == len(b), where
            if sub_kind == 1 and sub[0] != "string":    # primitive arrays are numpy arrays
                assert isinstance(a, np.ndarray), where
                # the dtype itself (an int16 read as uint16, a bool as uint8, would
                # give the same bytes), then the values in that native dtype
                want = np.dtype("u1" if sub[0] == "byte" else _NP[sub[0]])
                assert a.dtype.newbyteorder("=") == want.newbyteorder("="), (where, a.dtype, want)
                ref_values = np.asarray(b).astype(np.int64) % 256 if sub[0] == "byte" else np.asarray(b)
                assert a.astype(want).tobytes() == np.asarray(ref_values, dtype=want).tobytes(), where
                assert np.array_equal(a, ref_values), where
            else:
                for i, (x, y) in enumerate(zip(a, b)):
                    if sub_kind == 1:
                        _same_base(x, y, sub[0], f"{where}[{i}]")
                    else:
                        _equal(x, y, sub, f"{where}[{i}]")


TYPES = sorted(TS.fielddefs)


@pytest.mark.parametrize("little", [True, False], ids=["le", "be"])
def test_every_jazzy_type_round_trips_exactly(little):
    rng = np.random.default_rng(7 if little else 8)
    checked = 0
    for name in TYPES:
        text = TS.generate_msgdef(name, ros_version=2)[0]
        decode = compile_schema(name, text)
        for _ in range(4):
            ref = _instance(rng, name)
            data = bytes(TS.serialize_cdr(ref, name, little_endian=little))
            _equal(decode(data), ref, name, name)
            checked += 1
    assert checked == 4 * len(TYPES) and len(TYPES) > 150


def test_flat_sequences_are_structured_arrays():
    name = "geometry_msgs/msg/PoseArray"
    decode = compile_schema(name, TS.generate_msgdef(name, ros_version=2)[0])
    Pose, Point, Quat = (TS.types[f"geometry_msgs/msg/{t}"] for t in ("Pose", "Point", "Quaternion"))
    poses = [Pose(position=Point(x=i, y=2.0 * i, z=-1.5), orientation=Quat(x=0, y=0, z=0, w=1.0)) for i in range(5)]
    hdr = TS.types["std_msgs/msg/Header"](stamp=TS.types["builtin_interfaces/msg/Time"](sec=3, nanosec=7),
                                          frame_id="rotor_hub")
    msg = decode(bytes(TS.serialize_cdr(TS.types[name](header=hdr, poses=poses), name)))
    big = decode(bytes(TS.serialize_cdr(TS.types[name](header=hdr, poses=poses), name, little_endian=False)))
    assert big.header == msg.header and type(big) is type(msg)     # one message class for both byte orders
    assert msg.header.frame_id == "rotor_hub" and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 7)
    xyz = to_rows(msg.poses["position"])
    np.testing.assert_array_equal(xyz, [[i, 2.0 * i, -1.5] for i in range(5)])
    assert xyz.shape == (5, 3) and xyz.dtype == np.float64


def test_bad_payloads_and_unsupported_schemas():
    name = "geometry_msgs/msg/WrenchStamped"
    decode = compile_schema(name, TS.generate_msgdef(name, ros_version=2)[0])
    ref = TS.serialize_cdr(_instance(np.random.default_rng(0), name), name)
    with pytest.raises(CdrError, match="too short"):
        decode(bytes(ref)[:-8])
    with pytest.raises(CdrError, match="encapsulation header"):
        decode(b"\x00")
    with pytest.raises(Unsupported, match="encapsulation 0x0007"):     # XCDR2 is not plain CDR
        decode(b"\x00\x07\x00\x00" + bytes(ref)[4:])
    with pytest.raises(Unsupported, match="wstring"):
        compile_schema("pkg/msg/T", "wstring name\n")
    with pytest.raises(Unsupported, match="not defined"):
        compile_schema("pkg/msg/T", "pkg/Missing m\n")
    with pytest.raises(CdrError, match="exceeds its bound"):
        compile_schema("pkg/msg/T", "int32[<=2] v\n")(b"\x00\x01\x00\x00" + np.array([3, 1, 2, 3], "<u4").tobytes())
