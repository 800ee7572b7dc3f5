"""Where the node may record, and the recording it opens (docs/ros.md,
"Recording").

``open_recording`` refuses a ``record_path`` that must not be written
(``ValueError``, one line: the node exits with status 2): a folder, the
model file, a file that is neither missing, empty nor an earlier MCAP
(``recording.check_replaceable``); it warns when it replaces an earlier
recording, and opens a ``SplitRecorder`` whose metadata holds the model
text and the node's parameters.  A fault of the disk later never stops the
node: the recorder reports it through ``notify``.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from ..recording import SplitRecorder, check_replaceable

__all__ = ["MIN_RECORD_BYTES", "open_recording"]

#: the smallest ``record_max_bytes`` (1 MiB): every split holds the model text and node parameters
#: (~40 kB for bo105_bmr.yaml), the schemas and channels of every topic (97 for four blades), its
#: summary and at least one chunk (a quarter of the limit); with 64 KiB the fixed part alone was
#: larger than the limit (files of 111 - 115 kB, a new one every few publish cycles)
MIN_RECORD_BYTES = 1 << 20


def open_recording(settings, *, model_name: str, node_name: str, log, notify: Callable[[str, str], None],
                   stop=None, start: dict | None = None) -> SplitRecorder:
    """The recording of ``settings`` (``parameters.NodeSettings``) of the
    model ``model_name`` read from ``settings.config_path``, by the node
    ``node_name`` (its fully qualified name); ``log``: its logger;
    ``notify(level, text)``: the recorder's faults; ``stop``: the process's
    ``lifecycle.Stop`` (a signal from here on finishes the file), or None;
    ``start``: how a trimmed run started (``trim_start.start_trimmed``'s
    values, metadata ``initial_state``; None: at rest)."""
    import yaml

    from ..configuration.model_config import read_yaml

    if stop is not None:
        stop.files_open = True     # a signal from here on finishes the file (``lifecycle.Stop``)
    config_path = settings.config_path
    record_path = settings.record_path
    if 0 < settings.record_max_bytes < MIN_RECORD_BYTES:
        raise ValueError(f"parameter record_max_bytes must be 0 (no limit) or at least {MIN_RECORD_BYTES} "
                         f"(1 MiB), got {settings.record_max_bytes}")
    path = Path(record_path)
    if path.is_dir() or not path.name or record_path.endswith(("/", os.sep)):
        why = "a directory" if path.is_dir() else "it ends with a slash"
        raise ValueError(f"parameter record_path must name a file, got {record_path!r} ({why})")
    if path.exists() and os.path.samefile(path, config_path):
        raise ValueError(f"parameter record_path {record_path!r} is the model file (config_file); "
                         "the recording would overwrite it")
    try:
        earlier = check_replaceable(path)
    except OSError as exc:
        raise ValueError(f"parameter record_path {record_path!r}: {exc.strerror} (remove it or choose "
                         "another record_path)") from None
    if earlier:
        log.warning(f"record_path {record_path!r}: replacing the earlier recording there")
    rec = SplitRecorder(path, metadata={
        "model": model_name, "config": config_path,
        "model_yaml": yaml.safe_dump(read_yaml(Path(config_path)), sort_keys=False),
        "node_parameters": yaml.safe_dump(settings.as_dict(), sort_keys=False),
        "node": node_name, **({"initial_state": yaml.safe_dump(start, sort_keys=False)} if start else {})},
        max_bytes=settings.record_max_bytes, max_duration=settings.record_max_duration,
        resume=settings.record_split, notify=notify)
    if stop is not None:
        stop.recorder = rec
    return rec
