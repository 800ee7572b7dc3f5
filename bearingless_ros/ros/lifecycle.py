"""The node's process from its first import to its exit: signals, rclpy
init, spin, and the ``finally`` that finishes every file.

SIGINT, SIGTERM and SIGHUP (the terminal or session that started the node
closed) end the node cleanly, in three windows:

* importing: ``rotor_node`` (the console script ``ros2 run`` starts) and
  ``python -m bearingless_ros.ros.node`` import the package, numba, rclpy
  and the kernels before ``run_node`` can install its handler: about a
  second, more on a busy machine.  The package's ``__init__`` calls
  ``startup.quiet_start`` before any heavy import: for the node's own
  process only, a signal then ends it at once with one line and status 0
  (nothing has been opened yet: no recording, no ROS context).
* building the node and running it: ``Stop`` (see there).
* closing: signals are ignored while the recording is finished, and after
  ``run_node`` returns (the interpreter's finalisation drops Python's
  handlers: a signal then must not turn a clean exit into death by the
  default action).
"""
from __future__ import annotations

import os
import signal
import sys

from .startup import STOP_SIGNALS

__all__ = ["STOP_SIGNALS", "Stop", "run_node"]

_STOPPED_WHILE_STARTING = b"rotor_node: stopped while starting\n"
#: exit status of a node whose start trim (``initial_state: trim``) cannot meet its targets
EXIT_TRIM_FAILED = 3


class Stop:
    """SIGINT / SIGTERM / SIGHUP while the node runs: a request that the spin loop
    sees at its next turn (at most 50 ms later), so that the signal never
    lands as an exception in the middle of rclpy's executor (a half-built
    ``Task`` then printed a traceback from its ``__del__`` at exit); a
    second one interrupts at once.  While the node closes (the recording is
    being finished) they are ignored (a close takes well under a second).

    During start-up: with nothing opened yet the process ends at once, with
    one line (as ``startup.quiet_start`` does before ``run_node``).  Once the
    recording is open, or the node is built, every signal is a request that
    ``run_node`` sees before the node runs: the rest of the build
    (publishers, the first state) takes well under a second, and closing the
    node finishes the file.  An exception raised there instead could cut the
    file off mid-record (the recorder removes a file it could not even
    start), or land where Python prints it (an import, a ctypes callback of
    numba's code generator), which swallowed it, or let it end the process
    by SIGINT after ``run_node`` had returned."""

    def __init__(self) -> None:
        self.running = False
        self.requested = False
        self.closing = False
        self.started = False       # the node is built (``run_node``)
        self.files_open = False    # a recording was opened while it was being built (``record_policy``)
        self.recorder = None       # that recording, for ``run_node`` to finish should the node never be built

    def __call__(self, signum, frame) -> None:
        if self.closing:
            return
        if not self.running and not self.started and not self.files_open:
            # an exception raised here can land in a ctypes callback of numba's code generator (it
            # loads and compiles kernels while the node is built), which prints it with a traceback,
            # swallows it and goes on starting the node (a clean-clone CI run: SIGINT 1 s after launch)
            os.write(2, _STOPPED_WHILE_STARTING)
            os._exit(0)
        if not self.running or not self.requested:
            self.requested = True
            return
        raise KeyboardInterrupt


#: rclpy's exceptions for a parameter it refuses at start (a value out of range, a wrong type)
_PARAMETER_ERRORS = ("InvalidParameterValueException", "ParameterNotDeclaredException",
                     "InvalidParameterTypeException")


def run_node(make_node, args: list[str] | None = None) -> int:
    """Run the node ``make_node(stop=...)`` builds (given the process's
    ``Stop``) until it is ``done``, shut down or signalled; then close it,
    print its ``summary()`` and destroy it.  Returns the exit status: 0, or
    2 for ROS arguments, parameters or a model it refuses, 3 for a start
    trim that cannot meet its targets (one line on stderr, no traceback).  Once it returns, the process ignores the stop
    signals."""
    import gc

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from ..analyses.trim import TrimError
    from ..configuration.model_config import ConfigError

    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:       # rclpy's RCLError: --ros-args it cannot parse (a params file, a remap, ...)
        text = " ".join(str(exc).split())
        print(f"rotor_node: bad ROS arguments: {text[:2000]}", file=sys.stderr)
        return 2
    stop = Stop()
    for sig in STOP_SIGNALS:
        signal.signal(sig, stop)
    node = None
    status = 0
    try:
        node = make_node(stop=stop)
        stop.started = True
        # the model, kernels and buffers live as long as the node: keep them out
        # of the cyclic collector's full passes (tens of ms each, a lag spike)
        gc.collect()
        gc.freeze()
        stop.running = True
        while rclpy.ok() and not node.done and not stop.requested:
            rclpy.spin_once(node, timeout_sec=0.05)
        stop.running = False
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:
        print(f"rotor_node: config error: {exc}", file=sys.stderr)
        status = 2
    except TrimError as exc:                # initial_state trim: the targets cannot be met
        print(f"rotor_node: trim failed: {exc}", file=sys.stderr)
        status = EXIT_TRIM_FAILED
    except Exception as exc:  # parameter and model errors: one line, no traceback
        if not rclpy.ok():
            print(f"rotor_node: shut down while starting ({exc})", file=sys.stderr)
        elif type(exc).__name__ in _PARAMETER_ERRORS or isinstance(exc, (ValueError, OSError)):
            print(f"rotor_node: {exc}", file=sys.stderr)
            status = 2
        else:
            raise
    finally:
        stop.closing = True                  # the recording is finished whatever arrives now
        if node is not None:
            node.close()
            print(node.summary(), flush=True)
            node.destroy_node()
        elif stop.recorder is not None:      # interrupted while being built, after its recording was opened
            why = stop.recorder.close()
            print(f"rotor_node: the node was not started; recording {stop.recorder.first} "
                  f"{'finished' if not why else why}", flush=True)
        rclpy.try_shutdown()
        # done: a signal while the interpreter exits (its finalisation drops Python's
        # handlers) must not turn this clean exit into death by the default action
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
    return status
