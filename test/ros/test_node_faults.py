"""Recorder faults never stop the node (issue 14, the disk-full case).

The disk fills up mid-run: the node process gets a file-size limit
(RLIMIT_FSIZE, with SIGXFSZ ignored, so a write past it fails with EFBIG
exactly as ENOSPC does on a full disk).  Reference: the documented
behaviour (docs/ros.md) — the node keeps simulating and publishing to its
``duration`` and exits 0 with its summary, the fault is one ERROR log line
and ERROR on /diagnostics with ``recording`` false, no traceback, and the
file is finished with its complete chunks (rosbags reads it; so does
``log recover``).

The other faults (a full tmpfs that gets room again, a read-only directory,
a file deleted mid-run, with ``record_split``) run the node in a mount
namespace of the test's own, where the test mounts a real small tmpfs and a
real read-only bind mount; size and duration splitting at the end.
test_recorder_faults.py injects the same faults at the recorder's file
layer, where they can be placed exactly.
"""
from __future__ import annotations

import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import SMALL, Peer, _DOMAINS, _STARTED, _finish, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray  # noqa: E402

LIMIT = 700 * 1024          # bytes the node may write to any file: one chunk of this run fits, two do not


def _limit_file_size():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


@pytest.mark.slow
def test_full_disk_stops_the_recording_not_the_node(tmp_path, monkeypatch):
    domain = next(_DOMAINS)
    rec = tmp_path / "full.mcap"
    real_popen = subprocess.Popen
    monkeypatch.setattr(subprocess, "Popen",
                        lambda *a, **k: real_popen(*a, preexec_fn=_limit_file_size, **k))
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=6.0", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={rec}",
                      "diagnostics_rate:=10.0", "detail_rate:=100.0")     # (the volume that fills LIMIT)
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
    # the partly written chunk was cut off and the file finished in place under the limit
    assert _finished(rec) and _read_all(rec)["/beams/blade/poses"] > 10
    fixed = tmp_path / "fixed.mcap"
    r = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "recover", str(rec), str(fixed)],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    from bearingless_ros.logs import RunLog
    with RunLog(fixed) as log:
        d = log.load()
    assert len(d.nodes["blade"].time) > 10            # what reached the disk before it was full is readable


# ---------------------------------------------------------------- a real full disk, a real read-only directory
class PrivateMounts:
    """A mount namespace of the test's own, held by a sleeping process: the
    test mounts a small tmpfs or a read-only bind mount in it, the node runs
    in it (``nsenter``), and the test reaches its files through
    ``/proc/<holder>/root`` (nothing is mounted on the machine itself, and
    it all goes when the holder ends).  Skips where the test cannot create
    a mount namespace (not root)."""

    def __init__(self) -> None:
        if os.geteuid() != 0 or not shutil.which("unshare") or not shutil.which("nsenter"):
            pytest.skip("a private tmpfs needs root (mount namespace); test_recorder_faults.py covers the same "
                        "faults injected at the recorder's file layer")
        self.proc = subprocess.Popen(["unshare", "-m", "--propagation", "private", "sleep", "600"])
        _STARTED.append(self.proc)
        own = os.readlink("/proc/self/ns/mnt")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                if os.readlink(f"/proc/{self.proc.pid}/ns/mnt") != own:
                    break
            except OSError:
                pass
            time.sleep(0.02)
        else:
            self.close()
            pytest.skip("could not create a mount namespace")

    def run(self, *cmd: str) -> None:
        subprocess.run(["nsenter", "-t", str(self.proc.pid), "-m", "--", *cmd], check=True, timeout=30)

    def host(self, path: Path) -> Path:
        """``path`` as the namespace sees it, reachable from here."""
        return Path(f"/proc/{self.proc.pid}/root") / Path(path).relative_to("/")

    def exe(self) -> list[str]:
        return ["nsenter", "-t", str(self.proc.pid), "-m", "--", sys.executable, "-m", "bearingless_ros.ros.node"]

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def mounts():
    m = PrivateMounts()
    yield m
    m.close()


def _diag(msg) -> dict:
    return {kv.key: kv.value for kv in msg.status[0].values}


def _level(msg) -> int:
    lvl = msg.status[0].level
    return lvl[0] if isinstance(lvl, (bytes, bytearray)) else int(lvl)


def _finished(path: Path) -> bool:
    from mcap.reader import SeekingReader
    with open(path, "rb") as fh:
        try:
            SeekingReader(fh, validate_crcs=True).get_summary()
        except Exception:  # noqa: BLE001
            return False
    return True


def _read_all(path: Path) -> dict:
    """Every message of one file through rosbags (each one decoded): counts per topic."""
    from rosbags.highlevel import AnyReader
    counts = {}
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


def _stamps(msgs) -> np.ndarray:
    return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])


@pytest.mark.slow
def test_a_full_tmpfs_pauses_the_recording_and_it_resumes_into_a_split(tmp_path, mounts):
    """A 4 MB tmpfs as the recording's directory, filled up by another
    process mid-run and freed again 1.5 s later, with ``record_split`` on.
    Reference: the documented behaviour (docs/ros.md, Recording) — the node
    simulates and publishes throughout (poses every 10 ms of simulated time,
    no gap), /diagnostics says ERROR with ``recording`` false while the
    disk is full and WARN once the recording has resumed into
    ``run_1.mcap``; both files are finished (the reserve next to the
    recording gave the first one room for its summary on the full disk),
    rosbags reads every message of both, and RunLog opens them as one run
    of the whole duration.  Exact: counts and stamps."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mounts.run("mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk))
    here = mounts.host(disk)
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=7.0", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={disk / 'run.mcap'}", "record_split:=true",
                      "diagnostics_rate:=10.0", "detail_rate:=100.0", exe=mounts.exe())   # (fills the 4 MB)
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        peer.sub("/diagnostics", DiagnosticArray)
        assert peer.spin(120.0, lambda: (here / "run.mcap").exists() and (here / "run.mcap").stat().st_size > 400_000
                         and len(peer.msgs["/beams/blade/poses"]) > 10 or proc.poll() is not None)
        with open(here / "filler", "wb") as fh:          # another process fills the disk
            try:
                while True:
                    fh.write(b"\0" * 65536)
                    fh.flush()
            except OSError:
                pass
        assert peer.spin(20.0, lambda: any(_level(d) == 2 and _diag(d)["recording"] == "False"
                                           for d in peer.msgs["/diagnostics"][-5:])), "no ERROR while the disk is full"
        peer.spin(1.5)
        (here / "filler").unlink()
        assert peer.spin(20.0, lambda: any(_diag(d)["recording"] == "True" and _diag(d)["record_files"] == "2"
                                           for d in peer.msgs["/diagnostics"][-5:])), "did not resume"
        assert peer.spin(60.0, lambda: proc.poll() is not None), "node did not end by its duration"
        files = sorted(p.name for p in here.iterdir())
        assert files == ["run.mcap", "run_1.mcap"], files          # no reserve left behind
        assert _finished(here / "run.mcap") and _finished(here / "run_1.mcap")
        counts = [_read_all(here / f) for f in files]
        from bearingless_ros.logs import RunLog
        with RunLog(here / "run.mcap") as log:
            run = log.load()
            splits = log.splits
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err
    assert "No space left on device" in err and "recording paused" in err and "recording resumed into" in err, err
    levels = [_level(d) for d in peer.msgs["/diagnostics"]]
    first_error = levels.index(2)
    assert 1 in levels[first_error:] and levels[-1] == 1, levels                   # WARN after the resumption
    last = _diag(peer.msgs["/diagnostics"][-1])
    assert last["recording"] == "True" and int(last["record_faults"]) == 1 and int(last["record_lost_messages"]) > 0
    d = peer.msgs["/diagnostics"][-1]
    epoch = d.header.stamp.sec + 1e-9 * d.header.stamp.nanosec - float(last["simulated_time_s"])
    sim = _stamps(peer.msgs["/beams/blade/poses"]) - epoch
    t_fault = float(re.search(r"at t = ([0-9.e+-]+) s: recording to \S+ failed", err).group(1))
    t_resume = float(re.search(r"at t = ([0-9.e+-]+) s: recording resumed into", err).group(1))
    assert sim[0] < t_fault < t_resume < sim[-1] - 0.5, (sim[0], t_fault, t_resume, sim[-1])
    assert np.max(np.diff(sim)) < 0.0105                     # published without a gap through the fault
    assert [s.index for s in splits] == [0, 1] and "resumed after a recorder fault" in splits[1].reason
    t = run.tip["blade"].time
    assert t[0] == 0.0 and t[-1] == pytest.approx(7.0, abs=1e-6)
    assert len(t) == counts[0]["/beams/blade/poses"] + counts[1]["/beams/blade/poses"]
    gap = np.max(np.diff(t))
    assert 1.0 < gap < 6.0, gap                                              # the pause, and only it
    assert np.sum(np.diff(t) > 0.0105) == 1


@pytest.mark.slow
def test_a_read_only_directory_then_a_deleted_file(tmp_path, mounts):
    """``record_path`` under a read-only directory (a read-only bind mount;
    its missing subdirectory cannot be created): the node starts anyway,
    ERROR on /diagnostics, and once the directory is writable the recording
    starts as ``run.mcap``; that file is then deleted mid-run: the node
    notices at its next chunk and resumes into ``run_1.mcap``.  Reference:
    docs/ros.md (Recording).  ``run_1.mcap`` is finished and read completely
    by rosbags; RunLog opens it as the run, with split 0 reported missing."""
    ro = tmp_path / "ro"
    ro.mkdir()
    mounts.run("mount", "--bind", str(ro), str(ro))
    mounts.run("mount", "-o", "remount,bind,ro", str(ro))
    rec = ro / "sub" / "run.mcap"
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=1.0", "duration:=8.0", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={rec}", "record_split:=true",
                      "diagnostics_rate:=10.0", exe=mounts.exe())
    peer = Peer(domain)
    try:
        peer.sub("/diagnostics", DiagnosticArray)
        assert peer.spin(120.0, lambda: any(_level(d) == 2 for d in peer.msgs["/diagnostics"])
                         or proc.poll() is not None), "no ERROR for the read-only directory"
        first = _diag(peer.msgs["/diagnostics"][-1])
        assert first["recording"] == "False" and "Read-only file system" in first["record_error"], first
        mounts.run("mount", "-o", "remount,bind,rw", str(ro))
        assert peer.spin(20.0, lambda: rec.exists() and rec.stat().st_size > 2000), "did not start recording"
        peer.spin(1.0)
        rec.unlink()                                         # the host sees the same directory
        assert peer.spin(10.0, lambda: (ro / "sub" / "run_1.mcap").exists()), "did not resume after the deletion"
        assert peer.spin(60.0, lambda: proc.poll() is not None), "node did not end by its duration"
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err
    assert "Read-only file system" in err and "deleted while recording" in err, err
    assert sorted(p.name for p in (ro / "sub").iterdir()) == ["run_1.mcap"]
    assert _finished(ro / "sub" / "run_1.mcap")
    counts = _read_all(ro / "sub" / "run_1.mcap")
    from bearingless_ros.logs import RunLog
    with pytest.warns(UserWarning, match="split"):
        log = RunLog(ro / "sub" / "run_1.mcap")
    with log:
        assert log.missing_splits == [0]
        run = log.load()
    assert len(run.tip["blade"].time) == counts["/beams/blade/poses"]
    assert run.tip["blade"].time[-1] > 1.0
    last = _diag(peer.msgs["/diagnostics"][-1])
    assert int(last["record_faults"]) == 2 and last["recording"] == "True"


def test_record_max_bytes_keeps_every_split_within_the_limit(tmp_path):
    """``record_max_bytes`` 1 MiB (its smallest value) on an 8 s run of the
    small rotor (~2.5 MB recorded): every split is a finished file of at
    most 1 MiB, and together they hold every pose (t = 0, 0.01, ..., 8).
    A limit below 1 MiB is a parameter error (exit 2, one line): with 64 KiB
    the fixed part of a file (model text, schemas, summary) was larger than
    the limit and every split overran it (111 - 115 kB)."""
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    limit = 1 << 20
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.0", "duration:=8.0", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={rec}", f"record_max_bytes:={limit}",
                      "detail_rate:=100.0")       # (the ~2.5 MB of the docstring)
    out, err = proc.communicate(timeout=180)       # it ends by its duration
    code = proc.returncode
    assert code == 0, err
    files = sorted(tmp_path.glob("run*.mcap"))
    assert len(files) >= 3, files
    total = 0
    for f in files:
        assert _finished(f) and f.stat().st_size <= limit, (f, f.stat().st_size)
        total += _read_all(f)["/beams/blade/poses"]
    assert total == 801
    proc = start_node(domain, f"config_file:={SMALL}", "duration:=0.1", f"record_path:={tmp_path / 'small.mcap'}",
                      "record_max_bytes:=65536")
    out, err = proc.communicate(timeout=120)       # a parameter error ends it
    code = proc.returncode
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "record_max_bytes must be 0 (no limit) or at least 1048576" in lines[0], err
    assert not (tmp_path / "small.mcap").exists()


def test_size_and_duration_limits_split_the_node_recording(tmp_path):
    """``record_max_duration`` 1 s on a 3.5 s run: rosbag2-like splits, each a
    finished file read completely by rosbags, that RunLog and ``log info``
    read as one run with every publication (a pose every 10 ms of simulated
    time, no gap at the split boundaries).  Reference: the node's own
    publications as received here (count and stamps, exact)."""
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, f"config_file:={SMALL}", "pacing:=0.0", "duration:=3.5", "time_step:=0.001",
                      "rotor_speed_command:=20.0", f"record_path:={rec}", "record_max_duration:=1.0")
    peer = Peer(domain)
    try:
        peer.sub("/beams/blade/poses", PoseArray)
        assert peer.spin(120.0, lambda: proc.poll() is not None), "node did not end by its duration"
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    files = sorted(tmp_path.glob("run*.mcap"))
    assert [f.name for f in files] == ["run.mcap", "run_1.mcap", "run_2.mcap", "run_3.mcap"], files
    total = 0
    for f in files:
        assert _finished(f), f
        total += _read_all(f)["/beams/blade/poses"]
    from bearingless_ros.logs import RunLog
    with RunLog(tmp_path / "run_2.mcap") as log:
        t = log.load().tip["blade"].time
    assert len(t) == total == 351                   # t = 0, 0.01, ..., 3.5
    assert np.allclose(np.diff(t), 0.01, atol=1e-6)
    r = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "split recording: 4 files read as one run" in r.stdout and "max_duration (1 s)" in r.stdout, r.stdout
