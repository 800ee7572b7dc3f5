"""Recording ROS 2 messages to MCAP files in the layout rosbag2 writes.

rosbag2-compatible means (MCAP ``ros2`` profile): header profile ``ros2``;
one schema per message type named ``pkg/msg/Type`` with encoding
``ros2msg`` and the full ``.msg`` text including its dependencies, in the
layout of rosbag2's message-definition cache (each after a newline, a line
of 80 ``=`` and ``MSG: pkg/Type``); channels with message encoding
``cdr`` and metadata ``offered_qos_profiles`` (YAML, metadata-v9 string form)
and ``topic_type_hash`` (RIHS01, from the installed type description);
messages serialised with ``rclpy.serialization`` exactly as the middleware
sends them; chunked and indexed with a summary and footer when the file is
closed.

Metadata records: ``bearingless_ros`` (our keys: model, model text, node
parameters), written when the file is opened so that a killed run keeps it;
``rosbag2``, written once when the file is finished, holds only what Jazzy's
``rosbag2_storage_mcap`` writes and reads (``MCAPStorage::update_metadata`` /
``read_metadata``): ``serialized_metadata`` — the YAML of ``BagMetadata``
version 9 with the final counts — and ``ROS_DISTRO``.  Without
``serialized_metadata`` rosbag2 assumes version 8 and decodes the QoS
policies as integers, which fails on the v9 strings.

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

__all__ = ["McapRecorder", "OWN_METADATA", "bag_metadata", "message_definition", "qos_metadata", "recover",
           "type_hash"]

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
        self._own = {"recorder": "bearingless_ros", **{str(k): str(v) for k, v in (metadata or {}).items()}}
        self._writer.add_metadata(OWN_METADATA, self._own)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._channel_meta: dict[str, dict] = {}
        self._counts: dict[str, int] = {}
        self._t0: int | None = None
        self._t1: int | None = None
        self.messages = 0
        self.closed = False

    def topic(self, name: str, type_name: str, qos: Qos = Qos()) -> None:
        """Register topic ``name`` of type ``pkg/msg/Type`` (idempotent)."""
        if name in self._channels:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=message_definition(type_name).encode())
        meta = {"offered_qos_profiles": qos_metadata(qos)}
        digest = type_hash(type_name)
        if digest:
            meta["topic_type_hash"] = digest
        self._channels[name] = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[type_name], metadata=meta)
        self._types[name] = type_name
        self._channel_meta[name] = meta
        self._counts[name] = 0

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
        self._counts[name] += 1
        t = int(stamp_ns)
        self._t0 = t if self._t0 is None else min(self._t0, t)
        self._t1 = t if self._t1 is None else max(self._t1, t)

    def _topics(self) -> list[dict]:
        return [{"name": n, "type": self._types[n],
                 "offered_qos_profiles": self._channel_meta[n]["offered_qos_profiles"],
                 "type_description_hash": self._channel_meta[n].get("topic_type_hash", ""),
                 "message_count": self._counts[n]} for n in self._channels]

    def close(self) -> None:
        """Write summary and footer (the file is complete and indexed)."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.add_metadata(ROSBAG2_METADATA, bag_metadata(
                self.path.name, self._topics(), self._t0, self._t1, _custom_data(self._own)))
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
    chunk's messages, with their schemas and channels, are kept, and our
    ``bearingless_ros`` metadata record (or, from a file of an older
    recorder, our keys of its ``rosbag2`` record).  A ``rosbag2`` record with
    the recovered counts is written at the end, as ``McapRecorder.close``
    does.  Returns counts ``{"messages", "channels", "truncated"}``.
    """
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    count, truncated = 0, False
    own: dict[str, str] = {}
    counts: dict[int, int] = {}
    t0 = t1 = None
    with open(src, "rb") as fin, open(dst, "wb") as fout:
        w = Writer(fout, chunk_size=chunk_size, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="bearingless_ros recover (mcap-python)")
        sid, cid = {}, {}
        try:
            for rec in StreamReader(fin, skip_magic=False, emit_chunks=False).records:
                if isinstance(rec, Metadata):
                    if rec.name == OWN_METADATA:
                        own.update(rec.metadata)
                    elif rec.name == ROSBAG2_METADATA and "serialized_metadata" not in rec.metadata:
                        own.update({k: v for k, v in rec.metadata.items() if k != "ROS_DISTRO"})
                elif isinstance(rec, Schema):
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
                        meta = dict(ch.metadata)
                        digest = type_hash(schemas[ch.schema_id].name)
                        if digest and "topic_type_hash" not in meta:
                            meta["topic_type_hash"] = digest
                        cid[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sid[ch.schema_id], meta)
                        counts[ch.id] = 0
                    w.add_message(cid[ch.id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                    count += 1
                    counts[ch.id] += 1
                    t0 = rec.log_time if t0 is None else min(t0, rec.log_time)
                    t1 = rec.log_time if t1 is None else max(t1, rec.log_time)
        except Exception:  # noqa: BLE001 - any decoding error marks the truncated tail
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
        w.add_metadata(ROSBAG2_METADATA, bag_metadata(Path(dst).name, topics, t0, t1, _custom_data(own)))
        w.finish()
    return {"messages": count, "channels": len(cid), "truncated": truncated}
