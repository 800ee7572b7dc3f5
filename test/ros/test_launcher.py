"""``bearingless-rotor rotor``: a rotor as several processes from one command
(issue 27, item 4), and its ROS launch file.

The launcher is started as a user starts it, a separate process on real
DDS; this test is a peer on the graph.  Checked: every per-blade topic of
the four-bladed rotor has exactly one publisher across the processes (a
blade of another process's set is not published twice), the rotor-level
ones one each, the summing node publishes ``hub/wrench``; a signal stops
every process with its recording finished (exit 0); a process that dies
stops the others (exit 3, one line naming it).
"""
from __future__ import annotations

import os
import py_compile
import re
import signal
import subprocess
import sys
import time

import pytest

from testkit import ROOT
from test_ros_node import _DOMAINS, _STARTED, Peer, _env, _mcap_messages

from bearingless_ros.ros.launcher import EXIT_PROCESS_FAILED, blade_sets, commands, node_parameters

FOUR = ROOT / "test" / "data" / "small_rotor_4.yaml"
LAUNCH_FILE = ROOT / "launch" / "rotor.launch.py"


def test_blade_sets_are_disjoint_and_cover_the_rotor():
    assert blade_sets(4, 2) == [(0, 1), (2, 3)]
    assert blade_sets(5, 2) == [(0, 1, 2), (3, 4)]
    assert blade_sets(4, 1) == [(0, 1, 2, 3)] and blade_sets(4, 4) == [(0,), (1,), (2,), (3,)]
    for bad in (0, 5):
        with pytest.raises(ValueError, match=r"--processes must be within 1..4"):
            blade_sets(4, bad)


def test_parameters_and_commands(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("rotor_node:\n  ros__parameters:\n    pacing: 0.5\n    record_path: runs/x.mcap\n"
                 "other_node:\n  ros__parameters:\n    pacing: 9.0\n")
    params = node_parameters(str(f), ["duration:=2.0", f"config_file:={FOUR}"])
    assert params == {"pacing": 0.5, "record_path": "runs/x.mcap", "duration": 2.0, "config_file": str(FOUR)}
    with pytest.raises(ValueError, match="parameter blades is set by the launcher"):
        node_parameters(None, ["blades:=[0]"])
    with pytest.raises(ValueError, match="is not NAME:=VALUE"):
        node_parameters(None, ["pacing=1"])
    cmds = commands(4, 2, "all.yaml", params, start_time=12.5)
    assert [c[0] for c in cmds] == ["rotor_node_0", "rotor_node_1", "rotor_sums"]
    assert "blades:=[2, 3]" in cmds[1][2] and "record_path:=runs/x.p1.mcap" in cmds[1][2]
    assert "start_time:=12.5" in cmds[0][2]
    one = commands(4, 1, "all.yaml", params)
    assert [c[0] for c in one] == ["rotor_node"] and not any("record_path" in a for a in one[0][2])


def test_the_launch_file_compiles_and_is_installed():
    py_compile.compile(str(LAUNCH_FILE), doraise=True)
    assert '"launch/rotor.launch.py"' in (ROOT / "setup.py").read_text()
    pytest.importorskip("launch", reason="no ROS launch package in this environment")
    pytest.importorskip("launch_ros")
    import importlib.util
    spec = importlib.util.spec_from_file_location("rotor_launch", LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.generate_launch_description().entities


# ------------------------------------------------------------------ over DDS
def _launch(domain: int, tmp_path, *params: str) -> tuple[subprocess.Popen, object, object]:
    pytest.importorskip("rclpy")
    out, err = open(tmp_path / "launcher.out", "w+"), open(tmp_path / "launcher.err", "w+")
    cmd = [sys.executable, "-m", "bearingless_ros", "rotor", "--processes", "2", "--start-delay", "3",
           "-p", f"config_file:={FOUR}", "-p", "time_step:=0.001", "-p", "pacing:=1.0", *params]
    proc = subprocess.Popen(cmd, env=_env(domain), cwd=ROOT, stdout=out, stderr=err, text=True)
    _STARTED.append(proc)
    return proc, out, err


def _pids(err) -> dict:
    """{process name: pid} from the launcher's first line."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        err.seek(0)
        m = re.search(r"started (.*)", err.read())
        if m:
            return {name: int(pid) for name, pid in re.findall(r"(\w+)(?: \(blades [^)]*\))? pid (\d+)", m.group(1))}
        time.sleep(0.1)
    raise AssertionError("the launcher did not start its processes")


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # a zombie until its parent reaps it: gone as a running process
    try:
        return open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def _end(proc, sig=signal.SIGINT, timeout=90.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


@pytest.mark.ros
@pytest.mark.slow
def test_the_launcher_publishes_each_blade_once_and_stops_cleanly(tmp_path):
    domain = next(_DOMAINS)
    rec = tmp_path / "rotor.mcap"
    proc, out, err = _launch(domain, tmp_path, "-p", f"record_path:={rec}")
    peer = Peer(domain)
    try:
        pids = _pids(err)
        assert set(pids) == {"rotor_node_0", "rotor_node_1", "rotor_sums"}
        from geometry_msgs.msg import WrenchStamped
        peer.sub("/hub/wrench", WrenchStamped)
        peer.sub("/blade_3/hub/flexbeam_1/wrench", WrenchStamped)
        node = peer.node
        per_blade = [f"/blade_{k}/{t}" for k in range(4) for t in (
            "beams/blade/poses", "beams/flexbeam_1/section_loads", "clevis/blade/wrench", "hub/flexbeam_2/wrench")]
        rotor = ["/hub/rotor_speed", "/hub/wrench"]

        def counts():
            return {t: node.count_publishers(t) for t in per_blade + rotor}
        assert peer.spin(120.0, lambda: all(n >= 1 for n in counts().values()) and len(peer.msgs["/hub/wrench"]) > 20
                         or proc.poll() is not None), (counts(), len(peer.msgs["/hub/wrench"]))
        peer.spin(2.0)                               # a publisher discovered late would show by now
        assert proc.poll() is None
        assert counts() == dict.fromkeys(per_blade + rotor, 1)
        assert node.count_publishers("/markers") == 2            # each node its own blades' markers
        # the summed hub load carries the blades' stamp (their shared start_time)
        stamps = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                  for m in peer.msgs["/blade_3/hub/flexbeam_1/wrench"]}
        assert sum(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec in stamps
                   for m in peer.msgs["/hub/wrench"]) > 10
    finally:
        peer.close()
        code = _end(proc)
    err.seek(0)
    text = err.read()
    assert code == 0, text[-3000:]
    assert all(_gone(pid) for pid in pids.values())
    out.seek(0)
    summary = out.read()
    assert "rotor_sums:" in summary and summary.count("recorded ") == 2
    for i, blades in enumerate(((0, 1), (2, 3))):
        messages, _ = _mcap_messages(tmp_path / f"rotor.p{i}.mcap")      # finished files (rosbags reads them)
        assert {int(t.split("/")[1][6:]) for t in messages if t.startswith("/blade_")} == set(blades)


@pytest.mark.ros
@pytest.mark.slow
def test_a_process_that_dies_stops_the_others(tmp_path):
    domain = next(_DOMAINS)
    proc, out, err = _launch(domain, tmp_path)
    try:
        pids = _pids(err)
        time.sleep(0.5)
        os.kill(pids["rotor_node_1"], signal.SIGKILL)
        code = proc.wait(120)
    finally:
        code = _end(proc)
    err.seek(0)
    text = err.read()
    assert code == EXIT_PROCESS_FAILED == 3, text[-3000:]
    assert "bearingless-rotor rotor: rotor_node_1 (blades [2, 3]) was killed by SIGKILL; stopping the others" in text
    assert "Traceback" not in text
    assert all(_gone(pid) for pid in pids.values())


@pytest.mark.ros
@pytest.mark.slow
def test_no_process_outlives_a_killed_launcher(tmp_path):
    """A launcher ended by SIGKILL (it cannot stop anything itself): its
    node processes and rotor_sums, each in a session of its own, end too
    (the parent-death signal), within the nodes' own stop time."""
    proc, out, err = _launch(next(_DOMAINS), tmp_path)
    try:
        pids = _pids(err)
        time.sleep(0.5)
        proc.kill()
        proc.wait(30)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(_gone(pid) for pid in pids.values()):
            time.sleep(0.1)
        alive = [name for name, pid in pids.items() if not _gone(pid)]
    finally:
        for pid in pids.values():
            if not _gone(pid):
                os.kill(pid, signal.SIGKILL)
    assert len(pids) == 3 and not alive, alive
