"""Signals while the node's process is still importing.

``rotor_node`` (the console script ``ros2 run`` starts) and ``python -m
bearingless_ros.ros.node`` import this package, numba, rclpy and the
kernels before ``ros.lifecycle.run_node`` can install its SIGINT / SIGTERM handler:
about a second, more on a busy machine.  A supervisor's signal in that
window would land as a ``KeyboardInterrupt`` traceback from the middle of
an import.  For the node's own process only (never for a program that
imports the package as a library), ``quiet_start`` installs a handler for
that window that ends the process at once with one line and status 0
(nothing has been opened yet: no recording, no ROS context); ``run_node``
replaces it.  Stdlib only (``ros/__init__`` imports nothing), because the
package's ``__init__`` calls it before any heavy import; the rest of the
node's lifecycle is ``lifecycle.py``.
"""
from __future__ import annotations

import os
import signal
import sys

#: the node executables (console script: module), the summing node of a split rotor too
_NODE_MODULES = {"rotor_node": "bearingless_ros.ros.node", "rotor_sums": "bearingless_ros.ros.rotor_sums"}
_name = "rotor_node"


def _node_process() -> str | None:
    """The executable's name if this process is one of the nodes, else None."""
    argv = list(getattr(sys, "orig_argv", sys.argv))
    base = os.path.basename(sys.argv[0] if sys.argv else "")
    if base in _NODE_MODULES:
        return base
    modules = {m: n for n, m in _NODE_MODULES.items()}
    return next((modules[b] for a, b in zip(argv, argv[1:]) if a == "-m" and b in modules), None)


#: the signals that stop the node cleanly (SIGHUP: the terminal or session that started it closed)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _stop(signum, frame) -> None:
    os.write(2, f"{_name}: stopped while starting\n".encode())
    os._exit(0)


def quiet_start() -> None:
    """Install the start-up handler if this process is a node (``rotor_node``, ``rotor_sums``)."""
    global _name
    name = _node_process()
    if name is not None:
        _name = name
        for sig in STOP_SIGNALS:
            signal.signal(sig, _stop)
