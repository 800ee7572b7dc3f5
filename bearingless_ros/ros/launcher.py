"""``bearingless-rotor rotor``: one rotor as several node processes, from one command.

    bearingless-rotor rotor --processes 2 [--params-file config/rotor_node.yaml] [-p NAME:=VALUE ...]

The model's N blades are dealt into ``--processes`` P disjoint sets of
consecutive blades ([0, 1] and [2, 3] for 4 blades on 2), one ``rotor_node``
process each (``blades`` parameter; names ``rotor_node_<i>`` with P > 1, so
that the graph has no two nodes of one name), plus with P > 1 the summing
node ``rotor_sums`` (``aero/rotor``, ``hub/wrench``).  Every process gets the
same parameters (the params file's ``rotor_node`` and ``/**`` sections, then
``-p``); ``record_path`` ``runs/x.mcap`` becomes one file per node process,
``runs/x.p<i>.mcap`` (each with its own blades' topics; ``rotor_sums`` does
not record).  With P > 1 the nodes share ``start_time``: simulated time 0 is
``--start-delay`` (default ``START_DELAY_S``) after the launch in every
process, so that their stamps agree and they keep pace together.

Watching: a node process that ends with a status other than 0 (killed,
crashed, refused its parameters) stops the others (SIGINT, then SIGKILL
after ``STOP_S``) with one line naming it; nodes that end with 0 (their
``duration`` reached) are waited for, then ``rotor_sums`` is stopped.
SIGINT, SIGTERM and SIGHUP stop every process with one SIGINT each (they run
in sessions of their own, so a terminal's Ctrl-C reaches only the launcher):
each finishes its recording.  Exit status: 0 every node ended with 0; 2 bad
arguments, or a node refused its parameters (its own status 2); 3 a process
ended otherwise, the others stopped (``EXIT_PROCESS_FAILED``).  No rclpy here.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from .startup import STOP_SIGNALS

__all__ = ["EXIT_PROCESS_FAILED", "Child", "blade_sets", "launch", "main_args", "node_parameters"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_PROCESS_FAILED = 0, 2, 3
#: wall s a process has to finish after SIGINT before it is killed
STOP_S = 30.0
#: wall s from the launch to the split rotor's simulated time 0 (``start_time``): a node process is ready in
#: 2 - 6 s on two busy cores; one that is later starts behind and catches up
START_DELAY_S = 8.0
#: the node names whose params-file sections apply to every node process
_SECTIONS = ("/**", "rotor_node", "/rotor_node")


def blade_sets(n_blades: int, processes: int) -> list[tuple[int, ...]]:
    """``processes`` disjoint sets of consecutive blades covering 0..n-1, as even as can be."""
    if not 1 <= processes <= n_blades:
        raise ValueError(f"--processes must be within 1..{n_blades} (the rotor's blades), got {processes}")
    q, r = divmod(n_blades, processes)
    sets, k = [], 0
    for i in range(processes):
        m = q + (i < r)
        sets.append(tuple(range(k, k + m)))
        k += m
    return sets


def node_parameters(params_file: str | None, given: list[str]) -> dict:
    """The node parameters of a params file's ``rotor_node`` and ``/**``
    sections, then ``NAME:=VALUE`` items (values read as YAML, as ROS reads
    them); ``ValueError`` (one line) for what cannot be read."""
    params: dict = {}
    if params_file:
        try:
            doc = yaml.safe_load(Path(params_file).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"cannot read --params-file {params_file}: {exc}") from None
        for section in _SECTIONS:
            params.update(((doc.get(section) or {}).get("ros__parameters") or {}) if isinstance(doc, dict) else {})
    for item in given:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise ValueError(f"-p {item!r} is not NAME:=VALUE")
        try:
            params[name] = yaml.safe_load(value)
        except yaml.YAMLError:
            params[name] = value
    if "blades" in params:
        raise ValueError("parameter blades is set by the launcher (--processes); leave it out")
    return params


@dataclass
class Child:
    """One process of the rotor: its ``name``, ``blades`` (None: ``rotor_sums``) and ``proc``."""

    name: str
    blades: tuple | None
    proc: subprocess.Popen

    def describe(self) -> str:
        return self.name + ("" if self.blades is None else f" (blades {list(self.blades)})")


def _record_path(path: str, i: int) -> str:
    p = Path(path)
    return str(p.with_name(f"{p.stem}.p{i}{p.suffix or '.mcap'}"))


def commands(n_blades: int, processes: int, params_file: str, params: dict, namespace: str = "",
             start_time: float = 0.0) -> list:
    """``(name, blades, argv)`` of every process: the node processes, then (P > 1) ``rotor_sums``;
    ``start_time``: their common simulated time 0 (s since 1970; 0: each its own start)."""
    ros = ["-r", f"__ns:={namespace}"] if namespace else []
    out = []
    sets = blade_sets(n_blades, processes)
    for i, blades in enumerate(sets):
        name = "rotor_node" if processes == 1 else f"rotor_node_{i}"
        argv = [sys.executable, "-m", "bearingless_ros.ros.node", "--ros-args", "--params-file", params_file,
                "-r", f"__node:={name}", *ros, "-p", f"blades:=[{', '.join(map(str, blades))}]"]
        if params.get("record_path") and processes > 1:
            argv += ["-p", f"record_path:={_record_path(params['record_path'], i)}"]
        if start_time and processes > 1 and not params.get("start_time"):
            argv += ["-p", f"start_time:={start_time!r}"]
        out.append((name, blades, argv))
    if processes > 1:
        argv = [sys.executable, "-m", "bearingless_ros.ros.rotor_sums", "--ros-args", *ros]
        if params.get("config_file"):
            argv += ["-p", f"config_file:={params['config_file']}"]
        out.append(("rotor_sums", None, argv))
    return out


def _die_with_parent() -> None:
    """In a child before it runs the node (Linux): a SIGTERM when the
    launcher ends, even by SIGKILL, so that no node outlives it (each child
    has a session of its own, which a signal to the launcher's group does
    not reach)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))     # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _stop(children: list[Child], skip=None) -> None:
    """SIGINT to every running child but ``skip``; SIGKILL after ``STOP_S``."""
    for c in children:
        if c is not skip and c.proc.poll() is None:
            c.proc.send_signal(signal.SIGINT)
    end = time.monotonic() + STOP_S
    for c in children:
        try:
            c.proc.wait(max(0.0, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()


def _say(text: str) -> None:
    print(f"bearingless-rotor rotor: {text}", file=sys.stderr, flush=True)


def launch(n_blades: int, processes: int, params: dict, namespace: str = "", poll_s: float = 0.1,
           start_delay: float = START_DELAY_S) -> int:
    """Start, watch and stop the processes of the rotor (module docstring); returns the exit status."""
    requested = []

    def on_signal(signum, frame):
        requested.append(signum)

    old = {sig: signal.signal(sig, on_signal) for sig in STOP_SIGNALS}
    fd, params_file = tempfile.mkstemp(prefix="rotor_", suffix=".yaml")
    children: list[Child] = []
    try:
        with os.fdopen(fd, "w") as f:
            yaml.safe_dump({"/**": {"ros__parameters": params}}, f, sort_keys=False)
        start = time.time() + start_delay
        for name, blades, argv in commands(n_blades, processes, params_file, params, namespace, start):
            # a session of its own: a terminal's Ctrl-C reaches the launcher only, which stops each child once
            children.append(Child(name, blades, subprocess.Popen(argv, start_new_session=True,
                                                                 preexec_fn=_die_with_parent)))
        _say(f"started {', '.join(c.describe() + f' pid {c.proc.pid}' for c in children)}")
        nodes = [c for c in children if c.blades is not None]
        while True:
            if requested:
                _say(f"signal {signal.Signals(requested[0]).name}: stopping every process")
                _stop(children)
                break
            failed = next((c for c in children if c.proc.poll() not in (None, 0)), None)
            if failed is not None:
                code = failed.proc.returncode
                how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with status {code}"
                _say(f"{failed.describe()} {how}; stopping the others")
                _stop(children, skip=failed)
                return EXIT_BAD_INPUT if code == EXIT_BAD_INPUT else EXIT_PROCESS_FAILED
            if all(c.proc.poll() == 0 for c in nodes):
                _stop(children)                   # the summing node, once every node has ended
                break
            time.sleep(poll_s)
        bad = [c for c in nodes if c.proc.returncode != 0]
        if bad:
            _say(f"{bad[0].describe()} exited with status {bad[0].proc.returncode}")
            return EXIT_PROCESS_FAILED
        return EXIT_OK
    finally:
        if any(c.proc.poll() is None for c in children):
            _stop(children)
        os.unlink(params_file)
        for sig, h in old.items():
            signal.signal(sig, h)


def main_args(args) -> int:
    """The ``rotor`` command of the CLI (``args``: ``processes``,
    ``params_file``, ``param``, ``namespace``)."""
    from ..configuration.model_config import load_config
    from ..configuration.shipped import default_model_file

    try:
        params = node_parameters(args.params_file, args.param)
        config = params.get("config_file") or str(default_model_file())
        n_blades = load_config(config).n_blades
        blade_sets(n_blades, args.processes)
    except ValueError as exc:
        _say(str(exc))
        return EXIT_BAD_INPUT
    return launch(n_blades, args.processes, params, namespace=args.namespace or "",
                  start_delay=START_DELAY_S if args.start_delay is None else args.start_delay)


def add_command(sub, positive_int, positive_float) -> None:
    """The ``rotor`` subcommand on the CLI's subparsers (``cli.build_parser``),
    with the CLI's argument types."""
    ro = sub.add_parser("rotor", help="run the rotor node as several processes (a blade set each) and the summing "
                                      "node, watched and stopped together (docs/ros.md, 'One rotor across processes')",
                        description="Start --processes node processes with disjoint blade sets of the model's rotor "
                                    "(and, with more than one, rotor_sums), watch them and stop them together.  Exit "
                                    "status: 0 every node ended with 0; 2 bad arguments or a node refused its "
                                    "parameters; 3 a process ended otherwise and the others were stopped.")
    ro.add_argument("--processes", type=positive_int, default=1,
                    help="node processes, 1 .. the rotor's blades (default 1: the whole rotor in one node)")
    ro.add_argument("--params-file", metavar="FILE", default=None,
                    help="node parameters (its rotor_node and /** sections), e.g. config/rotor_node.yaml")
    ro.add_argument("-p", dest="param", action="append", default=[], metavar="NAME:=VALUE",
                    help="a node parameter (after the params file), repeatable; record_path x.mcap records x.p<i>.mcap "
                         "per process")
    ro.add_argument("--namespace", default=None, help="the nodes' namespace (e.g. /rotor)")
    ro.add_argument("--start-delay", type=positive_float, default=None, metavar="S",
                    help="wall s from now to the split rotor's simulated time 0, every node's start_time "
                         "(default 8: the nodes are ready by then)")
    ro.set_defaults(func=main_args)
