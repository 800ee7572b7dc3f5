"""CDR bytes of every message the rotor node publishes, written from numpy arrays.

The mirror of the schema-compiled decoders in ``logs/cdr.py``: instead of
building an rclpy message object per pose, point field or marker point and
serialising it with ``rclpy.serialization.serialize_message``, each function
here returns the serialised message directly as ``bytes``, ready for
``publisher.publish(data)`` and for the recording.  The content is that of the
same-named conversion in ``messages.py`` (the tests check every function byte
for byte against ``serialize_message`` of it); no rclpy import is needed.

Encoding, as rmw_fastrtps (Fast-CDR 2, ``DDS_CDR``) writes it for ROS 2 Jazzy:
the 4-byte encapsulation header ``00 01 00 00`` (plain CDR, little endian),
then XCDR1 plain CDR — every primitive aligned to its own size (float64 to 8)
relative to the first byte after the header; a string is a uint32 length
counting the terminating NUL, the UTF-8 bytes and the NUL; a sequence is a
uint32 count and its elements, and an empty sequence adds no alignment
padding.  Padding bytes are written as zeros (Fast-CDR leaves them as
whatever the buffer held; readers ignore them).

Times: the node's stamps are integer nanoseconds, ``stamp_ns(t)`` of the
simulated time in seconds — the one rounding rule ``messages.stamp`` uses too.
"""
from __future__ import annotations

import operator
import struct
from functools import lru_cache

import numpy as np

__all__ = [
    "HUB_FRAME", "SECTION_FIELDS", "COLOURS", "ENCAPSULATION", "stamp_ns", "split_stamp", "section_table",
    "diagnostic_value", "pose_array", "wrench_stamped", "section_loads", "float64", "clock", "marker_array",
    "diagnostics", "WireError", "LayoutError", "read_wrench_stamped", "read_float64", "node_frame",
    "read_twist_stamped", "read_accel_stamped", "twist_stamped", "accel_stamped", "SHAFT_FRAME",
    "AIRLOAD_FIELDS", "read_airloads",
]

HUB_FRAME = "rotor_hub"
SHAFT_FRAME = "rotor_shaft"      # the non-rotating shaft frame of hub/twist and hub/accel
#: fields of the section-load point cloud, all float64, in this order (8 bytes apart)
SECTION_FIELDS = ("x", "y", "z", "s", "fx", "fy", "fz", "mx", "my", "mz")
#: fields an airload cloud must have, each float64 with count 1 (any offsets, more fields allowed)
AIRLOAD_FIELDS = ("s", "fx", "fy", "fz", "mx", "my", "mz")
#: RGB line colours of the beams' markers, cycled in beam order
COLOURS = ((0.12, 0.47, 0.71), (0.84, 0.15, 0.16), (0.17, 0.63, 0.17), (1.0, 0.5, 0.05),
           (0.58, 0.4, 0.74), (0.55, 0.34, 0.29))
#: CDR encapsulation header: representation id CDR_LE (0x0001), options 0
ENCAPSULATION = b"\x00\x01\x00\x00"

_NS = 1_000_000_000
_INT32 = (-(1 << 31), (1 << 31) - 1)
_ZEROS = bytes(8)
_U8 = struct.Struct("<B")
_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")
_TIME = struct.Struct("<iI")                  # builtin_interfaces/Time: int32 sec, uint32 nanosec
_F64 = struct.Struct("<d")
_F64X3 = struct.Struct("<3d")
_F64X6 = struct.Struct("<6d")
_U32X2 = struct.Struct("<2I")
_F32X4 = struct.Struct("<4f")
_FLOAT64_DATATYPE = 8                         # sensor_msgs/PointField.FLOAT64
_LEVELS = {"OK": 0, "WARN": 1, "ERROR": 2}    # diagnostic_msgs/DiagnosticStatus levels (byte)
_LINE_STRIP, _SPHERE_LIST, _ADD = 4, 7, 0     # visualization_msgs/Marker type and action constants


# ---------------------------------------------------------------- primitives
def stamp_ns(t: float) -> int:
    """Integer nanoseconds of ``t`` seconds (rounded to the nearest ns): the
    stamp of every message published at simulated (or epoch) time ``t``."""
    return int(round(t * 1e9))


def split_stamp(ns: int) -> tuple[int, int]:
    """``(sec, nanosec)`` of a stamp in ns, as ``builtin_interfaces/Time``
    holds it (``0 <= nanosec < 1e9``; ``sec`` must fit an int32)."""
    sec, nsec = divmod(operator.index(ns), _NS)
    if not _INT32[0] <= sec <= _INT32[1]:
        raise ValueError(f"stamp {ns} ns does not fit builtin_interfaces/Time (int32 seconds)")
    return sec, nsec


def _align(b: bytearray, k: int) -> None:
    """Pad ``b`` with zeros to a multiple of ``k`` bytes after the encapsulation header."""
    r = (len(b) - 4) % k
    if r:
        b += _ZEROS[:k - r]


def _string_uncached(s: str) -> bytes:
    """CDR string (length incl. NUL, UTF-8 bytes, NUL) without its alignment
    (a uint32: 4)."""
    if not isinstance(s, str):
        raise TypeError(f"expected a str, got {type(s).__name__} {s!r}")
    raw = s.encode("utf-8")
    if b"\0" in raw:
        raise ValueError(f"string {s!r} contains a NUL character")
    return _U32.pack(len(raw) + 1) + raw + b"\0"


#: frame ids, names and keys repeat every cycle
_string = lru_cache(maxsize=4096)(_string_uncached)


def _put_string(b: bytearray, s: str, string=_string) -> None:
    _align(b, 4)
    b += string(s)


def _header(stamp: int, frame_id: str) -> bytearray:
    """Encapsulation header and ``std_msgs/Header`` (stamp, frame id)."""
    b = bytearray(ENCAPSULATION)
    b += _TIME.pack(*split_stamp(stamp))
    b += _string(frame_id)                    # at offset 8: already aligned
    return b


def _rows(a, width: int, name: str) -> np.ndarray:
    """``a`` as a C-contiguous little-endian float64 (n, width) array."""
    arr = np.asarray(a, dtype="<f8")
    if arr.shape == (0,):                      # an empty list
        arr = arr.reshape(0, width)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (n, {width}), got {np.shape(a)}")
    return np.ascontiguousarray(arr)


def _vector3(v, name: str) -> tuple[float, float, float]:
    try:
        x, y, z = v
    except (TypeError, ValueError):
        raise ValueError(f"{name} must have 3 components, got {v!r}") from None
    return float(x), float(y), float(z)


# ---------------------------------------------------------------- shared content
def node_frame(beam: str, point: int, n_points: int, hub_aligned: bool = False) -> str:
    """Frame id of a beam node (``root``/``tip`` for the ends)."""
    name = "root" if point == 0 else "tip" if point == n_points - 1 else f"node_{point}"
    return f"{beam}/{name}" + ("/hub_aligned" if hub_aligned else "")


def section_table(beam) -> np.ndarray:
    """(n_points, 10) rows ``x, y, z`` (m, rotor_hub), ``s`` (m), ``fx, fy,
    fz`` (N), ``mx, my, mz`` (N m) of a ``BeamResult``: the internal force
    and moment at each node in hub-frame components, the mean of the two
    adjacent elements (the end nodes take their element's value).  The
    content of the ``section_loads`` point cloud (``SECTION_FIELDS``)."""
    n = len(beam.s)
    fh, mh = beam.forces_hub, beam.moments_hub
    node_f = np.empty((n, 3))
    node_m = np.empty((n, 3))
    node_f[0], node_m[0] = fh[0], mh[0]
    node_f[-1], node_m[-1] = fh[-1], mh[-1]
    node_f[1:-1] = 0.5 * (fh[:-1] + fh[1:])
    node_m[1:-1] = 0.5 * (mh[:-1] + mh[1:])
    return np.column_stack([beam.points, beam.s, node_f, node_m]).astype("<f8", copy=False)


def diagnostic_value(v) -> str:
    """The string of one diagnostic key/value: floats with 6 significant digits."""
    return f"{v:.6g}" if isinstance(v, float) else str(v)


# ---------------------------------------------------------------- messages
def pose_array(stamp: int, frame_id: str, points, quat_wxyz) -> bytes:
    """``geometry_msgs/PoseArray``: one pose per row of ``points`` (n, 3) (m)
    and ``quat_wxyz`` (n, 4) (unit quaternions, scalar first as the solver
    stores them; the message's order is x, y, z, w)."""
    p = _rows(points, 3, "points")
    q = _rows(quat_wxyz, 4, "quat_wxyz")
    n = len(p)
    if len(q) != n:
        raise ValueError(f"points has {n} rows but quat_wxyz has {len(q)}")
    b = _header(stamp, frame_id)
    _align(b, 4)
    b += _U32.pack(n)
    if n:
        poses = np.empty((n, 7), dtype="<f8")  # geometry_msgs/Pose: position x y z, orientation x y z w
        poses[:, :3] = p
        poses[:, 3:6] = q[:, 1:]
        poses[:, 6] = q[:, 0]
        _align(b, 8)
        b += poses.tobytes()
    return bytes(b)


def wrench_stamped(stamp: int, frame_id: str, force, moment) -> bytes:
    """``geometry_msgs/WrenchStamped``: ``force`` (3,) (N) and ``moment``
    (3,) (N m) in ``frame_id``."""
    try:
        if len(force) != 3 or len(moment) != 3:
            raise ValueError
        values = _F64X6.pack(*force, *moment)
    except (TypeError, ValueError, struct.error):   # the slow path names what is wrong
        values = _F64X6.pack(*_vector3(force, "force"), *_vector3(moment, "moment"))
    b = _header(stamp, frame_id)
    _align(b, 8)
    b += values
    return bytes(b)


def _section_fields_block() -> bytes:
    """The constant run of a section-load cloud from its ``fields`` sequence
    through ``point_step``: it starts 4-aligned and holds nothing wider than
    4 bytes, so its bytes do not depend on what precedes it."""
    b = bytearray(ENCAPSULATION)
    b += _U32.pack(len(SECTION_FIELDS))
    for i, name in enumerate(SECTION_FIELDS):
        _put_string(b, name)
        _align(b, 4)
        b += _U32.pack(8 * i)                  # offset
        b += _U8.pack(_FLOAT64_DATATYPE)       # datatype
        _align(b, 4)
        b += _U32.pack(1)                      # count
    b += _U8.pack(0)                           # is_bigendian
    _align(b, 4)
    b += _U32.pack(8 * len(SECTION_FIELDS))    # point_step
    return bytes(b[4:])


_SECTION_BLOCK = _section_fields_block()
_POINT_STEP = 8 * len(SECTION_FIELDS)


def section_loads(stamp: int, frame_id: str, table) -> bytes:
    """``sensor_msgs/PointCloud2`` of a section-load ``table`` (n, 10)
    (``section_table``): height 1, width n, one float64 field per
    ``SECTION_FIELDS`` entry, little endian, dense."""
    data = _rows(table, len(SECTION_FIELDS), "table").tobytes()
    n = len(data) // _POINT_STEP
    b = _header(stamp, frame_id)
    _align(b, 4)
    b += _U32X2.pack(1, n)                     # height, width
    b += _SECTION_BLOCK
    b += _U32X2.pack(_POINT_STEP * n, len(data))   # row_step, data count
    b += data
    b += b"\x01"                               # is_dense
    return bytes(b)


def float64(value: float) -> bytes:
    """``std_msgs/Float64``."""
    return ENCAPSULATION + _F64.pack(float(value))


def clock(stamp: int) -> bytes:
    """``rosgraph_msgs/Clock`` at ``stamp`` (ns)."""
    return ENCAPSULATION + _TIME.pack(*split_stamp(stamp))


# A marker's fields after its points — colors, texture_resource, texture,
# uv_coordinates, text, mesh_resource, mesh_file, mesh_use_embedded_materials —
# are all empty and at most 4-aligned, and they start 4-aligned (after the
# points' count, or after n 24-byte points at an 8-aligned offset).
def _marker_tail() -> bytes:
    b = bytearray(ENCAPSULATION)
    b += _U32.pack(0)                          # colors
    _put_string(b, "")                         # texture_resource
    _align(b, 4)
    b += _TIME.pack(0, 0)                      # texture.header.stamp
    _put_string(b, "")                         # texture.header.frame_id
    _put_string(b, "")                         # texture.format
    _align(b, 4)
    b += _U32.pack(0)                          # texture.data
    b += _U32.pack(0)                          # uv_coordinates
    _put_string(b, "")                         # text
    _put_string(b, "")                         # mesh_resource
    _put_string(b, "")                         # mesh_file.filename
    _align(b, 4)
    b += _U32.pack(0)                          # mesh_file.data
    b += b"\x00"                               # mesh_use_embedded_materials
    return bytes(b[4:])


_MARKER_TAIL = _marker_tail()
_IDENTITY_POSE = struct.pack("<7d", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def marker_array(stamp: int, beams: dict, line_width: float = 0.02) -> bytes:
    """``visualization_msgs/MarkerArray``: the deformed reference line of
    every beam (LINE_STRIP, width ``line_width`` m) and its nodes
    (SPHERE_LIST, diameter 2 ``line_width``) in ``rotor_hub``; ``beams``
    maps names to objects with ``points`` (n, 3) (m)."""
    head = _TIME.pack(*split_stamp(stamp)) + _string(HUB_FRAME)
    b = bytearray(ENCAPSULATION)
    b += _U32.pack(2 * len(beams))
    width = float(line_width)
    for k, (name, beam) in enumerate(beams.items()):
        r, g, bl = COLOURS[k % len(COLOURS)]
        pts = _rows(beam.points, 3, f"beams[{name!r}].points")
        raw = pts.tobytes()                    # geometry_msgs/Point[]: x y z float64
        for mid, (kind, scale) in enumerate(((_LINE_STRIP, width), (_SPHERE_LIST, 2.0 * width))):
            _align(b, 4)
            b += head
            _put_string(b, name)               # ns
            _align(b, 4)
            b += struct.pack("<3i", mid, kind, _ADD)
            _align(b, 8)
            b += _IDENTITY_POSE
            b += _F64X3.pack(scale, scale, scale)
            b += _F32X4.pack(r, g, bl, 1.0)    # color (float32 at an 8-aligned offset)
            b += _TIME.pack(0, 0)              # lifetime
            b += b"\x00"                       # frame_locked
            _align(b, 4)
            b += _U32.pack(len(pts))
            if len(pts):
                _align(b, 8)
                b += raw
            b += _MARKER_TAIL
    return bytes(b)


def diagnostics(name: str, hardware_id: str, level: str, message: str, values: dict, stamp: int) -> bytes:
    """``diagnostic_msgs/DiagnosticArray`` with one status (``level`` one of
    OK, WARN, ERROR) whose key/values are ``values`` as strings
    (``diagnostic_value``); header frame id empty."""
    if level not in _LEVELS:
        raise ValueError(f"diagnostic level must be one of {', '.join(_LEVELS)}, got {level!r}")
    b = _header(stamp, "")
    _align(b, 4)
    b += _U32.pack(1)                          # status
    b += _U8.pack(_LEVELS[level])
    _put_string(b, name)
    _put_string(b, message)
    _put_string(b, hardware_id)
    _align(b, 4)
    b += _U32.pack(len(values))
    for k, v in values.items():
        _put_string(b, str(k))
        _put_string(b, diagnostic_value(v), _string_uncached)
    return bytes(b)


# ---------------------------------------------------------------------- inputs
class WireError(ValueError):
    """Bytes that are not a well-formed message of the expected type."""


_BYTE_ORDER = {b"\x00\x01": "<", b"\x00\x00": ">"}      # CDR_LE, CDR_BE encapsulation ids


def _order(data: bytes, what: str) -> str:
    order = _BYTE_ORDER.get(bytes(data[:2]))
    if order is None or len(data) < 4:
        raise WireError(f"{what}: not plain-CDR bytes (encapsulation {bytes(data[:4]).hex() or 'missing'})")
    return order


def _check_end(data: bytes, end: int, what: str) -> None:
    """``WireError`` unless the message whose last field ends at byte ``end``
    (counted from the start of ``data``, encapsulation header included) is
    all of ``data``, or all of it but the padding a CDR serialiser may add at
    the end: up to the next multiple of 4 bytes (XCDR pads a payload to 4;
    the padding's content is not checked, Fast-CDR leaves it as the buffer
    held it).  rclpy's ``serialize_message`` and rmw_fastrtps send no such
    padding; rosbags' deserialiser allows up to 3 bytes after the end, so
    whatever passes here, it reads (the recording stays decodable)."""
    if not end <= len(data) <= (end + 3) & ~3:
        raise WireError(f"{what}: {len(data)} bytes, but the message ends at byte {end}"
                        f" (at most {(end + 3) & ~3} with padding to a multiple of 4)")


def read_wrench_stamped(data: bytes, what: str = "WrenchStamped") -> tuple[int, str, tuple, tuple]:
    """``(stamp ns, frame_id, force (3,) N, torque (3,) N m)`` of the CDR bytes
    of a ``geometry_msgs/WrenchStamped`` (either byte order); ``WireError``
    for truncated or malformed bytes, and for bytes after the message's end
    beyond its padding to a multiple of 4 (``_check_end``, every reader).
    ``TwistStamped`` and ``AccelStamped`` have the same layout (header, two
    Vector3): ``read_twist_stamped``, ``read_accel_stamped``."""
    o = _order(data, what)
    try:
        sec, nsec, n = struct.unpack_from(o + "iII", data, 4)
        end = 16 + n
        if n < 1 or end > len(data) or data[end - 1] != 0:
            raise WireError(f"{what}: bad frame_id string")
        frame = bytes(data[16:end - 1]).decode("utf-8")
        off = 4 + ((end - 4 + 7) & ~7)
        v = struct.unpack_from(o + "6d", data, off)
    except (struct.error, UnicodeDecodeError) as exc:
        raise WireError(f"{what}: malformed bytes ({exc})") from None
    _check_end(data, off + 48, what)
    return sec * _NS + nsec, frame, v[0:3], v[3:6]


def read_vector3_stamped(data: bytes) -> tuple[int, str, tuple]:
    """``(stamp ns, frame_id, (x, y, z))`` of the CDR bytes of a
    ``geometry_msgs/Vector3Stamped`` (either byte order); ``WireError`` for
    truncated or malformed bytes, or bytes after its end (``_check_end``)."""
    o = _order(data, "Vector3Stamped")
    try:
        sec, nsec, n = struct.unpack_from(o + "iII", data, 4)
        end = 16 + n
        if n < 1 or end > len(data) or data[end - 1] != 0:
            raise WireError("Vector3Stamped: bad frame_id string")
        frame = bytes(data[16:end - 1]).decode("utf-8")
        off = 4 + ((end - 4 + 7) & ~7)
        v = struct.unpack_from(o + "3d", data, off)
    except (struct.error, UnicodeDecodeError) as exc:
        raise WireError(f"Vector3Stamped: malformed bytes ({exc})") from None
    _check_end(data, off + 24, "Vector3Stamped")
    return sec * _NS + nsec, frame, v


def vector3_stamped(stamp: int, frame_id: str, v) -> bytes:
    """``geometry_msgs/Vector3Stamped`` of ``v`` (3,) in ``frame_id``."""
    b = _header(stamp, frame_id)
    _align(b, 8)
    b += struct.pack("<3d", *_vector3(v, "vector"))
    return bytes(b)
class LayoutError(WireError):
    """A well-formed message whose content does not have the layout the
    input needs (a point cloud without the airload fields, inconsistent
    steps): unlike other ``WireError``s it can be recorded."""


def _cdr_string(data, off: int, o: str, what: str) -> tuple[str, int]:
    off = 4 + ((off - 4 + 3) & ~3)
    (n,) = struct.unpack_from(o + "I", data, off)
    end = off + 4 + n
    if n < 1 or end > len(data) or data[end - 1] != 0:
        raise WireError(f"{what}: bad string at byte {off}")
    return bytes(data[off + 4:end - 1]).decode("utf-8"), end


def read_airloads(data: bytes) -> tuple[int, str, np.ndarray, np.ndarray, np.ndarray]:
    """``(stamp ns, frame_id, s (n,) m, force (n, 3) N/m, moment (n, 3) N m/m)``
    of the CDR bytes of a ``sensor_msgs/PointCloud2`` airload cloud (docs/ros.md):
    float64 fields ``s fx fy fz mx my mz`` (count 1, any offsets that fit in
    ``point_step`` without overlapping; other fields are ignored), the points
    ``height x width`` in rows of ``row_step`` bytes (``row_step >= width
    point_step``, ``data`` exactly ``height row_step`` bytes), in the byte order
    ``is_bigendian`` says.  A cloud without points (``height`` or ``width`` 0)
    gives empty arrays whatever its fields.  ``WireError`` for bytes that are not
    a PointCloud2 (bytes after its end too, ``_check_end``), ``LayoutError`` for
    a PointCloud2 that is not an airload table.  The arrays are contiguous copies.

    The run of bytes from ``fields`` through ``point_step`` (the layout) is
    parsed and checked once per layout: a stack sends the same one every time."""
    o = _order(data, "PointCloud2")
    try:
        sec, nsec = struct.unpack_from(o + "iI", data, 4)
        frame, off = _cdr_string(data, 12, o, "PointCloud2 frame_id")
        off = 4 + ((off - 4 + 3) & ~3)
        height, width = struct.unpack_from(o + "II", data, off)
        off += 8
        layout = None
        view = memoryview(data)
        for block, known in _LAYOUTS:
            if view[off:off + len(block)] == block:
                layout = known
                off += len(block)
                break
        if layout is None:
            layout, end = _parse_layout(data, off, o)
            if len(_LAYOUTS) >= 8:
                _LAYOUTS.pop()
            _LAYOUTS.insert(0, (bytes(data[off:end]), layout))
            off = end
        row_step, n_data = struct.unpack_from(o + "II", data, off)
        off += 8
        if off + n_data + 1 > len(data) or data[off + n_data] > 1:
            raise WireError("PointCloud2: bad data or is_dense")
        payload = view[off:off + n_data]
        _check_end(data, off + n_data + 1, "PointCloud2")
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise WireError(f"PointCloud2: malformed bytes ({exc})") from None
    dt, point_step, problem = layout
    stamp = sec * _NS + nsec
    n = height * width
    if n == 0:
        if n_data:
            raise LayoutError(f"airload cloud without points has {n_data} data bytes")
        return stamp, frame, np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
    if problem:
        raise LayoutError(problem)
    if row_step < width * point_step or n_data != height * row_step:
        raise LayoutError(f"airload cloud steps are inconsistent: {height} x {width} points of point_step "
                          f"{point_step}, row_step {row_step} (at least width x point_step = {width * point_step}), "
                          f"{n_data} data bytes (must be height x row_step = {height * row_step})")
    if row_step == width * point_step:
        rows = np.frombuffer(payload, dtype=dt, count=n)
    else:
        rows = np.ndarray((height, width), dtype=dt, buffer=payload, strides=(row_step, point_step)).ravel()
    table = rows.astype(_AIRLOAD_PACKED).view("=f8").reshape(n, 7)
    return stamp, frame, table[:, 0].copy(), table[:, 1:4].copy(), table[:, 4:7].copy()


_AIRLOAD_PACKED = np.dtype([(k, "=f8") for k in AIRLOAD_FIELDS])
_LAYOUTS: list = []          # (layout bytes, (dtype, point_step, problem)), most recent first


def _parse_layout(data, off: int, o: str) -> tuple[tuple, int]:
    """``((dtype or None, point_step, problem), end)`` of the layout run of a
    PointCloud2 from ``fields`` through ``point_step`` at ``off``; ``problem``
    says why it is not an airload table ("" if it is).  The run starts
    4-aligned and holds nothing wider than 4 bytes, so its meaning does not
    depend on what precedes it."""
    (n_fields,) = struct.unpack_from(o + "I", data, off)
    off += 4
    if n_fields > 10000 or n_fields * 13 > len(data):
        raise WireError(f"PointCloud2: {n_fields} fields in {len(data)} bytes")
    fields = {}
    duplicate = None
    for _ in range(n_fields):
        name, off = _cdr_string(data, off, o, "PointField name")
        off = 4 + ((off - 4 + 3) & ~3)
        f_off, f_type = struct.unpack_from(o + "IB", data, off)
        off = 4 + ((off + 5 - 4 + 3) & ~3)
        (f_count,) = struct.unpack_from(o + "I", data, off)
        off += 4
        if name in fields:
            duplicate = name
        fields[name] = (f_off, f_type, f_count)
    big = data[off]
    off = 4 + ((off + 1 - 4 + 3) & ~3)
    (point_step,) = struct.unpack_from(o + "I", data, off)
    off += 4
    if big > 1:
        raise WireError(f"PointCloud2: is_bigendian byte {big}")
    return _check_layout(fields, duplicate, point_step, bool(big)), off


def _check_layout(fields: dict, duplicate, point_step: int, big: bool) -> tuple:
    """``(dtype, point_step, "")`` of an airload table's point, or ``(None,
    point_step, why not)``."""
    if duplicate is not None:
        return None, point_step, f"airload cloud has the field {duplicate!r} twice"
    missing = [k for k in AIRLOAD_FIELDS if k not in fields]
    if missing:
        return None, point_step, (f"airload cloud lacks the field(s) {', '.join(missing)} (needs float64 "
                                  f"{' '.join(AIRLOAD_FIELDS)}; has {' '.join(fields) or 'none'})")
    spans = []
    for k in AIRLOAD_FIELDS:
        f_off, f_type, f_count = fields[k]
        if f_type != _FLOAT64_DATATYPE or f_count != 1:
            return None, point_step, (f"airload field {k!r} must be FLOAT64 ({_FLOAT64_DATATYPE}) with count 1, "
                                      f"got datatype {f_type}, count {f_count}")
        if f_off + 8 > point_step:
            return None, point_step, f"airload field {k!r} at offset {f_off} does not fit in point_step {point_step}"
        spans.append((f_off, k))
    spans.sort()
    for (a, ka), (b, kb) in zip(spans, spans[1:]):
        if b < a + 8:
            return None, point_step, f"airload fields {ka!r} (offset {a}) and {kb!r} (offset {b}) overlap"
    e = ">" if big else "<"
    dt = np.dtype({"names": list(AIRLOAD_FIELDS), "formats": [e + "f8"] * len(AIRLOAD_FIELDS),
                   "offsets": [fields[k][0] for k in AIRLOAD_FIELDS], "itemsize": point_step})
    return dt, point_step, ""


def read_twist_stamped(data: bytes) -> tuple[int, str, tuple, tuple]:
    """``(stamp ns, frame_id, linear (3,) m/s, angular (3,) rad/s)`` of a
    ``geometry_msgs/TwistStamped``."""
    return read_wrench_stamped(data, "TwistStamped")


def read_accel_stamped(data: bytes) -> tuple[int, str, tuple, tuple]:
    """``(stamp ns, frame_id, linear (3,) m/s^2, angular (3,) rad/s^2)`` of a
    ``geometry_msgs/AccelStamped``."""
    return read_wrench_stamped(data, "AccelStamped")


def twist_stamped(stamp: int, frame_id: str, linear, angular) -> bytes:
    """CDR bytes of a ``geometry_msgs/TwistStamped`` (the WrenchStamped layout)."""
    return wrench_stamped(stamp, frame_id, linear, angular)


def accel_stamped(stamp: int, frame_id: str, linear, angular) -> bytes:
    """CDR bytes of a ``geometry_msgs/AccelStamped`` (the WrenchStamped layout)."""
    return wrench_stamped(stamp, frame_id, linear, angular)


def read_float64(data: bytes) -> float:
    """The value of the CDR bytes of a ``std_msgs/Float64`` (12 bytes:
    ``WireError`` for fewer or more)."""
    o = _order(data, "Float64")
    try:
        (value,) = struct.unpack_from(o + "d", data, 4)
    except struct.error as exc:
        raise WireError(f"Float64: malformed bytes ({exc})") from None
    _check_end(data, 12, "Float64")
    return value
