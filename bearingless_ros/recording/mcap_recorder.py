"""Recording ROS 2 messages to MCAP files in the layout rosbag2 writes.

rosbag2-compatible means (MCAP ``ros2`` profile): header profile ``ros2``;
one schema per message type named ``pkg/msg/Type`` with encoding
``ros2msg`` and the full ``.msg`` text including its dependencies (each after
a line of 80 ``=`` and ``MSG: pkg/Type``); channels with message encoding
``cdr`` and metadata ``offered_qos_profiles`` (YAML); messages serialised
with ``rclpy.serialization`` exactly as the middleware sends them; chunked
and indexed with a summary and footer when the file is closed.

Memory stays bounded: chunks are compressed and written as they fill
(``chunk_size``, default 1 MiB).  A process killed before ``close`` leaves a
file without summary or footer whose complete chunks can still be read —
``recover`` rewrites them into a finished file (``bearingless-rotor log
recover``).
"""
from __future__ import annotations

import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["McapRecorder", "message_definition", "qos_metadata", "recover"]

_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
               "uint32", "int64", "uint64", "string", "wstring"}


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(sys.prefix) / "share")
    return dirs


def _msg_file(pkg: str, name: str) -> Path:
    for d in _share_dirs():
        f = d / pkg / "msg" / f"{name}.msg"
        if f.is_file():
            return f
    raise FileNotFoundError(f"no definition of {pkg}/msg/{name} under AMENT_PREFIX_PATH or {sys.prefix}/share")


def _dependencies(pkg: str, text: str) -> list[tuple[str, str]]:
    """(pkg, Type) of the non-primitive field types of a .msg text, in order."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        ftype = line.split()[0]
        if "=" in line.split(None, 1)[-1] and ftype in _PRIMITIVES | {"string", "wstring"}:
            continue                                  # a constant
        base = re.sub(r"\[.*\]$", "", ftype)
        base = re.sub(r"<=\d+$", "", base)
        if base in _PRIMITIVES:
            continue
        if "/" in base:
            parts = base.split("/")
            out.append((parts[0], parts[-1]))
        else:
            out.append((pkg, base))
    return out


def message_definition(type_name: str) -> str:
    """Full ``ros2msg`` text of ``pkg/msg/Type`` with its dependencies."""
    pkg, _, name = type_name.partition("/msg/")
    if not name:
        raise ValueError(f"expected pkg/msg/Type, got {type_name!r}")
    main = _msg_file(pkg, name).read_text()
    seen: dict[tuple[str, str], str] = {}

    def walk(p: str, text: str) -> None:
        for dep in _dependencies(p, text):
            if dep not in seen:
                seen[dep] = _msg_file(*dep).read_text()
                walk(dep[0], seen[dep])

    walk(pkg, main)
    parts = [main.rstrip("\n") + "\n"]
    for (p, n), text in seen.items():
        parts.append("=" * 80 + f"\nMSG: {p}/{n}\n" + text.rstrip("\n") + "\n")
    return "".join(parts)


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


class McapRecorder:
    """Streams serialised ROS 2 messages to an MCAP file (rosbag2 layout).

    ``topic(name, type_name, qos)`` registers a channel; ``write(name, msg,
    stamp_ns)`` appends a message (``rclpy`` message object or CDR bytes);
    ``close()`` writes the summary and footer.  Usable as a context manager.
    """

    def __init__(self, path: str | Path, chunk_size: int = 1 << 20, metadata: dict | None = None) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "wb")
        self._writer = Writer(self._fh, chunk_size=chunk_size, compression=CompressionType.LZ4)
        self._writer.start(profile="ros2", library="bearingless_ros recorder (mcap-python)")
        self._writer.add_metadata("rosbag2", {"ROS_DISTRO": os.environ.get("ROS_DISTRO", "jazzy"),
                                              "recorder": "bearingless_ros", **(metadata or {})})
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self.messages = 0
        self.closed = False

    def topic(self, name: str, type_name: str, qos: Qos = Qos()) -> None:
        """Register topic ``name`` of type ``pkg/msg/Type`` (idempotent)."""
        if name in self._channels:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=message_definition(type_name).encode())
        self._channels[name] = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": qos_metadata(qos)})
        self._types[name] = type_name

    def write(self, name: str, msg, stamp_ns: int, publish_ns: int | None = None) -> None:
        """Append one message on a registered topic at log time ``stamp_ns``."""
        if self.closed:
            return
        if isinstance(msg, (bytes, bytearray, memoryview)):
            data = bytes(msg)
        else:
            from rclpy.serialization import serialize_message
            data = serialize_message(msg)
        self._writer.add_message(self._channels[name], log_time=int(stamp_ns), data=data,
                                 publish_time=int(stamp_ns if publish_ns is None else publish_ns),
                                 sequence=self.messages)
        self.messages += 1

    def close(self) -> None:
        """Write summary and footer (the file is complete and indexed)."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.finish()
        finally:
            self._fh.close()

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def recover(src: str | Path, dst: str | Path, chunk_size: int = 1 << 20) -> dict:
    """Rewrite the readable records of a possibly truncated MCAP file (e.g.
    a run killed with SIGKILL) into a finished file.

    Reads records in order up to the first incomplete one; every complete
    chunk's messages, with their schemas and channels, are kept.  Returns
    counts ``{"messages", "channels", "truncated"}``.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    count, truncated = 0, False
    with open(src, "rb") as fin, open(dst, "wb") as fout:
        w = Writer(fout, chunk_size=chunk_size, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="bearingless_ros recover (mcap-python)")
        sid, cid = {}, {}
        try:
            for rec in StreamReader(fin, skip_magic=False, emit_chunks=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        continue
                    if ch.schema_id not in sid:
                        s = schemas[ch.schema_id]
                        sid[ch.schema_id] = w.register_schema(s.name, s.encoding, s.data)
                    if ch.id not in cid:
                        cid[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sid[ch.schema_id],
                                                        dict(ch.metadata))
                    w.add_message(cid[ch.id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                    count += 1
        except Exception:  # noqa: BLE001 - any decoding error marks the truncated tail
            truncated = True
        w.finish()
    return {"messages": count, "channels": len(cid), "truncated": truncated}
