"""Every shell command and tutorial snippet of the README and docs runs as written (issue 29).

Each page's ```sh blocks (and its ```python blocks: each alone for the pages
in ``PYTHON_PAGES``, all as one script for those in ``JOINED_PAGES``, none
for ``PYTHON_NOT_RUN`` with the reason) run in the order of the page, each sh
block as one bash script (``set -e``), in a fresh workspace per page: a temporary folder that holds
``config/``, ``examples/``, ``bench/``, ``tools/``, ``test/`` and the
``Makefile`` of this checkout (symbolic links) and ``.venv`` (a link to the
venv running the tests), so that ``.venv/bin/python -m bearingless_ros ...``
runs exactly as a user types it, with this checkout first on ``PYTHONPATH``
and its own ``ROS_DOMAIN_ID``.

A command that is not run is in ``SKIP`` with the reason (minutes long, needs
a ROS install or another machine, runs until Ctrl-C, or is covered by a
named test); ``test_every_skip_is_documented`` fails when a skipped command
is no longer in the docs, so the registry cannot rot.  ``REWRITE`` lists the
only changes made to a command, each with its reason.  The stack tutorial
(docs/tutorials/stack.md) needs two processes at once: test_stack_client.py
runs its commands.
"""
from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from testkit import ROOT
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted(DOCS.glob("*.md")),
         *sorted((DOCS / "tutorials").glob("*.md"))]
BLOCK = re.compile(r"^```(sh|bash|python)[ \t]*\n(.*?)^```", re.S | re.M)

# pages whose ```python blocks run too (self-contained snippets, in page order)
PYTHON_PAGES = {"docs/tutorials/first-run.md", "docs/tutorials/recordings.md", "docs/tutorials/sweep-dask.md",
                "docs/tutorials/cosimulation.md", "docs/sweeps.md"}

# pages whose ```python blocks build on each other (as typed into one interpreter): they run as one script,
# at the place of the page's last python block
JOINED_PAGES = {"docs/analyses.md", "docs/recorded-runs.md"}

# pages whose ```python blocks are not run, and why
PYTHON_NOT_RUN = {
    "docs/aeromechanics.md": "periodic state and trim of the BO-105, minutes; test_periodic.py and test_trim.py",
    "docs/logs.md": "needs a four-bladed and a split recording; test_logs.py reads both kinds",
}

# pages run elsewhere as a whole
ELSEWHERE = {"docs/tutorials/stack.md": "two processes at once: test/ros/test_stack_client.py runs its commands"}

_NODE_FOREVER = "runs until Ctrl-C; test_ros_node.py starts the same node with the same parameters file"
_BENCH = "a benchmark of minutes; docs/performance.md states its figure and its probe"
SKIP = {
    "make venv": "creates the venv this test runs in (minutes); the CI runs it",
    "make test": "the whole suite (about 10 minutes); the CI runs it",
    "make bench": _BENCH,
    "ros2 run bearingless_ros rotor_node --ros-args --params-file config/rotor_node.yaml":
        "needs a ROS 2 install and a colcon build; the venv's command beside it is the same node",
    ".venv/bin/python -m bearingless_ros.ros.node --ros-args --params-file config/rotor_node.yaml": _NODE_FOREVER,
    ".venv/bin/python -m bearingless_ros rotor --processes 2 --params-file config/rotor_node.yaml "
    "-p config_file:=config/bo105_rotor.yaml -p record_path:=runs/rotor.mcap":
        _NODE_FOREVER + "; test_launcher.py starts, watches and stops the launcher",
    "ros2 launch bearingless_ros rotor.launch.py processes:=2 config_file:=<model.yaml>":
        "needs ROS 2's launch (not in the venv); the launcher beside it starts the same processes",
    ".venv/bin/python tools/gen_config_docs.py":
        "rewrites the checked-in pages; test_docs.py and test_config.py check they equal the code",
    ".venv/bin/python -m pytest test/mechanics/test_element.py test/mechanics/test_system.py": "runs tests: this suite",
    "make test-fast": "runs tests: this suite's fast part (about 2 minutes)",
    "make test-ros": "runs tests: this suite's ROS part (5 - 10 minutes)",
    'make test-ros PYTEST_ARGS="--count 5 --repeat-scope session -x"': "runs the ROS tests five times (25 - 50 minutes)",
    ".venv/bin/python bench/realtime_bench.py --duration 30 --loads target,bulk": _BENCH,
    ".venv/bin/python bench/airload_bench.py": _BENCH,
    ".venv/bin/python bench/airload_bench.py --spin": _BENCH,
    ".venv/bin/python bench/long_run_bench.py": _BENCH,
    ".venv/bin/python bench/abuse_bench.py": _BENCH,
    ".venv/bin/python bench/cold_start_bench.py --repeat 5": _BENCH,
    ".venv/bin/python bench/sweep_bench.py --repeat 3": _BENCH,
    ".venv/bin/python bench/sweep_bench.py --overhead-only --repeat 9": _BENCH,
    ".venv/bin/python -m bearingless_ros sweep config/sweeps/snubber_study.yaml --out runs/snubber_study --scheduler tcp://head:8786":
        "needs a Dask scheduler on a machine `head`; docs/tutorials/sweep-dask.md runs one on 127.0.0.1",
    ".venv/bin/python -m bearingless_ros log recover runs/killed.mcap runs/recovered.mcap":
        "needs a recording whose node was killed; test_recorder_faults.py recovers such files",
    ".venv/bin/python -m bearingless_ros modes config/bo105_bmr.yaml --rpm 0:450:25 --unloaded --out runs":
        "19 speeds of modes, over a minute; test_mode_labels.py checks the labels it prints",
    ".venv/bin/python -m bearingless_ros periodic config/bo105_bmr.yaml --advance-ratio 0.2 --out runs/periodic":
        "shooting over revolutions, about a minute; test_periodic.py runs the same analysis",
    ".venv/bin/python -m bearingless_ros periodic config/bo105_bmr.yaml --advance-ratio 0.2 --out runs/periodic --json runs/periodic.json":
        "shooting over revolutions, about a minute; test_periodic.py runs the same analysis",
    ".venv/bin/python -m bearingless_ros trim config/bo105_rotor.yaml --advance-ratio 0.2 --thrust-coefficient 0.005 --json runs/trim.json":
        "trim of four blades, minutes; test_trim.py runs the same analysis",
    ".venv/bin/python -m bearingless_ros trim config/bo105_rotor.yaml --advance-ratio 0.2 --thrust-coefficient 0.005 --out runs/trim --json runs/trim.json":
        "trim of four blades, minutes; test_trim.py runs the same analysis",
    ".venv/bin/python -m bearingless_ros sweep config/sweeps/snubber_study.yaml --out runs/snubber_study":
        "the same sweep runs on a cluster of two workers in docs/tutorials/sweep-dask.md",
}

# the only changes made to a command before it runs: (pattern, replacement, why)
REWRITE = [
    (r"^make run\b", "make -o .venv/.installed run",
     "the venv exists: `make run` must not rebuild the shared venv when the sources are newer than its stamp"),
    (r"\b8786\b", "{port}", "a free port: another run of this test (or a user's cluster) may hold 8786"),
]

# commands a page uses that an earlier page creates, run first in its workspace
SETUP = {
    "docs/recorded-runs.md": ["make run"],
    "docs/logs.md": ["make run",
                     ".venv/bin/python -m bearingless_ros.ros.node --ros-args --params-file config/rotor_node.yaml"
                     " -p duration:=2.0 -p pacing:=0.0 -p record_path:=runs/a.mcap",
                     ".venv/bin/python -m bearingless_ros.ros.node --ros-args --params-file config/rotor_node.yaml"
                     " -p config_file:=config/bo105_bmr_snubber.yaml -p duration:=2.0 -p pacing:=0.0"
                     " -p record_path:=runs/b.mcap"],
    "docs/analyses.md": ["mkdir -p runs"],
}


def _rel(page: Path) -> str:
    return str(page.relative_to(ROOT))


def _commands(script: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, comment
    lines and blank lines left out (as bash reads them)."""
    out = []
    for line in script.replace("\\\n", " ").splitlines():
        line = re.sub(r"\s+", " ", line).strip()
        if line and not line.startswith("#"):
            out.append(line)
    return out


def _skip_key(cmd: str) -> str | None:
    bare = cmd.split(" # ", 1)[0].strip()
    for key in (cmd, bare):
        if key in SKIP:
            return key
    return None


def blocks(page: Path) -> list[tuple[str, str]]:
    """The page's runnable blocks in page order: ("sh", script) or ("python", code)."""
    out, found = [], BLOCK.findall(page.read_text())
    snippets = [body for lang, body in found if lang == "python"]
    for lang, body in found:
        if lang != "python":
            out.append(("sh", body))
        elif _rel(page) in PYTHON_PAGES:
            out.append(("python", body))
        elif _rel(page) in JOINED_PAGES and body is snippets[-1]:
            out.append(("python", "\n".join(snippets)))
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _workspace(tmp: Path) -> Path:
    for name in ("config", "examples", "bench", "tools", "test", "Makefile", "requirements", "setup.py", "setup.cfg"):
        if (ROOT / name).exists():
            (tmp / name).symlink_to(ROOT / name)
    (tmp / ".venv").symlink_to(Path(sys.executable).parent.parent)
    return tmp


def _script(body: str, port: int) -> tuple[str, list[str]]:
    """The bash script of a block with skipped commands left out and the
    rewrites applied; and the commands it skipped."""
    lines, skipped = ["set -e"], []
    for cmd in _commands(body):
        if _skip_key(cmd):
            skipped.append(cmd)
            continue
        for pattern, repl, _why in REWRITE:
            cmd = re.sub(pattern, repl.format(port=port), cmd)
        lines.append(cmd)
    return "\n".join(lines) + "\n", skipped


def run_block(ws: Path, lang: str, body: str, env: dict, port: int, timeout: float = 240.0) -> list[str]:
    """Run one block in ``ws``; fail with its output.  Returns the skipped commands."""
    skipped = []
    if lang == "python":
        path = ws / "snippet.py"
        path.write_text(body)
        argv = [str(ws / ".venv" / "bin" / "python"), str(path)]
    else:
        script, skipped = _script(body, port)
        argv = ["bash", "-c", script]
    # output to files, not pipes: a process the block leaves in the background keeps them open
    with open(ws / "stdout.txt", "w+") as fo, open(ws / "stderr.txt", "w+") as fe:
        proc = subprocess.Popen(argv, cwd=ws, env=env, stdout=fo, stderr=fe, text=True, start_new_session=True)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)     # whatever the block left running in the background
            except ProcessLookupError:
                pass
            proc.wait()
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read(), fe.read()
    assert proc.returncode != -signal.SIGKILL, \
        f"timed out after {timeout:g} s:\n{body}\nstdout: {out[-2000:]}\nstderr: {err[-2000:]}"
    assert proc.returncode == 0, f"exit {proc.returncode}:\n{body}\nstdout: {out[-3000:]}\nstderr: {err[-3000:]}"
    return skipped


def _env(domain: int) -> dict:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {**os.environ, "PYTHONPATH": path,
            "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "MPLBACKEND": "Agg",
            "PYTHONUNBUFFERED": "1"}


def _domain() -> int:
    from test_ros_node import _DOMAINS
    return next(_DOMAINS)


RUN_PAGES = [p for p in PAGES if blocks(p) and _rel(p) not in ELSEWHERE]


@pytest.mark.ros                        # pages start the node (DDS)
@pytest.mark.slow                       # 5 - 100 s a page: the commands' own durations
@pytest.mark.parametrize("page", RUN_PAGES, ids=_rel)
def test_page_commands_run_as_written(page, tmp_path):
    """Every command of the page that is not in SKIP exits 0, in page order."""
    ws = _workspace(tmp_path)
    env, port = _env(_domain()), _free_port()
    for cmd in SETUP.get(_rel(page), []):
        run_block(ws, "sh", cmd, env, port)
    for lang, body in blocks(page):
        run_block(ws, lang, body, env, port)


def test_every_python_snippet_is_run_or_excused():
    """A page with ```python blocks runs them (PYTHON_PAGES, JOINED_PAGES)
    or says why not (PYTHON_NOT_RUN), and every excused page still has some."""
    with_python = {_rel(p) for p in PAGES if "```python" in p.read_text()}
    handled = PYTHON_PAGES | JOINED_PAGES | set(PYTHON_NOT_RUN)
    assert not sorted(with_python - handled), sorted(with_python - handled)
    assert not sorted(set(PYTHON_NOT_RUN) - with_python)


def test_every_skip_is_documented():
    """Each skipped command is still in some page (the registry follows the docs)."""
    documented = {_skip_key(c) for p in PAGES for lang, body in blocks(p) if lang == "sh" for c in _commands(body)}
    assert not sorted(set(SKIP) - documented), sorted(set(SKIP) - documented)


def test_the_workspace_runs_this_checkout(tmp_path):
    """The commands see this checkout's package and shipped files, so the
    test checks the docs against the code beside them."""
    ws = _workspace(tmp_path)
    out = subprocess.run([str(ws / ".venv" / "bin" / "python"), "-c",
                          "import bearingless_ros, sys; print(bearingless_ros.__file__)"],
                         cwd=ws, env=_env(0), capture_output=True, text=True, check=True).stdout
    assert Path(out.strip()).resolve().is_relative_to(ROOT)


@pytest.mark.parametrize("example, page", [("examples/bo105_bmr_lag_damper.yaml", "docs/model.md"),
                                           ("examples/flap_hinge.yaml", "docs/model.md")])
def test_the_page_shows_the_shipped_example_as_it_is(example, page):
    """A YAML block of the page is the example file without its comment
    lines, or (for a part of a file) every line of the block is in the file."""
    text = (ROOT / example).read_text()
    body = "".join(line for line in text.splitlines(True) if not line.startswith("#"))
    shown = re.findall(r"^```yaml\n(.*?)^```", (ROOT / page).read_text(), re.S | re.M)
    lines = set(text.splitlines())
    assert any(b == body or (len(b.splitlines()) > 3 and set(b.splitlines()) <= lines) for b in shown), example


@pytest.mark.parametrize("script, args", [("tools/gen_config_docs.py", []), ("bench/time_bench.py", ["--probe"])])
def test_a_python_without_the_venv_is_told_which_to_use(script, args):
    """`python` in the docs is the project venv's (docs/install.md).  Run by
    an interpreter without its packages (here: without site-packages), the
    documented scripts say so in one line, no traceback, and change nothing."""
    proc = subprocess.run([sys.executable, "-S", script, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and ".venv/bin/python" in proc.stderr, proc.stderr
