"""Recorder faults and split recordings (issue 14), at the recorder's file layer.

Faults are injected into ``RecordFile.write`` (the one place the recorder
writes the recording): a write fails with the errno of a full disk, a file
too large, an I/O error or a read-only file system, optionally after
writing part of its bytes, as a real disk does.  test_node_faults.py does
the same through a real full tmpfs and a real read-only directory with the
node in its own process.

Reference for every case: the messages this test wrote (exact values, as
floats round-trip through CDR) against what the files hold, read back
completely by ``rosbags`` (an independent reader) and by ``RunLog`` (the
split set as one run), and the recorder's counts (recorded + lost =
written).  Tolerance: exact.
"""
from __future__ import annotations

import errno
import os
import stat
import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="message definitions come with the ROS 2 Python wheels (make test)")

from bearingless_ros.logs import RunLog  # noqa: E402
from bearingless_ros.recording import McapRecorder, RecordFile, SplitRecorder, recover  # noqa: E402
from bearingless_ros import codec  # noqa: E402

TOPIC = "/beams/blade/poses"
SPEED = "/hub/rotor_speed"
T0 = 1_700_000_000 * 10**9           # epoch of the synthetic run (ns)
DT = 10**7                           # 10 ms between messages
N_NODES = 7


def _points(k: int) -> np.ndarray:
    """Node positions (m) of message k: distinct, incompressible-ish values."""
    rng = np.random.default_rng(k)
    p = np.zeros((N_NODES, 3))
    p[:, 0] = np.linspace(0.0, 2.0, N_NODES)
    p[:, 2] = rng.normal(0.0, 1e-3, N_NODES)
    p[-1, 2] = 1e-4 * k                       # the tip: the message index, readable back exactly
    return p


QUAT = np.tile([1.0, 0.0, 0.0, 0.0], (N_NODES, 1))


class Disk:
    """Injected faults at the recorder's file layer: while ``error`` is set,
    a write to a recording (not to other files) writes ``partial`` of its
    bytes and then fails with that errno, as a full disk does."""

    def __init__(self, monkeypatch) -> None:
        self.error: int | None = None
        self.partial = 0.5
        self.limit: int | None = None          # a file-size limit (EFBIG beyond it), as RLIMIT_FSIZE
        real = RecordFile.write
        disk = self

        def write(f, data):
            if disk.limit is not None and f.size + len(data) > disk.limit:
                real(f, bytes(data)[:max(0, disk.limit - f.size)])
                raise OSError(errno.EFBIG, os.strerror(errno.EFBIG))
            if disk.error is not None:
                real(f, bytes(data)[:int(disk.partial * len(data))])
                raise OSError(disk.error, os.strerror(disk.error))
            real(f, data)
        monkeypatch.setattr(RecordFile, "write", write)


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _recorder(path, **kw) -> SplitRecorder:
    rec = SplitRecorder(path, metadata={"model": "synthetic"}, chunk_size=kw.pop("chunk_size", 8192), **kw)
    rec.topic(TOPIC, "geometry_msgs/msg/PoseArray")
    rec.topic(SPEED, "std_msgs/msg/Float64")
    return rec


def _write(rec, k: int) -> None:
    t = T0 + k * DT
    rec.write(TOPIC, codec.pose_array(t, "rotor_hub", _points(k), QUAT), t)
    rec.write(SPEED, codec.float64(float(k)), t)


def _rosbags(path: Path) -> list[int]:
    """Message indices k of every pose message of one file, through rosbags."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == TOPIC:
                k = int(round(msg.poses[-1].position.z / 1e-4))
                assert t == T0 + k * DT
                assert np.array_equal([[p.position.x, p.position.y, p.position.z] for p in msg.poses], _points(k))
                out.append(k)
            else:
                assert conn.topic == SPEED
    return out


def _finished(path: Path) -> bool:
    from mcap.reader import SeekingReader
    with open(path, "rb") as fh:
        try:
            SeekingReader(fh, validate_crcs=True).get_summary()
        except Exception:  # noqa: BLE001
            return False
    return True


def _run_indices(path: Path, **kw) -> list[int]:
    """Message indices k of the run opened from ``path``, through RunLog."""
    with RunLog(path, **kw) as log:
        d = log.load()
    tip = d.tip["blade"]
    k = np.round(tip.values[:, 2] / 1e-4).astype(int)
    assert np.allclose(tip.time, (T0 + k * DT - d.start_ns) * 1e-9, rtol=0, atol=1e-9)
    return k.tolist()


def _no_reserve(d: Path) -> None:
    assert not [p for p in d.iterdir() if p.name.endswith(".reserve")], list(d.iterdir())


@pytest.mark.parametrize("limit", ["max_bytes", "max_duration"])
def test_size_and_duration_splits_are_finished_files_read_as_one_run(tmp_path, limit):
    """rosbag2-like splitting: every split is a finished file (summary with
    valid CRCs) holding whole chunks, within ``max_bytes`` or spanning at
    most ``max_duration`` of log time; rosbags reads every message of every
    split; RunLog opens the set from any of its files as one run (every
    message, in order), and one file alone with ``splits=False``."""
    kw = {"max_bytes": 60_000} if limit == "max_bytes" else {"max_duration": 2.0}
    rec = _recorder(tmp_path / "run.mcap", **kw)
    n = 1000                                  # 10 s of log time
    for k in range(n):
        _write(rec, k)
    assert rec.close() == "" and rec.lost == 0 and rec.faults == 0
    files = rec.files
    assert len(files) >= 4 and files[0] == tmp_path / "run.mcap" and files[1] == tmp_path / "run_1.mcap"
    seen = []
    for f in files:
        assert _finished(f), f
        ks = _rosbags(f)
        assert ks, f
        if limit == "max_bytes":
            assert f.stat().st_size <= 60_000
        else:
            assert (ks[-1] - ks[0]) * DT < 2.0e9
        seen += ks
    assert seen == list(range(n))
    assert _run_indices(files[0]) == list(range(n))
    assert _run_indices(files[2]) == list(range(n))              # any file of the set opens the set
    assert _run_indices(files[1], splits=False) == _rosbags(files[1])
    with RunLog(files[-1]) as log:
        assert [s.index for s in log.splits] == list(range(len(files))) and log.finished
        assert log.splits[1].reason.startswith(limit) and not log.missing_splits
    _no_reserve(tmp_path)


@pytest.mark.parametrize("kind", ["text", "fifo"])
def test_a_split_file_that_is_not_a_recording_is_a_fault_not_replaced(tmp_path, kind):
    """The next split's name is taken by a file that is no recording (a text
    file, a FIFO): it is left as it was, and the roll into it is a fault
    that is notified (recording stopped, counted lost), not an exception
    out of ``write`` (which ended the node) nor a silent overwrite.  The
    first split stays a finished file.  The same rule refuses such a file as
    the first split and as `log recover`'s output (``check_replaceable``)."""
    from bearingless_ros.recording import check_replaceable
    other = tmp_path / "run_1.mcap"
    if kind == "text":
        other.write_text("precious\n")
    else:
        os.mkfifo(other)
    notes = []
    rec = _recorder(tmp_path / "run.mcap", max_bytes=60_000, notify=lambda level, text: notes.append((level, text)))
    for k in range(1000):
        _write(rec, k)
    rec.close()
    assert rec.faults == 1 and rec.lost > 0 and "run_1.mcap" in rec.error, rec.error
    assert [lv for lv, _ in notes] == ["error"] and "not replaced" in notes[0][1], notes
    first = _rosbags(tmp_path / "run.mcap")
    assert _finished(tmp_path / "run.mcap") and first == list(range(len(first))) and first
    if kind == "text":
        assert other.read_text() == "precious\n"
    else:
        assert stat.S_ISFIFO(os.stat(other).st_mode)
    with pytest.raises(OSError, match="not replaced"):
        check_replaceable(other)
    assert check_replaceable(tmp_path / "run.mcap") and not check_replaceable(tmp_path / "nothing.mcap")


def test_disk_full_pauses_the_recording_and_it_resumes_into_a_new_split(tmp_path, monkeypatch):
    """The disk fills mid-chunk (half a chunk written, then ENOSPC, until
    the test says it has room again): the partial tail is cut off, so the
    file ends with its complete chunks; the failed chunk is held and written
    first into the next split;
    messages written while paused are counted as lost, nothing else is; a
    retry while the disk is still full changes nothing; once it has room the
    recording resumes into ``run_1.mcap``, a finished file; the run read as
    one holds every message except the lost ones."""
    disk = Disk(monkeypatch)
    clock = Clock()
    notes = []
    rec = _recorder(tmp_path / "run.mcap", resume=True, clock=clock, notify=lambda lvl, t: notes.append((lvl, t)))
    for k in range(300):
        _write(rec, k)
    disk.error = errno.ENOSPC
    k = 300
    while rec.recording:
        _write(rec, k)
        k += 1
    assert "No space left on device" in rec.error and notes[-1][0] == "error" and rec.faults == 1
    paused = list(range(k, k + 50))
    for j in paused:
        _write(rec, j)
    clock.t += 5.0
    assert not rec.poll() and not rec.recording and rec.faults == 1      # still full
    disk.error = None
    assert not rec.poll()                                                 # not yet time to try again
    clock.t += 5.0
    assert rec.poll() and rec.recording and rec.path == tmp_path / "run_1.mcap"
    assert notes[-1][0] == "info" and "resumed into" in notes[-1][1]
    for j in range(k + 50, k + 300):
        _write(rec, j)
    assert rec.close() == ""
    # pose and speed message per k: lost = those of the paused ones (and the speed message of the last k
    # when its pose write was the one that failed)
    assert rec.lost in (2 * len(paused), 2 * len(paused) + 1) and rec.recorded + rec.lost == 2 * (k + 300)
    assert rec.files == [tmp_path / "run.mcap", tmp_path / "run_1.mcap"]
    want = [j for j in range(k + 300) if j not in paused]
    # the injected fault lasts through the salvage (no reserve to release here): run.mcap ends with its
    # last complete chunk, unfinished; recover finishes it for rosbags
    assert not _finished(rec.files[0]) and _finished(rec.files[1])
    recover(rec.files[0], tmp_path / "fixed.mcap")
    assert _rosbags(tmp_path / "fixed.mcap") + _rosbags(rec.files[1]) == want
    with pytest.warns(UserWarning, match="unfinished recording"):
        assert _run_indices(tmp_path / "run_1.mcap") == want
    with RunLog(tmp_path / "run.mcap") as log:
        assert "resumed after a recorder fault" in log.splits[1].reason
    _no_reserve(tmp_path)


def test_a_refused_chunk_is_saved_when_the_file_is_finished(tmp_path, monkeypatch):
    """One chunk write refused (ENOSPC, nothing written) and the disk has
    room again when the file is finished: ``salvage`` writes the failed
    chunk and the summary, so the file is finished with every message
    before the fault; without ``resume`` the recording stays off and later
    messages are counted as lost.  (That the reserve gives a really full
    disk room for the summary is tested on a real tmpfs,
    test_node_faults.py.)"""
    disk = Disk(monkeypatch)
    disk.partial = 0.0
    rec = _recorder(tmp_path / "run.mcap", chunk_size=4096)
    for k in range(200):
        _write(rec, k)
    before = rec.recorded

    real = RecordFile.write

    def once(f, data, state={"armed": True}):     # one refused write, then the space the reserve frees
        if state["armed"]:
            state["armed"] = False
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(f, data)
    monkeypatch.setattr(RecordFile, "write", once)
    k = 200
    while rec.recording:
        _write(rec, k)
        k += 1
    for j in range(k, k + 10):
        _write(rec, j)
    assert rec.close() == "" and not rec.resume and rec.files == [tmp_path / "run.mcap"]
    got = _rosbags(tmp_path / "run.mcap")
    assert _finished(tmp_path / "run.mcap") and got == list(range(k)) and k > before // 2   # every pose before the stop
    assert rec.recorded + rec.lost == 2 * (k + 10)        # pose + speed per k
    _no_reserve(tmp_path)


def test_a_deleted_file_is_noticed_and_the_recording_resumes(tmp_path):
    """The recording is deleted mid-run (its descriptor would write on into
    nothing): ``poll`` notices within ``retry_interval``, the messages of
    the deleted file are counted as lost, those not yet on disk go to the
    next split, and the recording resumes into ``run_1.mcap``, which
    ``RunLog`` opens as the run, warning that split 0 is missing.  Without
    ``poll`` the next chunk write notices (second half)."""
    clock = Clock()
    rec = _recorder(tmp_path / "run.mcap", resume=True, clock=clock)
    for k in range(200):
        _write(rec, k)
    (tmp_path / "run.mcap").unlink()
    assert not rec.poll() and rec.recording                  # not yet time to look
    clock.t += 1.0
    assert not rec.poll() and not rec.recording and "deleted" in rec.error
    clock.t += 1.0
    assert rec.poll() and rec.path == tmp_path / "run_1.mcap"
    for k in range(200, 400):
        _write(rec, k)
    (tmp_path / "run_1.mcap").unlink()
    k = 400
    while rec.recording:                                      # no poll: the next chunk write notices
        _write(rec, k)
        k += 1
    clock.t += 2.0
    assert rec.poll() and rec.path == tmp_path / "run_2.mcap" and rec.faults == 2
    for j in range(k, k + 200):
        _write(rec, j)
    assert rec.close() == ""
    got = _rosbags(tmp_path / "run_2.mcap")
    assert got == list(range(got[0], k + 200)) and got[0] < k        # the chunk that noticed came along
    assert rec.recorded + rec.lost == 2 * (k + 200)
    with pytest.warns(UserWarning, match="split file.s. 0, 1 of this recording are missing"):
        log = RunLog(tmp_path / "run_2.mcap")
    with log:
        assert log.missing_splits == [0, 1] and [s.index for s in log.splits] == [2]
    with pytest.warns(UserWarning, match="missing"):
        assert _run_indices(tmp_path / "run_2.mcap") == got
    _no_reserve(tmp_path)


@pytest.mark.parametrize("fault", ["not_a_directory", "read_only"])
def test_an_unwritable_directory_at_start_records_once_writable(tmp_path, monkeypatch, fault):
    """``record_path`` in a directory that cannot be created (a file is in
    its way) or on a read-only file system (EROFS injected): the recorder
    starts paused with the reason, every message is counted as lost, a
    retry that still fails changes nothing; once writable, the recording
    starts with split 0 (``run.mcap``, the name asked for)."""
    clock = Clock()
    if fault == "not_a_directory":
        blocker = tmp_path / "runs"
        blocker.write_text("not a directory")
        path = blocker / "run.mcap"
    else:
        disk = Disk(monkeypatch)
        disk.error, disk.partial = errno.EROFS, 0.0
        path = tmp_path / "runs" / "run.mcap"
    rec = _recorder(path, resume=True, clock=clock)
    assert not rec.recording and rec.faults == 1 and "cannot write" in rec.error
    assert not path.exists()                       # nothing half-made left behind
    for k in range(20):
        _write(rec, k)
    clock.t += 2.0
    assert not rec.poll() and rec.faults == 1
    if fault == "not_a_directory":
        blocker.unlink()
    else:
        disk.error = None
    clock.t += 2.0
    assert rec.poll() and rec.path == path
    for k in range(20, 300):
        _write(rec, k)
    assert rec.close() == "" and rec.lost == 40 and rec.files == [path]
    assert _rosbags(path) == list(range(20, 300)) == _run_indices(path)
    _no_reserve(path.parent)


def test_a_file_that_cannot_be_finished_ends_at_its_last_complete_chunk(tmp_path, monkeypatch):
    """A file-size limit (EFBIG past it, as RLIMIT_FSIZE) leaves no room even
    for the summary: the file is cut back to its last complete chunk (no
    partial record at its end), read by RunLog as an unfinished run with
    every message of its complete chunks, and finished by ``recover``
    (which rosbags then reads)."""
    disk = Disk(monkeypatch)
    disk.limit = 100_000
    rec = _recorder(tmp_path / "run.mcap")
    k = 0
    while rec.recording:
        _write(rec, k)
        k += 1
    assert "File too large" in rec.error
    rec.close()
    path = tmp_path / "run.mcap"
    assert not _finished(path) and path.stat().st_size <= 100_000
    data = path.read_bytes()
    pos, ops = 8, []                         # walk the records: the last one must end exactly at the end
    while pos < len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        ops.append(op)
        pos += 9 + length
    assert pos == len(data) and ops.count(0x06) >= 2, (pos, len(data), ops)
    with pytest.warns(UserWarning, match="unfinished recording"):
        got = _run_indices(path)
    assert got == list(range(len(got))) and rec.recorded in (2 * len(got) - 1, 2 * len(got))   # + speed msgs
    disk.limit = None
    recover(path, tmp_path / "fixed.mcap")
    assert _rosbags(tmp_path / "fixed.mcap") == got
    _no_reserve(tmp_path)


def test_mcap_recorder_alone_raises_and_salvages(tmp_path, monkeypatch):
    """``McapRecorder`` used directly: a fault raises ``RecorderFault`` (an
    OSError) naming the file; ``close`` then keeps what it can and says so."""
    from bearingless_ros.recording import RecorderFault

    disk = Disk(monkeypatch)
    rec = McapRecorder(tmp_path / "alone.mcap", chunk_size=4096)
    rec.topic(TOPIC, "geometry_msgs/msg/PoseArray")
    for k in range(100):
        rec.write(TOPIC, codec.pose_array(T0 + k * DT, "rotor_hub", _points(k), QUAT), T0 + k * DT)
    disk.error = errno.EIO
    with pytest.raises(RecorderFault, match="alone.mcap"):
        for k in range(100, 1000):
            rec.write(TOPIC, codec.pose_array(T0 + k * DT, "rotor_hub", _points(k), QUAT), T0 + k * DT)
    disk.error = None
    with pytest.raises(RecorderFault, match="finished with"):
        rec.close()
    assert _rosbags(tmp_path / "alone.mcap")[:10] == list(range(10))


def test_chunks_are_compressed_as_they_fill_and_read_back_exactly(tmp_path):
    """A chunk is compressed and checksummed 64 KiB at a time while it
    fills (``ChunkBuilder.feed``), so no single write compresses a whole
    chunk (that was the node's worst late cycle).  Reference: 3.2 MiB of
    messages of varied sizes (1 MiB chunks) written, then read back by the
    mcap reader with chunk CRC validation and by rosbags: every message, its
    channel and log time, exact; while a chunk fills, what is not yet fed to
    the compressor stays below 64 KiB plus one message."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    path = tmp_path / "chunks.mcap"
    rng = np.random.default_rng(3)
    sent = []
    with McapRecorder(path) as rec:
        rec.topic(TOPIC, "geometry_msgs/msg/PoseArray")
        rec.topic(SPEED, "std_msgs/msg/Float64")
        k = 0
        while sum(len(d) for _, d, _ in sent) < 3.2 * 2**20:
            n = int(rng.integers(1, 400))
            pts = rng.normal(size=(n, 3))
            q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
            for topic, data in ((TOPIC, codec.pose_array(T0 + k * DT, "rotor_hub", pts, q)),
                                (SPEED, codec.float64(float(k)))):
                rec.write(topic, data, T0 + k * DT)
                sent.append((topic, data, T0 + k * DT))
                assert rec._chunk.unfed < 64 * 1024 + len(data) + 64
            k += 1
    with open(path, "rb") as fh:
        got = [(ch.topic, m.data, m.log_time) for _, ch, m in make_reader(fh, validate_crcs=True).iter_messages()]
    assert got == sent
    with open(path, "rb") as fh:
        assert make_reader(fh).get_summary().statistics.chunk_count >= 3
    with AnyReader([path]) as reader:
        back = [(c.topic, bytes(raw), t) for c, t, raw in reader.messages()]
    assert back == sent
