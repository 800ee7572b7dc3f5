"""Recorder faults never stop the node (issue 14, the disk-full case).

The disk fills up mid-run: the node process gets a file-size limit
(RLIMIT_FSIZE, with SIGXFSZ ignored, so a write past it fails with EFBIG
exactly as ENOSPC does on a full disk).  Reference: the documented
behaviour (docs/ros.md) — the node keeps simulating and publishing to its
``duration`` and exits 0 with its summary, the fault is one ERROR log line
and ERROR on /diagnostics with ``recording`` false, no traceback, and the
file's complete chunks are readable after ``log recover``.
"""
from __future__ import annotations

import re
import resource
import signal
import subprocess
import sys

import pytest

from conftest import ROOT
from test_ros_node import SMALL, Peer, _DOMAINS, _finish, start_node

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray  # noqa: E402

LIMIT = 700 * 1024          # bytes the node may write to any file: one chunk of this run fits, two do not


def _limit_file_size():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def test_full_disk_stops_the_recording_not_the_node(tmp_path, monkeypatch):
    domain = next(_DOMAINS)
    rec = tmp_path / "full.mcap"
    real_popen = subprocess.Popen
    monkeypatch.setattr(subprocess, "Popen",
                        lambda *a, **k: real_popen(*a, preexec_fn=_limit_file_size, **k))
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=6.0", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={rec}",
                      "diagnostics_rate:=10.0")
    monkeypatch.setattr(subprocess, "Popen", real_popen)
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        peer.sub("/diagnostics", DiagnosticArray)
        assert peer.spin(60.0, lambda: proc.poll() is not None), "node did not end by its duration"
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    assert "Traceback" not in err, err
    assert "recording to" in err and "recording stopped" in err and "simulation and publishing go on" in err, err
    assert "simulated 6 s" in out, out
    last = {kv.key: kv.value for kv in peer.msgs["/diagnostics"][-1].status[0].values}
    d = peer.msgs["/diagnostics"][-1]
    epoch = d.header.stamp.sec + 1e-9 * d.header.stamp.nanosec - float(last["simulated_time_s"])
    t_fail = float(re.search(r"at t = ([0-9.e+-]+) s: recording to", err).group(1))
    sim = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec - epoch for m in peer.msgs["/beams/blade/poses"]]
    after = [s for s in sim if s > t_fail + 0.05]
    assert 0.5 < t_fail < 5.5, t_fail                         # the fault came mid-run ...
    assert len(after) >= 50 and max(sim) > 5.99, (t_fail, max(sim), len(after))   # ... and publishing went on
    assert peer.msgs["/diagnostics"][-1].status[0].level in (2, b"\x02")          # ERROR
    assert last["recording"] == "False" and "No such" not in last["record_error"] and last["record_error"]
    assert rec.stat().st_size <= LIMIT
    fixed = tmp_path / "fixed.mcap"
    r = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "recover", str(rec), str(fixed)],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    from bearingless_ros.logs import RunLog
    with RunLog(fixed) as log:
        d = log.load()
    assert len(d.nodes["blade"].time) > 10            # what reached the disk before it was full is readable
