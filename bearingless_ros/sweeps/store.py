"""The output directory of a sweep: per-case records and files, the table, sweep.json.

Layout of ``DIR``::

    sweep.json                 the sweep file (text and parsed), package version, environment, runs
    cases.parquet              one row per case of the sweep (docs/sweeps.md, "Columns")
    cases/<key16>/record.json  the case's outcome (status, error, results, worker, attempts, run)
    cases/<key16>/result.json  full static / modes results
    cases/<key16>/run.mcap     simulate: the run in the node's recording layout (``log info``)

A case directory is named by the first 16 hex digits of the case's key (the
hash of its merged model text, scenario text and analysis settings).  Its
``record.json`` is written last and atomically (temporary file, then
rename), after the result files: a record that exists is complete, and a
case killed half-way has none and is run again.  ``cases.parquet`` and
``sweep.json`` are rewritten (atomically too) from the records; they can
always be rebuilt from them, which a rerun does.
"""
from __future__ import annotations

import fcntl
import json
import os
import time
from pathlib import Path

__all__ = ["SweepStore", "StoreError", "table_rows", "override_columns"]

RECORD = "record.json"


class StoreError(OSError):
    """The output directory cannot be used (unwritable, in use); one line."""


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _jsonable(v):
    import numpy as np

    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


class SweepStore:
    """The output directory ``out`` of one sweep, locked while open (a second
    driver on the same directory gets a ``StoreError``)."""

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        try:
            (self.out / "cases").mkdir(parents=True, exist_ok=True)
            self._lock = open(self.out / ".lock", "a+")
        except OSError as exc:
            raise StoreError(f"cannot use output directory {self.out}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise StoreError(f"output directory {self.out} is in use by another sweep run") from None

    def close(self) -> None:
        if not self._lock.closed:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_UN)
            self._lock.close()

    def __enter__(self) -> "SweepStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------ records
    def case_dir(self, key: str) -> Path:
        return self.out / "cases" / key[:16]

    def records(self) -> dict[str, dict]:
        """Every complete record in the directory, by case key."""
        out = {}
        for f in sorted((self.out / "cases").glob(f"*/{RECORD}")):
            try:
                rec = json.loads(f.read_text())
            except (OSError, ValueError):
                continue                        # unreadable: as if absent, the case runs again
            if isinstance(rec, dict) and isinstance(rec.get("key"), str):
                out[rec["key"]] = rec
        return out

    def save(self, case, outcome: dict, run_id: str, previous: dict | None) -> dict:
        """Write the case's result files, then its record (atomically);
        returns the record."""
        d = self.case_dir(case.key)
        d.mkdir(parents=True, exist_ok=True)
        names = []
        for name, data in (outcome.get("files") or {}).items():
            _atomic_write(d / name, data)
            names.append(f"cases/{d.name}/{name}")
        rec = {k: v for k, v in outcome.items() if k != "files"}
        rec.update({"case": case.name, "key": case.key, "analysis": case.analysis["type"],
                    "overrides": case.overrides, "files": names, "run": run_id,
                    "attempts": int((previous or {}).get("attempts", 0)) + 1, "finished": time.time()})
        _atomic_write(d / RECORD, json.dumps(rec, indent=1, default=_jsonable, allow_nan=True).encode())
        return rec

    # ------------------------------------------------------------ table and manifest
    def write_table(self, sweep, records: dict[str, dict]) -> Path:
        """``cases.parquet``: one row per case of ``sweep`` (pending when
        it has no record yet)."""
        import pandas as pd

        df = pd.DataFrame(table_rows(sweep, records))
        path = self.out / "cases.parquet"
        tmp = path.with_name(f".cases.{os.getpid()}.parquet.tmp")
        df.to_parquet(tmp, index=False)
        os.replace(tmp, path)
        return path

    def read_manifest(self) -> dict:
        try:
            return json.loads((self.out / "sweep.json").read_text())
        except (OSError, ValueError):
            return {}

    def write_manifest(self, manifest: dict) -> Path:
        path = self.out / "sweep.json"
        _atomic_write(path, json.dumps(manifest, indent=1, default=_jsonable).encode())
        return path


def override_columns(sweep) -> dict[str, list]:
    """Per override path, the value of each case (``None`` when the case does
    not set it): numbers stay numbers, anything else is its JSON text."""
    cols = {}
    for p in sweep.paths:
        vals = [c.overrides.get(p) for c in sweep.cases]
        numeric = all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in vals)
        cols[f"set:{p}"] = [None if v is None else (float(v) if numeric else json.dumps(v)) for v in vals]
    return cols


def table_rows(sweep, records: dict[str, dict]) -> list[dict]:
    """The rows of ``cases.parquet`` in case order."""
    sets = override_columns(sweep)
    result_cols: dict[str, None] = {}
    for c in sweep.cases:
        rec = records.get(c.key)
        if rec:
            result_cols.update(dict.fromkeys(rec.get("results") or {}))
    rows = []
    for i, c in enumerate(sweep.cases):
        rec = records.get(c.key) or {}
        files = rec.get("files") or []
        row = {"case": c.name, "status": rec.get("status", "pending"), "error": rec.get("error", ""),
               "analysis": c.analysis["type"], "wall_time_s": rec.get("wall_time_s"),
               "cpu_time_s": rec.get("cpu_time_s"), "thread_cpu_s": rec.get("thread_cpu_s"),
               "attempts": int(rec.get("attempts", 0)), "worker": rec.get("worker", ""),
               "kernel_compiles": rec.get("kernel_compiles"), "key": c.key,
               "result_file": files[0] if files else ""}
        for k, v in sets.items():
            row[k] = v[i]
        res = rec.get("results") or {}
        for k in result_cols:
            row[k] = res.get(k)
        rows.append(row)
    return rows
