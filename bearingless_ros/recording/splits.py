"""A recording as a set of split files that survives recorder faults.

``SplitRecorder(path, ...)`` writes ``<stem>.mcap``, then ``<stem>_1.mcap``,
``<stem>_2.mcap``, ... in the same directory, each a finished MCAP file
(``McapRecorder``) with every topic registered and the same channel ids:

- ``max_bytes`` > 0: a split is finished before it would grow beyond
  ``max_bytes`` (a split holds at least one chunk); ``max_duration`` > 0
  (s of log time): a split is finished once its messages span that long —
  as rosbag2's ``max_bagfile_size`` / ``max_bagfile_duration``;
- a recorder fault (disk full, file deleted, I/O error, read-only file
  system, a directory that cannot be created or written) never raises: the
  split is finished as far as the disk lets it (``McapRecorder.salvage``)
  and recording *pauses*; with ``resume`` it goes on into the next split
  once writing is possible again (tried every ``retry_interval`` s of wall
  time, when the directory has room for two chunks), else it stays off.
  Messages written while paused are dropped and counted (``lost``); the
  chunk that failed is carried into the next split when it could not be
  saved into its own.

Every split carries in its ``bearingless_ros`` metadata record the keys of
``metadata`` plus ``run_id`` (the same for all splits of one recording),
``split_index`` (0, 1, ...), ``split_reason`` and ``split_first_file``
(``split_set`` finds the splits of a run; the log reader opens them as one
run).
"""
from __future__ import annotations

import errno
import os
import re
import time
import uuid
from pathlib import Path

from .mcap_recorder import McapRecorder, Qos

__all__ = ["SplitRecorder", "split_path", "split_set", "SPLIT_KEYS"]

SPLIT_KEYS = ("run_id", "split_index", "split_reason", "split_first_file")


def split_path(first: Path, index: int) -> Path:
    """File of split ``index`` of a recording whose first file is ``first``:
    ``first`` itself for 0, ``<stem>_<index><suffix>`` after it."""
    first = Path(first)
    return first if index == 0 else first.with_name(f"{first.stem}_{index}{first.suffix}")


def split_set(path: Path, read_metadata) -> list[tuple[int, Path]]:
    """The splits of the recording that ``path`` belongs to, ``[(index,
    path)]`` in order: ``path`` and every sibling ``<stem>[_k].mcap`` whose
    metadata (``read_metadata(p)`` -> dict, or None when unreadable) has
    the same ``run_id``.  A file without ``run_id`` is a set of one."""
    path = Path(path)
    own = read_metadata(path) or {}
    run = own.get("run_id")
    if not run:
        return [(0, path)]
    first = own.get("split_first_file") or path.name
    stem, suffix = Path(first).stem, Path(first).suffix
    pattern = re.compile(rf"^{re.escape(stem)}(?:_(\d+))?{re.escape(suffix)}$")
    found = {}
    for p in sorted(path.parent.iterdir()):
        m = pattern.match(p.name)
        if not m or not p.is_file():
            continue
        meta = own if p == path else (read_metadata(p) or {})
        if meta.get("run_id") != run:
            continue
        try:
            k = int(meta.get("split_index", m.group(1) or 0))
        except ValueError:
            continue
        found.setdefault(k, p)
    return sorted(found.items())


class SplitRecorder:
    """Records to split files (see module docstring).

    Parameters
    ----------
    path : the first file (``<stem>.mcap``)
    metadata : our metadata keys (model, node parameters, ...)
    chunk_size : bytes of messages per chunk
    max_bytes, max_duration : split limits (0 = none); bytes, s of log time
    resume : go on into a new split after a fault once writing works again
    retry_interval : s of wall time between attempts to resume
    notify : ``notify(level, text)`` for each fault and resumption
        (level ``"error"`` or ``"info"``); the caller logs them
    """

    def __init__(self, path: str | Path, metadata: dict | None = None, chunk_size: int = 1 << 20,
                 max_bytes: int = 0, max_duration: float = 0.0, resume: bool = False,
                 retry_interval: float = 1.0, notify=None, clock=time.monotonic) -> None:
        self.first = Path(path)
        self.metadata = dict(metadata or {})
        self.run_id = uuid.uuid4().hex
        self.max_bytes = int(max_bytes)
        self.chunk_size = int(chunk_size) if not self.max_bytes else int(min(chunk_size, max(4096, self.max_bytes // 4)))
        self.max_duration_ns = int(round(float(max_duration) * 1e9))
        self.resume = bool(resume)
        self.retry_interval = float(retry_interval)
        self._notify = notify or (lambda level, text: None)
        self._clock = clock
        self._topics: list[tuple[str, str, Qos]] = []
        self._known: set[str] = set()
        self.files: list[Path] = []             # splits created (the last one is being written)
        self.index = 0                          # split index of the file being (or to be) written
        self.rec: McapRecorder | None = None
        self.error = ""                         # the last fault ("" if none)
        self.retry_error = ""                   # why the last attempt to resume failed
        self.faults = 0
        self.lost = 0                           # messages not recorded (while paused)
        self.closed = False
        self._done = 0                          # messages in finished splits
        self._t_split: int | None = None        # log time of the first message of the current split
        self._carry = None                      # a chunk for the next split
        self._next_try = 0.0
        self._paused_since: float | None = None
        self._open("start")

    # ------------------------------------------------------------------ state
    @property
    def recording(self) -> bool:
        return self.rec is not None

    @property
    def path(self) -> Path:
        """The file being written (or the next one to be)."""
        return split_path(self.first, self.index)

    @property
    def messages(self) -> int:
        """Messages recorded in finished or current splits (on disk, or in the
        chunk being filled)."""
        return self._done + (self.rec.messages if self.rec else 0)

    @property
    def recorded(self) -> int:
        """Messages in complete chunks on disk, all splits."""
        return self._done + (self.rec.recorded if self.rec else 0)

    # ------------------------------------------------------------------ files
    def _open(self, reason: str, resuming: bool = False) -> bool:
        """Start split ``self.index`` (with the carried chunk, if any); a
        failure is a new fault (notified) unless this is an attempt to
        resume after one (``resuming``)."""
        path = self.path
        meta = {**self.metadata, "run_id": self.run_id, "split_index": str(self.index),
                "split_reason": reason, "split_first_file": self.first.name}
        rec = None
        try:
            rec = McapRecorder(path, self.chunk_size, meta, max_bytes=self.max_bytes)
            for name, type_name, qos in self._topics:
                rec.topic(name, type_name, qos)
            if self._carry is not None:
                carry, self._carry = self._carry, None
                rec.write_chunk(carry)
        except OSError as exc:
            if rec is not None:
                self._carry = self._carry or rec.overflow
                rec.overflow = None
                rec.salvage()
                if rec.recorded == 0 and not rec.deleted:
                    rec._discard()             # only its header made it: try this split again later
                else:                          # pragma: no cover - a part of the carried chunk cannot be on disk
                    self.files.append(path)
                    self.index += 1
            self._fault(f"cannot write {path}: {exc.strerror or exc}", new=not resuming)
            return False
        self.rec = rec
        self.files.append(path)
        self._t_split = None
        self._next_try = self._clock() + self.retry_interval      # the next look at the file
        return True

    def _fault(self, what: str, new: bool = True) -> None:
        """Recording paused (or stopped): a new fault is counted, kept in
        ``error`` and notified; a failed attempt to resume only in
        ``retry_error``."""
        now = self._clock()
        if new:
            self.faults += 1
            self.error, self.retry_error = what, ""
            self._paused_since = now
            self._notify("error", what + ("; recording paused: it resumes into a new split file when writing works "
                                          "again" if self.resume else "; recording stopped"))
        else:
            self.retry_error = what
        self._next_try = now + self.retry_interval

    def _failed(self, exc: OSError) -> None:
        """The current split failed: keep what can be kept, pause."""
        rec, self.rec = self.rec, None
        kept = rec.salvage()
        self._carry, rec.overflow = rec.overflow, None
        carried = sum(self._carry.counts.values()) if self._carry is not None else 0
        if rec.deleted:
            self.lost += rec.messages - carried
        else:
            self._done += rec.recorded
            self.lost += rec.messages - rec.recorded - carried
        self.index += 1
        if self._carry is not None and self.resume:
            kept += f"; {carried} message(s) held for the next split"
        elif self._carry is not None:
            self._carry = None
            self.lost += carried
        self._fault(f"recording to {rec.path} failed: {exc.strerror or exc}; {kept}")

    def _roll(self, reason: str) -> None:
        """Finish the current split and start the next (size or duration limit)."""
        rec = self.rec
        carry, rec.overflow = rec.overflow, None
        try:
            rec.finish()
        except OSError as exc:
            rec.overflow = carry
            self._failed(exc)
            return
        self.rec = None
        self._done += rec.recorded
        self._carry = carry
        self.index += 1
        self._open(reason)

    # ------------------------------------------------------------------ API
    def topic(self, name: str, type_name: str, qos: Qos = Qos()) -> None:
        """Register a topic (in this and every later split)."""
        if name in self._known:
            return
        self._known.add(name)
        self._topics.append((name, type_name, qos))
        if self.rec is not None:
            try:
                self.rec.topic(name, type_name, qos)
            except OSError as exc:
                self._failed(exc)

    def write(self, name: str, data, stamp_ns: int) -> None:
        """Record one message (never raises for a fault of the disk)."""
        rec = self.rec
        if rec is None:
            if not self.closed:
                self.lost += 1
            return
        t = int(stamp_ns)
        if self.max_duration_ns:
            if self._t_split is None:
                self._t_split = t
            elif t - self._t_split >= self.max_duration_ns:
                self._roll(f"max_duration ({self.max_duration_ns * 1e-9:g} s)")
                rec = self.rec
                if rec is None:
                    self.lost += 1
                    return
                self._t_split = t
        try:
            if not rec.write(name, data, t):
                self._roll(f"max_bytes ({self.max_bytes} bytes)")
        except OSError as exc:
            self._failed(exc)

    def poll(self) -> bool:
        """Call often (cheap): every ``retry_interval`` s checks that the file
        being written still exists (a deleted file is a fault: writes to it
        would go nowhere), and after a fault resumes when writing works
        again; True when it resumed."""
        if self.closed or self._clock() < self._next_try:
            return False
        if self.rec is not None:
            self._next_try = self._clock() + self.retry_interval
            if self.rec._file.lost():
                self.rec.deleted = True
                self.rec.failed = f"{self.rec.path} was deleted while recording"
                self._failed(OSError(errno.ENOENT, self.rec.failed))
            return False
        if not self.resume:
            return False
        self._next_try = self._clock() + self.retry_interval
        if not self._room():
            return False
        paused = self._clock() - (self._paused_since or self._clock())
        if not self._open(f"resumed after a recorder fault ({self.error})", resuming=True):
            return False
        self._paused_since = None
        self.retry_error = ""
        self._notify("info", f"recording resumed into {self.path} after {paused:.3g} s paused "
                             f"({self.lost} messages not recorded so far)")
        return True

    def _room(self) -> bool:
        """Room for two chunks and a reserve in the directory of the next split."""
        d = self.path.parent
        while not d.exists() and d != d.parent:
            d = d.parent
        try:
            st = os.statvfs(d)
        except OSError:
            return True                        # cannot tell: try
        return st.f_bavail * st.f_frsize >= 2 * self.chunk_size + 2 * McapRecorder.RESERVE_MARGIN

    def close(self) -> str:
        """Finish the current split; returns "" or what went wrong (one line)."""
        if self.closed:
            return ""
        self.closed = True
        rec, self.rec = self.rec, None
        if rec is None:
            if self._carry is not None:
                self.lost += sum(self._carry.counts.values())
                self._carry = None
            return ""
        try:
            rec.finish()
        except OSError as exc:
            self.faults += 1
            kept = rec.salvage()
            if rec.deleted:
                self.lost += rec.messages
            else:
                self._done += rec.recorded
                self.lost += rec.messages - rec.recorded
            self.error = f"finishing {rec.path} failed: {exc.strerror or exc}; {kept}"
            return self.error
        self._done += rec.recorded
        return ""

    def __enter__(self) -> "SplitRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
