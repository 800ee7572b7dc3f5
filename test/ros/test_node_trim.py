"""The node started in a trimmed state (issue 28: ``initial_state: trim``),
over DDS.

Reference: the trim analysis (``analyses.trim``, through
``rotor.periodic_start.solve_start_trim`` with the node's step and
``rho_inf``) run in the test process on the same model file: its periodic
solution sampled at every step of a revolution.  The node's published
states must be that solution at each blade's azimuth (transport and start),
repeat after a revolution (the state is periodic, the physics) and carry
the target thrust."""
from __future__ import annotations

import math

import numpy as np
import pytest

from test_periodic import OMEGA, R
from test_ros_node import Peer, _DOMAINS, _diag_values, _finish, _ns, start_node
from test_trim import MODEL_YAML

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, Vector3Stamped  # noqa: E402

STEPS = 36                               # per revolution, a multiple of the 4 blades
DT = 2 * math.pi / OMEGA / STEPS         # s: the node's step divides the revolution
MU, CT = 0.1, 0.005


def _model(tmp_path, stall=1.5, coupling="blade"):
    p = tmp_path / "articulated.yaml"
    p.write_text(MODEL_YAML.replace("STALL_INFLOW", f"momentum\n  inflow_coupling: {coupling}")
                 .replace("STALL_ANGLE", str(stall)))
    return p


def _trim_params(model, ct=CT, mu=MU):
    return [f"config_file:={model}", "initial_state:=trim", f"trim_thrust_coefficient:={ct}",
            f"trim_advance_ratio:={mu}", "trim_collective:=0.1", f"time_step:={DT!r}"]


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["blade", "rotor"])
def test_the_node_starts_in_the_trimmed_periodic_state(tmp_path, coupling):
    """Four blades, mu = 0.1, C_T = 0.005 wind-tunnel trim, with each
    blade's inflow or one rotor inflow (``inflow_coupling: rotor``: the
    trim's periodic solves iterate it, the node updates it every step from
    the four blades' loads), a state published
    every step (36 per revolution), the node its own clock (stamps =
    simulated time), paced at 0.05 so that the peer hears it from its first
    revolutions.  For every state received at step j: blade k's tip (last
    pose of `blade_<k>/beams/blade/poses`, rotor_hub) is the trim's periodic
    tip at step j + 9 k turned by psi_k (1e-6 of the tip's largest
    displacement: the transport, the start at each azimuth and the run
    continuing the periodic state; the node steps with checked convergence
    to 1e-10), the states a revolution apart are the same (periodicity,
    1e-6 of the tip's range over the revolution: measured ~1e-7), the
    published rotor thrust `aero/rotor` is the sum of the periodic blade
    thrusts at the four azimuths (1e-6) and its mean over a revolution the
    target C_T (1e-4, the trim's tolerance).  /diagnostics reports the start:
    initial_state trim, the trim's wall time and the achieved C_T; the log
    says how long the trim took, the recording's metadata how it started."""
    from bearingless_ros.analyses.dynamics import TimeOptions
    from bearingless_ros.analyses.periodic import FlightCondition
    from bearingless_ros.analyses.trim import TrimTarget
    from bearingless_ros.configuration.model_config import build_system, load_config
    from bearingless_ros.rotor.periodic_start import solve_start_trim

    model = _model(tmp_path, coupling=coupling)
    system, _, static_options = build_system(load_config(model))
    cond = FlightCondition.from_advance_ratio(OMEGA, MU, R, collective=0.1)
    tr = solve_start_trim(system, cond, TrimTarget(thrust_coefficient=CT), DT, 4,
                          TimeOptions(rho_inf=0.5), static_options)
    out = tr.periodic.outputs
    tip = np.array([out.series(f"tip/blade/{c}") for c in "xyz"]).T[:STEPS] + [R, 0.0, 0.0]   # blade frame
    thrust = np.asarray(out.series("aero/thrust"))[:STEPS]
    domain = next(_DOMAINS)
    rec = tmp_path / "run.mcap"
    proc = start_node(domain, *_trim_params(model), "publish_clock:=true", "pacing:=0.05", f"record_path:={rec}",
                      f"publish_rate:={1.0 / DT!r}", f"detail_rate:={1.0 / DT!r}",     # aero/rotor at every step
                      f"duration:={3 * STEPS * DT!r}", "convergence:=checked", "newton_tolerance:=1e-10",
                      "diagnostics_rate:=10.0")
    poses = [f"/blade_{k}/beams/blade/poses" for k in range(4)]
    peer = Peer(domain)
    try:
        for t in poses:
            peer.sub(t, PoseArray)
        peer.sub("/aero/rotor", Vector3Stamped)
        peer.sub("/diagnostics", DiagnosticArray)
        assert peer.spin(240.0, lambda: proc.poll() is not None)        # it runs 3 revolutions and ends
    finally:
        peer.close()
        code, stdout, err = _finish(proc)
    assert code == 0 and "Traceback" not in err, err[-3000:]
    log = stdout + err
    assert "trimmed in " in log and "periodic solves of 36 steps per revolution" in log, log[-3000:]
    scale, rng = np.abs(tip - [R, 0, 0]).max(), np.ptp(tip, axis=0).max()
    by_step = [{} for _ in range(4)]
    for k, topic in enumerate(poses):
        psi = 2 * math.pi * k / 4
        turn = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
        for m in peer.msgs[topic]:
            j = round(_ns(m.header.stamp) * 1e-9 / DT)
            p = m.poses[-1].position
            got = np.array([p.x, p.y, p.z])
            by_step[k][j] = got
            assert np.allclose(got, turn @ tip[(j + 9 * k) % STEPS], rtol=0, atol=1e-6 * scale), (k, j)
    assert min(len(s) for s in by_step) > 2 * STEPS, [len(s) for s in by_step]   # the last 2 of 3 revolutions
    pairs = 0
    for k in range(4):
        for j, got in by_step[k].items():
            if j + STEPS in by_step[k]:
                assert np.allclose(by_step[k][j + STEPS], got, rtol=0, atol=1e-6 * rng), (k, j)
                pairs += 1
    assert pairs >= 4 * STEPS
    rotor = {round(_ns(m.header.stamp) * 1e-9 / DT): m.vector.x for m in peer.msgs["/aero/rotor"]}
    for j, v in rotor.items():
        assert v == pytest.approx(sum(thrust[(j + 9 * k) % STEPS] for k in range(4)), rel=1e-6), j
    last = max(rotor)
    rev = [rotor[j] for j in range(last - STEPS + 1, last + 1)]
    area = 1.225 * math.pi * R ** 2 * (OMEGA * R) ** 2
    assert np.mean(rev) / area == pytest.approx(CT, rel=1e-4)
    diag = _diag_values(peer)
    assert diag["initial_state"] == "trim" and float(diag["trim_wall_s"]) > 0
    assert float(diag["trim_thrust_coefficient"]) == pytest.approx(CT, rel=1e-4)
    assert float(diag["trim_theta0_rad"]) == pytest.approx(tr.controls[0], rel=1e-5)   # (6 digits)
    import yaml
    from mcap.reader import make_reader
    with open(rec, "rb") as f:
        meta = next(m.metadata for m in make_reader(f).iter_metadata() if m.name == "bearingless_ros")
    start = yaml.safe_load(meta["initial_state"])              # the recording says how the run started
    assert start["initial_state"] == "trim" and start["trim_theta0_rad"] == pytest.approx(tr.controls[0], rel=1e-9)


@pytest.mark.slow
def test_a_start_trim_that_cannot_be_met_exits_3_with_one_line(tmp_path):
    """Hover, stall at 0.25 rad and C_T = 0.03: beyond the rotor.  The node
    does not start: exit status 3 and one stderr line saying why."""
    domain = next(_DOMAINS)
    proc = start_node(domain, *_trim_params(_model(tmp_path, stall=0.25), ct=0.03, mu=0.0))
    proc.wait(timeout=240.0)
    code, _, err = _finish(proc)
    lines = err.strip().splitlines()
    assert code == 3 and "Traceback" not in err, err[-3000:]
    assert len(lines) == 1 and lines[0].startswith("rotor_node: trim failed: ") and "not reachable" in lines[0]


@pytest.mark.parametrize("params, words", [
    (["initial_state:=trim"], "exactly one of trim_thrust (N) and trim_thrust_coefficient"),
    (["initial_state:=trim", "trim_thrust:=1000.0", "trim_thrust_coefficient:=0.005"], "exactly one of"),
    (["initial_state:=hover"], "initial_state must be 'rest' or 'trim'"),
    (["trim_target:=moments"], "trim_target must be 'flapping' or 'hub_moments'"),
    (["trim_flapping:=[0.1]"], "trim_flapping must be two finite numbers"),
])
def test_trim_parameters_that_cannot_work_exit_2(tmp_path, params, words):
    """Trim parameters the node refuses before it trims: exit 2, one line."""
    proc = start_node(next(_DOMAINS), f"config_file:={_model(tmp_path)}", *params)
    proc.wait(timeout=120.0)
    code, _, err = _finish(proc)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and words in lines[0], err[-2000:]
