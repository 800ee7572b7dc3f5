"""Log analysis (issue 6): reading recorded runs, tables, figures, bad input."""
from __future__ import annotations

import csv
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bearingless_ros.logs import LogError, RunLog
from bearingless_ros.logs.tables import COLUMNS, render_markdown

from testkit import ROOT

rclpy = pytest.importorskip("rclpy", reason="the ROS 2 Python wheels are part of the test venv (make test)")
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node  # noqa: E402


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *args], capture_output=True, text=True, cwd=ROOT)


BEAMS = ("flexbeam_1", "flexbeam_2", "torque_tube", "blade")
HUB_BEAMS = ("flexbeam_1", "flexbeam_2")


def _record(rec, args, topic, msg_type, msg, subs=()):
    """Run the node with ``args`` recording to ``rec``, send ``msg`` on
    ``topic`` once the node has matched the peer's writer
    (``Peer.wait_until_node_hears``: a publisher's subscription count is only
    the peer's side, and a volatile reader skips what was sent before it
    matched — a clean-clone CI run recorded the air model without its hub
    velocity that way) and wait until it ends (its `duration`); what the
    peer received on ``subs`` ((topic, type) pairs).  The peer and its
    endpoints exist before the node starts: the node's run lasts a few
    seconds whatever the peer does, and a participant that misses the
    other's first announcements waits for the next (~3 s; a clean-clone CI
    run saw a 1 s air run end undiscovered)."""
    domain = next(_DOMAINS)
    peer = Peer(domain)
    proc = None
    try:
        for t, typ in subs:
            peer.sub(t, typ)
        pub = peer.pub(topic, msg_type)
        proc = start_node(domain, *args, f"record_path:={rec}")
        peer.wait_for_node(proc, topic)
        peer.wait_until_node_hears(proc)
        pub.publish(msg)
        peer.spin(120.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        if proc is not None:
            code, out, err = _finish(proc)
    assert code == 0, err
    return peer.msgs


@pytest.fixture(scope="module")
def node_run(tmp_path_factory):
    """A short recorded node run with a load step, and what a subscriber got
    on every pose, clevis, hub and speed topic."""
    rec = tmp_path_factory.mktemp("run") / "small.mcap"
    subs = ([(f"/beams/{b}/poses", PoseArray) for b in BEAMS] + [(f"/clevis/{b}/wrench", WrenchStamped) for b in BEAMS]
            + [(f"/hub/{b}/wrench", WrenchStamped) for b in HUB_BEAMS] + [("/hub/rotor_speed", Float64)])
    w = WrenchStamped()
    w.header.frame_id = "blade/tip/hub_aligned"
    w.wrench.force.z = 60.0
    msgs = _record(rec, (f"config_file:={SMALL}", "pacing:=0.5", "time_step:=0.001", "duration:=2.0",
                         "initial_rotor_speed:=20.0", "rotor_speed_command:=25.0"), "/load", WrenchStamped, w, subs)
    return rec, msgs


def _ns(m):
    return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


@pytest.mark.ros
def test_round_trip_is_bit_for_bit(node_run):
    """Everything a subscriber received equals what the log reader returns,
    bit for bit on the floats, matched by header stamp: the node positions
    of every beam, all six components of every clevis and hub wrench; every
    received message is found (the log may hold a few more, published
    before the subscriber was discovered; a stamp repeats only for the final
    state, with the same values)."""
    rec, msgs = node_run
    with RunLog(rec) as log:
        d = log.load()
    start_ns = d.start_ns

    def index(series):
        idx = {}
        for k, t in enumerate(series.time):
            ns = int(round(t * 1e9)) + start_ns
            if ns in idx:        # the final state is published twice when `duration` ends the run
                assert np.array_equal(series.values[idx[ns]], series.values[k]), ns
            idx[ns] = k
        assert len(idx) >= len(series.time) - 1
        return idx
    for b in BEAMS:
        nodes = d.nodes[b]
        by_t = index(nodes)
        poses = msgs[f"/beams/{b}/poses"]
        assert len(poses) > 10 and len(nodes.time) >= len(poses), b
        for m in poses:
            k = by_t.get(_ns(m))
            assert k is not None, (b, _ns(m))
            sent = np.array([[p.position.x, p.position.y, p.position.z] for p in m.poses])
            assert np.array_equal(sent, nodes.values[k])
    for kind, beams in (("clevis", BEAMS), ("hub", HUB_BEAMS)):
        assert set(getattr(d, kind)) == set(beams), kind
        for b in beams:
            series = getattr(d, kind)[b]
            by_t = index(series)
            got = msgs[f"/{kind}/{b}/wrench"]
            assert len(got) > 10 and len(series.time) >= len(got), (kind, b)
            for m in got:
                k = by_t.get(_ns(m))
                assert k is not None, (kind, b, _ns(m))
                f, t = m.wrench.force, m.wrench.torque
                assert np.array_equal(series.values[k], [f.x, f.y, f.z, t.x, t.y, t.z]), (kind, b)
    # the speed (no header: log time) in the order published
    speeds = [m.data for m in msgs["/hub/rotor_speed"]]
    assert len(speeds) > 10 and speeds == list(d.rotor_speed.values[-len(speeds):])
    # inputs and speeds are there too
    assert len(d.loads) == 1 and d.loads[0][1] == "blade/tip/hub_aligned" and d.loads[0][2][2] == 60.0
    # the load was sent with a zero stamp (the node ignores input stamps): its time is when the node took
    # it, within the 2 s run (from the header it was -1.8e9 s)
    assert 0.0 <= d.loads[0][0] <= 2.0, d.loads[0]
    assert d.rotor_speed is not None and d.rotor_speed.values[-1] > 20.0
    assert log.model_config()["name"] == "small_rotor"
    # tip displacement is measured from the undeformed tip of the recorded model
    assert np.allclose(d.tip["blade"].values - d.tip_displacement["blade"].values, [2.0, 0.0, 0.0], atol=1e-12)


def _copy_under_namespaces(src: Path, dst: Path, namespaces) -> None:
    """Rewrite a recording with every node topic (all but /diagnostics) once
    under each namespace, as several namespaced nodes recorded together."""
    from mcap.reader import make_reader
    from mcap.writer import Writer
    with open(src, "rb") as fin, open(dst, "wb") as fout:
        reader = make_reader(fin)
        w = Writer(fout)
        w.start(profile="ros2", library="test")
        schema_ids, chan_ids = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in schema_ids:
                schema_ids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            for ns in namespaces if channel.topic != "/diagnostics" else ("",):
                key = (channel.id, ns)
                if key not in chan_ids:
                    chan_ids[key] = w.register_channel(ns + channel.topic, channel.message_encoding,
                                                       schema_ids[schema.id], channel.metadata)
                w.add_message(chan_ids[key], message.log_time, message.data, message.publish_time)
        w.finish()


@pytest.mark.ros
def test_namespaced_topics(node_run, tmp_path):
    """A file with two rotor nodes' topics under /rotor_1 and /rotor_2: without
    a namespace the reader refuses, naming both; with one it reads that
    node's topics, equal to the original recording's; an unknown namespace
    is a clear error; the command line takes --namespace."""
    rec, _ = node_run
    both = tmp_path / "both.mcap"
    _copy_under_namespaces(rec, both, ("/rotor_1", "/rotor_2"))
    with pytest.raises(LogError, match=r"several rotor nodes.*'/rotor_1', '/rotor_2'"):
        RunLog(both)
    with pytest.raises(LogError, match=r"no rotor topics under namespace '/rotor_3'"):
        RunLog(both, namespace="/rotor_3")
    with RunLog(rec) as log:
        ref = log.load()
    for ns in ("/rotor_1", "/rotor_2"):
        with RunLog(both, namespace=ns) as log:
            assert log.namespace == ns
            d = log.load()
        for b in BEAMS:
            assert np.array_equal(d.nodes[b].values, ref.nodes[b].values)
            assert np.array_equal(d.nodes[b].time, ref.nodes[b].time)
            assert np.array_equal(d.clevis[b].values, ref.clevis[b].values)
        for b in HUB_BEAMS:
            assert np.array_equal(d.hub[b].values, ref.hub[b].values)
        assert np.array_equal(d.rotor_speed.values, ref.rotor_speed.values)
        assert [(t, f) for t, f, *_ in d.loads] == [(t, f) for t, f, *_ in ref.loads]
    proc = _cli("log", "info", str(both), "--namespace", "/rotor_2")
    assert proc.returncode == 0, proc.stderr
    assert "node namespace '/rotor_2'" in proc.stdout and "/rotor_2/beams/blade/poses" in proc.stdout
    proc = _cli("log", "info", str(both))
    assert proc.returncode == 2 and "several rotor nodes" in proc.stderr and "Traceback" not in proc.stderr


def test_schema_the_compiled_decoder_rejects_is_read_by_the_fallback(tmp_path):
    """A PoseArray schema with a wstring constant (legal ROS 2, which cdr.py
    does not compile) is decoded by the generic mcap-ros2 decoder; a plain
    WrenchStamped beside it by the compiled one; both give the values written
    (serialised by rosbags, an independent CDR writer)."""
    from mcap.writer import Writer
    from rosbags.typesys import Stores, get_typestore

    from bearingless_ros.codec.schema import Unsupported, compile_schema
    ts = get_typestore(Stores.ROS2_JAZZY)
    pa, ws = "geometry_msgs/msg/PoseArray", "geometry_msgs/msg/WrenchStamped"
    pa_text = 'wstring GREETING="hello"\n' + ts.generate_msgdef(pa, ros_version=2)[0]
    with pytest.raises(Unsupported):
        compile_schema(pa, pa_text)                    # the case the fallback is for
    T = ts.types
    rng = np.random.default_rng(11)
    truth_p, truth_w = [], []
    p = tmp_path / "fallback.mcap"
    with open(p, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="test")
        c_p = w.register_channel("/beams/blade/poses", "cdr", w.register_schema(pa, "ros2msg", pa_text.encode()))
        c_w = w.register_channel("/clevis/blade/wrench", "cdr", w.register_schema(
            ws, "ros2msg", ts.generate_msgdef(ws, ros_version=2)[0].encode()))
        for k in range(20):
            t_ns = 3_000_000_000 + k * 10_000_000
            hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9,
                                                                                  nanosec=t_ns % 10**9),
                                           frame_id="rotor_hub")
            pts = rng.normal(size=(4, 3))
            msg = T[pa](header=hdr, poses=[T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=x, y=y, z=z),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)) for x, y, z in pts])
            w.add_message(c_p, t_ns, bytes(ts.serialize_cdr(msg, pa)), t_ns)
            fm = rng.normal(size=6)
            V = T["geometry_msgs/msg/Vector3"]
            wm = T[ws](header=hdr, wrench=T["geometry_msgs/msg/Wrench"](force=V(x=fm[0], y=fm[1], z=fm[2]),
                                                                       torque=V(x=fm[3], y=fm[4], z=fm[5])))
            w.add_message(c_w, t_ns, bytes(ts.serialize_cdr(wm, ws)), t_ns)
            truth_p.append(pts)
            truth_w.append(fm)
        w.finish()
    with RunLog(p) as log:
        d = log.load()
    assert np.array_equal(d.nodes["blade"].values, np.array(truth_p))
    assert np.array_equal(d.clevis["blade"].values, np.array(truth_w))
    assert np.allclose(d.nodes["blade"].time, np.arange(20) * 0.01, atol=1e-12)


@pytest.mark.ros
def test_log_recover_command_line(node_run, tmp_path):
    """`log recover` on a cut file writes a finished file with the messages
    of its complete chunks, which RunLog reads as finished; a missing input
    is a one-line error with exit 2."""
    from bearingless_ros.recording import recover
    rec, _ = node_run
    chunked = tmp_path / "chunked.mcap"
    recover(rec, chunked, chunk_size=16_384)
    raw = chunked.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(raw[: int(len(raw) * 0.6)])
    out = tmp_path / "recovered.mcap"
    proc = _cli("log", "recover", str(cut), str(out))
    assert proc.returncode == 0, proc.stderr
    assert "truncated (unfinished) file" in proc.stdout and str(out) in proc.stdout
    n_written = int(proc.stdout.split("wrote ")[1].split()[0])
    with RunLog(out) as log:
        assert log.finished
        d = log.load()
    with RunLog(chunked) as log:
        full = log.load()
    n = len(d.nodes["blade"].time)
    assert 0 < n < len(full.nodes["blade"].time) and d.messages == n_written - _inputs_and_other(out)
    assert np.array_equal(d.nodes["blade"].values, full.nodes["blade"].values[:n])
    proc = _cli("log", "recover", str(tmp_path / "nope.mcap"), str(tmp_path / "x.mcap"))
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "nope.mcap" in lines[0] and "Traceback" not in proc.stderr


def _inputs_and_other(path) -> int:
    """Messages of a file on topics RunLog does not read (section loads, markers)."""
    from mcap.reader import make_reader
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    skip = ("section_loads", "markers")
    return sum(summary.statistics.channel_message_counts.get(c.id, 0) for c in summary.channels.values()
               if c.topic.endswith(skip))


@pytest.mark.parametrize("shuffled", [False, True], ids=["in_order", "out_of_order"])
def test_reads_a_file_written_by_rosbags(tmp_path, shuffled):
    """A rosbag2 MCAP written by rosbags' own writer (schemas from its type
    store) is read through its schemas with the same values; messages written
    out of time order come back in time order."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    PoseArrayT = ts.types["geometry_msgs/msg/PoseArray"]
    PoseT, PointT, QuatT = (ts.types[f"geometry_msgs/msg/{n}"] for n in ("Pose", "Point", "Quaternion"))
    HeaderT, TimeT = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    WrenchT, WStT, Vec = (ts.types[f"geometry_msgs/msg/{n}"] for n in ("Wrench", "WrenchStamped", "Vector3"))
    F64 = ts.types["std_msgs/msg/Float64"]
    bag = tmp_path / "rb"
    rng = np.random.default_rng(3)
    truth = {"blade": [None] * 50, "clevis": [None] * 50}
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c_p = w.add_connection("/beams/blade/poses", PoseArrayT.__msgtype__, typestore=ts)
        c_w = w.add_connection("/clevis/blade/wrench", WStT.__msgtype__, typestore=ts)
        c_s = w.add_connection("/hub/rotor_speed", F64.__msgtype__, typestore=ts)
        for k in (rng.permutation(50) if shuffled else range(50)):
            t_ns = 5_000_000_000 + int(k) * 10_000_000
            hdr = HeaderT(stamp=TimeT(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="rotor_hub")
            pts = rng.normal(size=(5, 3))
            msg = PoseArrayT(header=hdr, poses=[PoseT(position=PointT(x=p[0], y=p[1], z=p[2]),
                                                      orientation=QuatT(x=0.0, y=0.0, z=0.0, w=1.0)) for p in pts])
            w.write(c_p, t_ns, ts.serialize_cdr(msg, PoseArrayT.__msgtype__))
            fm = rng.normal(size=6)
            wm = WStT(header=hdr, wrench=WrenchT(force=Vec(x=fm[0], y=fm[1], z=fm[2]), torque=Vec(x=fm[3], y=fm[4], z=fm[5])))
            w.write(c_w, t_ns, ts.serialize_cdr(wm, WStT.__msgtype__))
            w.write(c_s, t_ns, ts.serialize_cdr(F64(data=float(k)), F64.__msgtype__))
            truth["blade"][k] = pts
            truth["clevis"][k] = fm
    mcap = next(bag.glob("*.mcap"))
    with RunLog(mcap) as log:
        d = log.load()
    assert np.array_equal(d.nodes["blade"].values, np.array(truth["blade"]))
    assert np.array_equal(d.clevis["blade"].values, np.array(truth["clevis"]))
    assert np.allclose(d.nodes["blade"].time, np.arange(50) * 0.01, atol=1e-12)
    assert np.array_equal(d.rotor_speed.values, np.arange(50.0))
    # no model in that file: displacement relative to the first sample
    assert np.array_equal(d.tip_displacement["blade"].values[0], [0.0, 0.0, 0.0])


@pytest.mark.slow
@pytest.mark.ros
def test_info_export_plot_compare(node_run, tmp_path):
    rec, _ = node_run
    proc = _cli("log", "info", str(rec))
    assert proc.returncode == 0, proc.stderr
    for text in ("duration", "/beams/blade/poses", "Hz", "model 'small_rotor'", "min / max / RMS",
                 "tip displacement blade/z", "clevis flexbeam_1 fx", "rotor speed"):
        assert text in proc.stdout, text
    proc = _cli("log", "export", str(rec), "--csv", str(tmp_path / "csv"), "--parquet", str(tmp_path / "pq"))
    assert proc.returncode == 0, proc.stderr
    import csv
    for name, (_, cols) in COLUMNS.items():
        header = next(csv.reader(open(tmp_path / "csv" / f"small_{name}.csv")))
        expected = [c for c, _ in cols if c != "<key>"]
        assert header[:len(expected)] == expected, name
    import pyarrow.parquet as pq
    assert pq.read_table(tmp_path / "pq" / "small_tip.parquet").num_rows > 10
    proc = _cli("log", "plot", str(rec), "--out", str(tmp_path / "plots"))
    assert proc.returncode == 0, proc.stderr
    pngs = sorted((tmp_path / "plots").glob("*.png"))
    assert {p.name for p in pngs} >= {"small_tip.png", "small_clevis.png", "small_hub.png",
                                      "small_rotor_speed.png", "small_shape.png"}
    for p in pngs:
        b = p.read_bytes()
        assert b[:8] == b"\x89PNG\r\n\x1a\n" and len(b) > 10_000
    other = tmp_path / "other.mcap"
    shutil.copy(rec, other)
    proc = _cli("log", "compare", str(rec), str(other), "--out", str(tmp_path / "cmp"))
    assert proc.returncode == 0, proc.stderr
    assert "peak |clevis flexbeam_1 fx (N)|" in proc.stdout
    assert len(list((tmp_path / "cmp").glob("*.png"))) == 3


_MOMENTS = ("mx", "my", "mz", "torque")          # the quantities in N m: wrench moments, the rotor's air torque


@pytest.mark.ros
def test_moment_columns_end_in_Nm_in_every_table(node_run, tmp_path):
    """One unit convention for every table (analyses.columns): each moment
    column of the `simulate --csv` history, of the sweep tables' quantities
    and of the `log export` tables ends `_Nm` (N m); none is written `_N_m`."""
    from bearingless_ros.sweeps.case import quantity_name
    from test_node_aero import _model

    hist = tmp_path / "history"
    proc = _cli("simulate", str(_model(tmp_path)), "--duration", "0.004", "--dt", "1e-3",
                "--csv", f"{hist}.csv", "--json", f"{hist}.json")
    assert proc.returncode == 0, proc.stderr
    header = next(csv.reader(open(f"{hist}.csv")))
    series = list(json.loads(Path(f"{hist}.json").read_text())["series"])
    assert len(header) == 3 + len(series)            # time_s, rotor_speed_rad_s, newton_iterations, the series
    simulated = dict(zip(series, header[3:]))
    rec, _ = node_run
    proc = _cli("log", "export", str(rec), "--csv", str(tmp_path / "csv"))
    assert proc.returncode == 0, proc.stderr
    exported = [c for f in sorted((tmp_path / "csv").glob("*.csv")) for c in next(csv.reader(open(f)))]
    moments = {"simulate": [c for n, c in simulated.items() if n.rsplit("/", 1)[-1] in _MOMENTS],
               "sweep": [quantity_name(n) for n in series if n.rsplit("/", 1)[-1] in _MOMENTS],
               "log export": [c for c in exported if c.split("_", 1)[0] in _MOMENTS]}
    for table, columns in moments.items():
        assert columns and all(c.endswith("_Nm") for c in columns), (table, columns)
    assert {"clevis_blade_mx_Nm", "aero_torque_Nm"} <= set(moments["simulate"])
    assert {"mx_Nm", "torque_Nm"} <= set(moments["log export"])
    assert not [c for c in [*header, *map(quantity_name, series), *exported] if "_N_m" in c]


@pytest.mark.ros
def test_dataframes(node_run):
    rec, _ = node_run
    with RunLog(rec) as log:
        d = log.load()
    df = d.to_frame("clevis")
    assert list(df.columns) == [c for c, _ in COLUMNS["clevis"][1]]
    assert set(df["beam"]) == {"flexbeam_1", "flexbeam_2", "torque_tube", "blade"}
    assert len(d.to_frame("nodes")) == sum(s.values.shape[0] * s.values.shape[1] for s in d.nodes.values())


def test_docs_logs_md_lists_the_columns():
    text = (ROOT / "docs" / "logs.md").read_text()
    assert render_markdown() in text, "regenerate docs/logs.md: python tools/gen_config_docs.py"


@pytest.mark.ros
def test_unfinished_file_is_read_up_to_its_last_complete_chunk(node_run, tmp_path):
    from bearingless_ros.recording import recover
    rec, _ = node_run
    chunked = tmp_path / "chunked.mcap"        # the same run in many small chunks
    recover(rec, chunked, chunk_size=16_384)
    raw = chunked.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(raw[: int(len(raw) * 0.7)])
    with pytest.warns(UserWarning, match="unfinished recording"):
        with RunLog(cut) as log:
            assert not log.finished
            d = log.load()
    with RunLog(chunked) as log:
        full = log.load()
    n = len(d.nodes["blade"].time)
    assert 0 < n < len(full.nodes["blade"].time)
    assert np.array_equal(d.nodes["blade"].values, full.nodes["blade"].values[:n])
    proc = _cli("log", "info", str(cut))
    assert proc.returncode == 0 and "UNFINISHED" in proc.stdout and "warning" in proc.stderr


@pytest.mark.parametrize("kind", ["text", "ros1", "no_topics", "empty_mcap_prefix", "missing", "directory",
                                  "bad_schema"])
def test_bad_input_is_a_one_line_error(tmp_path, kind):
    from mcap.writer import Writer
    p = tmp_path / f"{kind}.mcap"
    if kind == "text":
        p.write_text("this is not an mcap file\n")
        expect = "not an MCAP file"
    elif kind == "ros1":
        with open(p, "wb") as fh:
            w = Writer(fh)
            w.start(profile="ros1", library="test")
            w.finish()
        expect = "profile 'ros1'"
    elif kind == "no_topics":
        from bearingless_ros.recording import McapRecorder
        from std_msgs.msg import Float64
        with McapRecorder(p) as r:
            r.topic("/chatter", "std_msgs/msg/Float64")
            r.write("/chatter", Float64(data=1.0), 1)
        expect = "no rotor topics"
    elif kind == "empty_mcap_prefix":
        p.write_bytes(b"\x89MCAP0\r\n")
        expect = "MCAP"
    elif kind == "directory":
        p.mkdir()
        expect = "a directory, not an MCAP file"
    elif kind == "bad_schema":                  # a schema text that is no message definition
        with open(p, "wb") as fh:
            w = Writer(fh)
            w.start(profile="ros2", library="test")
            sid = w.register_schema("geometry_msgs/msg/PoseArray", "ros2msg", b"this is not a msg definition !!!")
            cid = w.register_channel("/beams/blade/poses", "cdr", sid)
            w.add_message(cid, 1, b"\x00\x01\x00\x00" + bytes(16), 1)
            w.finish()
        with pytest.raises(LogError, match="is not a readable message definition"):
            with RunLog(p) as log:
                log.load()
        proc = _cli("log", "info", str(p))
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert len(lines) == 1 and "not a readable message definition" in lines[0], proc.stderr
        return
    else:
        expect = "no such file"
    with pytest.raises(LogError, match=expect):
        RunLog(p)
    proc = _cli("log", "info", str(p))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and expect.split("'")[0] in lines[0]


@pytest.fixture(scope="module")
def air_run(tmp_path_factory):
    """A short recorded run of the two-bladed air model of test_node_aero
    (uniform momentum inflow) with a hub velocity of 6 m/s along shaft x
    sent after the start (so the blades' air loads differ)."""
    from geometry_msgs.msg import TwistStamped
    from test_node_aero import _model
    tmp = tmp_path_factory.mktemp("air")
    m = TwistStamped()
    m.header.frame_id = "rotor_shaft"
    m.twist.linear.x = 6.0
    rec = tmp / "air.mcap"
    _record(rec, (f"config_file:={_model(tmp)}", "pacing:=0.5", "time_step:=0.001", "duration:=2.0",
                  "publish_rate:=100.0", "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0"),
            "/hub/twist", TwistStamped, m)
    return rec


@pytest.mark.slow
@pytest.mark.ros
def test_air_topics_are_read_into_tables(air_run, tmp_path):
    """The built-in aerodynamics' topics of a node recording (two blades:
    `blade_<k>/aero/wrench`, `blade_<k>/aero/inflow`, and `aero/rotor`) are
    in `RunLog.load()` (`aero[k]`, `inflow[k]`, `aero_rotor`) and in the
    `aero`, `inflow` and `aero_rotor` tables exactly as recorded: every
    message of the file, read by an independent reader (rosbags), equals
    the table row of its blade and header stamp, bit for bit on the floats
    (at the default `detail_rate`, 10 Hz: 21 messages over 2 s, t = 0 .. 2);
    the blades differ (forward flight); `log export` writes the three
    tables with those values (CSV floats as repr, parsed back exactly),
    `log info` lists the rotor thrust and `log plot` draws `<run>_aero.png`."""
    import csv
    from test_ros_node import _mcap_messages
    msgs, types = _mcap_messages(air_run)
    assert types["/aero/rotor"] == "geometry_msgs/msg/Vector3Stamped"
    with RunLog(air_run) as log:
        d = log.load()
    tabs = {name: d.to_frame(name) for name in ("aero", "inflow", "aero_rotor")}
    assert set(d.aero) == set(d.inflow) == {0, 1}
    t0 = d.start_ns

    def rows(df, blade=None):
        sel = df if blade is None else df[df.blade == blade]
        return {int(round(t * 1e9)) + t0: r for t, r in zip(sel.time_s, sel.drop(columns=["time_s"]).to_numpy())}
    for blade in (0, 1):
        got = rows(tabs["aero"], blade)
        recorded = msgs[f"/blade_{blade}/aero/wrench"]
        assert len(recorded) == 21 and len(got) == len({_ns(m) for _, m in recorded})
        for _, m in recorded:
            f, t = m.wrench.force, m.wrench.torque
            assert list(got[_ns(m)][1:]) == [f.x, f.y, f.z, t.x, t.y, t.z], (blade, _ns(m))
        got = rows(tabs["inflow"], blade)
        recorded = msgs[f"/blade_{blade}/aero/inflow"]
        assert len(recorded) == 21
        for _, m in recorded:
            assert list(got[_ns(m)][1:]) == [m.vector.x, m.vector.y, m.vector.z], (blade, _ns(m))
    got = rows(tabs["aero_rotor"])
    recorded = msgs["/aero/rotor"]
    assert len(recorded) == 21 and len(tabs["aero_rotor"]) >= len(recorded)
    for _, m in recorded:
        assert list(got[_ns(m)]) == [m.vector.x, m.vector.y, m.vector.z], _ns(m)
    assert list(tabs["aero"].columns) == [c for c, _ in COLUMNS["aero"][1]]
    a0, a1 = d.aero[0].values, d.aero[1].values
    n = min(len(a0), len(a1))
    assert np.abs(a0[:n, 2] - a1[:n, 2]).max() > 1e-3 * np.abs(a0[:, 2]).max() > 0
    assert d.inflow[0].values[-1, 2] > 0.1                  # mu from the 6 m/s hub velocity
    proc = _cli("log", "export", str(air_run), "--csv", str(tmp_path / "csv"))
    assert proc.returncode == 0, proc.stderr
    for name, df in tabs.items():
        with open(tmp_path / "csv" / f"air_{name}.csv") as fh:
            r = list(csv.reader(fh))
        assert r[0] == list(df.columns) and len(r) == len(df) + 1, name
        assert np.array_equal(np.array(r[1:], dtype=float), df.to_numpy(dtype=float)), name
    proc = _cli("log", "info", str(air_run))
    assert proc.returncode == 0 and "aero rotor thrust (N)" in proc.stdout and "inflow blade 1" in proc.stdout
    proc = _cli("log", "plot", str(air_run), "--out", str(tmp_path / "plots"))
    assert proc.returncode == 0, proc.stderr
    png = (tmp_path / "plots" / "air_aero.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


@pytest.mark.ros
def test_info_measures_the_tips_from_the_undeformed_model(node_run, tmp_path):
    """`log info` reads only the tips (``load(nodes=False)``); its tip
    displacements are still against the recorded model's undeformed tip,
    as those of `export` and `compare` (docs/logs.md): the same values, not
    displacements from the first sample (an earlier reader fell back to the
    first sample when it kept only the last point of each PoseArray)."""
    rec, _ = node_run
    with RunLog(rec) as log:
        tips = log.load(nodes=False).tip_displacement["blade"].values
        full = log.load(nodes=True).tip_displacement["blade"].values
    assert np.array_equal(tips, full)
    assert np.abs(tips[0]).max() > 1e-4            # the first sample is deformed already (not the reference)
    proc = _cli("log", "info", str(rec))
    row = next(ln for ln in proc.stdout.splitlines() if "tip displacement blade/z" in ln)
    assert float(row.split()[-1]) == pytest.approx(np.sqrt(np.mean(full[:, 2] ** 2)), rel=1e-5)


@pytest.mark.ros
def test_log_recover_refuses_its_input_as_output_and_keeps_every_channel(node_run, tmp_path):
    """`log recover A A` would read the file while truncating it: refused,
    the file untouched.  A file that is no MCAP is refused, not "recovered"
    into an empty one.  Channels announced without a message are kept, and
    a killed recorder's reserve file beside the input is removed."""
    from mcap.reader import make_reader
    rec, _ = node_run
    src = tmp_path / "killed.mcap"
    raw = rec.read_bytes()
    src.write_bytes(raw[: int(len(raw) * 0.6)])
    reserve = tmp_path / ".killed.mcap.reserve"
    reserve.write_bytes(bytes(100))
    before = src.read_bytes()
    for out in (str(src), str(tmp_path / "." / "killed.mcap")):
        proc = _cli("log", "recover", str(src), out)
        assert proc.returncode == 2 and "the output is the input" in proc.stderr and "Traceback" not in proc.stderr
        assert src.read_bytes() == before
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording\n")
    proc = _cli("log", "recover", str(text), str(tmp_path / "r.mcap"))
    assert proc.returncode == 2 and "not an MCAP file" in proc.stderr and not (tmp_path / "r.mcap").exists()
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    for out in (text, fifo):                     # an output that is no recording is not replaced
        proc = _cli("log", "recover", str(src), str(out))
        assert proc.returncode == 2 and "not replaced" in proc.stderr, proc.stderr
    assert text.read_text() == "not a recording\n" and stat.S_ISFIFO(os.stat(fifo).st_mode)
    proc = _cli("log", "recover", str(src), str(tmp_path / "no_dir" / "deeper" / "r.mcap"))
    assert proc.returncode == 2 and "no_dir" in proc.stderr and "Traceback" not in proc.stderr
    out = tmp_path / "recovered.mcap"
    proc = _cli("log", "recover", str(src), str(out))
    assert proc.returncode == 0, proc.stderr
    with open(rec, "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    with open(out, "rb") as fh:
        got = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert got == topics                             # also those with no message (e.g. the inputs not sent)
    assert not reserve.exists() and not list(tmp_path.glob(".*.recovering"))


@pytest.mark.ros
def test_a_damaged_chunk_is_an_error_not_a_value(node_run, tmp_path):
    """A byte changed inside a chunk (here an uncompressed one, so that it
    still decodes) fails the chunk's CRC: a one-line error that points to
    `log recover`, never a silently different number."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    rec, _ = node_run
    plain = tmp_path / "plain.mcap"
    with open(rec, "rb") as fin, open(plain, "wb") as fout:
        r = make_reader(fin)
        w = Writer(fout, compression=CompressionType.NONE)
        w.start(profile="ros2", library="test")
        sids, cids, payload = {}, {}, None
        for schema, ch, msg in r.iter_messages():
            if schema.id not in sids:
                sids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in cids:
                cids[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sids[schema.id], ch.metadata)
            w.add_message(cids[ch.id], msg.log_time, msg.data, msg.publish_time)
            if payload is None and ch.topic == "/beams/blade/poses":
                payload = msg.data
        w.finish()
    raw = bytearray(plain.read_bytes())
    at = raw.index(payload) + len(payload) // 2        # inside a pose's doubles
    raw[at] ^= 0x10
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(raw))
    with RunLog(plain) as log:
        log.load()                                      # the copy itself reads
    with pytest.raises(LogError, match="damaged record.*log recover"):
        with RunLog(bad) as log:
            log.load()
    proc = _cli("log", "export", str(bad), "--csv", str(tmp_path / "csv"))
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "crc" in lines[0].lower(), proc.stderr


@pytest.mark.ros
def test_output_folders_that_are_files_are_one_line_errors(node_run, tmp_path):
    rec, _ = node_run
    f = tmp_path / "afile"
    f.write_text("x")
    for args in (("export", str(rec), "--csv", str(f)), ("export", str(rec), "--parquet", str(f)),
                 ("plot", str(rec), "--out", str(f)), ("compare", str(rec), str(rec), "--out", str(f))):
        proc = _cli("log", *args)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, (args, proc.stderr)
        assert len(lines) == 1 and "not a folder" in lines[0], (args, proc.stderr)
    assert f.read_text() == "x"


@pytest.mark.ros
def test_a_closed_pipe_ends_the_command_quietly(node_run):
    """`log info RUN | head -1`: the reader leaves early; no traceback."""
    rec, _ = node_run
    proc = subprocess.run(f"{sys.executable} -m bearingless_ros log info {rec} | head -1", shell=True,
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.count("\n") == 1 and "Traceback" not in proc.stderr and "Broken" not in proc.stderr


@pytest.mark.ros
def test_plot_times_outside_the_run_are_an_error(node_run, tmp_path):
    """`log plot --times` outside the recorded span is named, not clamped
    silently to the start or end."""
    rec, _ = node_run
    proc = _cli("log", "plot", str(rec), "--times", "100,-5", "--out", str(tmp_path / "p"))
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "--times 100, -5: outside the run" in lines[0], proc.stderr
    assert not list((tmp_path / "p").glob("*.png"))
