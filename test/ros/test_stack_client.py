"""The stack tutorial (docs/tutorials/stack.md) runs as written: its node and
its client, examples/stack_client.py, over DDS in two processes.

The node runs in a process of its own (test_ros_node.start_node's domain and
localhost discovery); the client is a second process run exactly as the page
shows it, and ends by itself once it has seen its simulated second (it waits
on the node's outputs, never on a sleep).  Reference for what it must have
seen: the steady solve of the same model with the tip load the client adds
(an independent path: the static solver, not the time integration the node
runs), after one second of the aerodynamically damped response.
"""
from __future__ import annotations

import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

from test_ros_node import _DOMAINS, _env, _finish, _node_failed

pytest.importorskip("rclpy", reason="the ROS 2 Python wheels are part of the test venv (make test)")

from testkit import ROOT
PAGE = ROOT / "docs" / "tutorials" / "stack.md"
VEC = r"\[([-+0-9.e]+), ([-+0-9.e]+), ([-+0-9.e]+)\]"


def _page_command(prefix: str) -> list[str]:
    """The page's command that starts with ``prefix``, as argv (the venv's
    interpreter is the one running this test)."""
    for block in re.findall(r"^```sh\n(.*?)^```", PAGE.read_text(), re.S | re.M):
        for line in block.replace("\\\n", " ").splitlines():
            if line.startswith(prefix):
                argv = shlex.split(line, comments=True)
                assert argv[0] == ".venv/bin/python", line
                return [sys.executable, *argv[1:]]
    raise AssertionError(f"{PAGE.name} has no command starting with {prefix!r}")


def _tip_after_static(force_z: float) -> float:
    """Tip z (m) of the steady solve at 44.506 rad/s with the model file's
    tip load plus ``force_z`` (N, rotor_hub z) at the blade tip."""
    import bearingless_ros as br
    cfg = br.load_config(ROOT / "config" / "bo105_bmr.yaml")
    blade = next(b for b in cfg.data["beams"] if b["name"] == "blade")
    blade["point_loads"][0]["force"][2] += force_z
    cfg.data["rotor"]["rotor_speed"] = 44.506
    system, inputs, options = br.build_system(cfg)
    return float(br.solve_static(system, inputs, options).beams["blade"].points[-1, 2])


@pytest.mark.ros
@pytest.mark.slow                       # about 10 s: the node's start and one simulated second in real time
def test_the_stack_client_sees_its_load_bring_the_tip_down():
    """The page's node (steady at 425 RPM, real-time pacing) and the page's
    client (2 kN down at the tip in rotor_hub axes, speed held): the client
    exits 0 and prints the tip and clevis wrench before and after; the tip
    came down (z before: the steady coning with the file's 100 N, about
    0.15 m) to within 0.03 m of the steady solve with the load, and the
    blade's vertical force at the clevis fell by 1 – 3 kN; the node's
    summary lists the topic load in effect, added to the file's."""
    node_cmd = _page_command(".venv/bin/python -m bearingless_ros.ros.node")
    client_cmd = _page_command(".venv/bin/python examples/stack_client.py")
    domain = next(_DOMAINS)
    node = subprocess.Popen(node_cmd, cwd=ROOT, env=_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        client = subprocess.run(client_cmd + ["--timeout", "180"], cwd=ROOT, env=_env(domain), capture_output=True,
                                text=True, timeout=240)
    except subprocess.TimeoutExpired:
        _node_failed(node, "the client did not end")
    if client.returncode != 0:
        _node_failed(node, f"client exit {client.returncode}: {client.stderr[-2000:]}")
    code, out, err = _finish(node)
    assert code == 0, err[-2000:]
    lines = client.stdout.splitlines()
    before = next(ln for ln in lines if ln.startswith("before:"))
    after = next(ln for ln in lines if ln.startswith("after:"))

    def tip_and_force(line):
        tip, force = re.findall(VEC, line)[:2]
        return np.array(tip, float), np.array(force, float)
    (tip0, f0), (tip1, f1) = tip_and_force(before), tip_and_force(after)
    assert "(rotor_hub)" in before and "(blade/root/hub_aligned)" in before
    assert abs(tip0[2] - _tip_after_static(0.0)) < 5e-3, tip0             # started in the steady state
    reference = _tip_after_static(-2000.0)
    assert tip1[2] < tip0[2] - 0.1 and abs(tip1[2] - reference) < 0.03, (tip0, tip1, reference)
    assert 1000.0 < f0[2] - f1[2] < 3000.0, (f0, f1)
    assert "topic F [0.0, 0.0, -2000.0] N" in out, out[-3000:]
