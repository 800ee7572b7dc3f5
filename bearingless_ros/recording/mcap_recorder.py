"""Recording ROS 2 messages to MCAP files in the layout rosbag2 writes.

rosbag2-compatible means (MCAP ``ros2`` profile): header profile ``ros2``;
one schema per message type named ``pkg/msg/Type`` with encoding
``ros2msg`` and the full ``.msg`` text including its dependencies, in the
layout of rosbag2's message-definition cache (each after a newline, a line
of 80 ``=`` and ``MSG: pkg/Type``); channels with message encoding
``cdr`` and metadata ``offered_qos_profiles`` (YAML, metadata-v9 string form)
and ``topic_type_hash`` (RIHS01, from the installed type description);
messages serialised with ``rclpy.serialization`` exactly as the middleware
sends them (or their CDR bytes as given); LZ4-compressed chunks with
message indexes, and a summary and footer when the file is finished.  The
records are built here (with ``mcap.records``) and written by one file
layer (``RecordFile``), so that the recorder always knows which bytes on
disk are complete: a fault of the disk never leaves a partial record at
the end of the file, and the file is finished as far as the disk lets it
(``McapRecorder.salvage``).  ``splits.SplitRecorder`` builds on it: size
and duration splits, and resumption into a new file after a fault.

Metadata records: ``bearingless_ros`` (our keys: model, model text, node
parameters), written when the file is opened so that a killed run keeps it;
``rosbag2``, written once when the file is finished, holds only what Jazzy's
``rosbag2_storage_mcap`` writes and reads (``MCAPStorage::update_metadata`` /
``read_metadata``): ``serialized_metadata`` — the YAML of ``BagMetadata``
version 9 with the final counts — and ``ROS_DISTRO``.  Without
``serialized_metadata`` rosbag2 assumes version 8 and decodes the QoS
policies as integers, which fails on the v9 strings.

Memory stays bounded: chunks are compressed and written as they fill
(``chunk_size``, default 1 MiB of messages).  A process killed before ``close`` leaves a
file without summary or footer whose complete chunks can still be read —
``recover`` rewrites them into a finished file (``bearingless-rotor log
recover``).
"""
from __future__ import annotations

import errno
import os
import re
import stat
import struct
import sys
import zlib
from dataclasses import dataclass
from pathlib import Path

__all__ = ["McapRecorder", "OWN_METADATA", "RecordFile", "RecorderFault", "RecoverError", "bag_metadata",
           "check_replaceable", "message_definition", "qos_metadata", "recover", "type_hash"]

OWN_METADATA = "bearingless_ros"     # name of our metadata record
ROSBAG2_METADATA = "rosbag2"         # the record rosbag2 reads
BAG_METADATA_VERSION = 9             # rosbag2_storage BagMetadata version of Jazzy
_CUSTOM_KEYS = ("recorder", "model", "config", "node")   # short keys also put in custom_data

# rosbag2_cpp LocalMessageDefinitionSource (message_definitions/local_message_definition_source.cpp):
# the first token of every line is a field type; these are the primitives it skips
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
               "uint32", "int64", "uint64", "string"}
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_DELIMITER = "=" * 80 + "\n"
MAGIC = b"\x89MCAP0\r\n"


def check_replaceable(path: str | Path) -> bool:
    """Whether a recording may be written at ``path``: ``OSError`` (its
    ``filename`` the path) unless it is missing, an empty file or an MCAP
    file (an earlier recording, replaced); a device, FIFO, socket or folder,
    or a file that is no MCAP, is never truncated, replaced or removed.
    Returns True when there is an earlier recording (non-empty) to replace."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    if not stat.S_ISREG(st.st_mode):
        raise OSError(errno.EEXIST, "not a regular file (a device, FIFO, socket or folder); a recording must be "
                                    "a file, and this is not replaced", str(path))
    if not st.st_size:
        return False
    with open(path, "rb") as fh:
        if fh.read(len(MAGIC)) != MAGIC:
            raise OSError(errno.EEXIST, "an existing file that is not an MCAP recording; it is not replaced",
                          str(path))
    return True


_MESSAGE = struct.Struct("<BQHIQQ")      # Message record head: opcode, length, channel, sequence, log, publish
_INDEX_ENTRY = struct.Struct("<QQ")      # MessageIndex entry: log time, offset in the chunk
_FEED = 64 * 1024                        # bytes of a chunk compressed at a time (LZ4's block size)


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(sys.prefix) / "share")
    return dirs


def _msg_file(type_name: str) -> Path:
    """The .msg file of ``pkg/Type`` or ``pkg/msg/Type``."""
    parts = type_name.split("/")
    if len(parts) not in (2, 3):
        raise ValueError(f"expected pkg/msg/Type or pkg/Type, got {type_name!r}")
    pkg, ns, name = (parts[0], "msg", parts[1]) if len(parts) == 2 else parts
    for d in _share_dirs():
        f = d / pkg / ns / f"{name}.msg"
        if f.is_file():
            return f
    raise FileNotFoundError(f"no definition of {pkg}/{ns}/{name} under AMENT_PREFIX_PATH or {sys.prefix}/share")


def _dependencies(pkg: str, text: str) -> list[str]:
    """Non-primitive field types of a .msg text as rosbag2 finds them
    (``parse_msg_dependencies``): ``pkg/Type`` names, sorted (a std::set)."""
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{pkg}/{t}")
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """Full ``ros2msg`` text of ``pkg/msg/Type`` with its dependencies, byte
    for byte as rosbag2's message-definition cache builds it
    (``LocalMessageDefinitionSource::get_full_text``): the .msg file as it
    is, then depth first, each dependency once, in sorted order per level:
    a newline, 80 ``=``, ``MSG: pkg/Type`` and that file's text."""
    pkg, _, name = type_name.partition("/msg/")
    if not name:
        raise ValueError(f"expected pkg/msg/Type, got {type_name!r}")
    seen: set[str] = set()

    def full(t: str, depth: int) -> str:
        if depth <= 0:
            raise ValueError(f"message definitions nested too deeply resolving {type_name}")
        text = _msg_file(t).read_text()
        out = text
        for dep in _dependencies(t.split("/")[0], text):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + _DELIMITER + f"MSG: {dep}\n" + full(dep, depth - 1)
        return out

    return full(type_name, 50)


def type_hash(type_name: str) -> str | None:
    """RIHS01 type-description hash of ``pkg/msg/Type`` as the installed
    rosidl generated it (``share/<pkg>/msg/<Type>.json``, written by
    ``rosidl_generator_type_description``; the hash rclcpp reports and
    rosbag2 stores as ``topic_type_hash``), or None when not installed.
    The rclpy message classes of this environment expose no hash attribute."""
    import json

    pkg, _, name = type_name.partition("/msg/")
    for d in _share_dirs():
        f = d / pkg / "msg" / f"{name}.json"
        if f.is_file():
            try:
                hashes = json.loads(f.read_text()).get("type_hashes", [])
            except (OSError, ValueError):
                return None
            for h in hashes:
                if h.get("type_name") == type_name and str(h.get("hash_string", "")).startswith("RIHS01_"):
                    return h["hash_string"]
            return None
    return None


def bag_metadata(file_name: str, topics: list[dict], start_ns: int | None, end_ns: int | None,
                 custom_data: dict | None = None, ros_distro: str | None = None) -> dict:
    """The ``rosbag2`` metadata record's key-value map: ``serialized_metadata``
    (YAML of rosbag2_storage ``BagMetadata`` version 9, the layout of
    ``YAML::convert<BagMetadata>::encode`` in rosbag2_storage/yaml.hpp, not
    wrapped in ``rosbag2_bagfile_information:`` — that wrapper belongs to the
    separate metadata.yaml file) and ``ROS_DISTRO``.

    ``topics``: dicts with ``name``, ``type``, ``offered_qos_profiles`` (the
    channel's string), ``type_description_hash`` and ``message_count``;
    ``start_ns``/``end_ns``: log times (ns since the epoch) of the first and
    last message, None when there are none.
    """
    import yaml

    distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
    count = sum(int(t["message_count"]) for t in topics)
    start = int(start_ns) if start_ns is not None else 0
    duration = int(end_ns) - start if start_ns is not None and end_ns is not None else 0
    doc = {
        "version": BAG_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t["name"], "type": t["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": t.get("offered_qos_profiles", ""),
                                "type_description_hash": t.get("type_description_hash") or ""},
             "message_count": int(t["message_count"])} for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": {str(k): str(v) for k, v in (custom_data or {}).items()},
        "ros_distro": distro,
    }
    return {"serialized_metadata": yaml.safe_dump(doc, sort_keys=False, default_flow_style=False),
            "ROS_DISTRO": distro}


def _custom_data(own: dict) -> dict:
    return {k: str(own[k]) for k in _CUSTOM_KEYS if k in own}


@dataclass(frozen=True)
class Qos:
    """The QoS a topic was offered with (rosbag2 ``offered_qos_profiles``)."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10


def qos_metadata(qos: Qos) -> str:
    """``offered_qos_profiles`` YAML in rosbag2's (metadata v9) form."""
    inf = "    sec: 2147483647\n    nsec: 4294967295\n"
    return ("- history: keep_last\n"
            f"  depth: {int(qos.depth)}\n"
            f"  reliability: {'reliable' if qos.reliable else 'best_effort'}\n"
            f"  durability: {'transient_local' if qos.transient_local else 'volatile'}\n"
            f"  deadline:\n{inf}"
            f"  lifespan:\n{inf}"
            "  liveliness: automatic\n"
            f"  liveliness_lease_duration:\n{inf}"
            "  avoid_ros_namespace_conventions: false")


class RecordFile:
    """The recorder's file layer: unbuffered writes of whole byte strings to
    one file, tracking how many bytes are on disk (``size``).

    A write either completes or raises ``OSError`` (disk full, file too
    large, I/O error, read-only file system), with ``size`` the bytes that
    did reach the file; ``truncate`` cuts a partly written tail off again.
    ``lost()`` tells whether the file was deleted while open (writes to the
    descriptor then go nowhere a reader can find).  A file renamed while
    open is not lost: it lives on under its new name.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o644)
        self.size = 0

    def write(self, data) -> None:
        view = memoryview(data)
        while view:
            n = os.write(self.fd, view)
            if n <= 0:                   # pragma: no cover - os.write raises rather than return 0
                raise OSError(errno.EIO, "write wrote nothing")
            self.size += n
            view = view[n:]

    def truncate(self, size: int) -> None:
        os.ftruncate(self.fd, size)
        os.lseek(self.fd, size, os.SEEK_SET)
        self.size = size

    def lost(self) -> bool:
        try:
            return os.fstat(self.fd).st_nlink == 0
        except OSError:
            return True

    def close(self) -> None:
        if self.fd >= 0:
            fd, self.fd = self.fd, -1
            os.close(fd)


class RecorderFault(OSError):
    """Writing the recording failed; ``salvage`` says what was kept."""


@dataclass
class _Chunk:
    """A compressed chunk and its message indexes, ready to be written at
    any offset of any file with the same channel ids."""

    record: bytes                     # the Chunk record
    indexes: list                     # [(channel_id, MessageIndex record bytes)]
    start: int                        # log times (ns) of its first and last message
    end: int
    counts: dict                      # channel id -> messages
    uncompressed_size: int
    compressed_size: int

    @property
    def nbytes(self) -> int:
        return len(self.record) + sum(len(b) for _, b in self.indexes)


def _record(op: int, body: bytes) -> bytes:
    return struct.pack("<BQ", op, len(body)) + body


def _built(rec) -> bytes:
    """The bytes of one mcap record object."""
    from mcap.data_stream import RecordBuilder
    b = RecordBuilder()
    rec.write(b)
    return b.end()


class McapRecorder:
    """Streams serialised ROS 2 messages to an MCAP file (rosbag2 layout).

    ``topic(name, type_name, qos)`` registers a channel; ``write(name, msg,
    stamp_ns)`` appends a message (``rclpy`` message object or CDR bytes);
    ``close()`` writes the summary and footer.  Usable as a context manager.

    What is on disk is always a valid MCAP prefix: header, metadata, schemas
    and channels (written as they are registered, outside chunks, so that no
    later fault can lose them), then whole chunks, each written with its
    message indexes in one piece.  A write that fails raises
    ``RecorderFault`` (an ``OSError``) and leaves the recorder *failed*:
    ``salvage()`` then cuts the partly written tail off and finishes the file
    as far as the disk lets it.  A small reserve file next to the recording
    (``.<name>.reserve``, removed when the file is finished) holds the space
    the summary needs, so a full disk still gets a finished file.

    ``max_bytes`` > 0: ``write`` returns False instead of writing a chunk
    that would take the finished file beyond ``max_bytes`` (unless it is the
    first chunk); the chunk is kept in ``overflow`` for the next file
    (``SplitRecorder``).
    """

    RESERVE_MARGIN = 64 * 1024           # bytes of reserve beyond the summary's estimated size

    def __init__(self, path: str | Path, chunk_size: int = 1 << 20, metadata: dict | None = None,
                 max_bytes: int = 0, reserve: bool = True) -> None:
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.max_bytes = int(max_bytes)
        self._own = {"recorder": "bearingless_ros", **{str(k): str(v) for k, v in (metadata or {}).items()}}
        self._schemas: dict[str, int] = {}
        self._schema_records: list[bytes] = []
        self._channels: dict[str, int] = {}
        self._channel_records: list[bytes] = []
        self._types: dict[str, str] = {}
        self._channel_meta: dict[str, dict] = {}
        self._counts: dict[int, int] = {}            # committed (on disk) messages per channel id
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._t0: int | None = None                  # log times of the committed messages
        self._t1: int | None = None
        # the chunk being filled (``_buf``), compressed 64 KiB at a time as it fills (``_feed``): its LZ4
        # frame so far, how much of it is fed, the CRC-32 of that part; per channel id its MessageIndex
        # entries (log time, offset), packed
        self._buf = bytearray()
        self._comp = None
        self._cparts: list[bytes] = []
        self._fed = 0
        self._crc = 0
        self._index: dict[int, bytearray] = {}
        self._pending_counts: dict[int, int] = {}
        self._p0 = self._p1 = 0
        self._seq = 0
        self.overflow: _Chunk | None = None
        self.messages = 0                             # written (accepted) messages
        self.closed = False
        self.failed: str = ""                         # why writing stopped ("" while it works)
        self.deleted = False                          # the file was deleted while open
        self.finished = False
        self.last_ns: int | None = None               # log time of the last message written
        self._reserve_path = self.path.with_name(f".{self.path.name}.reserve") if reserve else None
        self._reserve_size = 0
        check_replaceable(self.path)           # (a split file of a set is checked here too: a fault, not an exit)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = RecordFile(self.path)
        try:
            from mcap.records import Header, Metadata, MetadataIndex
            head = MAGIC + _built(Header(profile="ros2", library="bearingless_ros recorder (mcap-python records)"))
            meta = _built(Metadata(name=OWN_METADATA, metadata=self._own))
            self._metadata_indexes.append(_built(MetadataIndex(offset=len(head), length=len(meta), name=OWN_METADATA)))
            self._file.write(head + meta)
            self.committed = self._file.size
            self._grow_reserve()
        except BaseException:
            self._discard()
            raise

    def _discard(self) -> None:
        """Remove a file that could not even be started (and its reserve)."""
        self._file.close()
        self.closed = True
        for p in (self.path, self._reserve_path):
            if p is not None:
                try:
                    p.unlink()
                except OSError:
                    pass

    # ------------------------------------------------------------------ writing
    @property
    def size(self) -> int:
        """Bytes on disk of complete records."""
        return self.committed

    def topic(self, name: str, type_name: str, qos: Qos = Qos()) -> None:
        """Register topic ``name`` of type ``pkg/msg/Type`` (idempotent)."""
        from mcap.records import Channel, Schema

        if name in self._channels:
            return
        out = b""
        if type_name not in self._schemas:
            sid = len(self._schemas) + 1
            rec = _built(Schema(id=sid, data=message_definition(type_name).encode(), encoding="ros2msg", name=type_name))
            self._schemas[type_name] = sid
            self._schema_records.append(rec)
            out += rec
        meta = {"offered_qos_profiles": qos_metadata(qos)}
        digest = type_hash(type_name)
        if digest:
            meta["topic_type_hash"] = digest
        cid = len(self._channels) + 1
        rec = _built(Channel(id=cid, topic=name, message_encoding="cdr", metadata=meta, schema_id=self._schemas[type_name]))
        self._channels[name] = cid
        self._channel_records.append(rec)
        self._types[name] = type_name
        self._channel_meta[name] = meta
        self._counts[cid] = 0
        out += rec
        self._put(out)

    def _put(self, data: bytes) -> None:
        """Write whole records and commit them (or fail)."""
        if self.failed or self._file.fd < 0:
            raise RecorderFault(errno.EIO, f"the recording {self.path} is {'failed' if self.failed else 'closed'}")
        if self._file.lost():
            self.deleted = True
            self.failed = f"{self.path} was deleted while recording"
            raise RecorderFault(errno.ENOENT, self.failed)
        try:
            self._file.write(data)
        except OSError as exc:
            self.failed = f"{type(exc).__name__}: {exc}"
            raise RecorderFault(exc.errno, f"writing {self.path} failed: {exc.strerror or exc}") from exc
        self.committed = self._file.size

    def write(self, name: str, msg, stamp_ns: int, publish_ns: int | None = None) -> bool:
        """Append one message on a registered topic at log time ``stamp_ns``.
        Returns False when the chunk it completed did not fit under
        ``max_bytes`` (kept in ``overflow``; the message is in it)."""
        if self.closed:
            return True
        if isinstance(msg, (bytes, bytearray, memoryview)):
            data = msg
        else:
            from rclpy.serialization import serialize_message
            data = serialize_message(msg)
        cid = self._channels[name]
        t = int(stamp_ns)
        if not self._pending_counts:
            self._p0 = self._p1 = t
            self._open_chunk()
        elif t < self._p0:
            self._p0 = t
        elif t > self._p1:
            self._p1 = t
        idx = self._index.get(cid)
        if idx is None:
            idx = self._index[cid] = bytearray()
        buf = self._buf
        idx += _INDEX_ENTRY.pack(t, len(buf))
        buf += _MESSAGE.pack(0x05, 22 + len(data), cid, self._seq & 0xFFFFFFFF, t,
                             t if publish_ns is None else int(publish_ns))
        buf += data
        if len(buf) - self._fed >= _FEED:
            self._feed()
        self._seq += 1
        self.messages += 1
        self.last_ns = t
        self._pending_counts[cid] = self._pending_counts.get(cid, 0) + 1
        if len(buf) >= self.chunk_size:
            return self._write_chunk(self._take_chunk())
        return True

    def _open_chunk(self) -> None:
        """Start the next chunk (buffer and LZ4 frame).  The chunk is
        compressed and checksummed 64 KiB at a time as messages come
        (``_feed``), not all at once when it is full: a whole 1 MiB chunk took
        1.7 ms (5.6 ms on a loaded 2-core machine) in the middle of a publish
        cycle, the node's worst late cycle (docs/performance.md)."""
        import lz4.frame

        if self._comp is None:
            self._comp = lz4.frame.LZ4FrameCompressor()
        self._buf = bytearray()
        self._cparts = [self._comp.begin()]
        self._fed = 0
        self._crc = 0

    def _feed(self) -> None:
        """Compress and checksum what the chunk's buffer holds beyond what
        was fed already (LZ4 compresses each full 64 KiB block, keeps the rest)."""
        with memoryview(self._buf) as view, view[self._fed:] as part:    # no copy; released before it grows
            self._crc = zlib.crc32(part, self._crc)
            out = self._comp.compress(part)
        self._fed = len(self._buf)
        if out:
            self._cparts.append(out)

    def _take_chunk(self) -> _Chunk | None:
        """The chunk being filled, its LZ4 frame ended, with its message
        indexes; the next message starts a new one."""
        if not self._pending_counts:
            return None
        self._feed()
        self._cparts.append(self._comp.flush())
        comp = b"".join(self._cparts)
        n = len(self._buf)
        body = (struct.pack("<QQQI", self._p0, self._p1, n, self._crc)
                + struct.pack("<I", 3) + b"lz4" + struct.pack("<Q", len(comp)) + comp)
        indexes = [(cid, _record(0x07, struct.pack("<HI", cid, len(arr)) + arr))
                   for cid, arr in sorted(self._index.items())]
        chunk = _Chunk(_record(0x06, body), indexes, self._p0, self._p1, dict(self._pending_counts), n, len(comp))
        self._buf = bytearray()
        self._cparts = []
        self._fed = 0
        self._index = {}
        self._pending_counts = {}
        return chunk

    def _write_chunk(self, chunk: _Chunk | None) -> bool:
        """Write ``chunk`` (or keep it in ``overflow`` when ``max_bytes`` says
        it belongs in the next file); ``RecorderFault`` on failure, with the
        chunk in ``overflow`` for ``salvage`` or the next file."""
        if chunk is None:
            return True
        if (self.max_bytes and self._chunk_indexes
                and self.committed + chunk.nbytes + self._summary_estimate(chunk) > self.max_bytes):
            self.overflow = chunk
            return False
        start = self.committed
        try:
            self._grow_reserve(chunk)
            self._put(chunk.record + b"".join(b for _, b in chunk.indexes))
        except RecorderFault:
            self.overflow = chunk
            raise
        self._commit(chunk, start)
        return True

    def write_chunk(self, chunk: _Chunk) -> None:
        """Write a chunk taken from another file (``overflow``) with the
        same channels, as the next chunk of this one."""
        self.overflow = None
        self.messages += sum(chunk.counts.values())
        if not self._write_chunk(chunk):        # pragma: no cover - a first chunk always fits
            raise RecorderFault(errno.EFBIG, "chunk larger than max_bytes")

    def _commit(self, chunk: _Chunk, start: int) -> None:
        from mcap.records import ChunkIndex

        offsets, pos = {}, start + len(chunk.record)
        for cid, b in chunk.indexes:
            offsets[cid] = pos
            pos += len(b)
        self._chunk_indexes.append(_built(ChunkIndex(
            message_start_time=chunk.start, message_end_time=chunk.end, chunk_start_offset=start,
            chunk_length=len(chunk.record), message_index_offsets=offsets,
            message_index_length=chunk.nbytes - len(chunk.record), compression="lz4",
            compressed_size=chunk.compressed_size, uncompressed_size=chunk.uncompressed_size)))
        for cid, n in chunk.counts.items():
            self._counts[cid] += n
        self._t0 = chunk.start if self._t0 is None else min(self._t0, chunk.start)
        self._t1 = chunk.end if self._t1 is None else max(self._t1, chunk.end)

    @property
    def recorded(self) -> int:
        """Messages in complete chunks on disk."""
        return sum(self._counts.values())

    @property
    def pending(self) -> int:
        """Messages not on disk yet (the chunk being filled and ``overflow``)."""
        return sum(self._pending_counts.values()) + (sum(self.overflow.counts.values()) if self.overflow else 0)

    # ------------------------------------------------------------------ the reserve
    def _summary_estimate(self, extra: _Chunk | None = None) -> int:
        """Bytes the tail (rosbag2 record, summary, footer) takes, generously."""
        n = (sum(map(len, self._schema_records)) + sum(map(len, self._channel_records))
             + sum(map(len, self._chunk_indexes)) + sum(map(len, self._metadata_indexes))
             + 700 * len(self._channels) + 4096)
        if extra is not None:
            n += 80 + 10 * len(extra.indexes)
        return n

    def _grow_reserve(self, extra: _Chunk | None = None) -> None:
        """Keep the reserve file at least the tail's estimate plus a margin."""
        if self._reserve_path is None:
            return
        want = self._summary_estimate(extra) + self.RESERVE_MARGIN // 2
        if want <= self._reserve_size:
            return
        target = want + self.RESERVE_MARGIN
        try:
            with open(self._reserve_path, "ab") as fh:
                fh.write(b"\0" * (target - self._reserve_size))
        except OSError as exc:
            self.failed = f"{type(exc).__name__}: {exc}"
            raise RecorderFault(exc.errno, f"no room for the recording's reserve next to {self.path}: "
                                           f"{exc.strerror or exc}") from exc
        self._reserve_size = target

    def _release_reserve(self) -> None:
        if self._reserve_path is not None and self._reserve_size:
            try:
                self._reserve_path.unlink()
            except OSError:
                pass
            self._reserve_size = 0

    # ------------------------------------------------------------------ finishing
    def _tail(self) -> bytes:
        """rosbag2 metadata record, DataEnd, summary, footer and magic for
        the committed content (as ``mcap.writer.Writer.finish`` lays them out)."""
        from mcap.records import DataEnd, Metadata, MetadataIndex, Statistics, SummaryOffset

        start = self.committed
        names = {cid: n for n, cid in self._channels.items()}
        meta = _built(Metadata(name=ROSBAG2_METADATA, metadata=bag_metadata(
            self.path.name, self._topics(), self._t0, self._t1, _custom_data(self._own))))
        meta_index = self._metadata_indexes + [_built(MetadataIndex(offset=start, length=len(meta), name=ROSBAG2_METADATA))]
        data = meta + _built(DataEnd(0))
        summary_start = start + len(data)
        groups = []
        stats = Statistics(message_count=self.recorded, schema_count=len(self._schemas),
                           channel_count=len(self._channels), attachment_count=0,
                           metadata_count=len(meta_index), chunk_count=len(self._chunk_indexes),
                           message_start_time=self._t0 or 0, message_end_time=self._t1 or 0,
                           channel_message_counts={cid: self._counts[cid] for cid in names})
        for op, recs in ((0x03, self._schema_records), (0x04, self._channel_records), (0x0B, [_built(stats)]),
                         (0x08, self._chunk_indexes), (0x0A, []), (0x0D, meta_index)):
            groups.append((op, b"".join(recs)))
        summary, offsets, pos = b"", [], summary_start
        for op, blob in groups:
            offsets.append(_built(SummaryOffset(group_opcode=op, group_start=pos, group_length=len(blob))))
            summary += blob
            pos += len(blob)
        summary_offset_start = pos
        summary += b"".join(offsets)
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", 0x02, 20, summary_start, summary_offset_start), crc)
        footer = _record(0x02, struct.pack("<QQI", summary_start, summary_offset_start, crc))
        return data + summary + footer + MAGIC

    def _finish(self) -> None:
        start = self.committed
        try:
            self._put(self._tail())
        except RecorderFault:
            self._cut(start)
            raise
        self.finished = True

    def _cut(self, size: int) -> None:
        """Cut a partly written tail off (the file ends with whole records)."""
        try:
            self._file.truncate(size)
            self.committed = size
        except OSError:
            pass

    def salvage(self) -> str:
        """After a fault: cut the partly written tail off, release the
        reserve and finish the file with what fits (the failed chunk if it
        can still be written, else only the complete chunks before it); if
        even that fails, leave the file ending at its last complete chunk
        (readable as an unfinished file; ``recover`` finishes it).  Closes
        the recorder; returns what was kept, one line."""
        if self.closed:
            return "closed"
        self.deleted = self.deleted or self._file.lost()
        try:
            if self.deleted:                     # what is not on disk yet can go to the next file
                self.overflow = self.overflow or self._take_chunk()
                return f"the {self.recorded} messages in its complete chunks are lost"
            self._cut(self.committed)
            self._release_reserve()
            carry = self.overflow or self._take_chunk()
            err = self.failed
            self.failed = ""
            if carry is not None:
                start = self.committed
                try:
                    self._put(carry.record + b"".join(b for _, b in carry.indexes))
                    self._commit(carry, start)
                    carry = None
                except RecorderFault:
                    self._cut(start)
                    self.failed = ""
            self.overflow = carry
            try:
                self._finish()
            except RecorderFault as exc:
                self.failed = err or str(exc)
                return (f"{self.path} could not be finished ({exc.strerror or exc}); it ends with its last complete "
                        f"chunk ({self.recorded} messages readable; `bearingless-rotor log recover` finishes it)")
            kept = f"{self.path} finished with {self.recorded} messages"
            if carry is not None:
                kept += f" (the last {sum(carry.counts.values())} did not fit)"
            return kept
        finally:
            self.closed = True
            self._file.close()
            self._release_reserve()

    def _topics(self) -> list[dict]:
        return [{"name": n, "type": self._types[n],
                 "offered_qos_profiles": self._channel_meta[n]["offered_qos_profiles"],
                 "type_description_hash": self._channel_meta[n].get("topic_type_hash", ""),
                 "message_count": self._counts[self._channels[n]]} for n in self._channels]

    def finish(self) -> None:
        """Write the chunk being filled, the summary and the footer: the file
        is complete and indexed (``RecorderFault`` if the disk refuses;
        ``salvage`` then keeps what it can)."""
        if self.closed:
            return
        if self.failed:
            raise RecorderFault(errno.EIO, self.failed)
        if self.overflow is not None:            # max_bytes: the caller did not take it; write it here
            chunk, self.overflow = self.overflow, None
            mb, self.max_bytes = self.max_bytes, 0
            try:
                self._write_chunk(chunk)
            finally:
                self.max_bytes = mb
        self._write_chunk(self._take_chunk())
        self._finish()
        self.closed = True
        self._file.close()
        self._release_reserve()

    def close(self) -> None:
        """Finish the file; after a fault keep what can be kept (``salvage``)
        and raise ``RecorderFault`` saying so."""
        if self.closed:
            return
        try:
            self.finish()
        except RecorderFault:
            kept = self.salvage()
            raise RecorderFault(errno.EIO, f"{self.failed or 'writing failed'}; {kept}") from None

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class RecoverError(ValueError):
    """``recover`` cannot start: its input is no MCAP file, or its output is its input."""


def recover(src: str | Path, dst: str | Path, chunk_size: int = 1 << 20) -> dict:
    """Rewrite the readable records of a possibly truncated MCAP file (e.g.
    a run killed with SIGKILL) into a finished file.

    Reads records in order up to the first incomplete (or damaged: chunk
    CRCs are checked) one; every complete chunk's messages, with their
    schemas and every channel announced before the cut (also those without
    messages), are kept, and our ``bearingless_ros`` metadata record (or,
    from a file of an older recorder, our keys of its ``rosbag2`` record).  A
    ``rosbag2`` record with the recovered counts is written at the end, as
    ``McapRecorder.close`` does.  The output is written to a temporary file
    beside ``dst`` and renamed when finished, so that a failure leaves no
    half-written ``dst``; the reserve file a killed recorder left beside
    ``src`` (``.<name>.reserve``) is removed.  ``RecoverError`` if ``src``
    is not an MCAP file or ``dst`` is ``src``; ``OSError`` (its
    ``filename`` set) if either cannot be read or written.  Returns counts
    ``{"messages", "channels", "truncated"}``.
    """
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer

    src, dst = Path(src), Path(dst)
    with open(src, "rb") as fin:
        if fin.read(len(MAGIC)) != MAGIC:
            raise RecoverError(f"{src}: not an MCAP file (bad magic bytes)")
    if dst.exists() and os.path.samefile(src, dst):
        raise RecoverError(f"{dst}: the output is the input; give another file name "
                           "(the input is read while the output is written)")
    try:
        check_replaceable(dst)
    except OSError as exc:
        raise RecoverError(f"{dst}: {exc.strerror}") from None
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    count, truncated = 0, False
    own: dict[str, str] = {}
    counts: dict[int, int] = {}
    t0 = t1 = None
    tmp = dst.with_name(f".{dst.name}.recovering")
    try:
        with open(src, "rb") as fin, open(tmp, "wb") as fout:
            w = Writer(fout, chunk_size=chunk_size, compression=CompressionType.LZ4)
            w.start(profile="ros2", library="bearingless_ros recover (mcap-python)")
            sid, cid = {}, {}

            def channel_id(ch: Channel) -> int:
                if ch.schema_id not in sid:
                    sc = schemas[ch.schema_id]
                    sid[ch.schema_id] = w.register_schema(sc.name, sc.encoding, sc.data)
                if ch.id not in cid:
                    meta = dict(ch.metadata)
                    digest = type_hash(schemas[ch.schema_id].name)
                    if digest and "topic_type_hash" not in meta:
                        meta["topic_type_hash"] = digest
                    cid[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sid[ch.schema_id], meta)
                    counts[ch.id] = 0
                return cid[ch.id]
            try:
                for rec in StreamReader(fin, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                    if isinstance(rec, Metadata):
                        if rec.name == OWN_METADATA:
                            own.update(rec.metadata)
                        elif rec.name == ROSBAG2_METADATA and "serialized_metadata" not in rec.metadata:
                            own.update({k: v for k, v in rec.metadata.items() if k != "ROS_DISTRO"})
                    elif isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                        if rec.schema_id in schemas:     # announced: kept even if no message of it follows
                            channel_id(rec)
                    elif isinstance(rec, Message):
                        ch = channels.get(rec.channel_id)
                        if ch is None or ch.schema_id not in schemas:
                            continue
                        w.add_message(channel_id(ch), rec.log_time, rec.data, rec.publish_time, rec.sequence)
                        count += 1
                        counts[ch.id] += 1
                        t0 = rec.log_time if t0 is None else min(t0, rec.log_time)
                        t1 = rec.log_time if t1 is None else max(t1, rec.log_time)
            except Exception:  # noqa: BLE001 - any decoding error marks the truncated (or damaged) tail
                truncated = True
            if own:
                w.add_metadata(OWN_METADATA, own)
            topics = []
            for old_id in cid:
                ch = channels[old_id]
                digest = type_hash(schemas[ch.schema_id].name)
                topics.append({"name": ch.topic, "type": schemas[ch.schema_id].name,
                               "offered_qos_profiles": ch.metadata.get("offered_qos_profiles", ""),
                               "type_description_hash": ch.metadata.get("topic_type_hash") or digest or "",
                               "message_count": counts[old_id]})
            w.add_metadata(ROSBAG2_METADATA, bag_metadata(dst.name, topics, t0, t1, _custom_data(own)))
            w.finish()
        os.replace(tmp, dst)
    except OSError as exc:
        if exc.filename is not None and Path(exc.filename) == tmp:
            exc.filename = str(dst)                  # name the file the user gave
        raise
    finally:
        tmp.unlink(missing_ok=True)
    src.with_name(f".{src.name}.reserve").unlink(missing_ok=True)
    return {"messages": count, "channels": len(cid), "truncated": truncated}
