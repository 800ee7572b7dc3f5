"""Log analysis (issue 6): reading recorded runs, tables, figures, bad input."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bearingless_ros.logs import LogError, RunLog
from bearingless_ros.logs.tables import COLUMNS, render_markdown

from conftest import ROOT

rclpy = pytest.importorskip("rclpy", reason="the ROS 2 Python wheels are part of the test venv (make test)")
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402

from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node  # noqa: E402


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def node_run(tmp_path_factory):
    """A short recorded node run with a load step, and what a subscriber got."""
    tmp = tmp_path_factory.mktemp("run")
    rec = tmp / "small.mcap"
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.5", "time_step:=0.001", "duration:=2.0",
                      f"record_path:={rec}", "initial_rotor_speed:=20.0", "rotor_speed_command:=25.0")
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        peer.sub("/clevis/flexbeam_1/wrench", WrenchStamped)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        w = WrenchStamped()
        w.header.frame_id = "blade/tip/hub_aligned"
        w.wrench.force.z = 60.0
        load.publish(w)
        peer.spin(120.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    return rec, peer.msgs


def _ns(m):
    return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


def test_round_trip_is_bit_for_bit(node_run):
    """Everything a subscriber received equals what the log reader returns,
    bit for bit on the floats (matched by header stamp)."""
    rec, msgs = node_run
    with RunLog(rec) as log:
        d = log.load()
    start_ns = d.start_ns
    nodes = d.nodes["blade"]
    by_t = {int(round(t * 1e9)) + start_ns: k for k, t in enumerate(nodes.time)}
    poses = msgs["/beams/blade/poses"]
    assert len(poses) > 20
    matched = 0
    for m in poses:
        k = by_t.get(_ns(m))
        assert k is not None, _ns(m)
        sent = np.array([[p.position.x, p.position.y, p.position.z] for p in m.poses])
        assert np.array_equal(sent, nodes.values[k])
        matched += 1
    assert matched == len(poses)
    cl = d.clevis["flexbeam_1"]
    for m in msgs["/clevis/flexbeam_1/wrench"]:
        k = int(np.argmin(np.abs(cl.time - (_ns(m) - start_ns) * 1e-9)))
        f = m.wrench.force
        assert np.array_equal(cl.values[k, :3], [f.x, f.y, f.z])
    # inputs and speeds are there too
    assert len(d.loads) == 1 and d.loads[0][1] == "blade/tip/hub_aligned" and d.loads[0][2][2] == 60.0
    assert d.rotor_speed is not None and d.rotor_speed.values[-1] > 20.0
    assert log.model_config()["name"] == "small_rotor"
    # tip displacement is measured from the undeformed tip of the recorded model
    assert np.allclose(d.tip["blade"].values - d.tip_displacement["blade"].values, [2.0, 0.0, 0.0], atol=1e-12)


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


@pytest.mark.parametrize("kind", ["text", "ros1", "no_topics", "empty_mcap_prefix", "missing"])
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
    else:
        expect = "no such file"
    with pytest.raises(LogError, match=expect):
        RunLog(p)
    proc = _cli("log", "info", str(p))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and expect.split("'")[0] in lines[0]
