"""Recordings that Jazzy's rosbag2 itself opens (issue 11).

Reference: ros2/rosbag2 (Jazzy), read by the rules below, re-implemented
here in a few lines because rosbag2's C++ is not part of the test venv:

- ``rosbag2_storage_mcap/src/mcap_storage.cpp``, ``MCAPStorage::read_metadata``:
  every metadata record named ``rosbag2`` (through the summary's metadata
  index) is read in turn; with key ``serialized_metadata`` its YAML is
  decoded as ``BagMetadata``, without it ``version`` is set to 8; key
  ``ROS_DISTRO`` overrides ``ros_distro``.  Counts, duration and start time
  are then taken from the MCAP Statistics record; each channel's
  ``offered_qos_profiles`` is decoded with ``to_rclcpp_qos_vector(s, version)``
  and ``topic_type_hash`` becomes the topic's ``type_description_hash``.
- ``rosbag2_storage/include/rosbag2_storage/yaml.hpp``,
  ``convert<BagMetadata>::decode`` (fields by version: >= 3 compression,
  >= 4 offered_qos_profiles, >= 5 files, >= 6 custom_data, >= 7
  type_description_hash, >= 8 ros_distro; the document is *not* wrapped in
  ``rosbag2_bagfile_information:``, that is only metadata.yaml's layout).
- ``rosbag2_storage/src/rosbag2_storage/qos.cpp``, ``convert<Rosbag2QoS>::decode``:
  history as int or string; for version <= 8 reliability, durability and
  liveliness ``as<int>()`` (a string such as ``reliable`` throws), for 9 the
  ``rmw_qos_*_policy_from_str`` names (unknown names give ``UNKNOWN``).

Tolerance: all comparisons are exact (integers and strings).
"""
from __future__ import annotations

import signal
from pathlib import Path

import pytest
import yaml

from testkit import ROOT

# ----------------------------------------------------------------- rosbag2 rules


class Rosbag2Error(ValueError):
    """Where rosbag2 (yaml-cpp) would throw."""


def _as_int(v) -> int:
    """yaml-cpp ``as<int>()`` / ``as<uint64_t>()``: integer scalars only."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise Rosbag2Error(f"bad conversion to int: {v!r}")
    return v


def _as_str(v) -> str:
    """yaml-cpp ``as<std::string>()``: any scalar (its text), not maps/sequences/null."""
    if v is None or isinstance(v, (dict, list)):
        raise Rosbag2Error(f"bad conversion to string: {v!r}")
    return str(v).lower() if isinstance(v, bool) else str(v)


def _as_bool(v) -> bool:
    if not isinstance(v, bool):
        raise Rosbag2Error(f"bad conversion to bool: {v!r}")
    return v


def _field(node: dict, key: str):
    if not isinstance(node, dict) or key not in node:
        raise Rosbag2Error(f"missing field {key!r}")
    return node[key]


# rmw/src/qos_string_conversions.c: the names rmw_qos_*_policy_from_str knows
_HISTORY = {"system_default", "keep_last", "keep_all"}
_RELIABILITY = {"system_default", "reliable", "best_effort", "best_available"}
_DURABILITY = {"system_default", "transient_local", "volatile", "best_available"}
_LIVELINESS = {"system_default", "automatic", "manual_by_topic", "best_available"}


def _policy_from_str(v, names) -> str:
    s = _as_str(v)
    return s if s in names else "unknown"


def decode_qos_vector(serialized: str, version: int) -> list[dict]:
    """``rosbag2_storage::to_rclcpp_qos_vector(serialized, version)``."""
    if serialized == "":
        return []
    node = yaml.safe_load(serialized)
    if not isinstance(node, list):
        raise Rosbag2Error("offered_qos_profiles is not a sequence")
    out = []
    for q in node:
        h = _field(q, "history")
        history = h if isinstance(h, int) and not isinstance(h, bool) else _policy_from_str(h, _HISTORY)
        if version <= 8:
            rel = _as_int(_field(q, "reliability"))
            dur = _as_int(_field(q, "durability"))
            live = _as_int(_field(q, "liveliness"))
        else:
            rel = _policy_from_str(_field(q, "reliability"), _RELIABILITY)
            dur = _policy_from_str(_field(q, "durability"), _DURABILITY)
            live = _policy_from_str(_field(q, "liveliness"), _LIVELINESS)
        depth = _as_int(_field(q, "depth")) if history in ("keep_last", 1) else None
        times = {k: (_as_int(_field(_field(q, k), "sec")), _as_int(_field(_field(q, k), "nsec")))
                 for k in ("deadline", "lifespan", "liveliness_lease_duration")}
        out.append({"history": history, "depth": depth, "reliability": rel, "durability": dur,
                    "liveliness": live, **times,
                    "avoid_ros_namespace_conventions": _as_bool(_field(q, "avoid_ros_namespace_conventions"))})
    return out


def decode_bag_metadata(node) -> dict:
    """``YAML::convert<rosbag2_storage::BagMetadata>::decode``."""
    version = _as_int(_field(node, "version"))
    m = {"version": version,
         "storage_identifier": _as_str(_field(node, "storage_identifier")),
         "duration": _as_int(_field(_field(node, "duration"), "nanoseconds")),
         "starting_time": _as_int(_field(_field(node, "starting_time"), "nanoseconds_since_epoch")),
         "message_count": _as_int(_field(node, "message_count"))}
    topics = _field(node, "topics_with_message_count")
    if not isinstance(topics, list):
        raise Rosbag2Error("topics_with_message_count is not a sequence")
    m["topics"] = []
    for t in topics:
        tm = _field(t, "topic_metadata")
        m["topics"].append({
            "name": _as_str(_field(tm, "name")), "type": _as_str(_field(tm, "type")),
            "serialization_format": _as_str(_field(tm, "serialization_format")),
            "offered_qos_profiles": _as_str(_field(tm, "offered_qos_profiles")) if version >= 4 else "",
            "type_description_hash": _as_str(_field(tm, "type_description_hash")) if version >= 7 else "",
            "message_count": _as_int(_field(t, "message_count"))})
    m["relative_file_paths"] = [_as_str(p) for p in _field(node, "relative_file_paths")]
    if version >= 3:
        m["compression_format"] = _as_str(_field(node, "compression_format"))
        m["compression_mode"] = _as_str(_field(node, "compression_mode"))
    if version >= 5:
        m["files"] = [{"path": _as_str(_field(f, "path")),
                       "starting_time": _as_int(_field(_field(f, "starting_time"), "nanoseconds_since_epoch")),
                       "duration": _as_int(_field(_field(f, "duration"), "nanoseconds")),
                       "message_count": _as_int(_field(f, "message_count"))} for f in _field(node, "files")]
    if version >= 6:
        cd = _field(node, "custom_data")
        m["custom_data"] = {} if cd is None else {_as_str(k): _as_str(v) for k, v in cd.items()}
    if version >= 8:
        m["ros_distro"] = _as_str(_field(node, "ros_distro"))
    return m


def read_metadata(path: Path) -> dict:
    """``MCAPStorage::read_metadata`` on a finished MCAP file."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None, "no summary (rosbag2 would fall back to a scan)"
        # BagMetadata's default version (bag_metadata.hpp) stands when no 'rosbag2' record exists
        bag, version, distro, records = None, 9, None, []
        for m in reader.iter_metadata():        # the summary's metadata indexes, in file order
            if m.name != "rosbag2":
                continue
            records.append(dict(m.metadata))
            if m.metadata.get("serialized_metadata", ""):
                bag = decode_bag_metadata(yaml.safe_load(m.metadata["serialized_metadata"]))
                version = bag["version"]
            else:
                version = 8
            if "ROS_DISTRO" in m.metadata:
                distro = m.metadata["ROS_DISTRO"]
        st = summary.statistics
        channels = []
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            if schema is None:
                raise Rosbag2Error(f"Could not find schema for topic {ch.topic}")
            qos = ch.metadata.get("offered_qos_profiles")
            channels.append({
                "name": ch.topic, "type": schema.name, "serialization_format": ch.message_encoding,
                "qos": decode_qos_vector(qos, version) if qos is not None else [],
                "type_description_hash": ch.metadata.get("topic_type_hash", ""),
                "message_count": st.channel_message_counts.get(cid, 0)})
    return {"records": records, "bag": bag, "version": version, "ros_distro": distro, "channels": channels,
            "message_count": st.message_count, "duration": st.message_end_time - st.message_start_time,
            "starting_time": st.message_start_time}


def check_rosbag2_opens(path: Path) -> dict:
    """The assertions every recording of ours must pass."""
    r = read_metadata(path)
    assert len(r["records"]) == 1, f"{len(r['records'])} 'rosbag2' metadata records"
    assert set(r["records"][0]) == {"serialized_metadata", "ROS_DISTRO"}, sorted(r["records"][0])
    assert r["version"] == 9 and r["bag"] is not None
    bag = r["bag"]
    assert r["ros_distro"] == bag["ros_distro"] == "jazzy"
    assert bag["storage_identifier"] == "mcap"
    assert bag["compression_format"] == "" and bag["compression_mode"] == ""
    assert bag["relative_file_paths"] == [path.name]
    assert bag["message_count"] == r["message_count"] > 0
    assert bag["duration"] == r["duration"] and bag["starting_time"] == r["starting_time"]
    assert bag["files"] == [{"path": path.name, "starting_time": r["starting_time"], "duration": r["duration"],
                             "message_count": r["message_count"]}]
    by_name = {t["name"]: t for t in bag["topics"]}
    assert sorted(by_name) == sorted(c["name"] for c in r["channels"])
    for c in r["channels"]:
        t = by_name[c["name"]]
        assert t["message_count"] == c["message_count"], c["name"]
        assert t["type"] == c["type"] and t["serialization_format"] == c["serialization_format"] == "cdr"
        assert c["qos"], f"{c['name']}: no offered_qos_profiles"
        for q in c["qos"]:
            assert "unknown" not in (q["history"], q["reliability"], q["durability"], q["liveliness"]), q
        assert decode_qos_vector(t["offered_qos_profiles"], 9) == c["qos"]
        assert c["type_description_hash"].startswith("RIHS01_") and len(c["type_description_hash"]) == 71
        assert t["type_description_hash"] == c["type_description_hash"]
    return r


# ----------------------------------------------------------------- helpers

def _poses(n: int):
    from geometry_msgs.msg import Pose, PoseArray
    msg = PoseArray()
    msg.header.frame_id = "hub"
    msg.poses = [Pose() for _ in range(n)]
    for k, p in enumerate(msg.poses):
        p.position.x = 0.1 * k
    return msg


def _record(path: Path, metadata=None, n=30, chunk_size=4096) -> None:
    from bearingless_ros.recording import McapRecorder, Qos
    from std_msgs.msg import Float64
    with McapRecorder(path, chunk_size=chunk_size, metadata=metadata) as rec:
        rec.topic("/beams/blade/poses", "geometry_msgs/msg/PoseArray", Qos(depth=10))
        rec.topic("/rotor_speed", "std_msgs/msg/Float64", Qos(reliable=False, transient_local=True, depth=1))
        rec.topic("/unused", "std_msgs/msg/Float64")
        for k in range(n):
            rec.write("/beams/blade/poses", _poses(5), 1_700_000_000_000_000_000 + 2_000_000 * k)
            if k % 3 == 0:
                rec.write("/rotor_speed", Float64(data=float(k)), 1_700_000_000_000_000_000 + 2_000_000 * k + 7)


# ----------------------------------------------------------------- tests

def test_rosbag2_reads_a_recorder_file_as_version_9(tmp_path):
    """A McapRecorder file (no ROS graph) decodes under rosbag2's rules."""
    rec = tmp_path / "run.mcap"
    _record(rec, metadata={"model": "small", "model_yaml": _small_text(), "node_parameters": "a: 1\n"})
    r = check_rosbag2_opens(rec)
    counts = {c["name"]: c["message_count"] for c in r["channels"]}
    assert counts == {"/beams/blade/poses": 30, "/rotor_speed": 10, "/unused": 0}
    qos = {c["name"]: c["qos"][0] for c in r["channels"]}
    assert (qos["/rotor_speed"]["reliability"], qos["/rotor_speed"]["durability"], qos["/rotor_speed"]["depth"]) \
        == ("best_effort", "transient_local", 1)
    assert r["bag"]["custom_data"] == {"recorder": "bearingless_ros", "model": "small"}
    # the hash is the one the installed rosidl generated for the type
    import json
    from bearingless_ros.recording.mcap_recorder import _share_dirs
    desc = next(d / "geometry_msgs/msg/PoseArray.json" for d in _share_dirs()
                if (d / "geometry_msgs/msg/PoseArray.json").is_file())
    want = json.loads(desc.read_text())["type_hashes"][0]
    assert want["type_name"] == "geometry_msgs/msg/PoseArray"
    assert next(c for c in r["channels"] if c["name"] == "/beams/blade/poses")["type_description_hash"] \
        == want["hash_string"]


def _small_text() -> str:
    return (ROOT / "test" / "data" / "small_rotor.yaml").read_text()


def test_the_old_layout_is_what_rosbag2_rejects():
    """The rule the fix answers: without serialized_metadata the v9 QoS
    strings do not decode (version 8 reads them as integers)."""
    from bearingless_ros.recording import Qos, qos_metadata
    with pytest.raises(Rosbag2Error):
        decode_qos_vector(qos_metadata(Qos()), 8)
    assert decode_qos_vector(qos_metadata(Qos()), 9)[0]["reliability"] == "reliable"


def test_runlog_reads_new_and_old_metadata(tmp_path):
    """RunLog finds our keys in the `bearingless_ros` record (new files) and
    in the `rosbag2` record (files of the recorder before issue 11), and
    shows the bag metadata when there is one."""
    from mcap.writer import CompressionType, Writer
    from rclpy.serialization import serialize_message

    from bearingless_ros.logs import RunLog
    from bearingless_ros.recording import message_definition, qos_metadata, Qos

    new = tmp_path / "new.mcap"
    _record(new, metadata={"model": "small_rotor", "model_yaml": _small_text()})
    old = tmp_path / "old.mcap"
    with open(old, "wb") as fh:                       # the layout the recorder wrote before issue 11
        w = Writer(fh, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="bearingless_ros recorder (mcap-python)")
        w.add_metadata("rosbag2", {"ROS_DISTRO": "jazzy", "recorder": "bearingless_ros", "model": "small_rotor",
                                   "model_yaml": _small_text()})
        sid = w.register_schema("geometry_msgs/msg/PoseArray", "ros2msg",
                                message_definition("geometry_msgs/msg/PoseArray").encode())
        cid = w.register_channel("/beams/blade/poses", "cdr", sid, {"offered_qos_profiles": qos_metadata(Qos())})
        for k in range(4):
            w.add_message(cid, 10 + k, serialize_message(_poses(5)), 10 + k, k)
        w.finish()
    for path in (new, old):
        with RunLog(path) as log:
            assert log.metadata["model"] == "small_rotor"
            assert log.model_config()["name"] == yaml.safe_load(_small_text())["name"]
            assert "serialized_metadata" not in log.metadata
    with RunLog(new) as log:
        assert log.bag_metadata["version"] == 9 and log.bag_metadata["message_count"] == 40
        assert "version 9" in log.bag_summary and "40 messages on 3 topics" in log.bag_summary
        assert "distro jazzy" in log.bag_summary
    with RunLog(old) as log:
        assert log.bag_metadata is None and "none" in log.bag_summary
    with pytest.raises(Rosbag2Error, match="bad conversion to int: 'reliable'"):
        read_metadata(old)                            # and rosbag2 would indeed refuse the old one


def test_recover_writes_the_rosbag2_record(tmp_path):
    """A file cut mid-run (no summary, no rosbag2 record) recovered by
    `recover` passes the same rules, with the counts of what was kept,
    and keeps our own record."""
    from bearingless_ros.logs import RunLog
    from bearingless_ros.recording import recover
    rec = tmp_path / "run.mcap"
    _record(rec, metadata={"model": "small_rotor"}, n=200, chunk_size=2048)
    data = rec.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    out = tmp_path / "recovered.mcap"
    info = recover(cut, out)
    assert info["truncated"] and 0 < info["messages"] < 267
    r = check_rosbag2_opens(out)
    assert r["message_count"] == info["messages"]
    with RunLog(out) as log:
        assert log.metadata["model"] == "small_rotor"


# ----------------------------------------------------------------- with the node

@pytest.fixture(scope="module")
def node_helpers():
    pytest.importorskip("rclpy")
    import test_ros_node
    return test_ros_node


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.ros
def test_signal_ended_node_recording_opens_in_rosbag2(tmp_path, node_helpers, sig):
    """A node run ended by SIGINT / SIGTERM: the finished file passes."""
    h = node_helpers
    from geometry_msgs.msg import PoseArray
    domain = next(h._DOMAINS)
    rec = tmp_path / "sig.mcap"
    proc = h.start_node(domain, f"config_file:={h.SMALL}", "pacing:=1.0", f"record_path:={rec}",
                        "time_step:=0.001")
    peer = h.Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        assert peer.spin(180.0, lambda: len(peer.msgs["/beams/blade/poses"]) >= 5)
    finally:
        peer.close()
    code, out, err = h._finish(proc, sig)
    assert code == 0, err
    r = check_rosbag2_opens(rec)
    assert r["bag"]["custom_data"]["model"]
    from bearingless_ros.logs import RunLog
    with RunLog(rec) as log:
        assert log.bag_metadata["version"] == 9 and "model_yaml" in log.metadata


@pytest.mark.slow
@pytest.mark.ros
def test_sigkilled_node_recording_recovered_opens_in_rosbag2(tmp_path, node_helpers):
    """A node killed with SIGKILL, its file recovered: the result passes."""
    h = node_helpers
    from bearingless_ros.recording import recover
    domain = next(h._DOMAINS)
    rec = tmp_path / "killed.mcap"
    proc = h.start_node(domain, f"config_file:={h.SMALL}", "pacing:=0.0", f"record_path:={rec}",
                        "time_step:=0.001", "publish_rate:=200.0")
    h.kill_once_recorded(proc, rec, 1_500_000, poll=0.1)
    out = tmp_path / "recovered.mcap"
    info = recover(rec, out)
    assert info["truncated"] and info["messages"] > 0
    r = check_rosbag2_opens(out)
    assert r["message_count"] == info["messages"]
    assert r["bag"]["custom_data"]["model"]


# ----------------------------------------------------------------- schema text

# Expected layout, derived by hand from rosbag2_cpp's LocalMessageDefinitionSource::get_full_text
# (rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp): the root
# .msg text unchanged, then depth first each dependency once, the dependencies of one file in
# sorted (std::set) order, each as "\n" + 80 "=" + "\nMSG: pkg/Type\n" + its .msg text.
_SCHEMA_ORDER = {
    "geometry_msgs/msg/PoseArray": ["geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                                    "std_msgs/Header", "builtin_interfaces/Time"],
    "sensor_msgs/msg/PointCloud2": ["sensor_msgs/PointField", "std_msgs/Header", "builtin_interfaces/Time"],
    "diagnostic_msgs/msg/DiagnosticArray": ["diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/KeyValue",
                                            "std_msgs/Header", "builtin_interfaces/Time"],
}


@pytest.mark.parametrize("type_name", sorted(_SCHEMA_ORDER))
def test_schema_text_is_rosbag2s_layout(type_name):
    """Schema text byte-identical to rosbag2's message-definition cache."""
    from bearingless_ros.recording import message_definition
    from bearingless_ros.recording.mcap_recorder import _share_dirs

    def msg(t):
        pkg, name = t.split("/")[0], t.split("/")[-1]
        return next((d / pkg / "msg" / f"{name}.msg").read_text() for d in _share_dirs()
                    if (d / pkg / "msg" / f"{name}.msg").is_file())

    want = msg(type_name) + "".join("\n" + "=" * 80 + f"\nMSG: {t}\n" + msg(t) for t in _SCHEMA_ORDER[type_name])
    assert message_definition(type_name) == want
