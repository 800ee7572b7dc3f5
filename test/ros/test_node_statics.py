"""What the node publishes against statics (issue 25), with real DDS and a
separate node process.

The other node tests compare the topics with ``RotorRuntime.snapshot``, the
code that computed them.  The references here are hand-built from the
published geometry alone (node positions and orientations) and the model
file's numbers: the free body of the blade (tip load, the clevis wrench,
the inertial loads of a steadily rotating blade) and of the whole rotor
(hub reactions), the section loads of a cantilever by statics, a follower
load turned by the published tip orientation, and the orientations against
the tangent of the published reference line.

Discrete statics used (formulation F1/F2, one-point integration): element i
has its centre c_i midway between its end nodes and its deformed tangent
along p_{i+1} - p_i (shear-rigid sections); its internal force F_i and
moment M_i (about c_i) are the section loads' element values; the inertial
load of each half element acts on its end node: in steady rotation at
omega = (0, 0, Omega) the centrifugal force (dL/2) mu Omega^2 (c_x, c_y, 0)
and the gyroscopic moment -(dL/2) omega x H, H = C diag(i11, i22, i33) C^T
omega.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from test_ros_node import (SMALL, STATE_TOPICS, Peer, _DOMAINS, _clock, _diag_values, _fail_with_node_output,
                           _finish, _ns, decode_cloud, start_node)

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402


def _numbers(v):
    """YAML 1.1 (PyYAML) reads ``6.0e3`` as a string: the model file's numbers as floats."""
    if isinstance(v, dict):
        return {k: _numbers(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_numbers(x) for x in v]
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


MODEL = _numbers(yaml.safe_load(SMALL.read_text()))
SECTIONS = {b["name"]: b["section"] for b in MODEL["beams"]}
ELEMENT = {b["name"]: np.linalg.norm(np.subtract(*b["geometry"]["keypoints"][::-1])) / b["geometry"]["elements"]
           for b in MODEL["beams"]}                     # element arc length (m) of each straight beam
TIP_LOAD = np.array(MODEL["beams"][3]["point_loads"][0]["force"])      # the file's dead load on the blade tip (N)
assert MODEL["beams"][3]["name"] == "blade" and MODEL["beams"][3]["point_loads"][0]["at"] == "end"


def _rotation(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z): its columns are
    the rotated frame's axes (Hamilton convention, REP 103's)."""
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _publication(peer, ns: int) -> dict:
    """The state topics of the publication stamped ``ns``, decoded: per beam
    ``points`` (n, 3), ``quats`` (n, 4: w, x, y, z), and, where subscribed,
    the section loads' node rows ``F``, ``M`` (n, 3); the clevis and hub
    wrenches as (force, moment)."""
    def one(topic):
        found = [m for m in peer.msgs[topic] if _ns(m.header.stamp) == ns]
        assert len(found) == 1, (topic, ns, len(found))
        return found[0]
    out = {"beams": {}, "clevis": {}, "hub": {}}
    for topic in peer.msgs:
        parts = topic.strip("/").split("/")
        if len(parts) != 3:
            continue
        if parts[0] == "beams" and parts[2] == "poses":
            poses = one(topic).poses
            out["beams"].setdefault(parts[1], {}).update(
                points=np.array([[p.position.x, p.position.y, p.position.z] for p in poses]),
                quats=np.array([[p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z] for p in poses]))
        elif parts[0] == "beams" and parts[2] == "section_loads":
            rows = decode_cloud(one(topic))
            out["beams"].setdefault(parts[1], {}).update(
                F=np.column_stack([rows["fx"], rows["fy"], rows["fz"]]),
                M=np.column_stack([rows["mx"], rows["my"], rows["mz"]]))
        elif parts[0] in ("clevis", "hub") and parts[2] == "wrench":
            w = one(topic).wrench
            out[parts[0]][parts[1]] = (np.array([w.force.x, w.force.y, w.force.z]),
                                       np.array([w.torque.x, w.torque.y, w.torque.z]))
    return out


def _element_values(rows: np.ndarray) -> np.ndarray:
    """The element values behind the section loads' node rows (docs/ros.md:
    node k is the mean of its two elements, an end node its element's)."""
    e = [rows[0]]
    for k in range(1, len(rows) - 1):
        e.append(2.0 * rows[k] - e[-1])
    assert np.allclose(e[-1], rows[-1], rtol=0, atol=1e-9 * max(1.0, np.abs(rows).max()))
    return np.array(e)


def _inertial_loads(beam: str, b: dict, omega: float):
    """Per element of ``beam`` in steady rotation at ``omega`` rad/s about hub
    z: centre c_i (m), centrifugal force per length (N/m) and gyroscopic
    moment per length -omega x H (N m/m), with H from the section inertias of
    the model file and the element's rotation taken as the mean of its end
    nodes' (error ~ the angle between them squared, returned too)."""
    sec, p, q = SECTIONS[beam], b["points"], b["quats"]
    c = 0.5 * (p[1:] + p[:-1])
    cf = sec["mass_per_length"] * omega ** 2 * np.column_stack([c[:, 0], c[:, 1], np.zeros(len(c))])
    w = np.array([0.0, 0.0, omega])
    inertia = np.diag([sec["i11"], sec["i22"], sec["i33"]])
    gyro, spread = [], []
    for qa, qb in zip(q[:-1], q[1:]):
        qb = qb if np.dot(qa, qb) >= 0 else -qb                  # q and -q: one rotation
        C = _rotation(qa + qb)
        gyro.append(-np.cross(w, C @ inertia @ C.T @ w))
        spread.append(2.0 * np.arccos(min(1.0, abs(np.dot(qa, qb)) / (np.linalg.norm(qa) * np.linalg.norm(qb)))))
    return c, cf, np.array(gyro), np.array(spread)


def _close(a, b, tol):
    return np.abs(np.asarray(a) - np.asarray(b)).max() <= tol * max(1.0, np.abs(b).max())


# ------------------------------------------------------------ a steadily rotating blade
def test_clevis_wrench_balances_the_rotating_blade_and_its_section_loads():
    """The small rotor in steady rotation (20 rad/s from its steady start,
    the model file's 20 N dead tip load, no air): the published clevis
    wrench of the blade equals
    (a) the blade's root load recomputed from the published section loads:
        the first element's internal force and moment (about its centre)
        brought to the clevis node, plus the inertial load of the half
        element in between (centrifugal force, gyroscopic moment);
    (b) the blade's free body: the tip load and its moment arm plus every
        element's centrifugal force and gyroscopic moment, from the
        published node positions and orientations and the model file's
        section mass;
    and the two hub reactions balance the tip load and the inertial loads
    of every beam (moments about the hub centre).  Tolerance 1e-9 (N, N m)
    times max(1, magnitude) (Newton tolerance 1e-10), plus, for moments
    with gyroscopic terms, the error of taking an element's rotation as the
    mean of its end nodes' (|gyroscopic moment| x angle between them^2)."""
    omega = 20.0
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={SMALL}", "detail_rate:=100.0", "pacing:=1.0", f"initial_rotor_speed:={omega}",
                      f"rotor_speed_command:={omega}", "time_step:=0.001", "convergence:=checked",
                      "newton_tolerance:=1e-10")
    peer = Peer(domain)
    topics = [t for t in STATE_TOPICS if t.endswith("poses") or t in (
        "/beams/blade/section_loads", "/clevis/blade/wrench", "/hub/flexbeam_1/wrench", "/hub/flexbeam_2/wrench")]
    try:
        for topic in topics:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/hub/rotor_speed", Float64)

        def common():
            stamps = [{_ns(m.header.stamp) for m in peer.msgs[t]} for t in topics]
            both = set.intersection(*stamps)
            return max(both) if both else None
        assert peer.spin(180.0, lambda: common() is not None and peer.msgs["/hub/rotor_speed"]), \
            {t: len(v) for t, v in peer.msgs.items()}
        state = _publication(peer, common())
        speeds = {m.data for m in peer.msgs["/hub/rotor_speed"]}
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    assert speeds == {omega}
    bl = state["beams"]["blade"]
    p, dL = bl["points"], ELEMENT["blade"]
    force, moment = state["clevis"]["blade"]
    c, cf, gyro, spread = _inertial_loads("blade", bl, omega)
    gyro_tol = dL * np.sum(np.linalg.norm(gyro, axis=1) * spread ** 2)
    # (a) from the section loads: element 0's force and moment, moved from its centre to the clevis node
    F0, M0 = _element_values(bl["F"])[0], _element_values(bl["M"])[0]
    assert _close(force, F0 + 0.5 * dL * cf[0], 1e-9), (force, F0 + 0.5 * dL * cf[0])
    want = M0 + np.cross(c[0] - p[0], F0) + 0.5 * dL * gyro[0]
    assert np.abs(moment - want).max() <= 1e-9 * max(1.0, np.abs(want).max()) + gyro_tol, (moment, want)
    # (b) the blade's free body: what the blade puts on the clevis balances the tip load and its inertia
    want_f = TIP_LOAD + dL * cf.sum(axis=0)
    want_m = np.cross(p[-1] - p[0], TIP_LOAD) + dL * (np.cross(c - p[0], cf) + gyro).sum(axis=0)
    assert _close(force, want_f, 1e-9), (force, want_f)
    assert np.abs(moment - want_m).max() <= 1e-9 * max(1.0, np.abs(want_m).max()) + gyro_tol, (moment, want_m)
    assert force[0] > 3000.0 and abs(moment[1]) > 10.0     # the centrifugal force, the flap moment: not trivial
    # the whole rotor: hub reactions + tip load + every beam's inertial loads = 0, moments about the hub centre
    total_f, total_m, tol_m = TIP_LOAD.copy(), np.cross(p[-1], TIP_LOAD), 0.0
    for name, b in state["beams"].items():
        c, cf, gyro, spread = _inertial_loads(name, b, omega)
        total_f += ELEMENT[name] * cf.sum(axis=0)
        total_m += ELEMENT[name] * (np.cross(c, cf) + gyro).sum(axis=0)
        tol_m += ELEMENT[name] * np.sum(np.linalg.norm(gyro, axis=1) * spread ** 2)
    for name, (f, m) in state["hub"].items():
        total_f += f
        total_m += m + np.cross(state["beams"][name]["points"][0], f)
    scale = max(np.abs(f).max() for f, _ in state["hub"].values())
    assert np.abs(total_f).max() <= 1e-9 * scale, total_f
    assert np.abs(total_m).max() <= 1e-9 * max(np.abs(m).max() for _, m in state["hub"].values()) + tol_m, total_m


# ------------------------------------------------------------ static tip loads, dead and follower
# The small rotor made (nearly) massless and not turning: a load sent on `load` settles within a few steps
# of 10 ms (rho_inf 0 damps the fast vibration away), so the published state is a static equilibrium.
LIGHT = _numbers(yaml.safe_load(SMALL.read_text()))
for _b in LIGHT["beams"]:
    _b["section"] = {**_b["section"], **{k: 1e-6 * _b["section"][k] for k in ("mass_per_length", "i11", "i22", "i33")}}
    _b.pop("point_loads", None)
LOAD = np.array([0.0, 0.0, 600.0])          # N: flaps the blade tip ~0.3 rad
SETTLE = 20                                  # steps of 10 ms per load (the transient: < 1e-12 N after 16)


def _send(load_pub, frame, force):
    w = WrenchStamped()
    w.header.frame_id = frame
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in force)
    load_pub.publish(w)


@pytest.fixture(scope="module")
def static_run(tmp_path_factory):
    """The light rotor at rest, driven by /clock in steps of 10 ms: LOAD as
    a dead load (`blade/tip/hub_aligned`) for SETTLE steps, then that one
    removed and the same components as a follower load (`blade/tip`) for
    SETTLE steps.  Returns the two settled publications."""
    model = tmp_path_factory.mktemp("statics") / "light_rotor.yaml"
    model.write_text(yaml.safe_dump(LIGHT, sort_keys=False))
    domain = next(_DOMAINS)
    proc = start_node(domain, f"config_file:={model}", "detail_rate:=100.0", "use_sim_time:=true", "initial_rotor_speed:=0.0",
                      "rotor_speed_command:=0.0", "time_step:=0.01", "publish_rate:=100.0", "rho_inf:=0.0",
                      "convergence:=checked", "newton_tolerance:=1e-10", "diagnostics_rate:=100.0")
    peer = Peer(domain)
    topics = STATE_TOPICS

    def tick(k):
        clock.publish(_clock(1.0 + 0.01 * k))
        ns = 1_000_000_000 + 10_000_000 * k
        assert peer.spin(60.0, lambda: all(any(_ns(m.header.stamp) == ns for m in peer.msgs[t]) for t in topics)), k
        return ns
    try:
        for topic in topics:
            peer.sub(topic, PointCloud2 if topic.endswith("section_loads") else
                     PoseArray if topic.endswith("poses") else WrenchStamped)
        peer.sub("/diagnostics", DiagnosticArray)
        clock = peer.pub("/clock", Clock)
        load = peer.pub("/load", WrenchStamped)
        peer.wait_for_node(proc, "/load")
        peer.wait_until_node_hears(proc)                 # each load below is sent once
        assert peer.spin(60.0, lambda: clock.publish(_clock(1.0)) or _diag_values(peer, 1_000_000_000) is not None)
        _send(load, "blade/tip/hub_aligned", LOAD)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_load") == "1"), _diag_values(peer)
        for k in range(1, SETTLE + 1):
            ns = tick(k)
        dead = _publication(peer, ns)
        _send(load, "blade/tip/hub_aligned", (0.0, 0.0, 0.0))
        _send(load, "blade/tip", LOAD)
        assert peer.spin(30.0, lambda: (_diag_values(peer) or {}).get("received_load") == "3"), _diag_values(peer)
        for k in range(SETTLE + 1, 2 * SETTLE + 1):
            ns = tick(k)
        follower = _publication(peer, ns)
        assert peer.spin(30.0, lambda: _diag_values(peer, ns) is not None)
        diag = _diag_values(peer, ns)
    except AssertionError as exc:
        _fail_with_node_output(peer, proc, exc)
    peer.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    assert diag["rejected_inputs"] == "0" and diag["applied_load"] == "3" and diag["solver_failures"] == "0", diag
    return {"dead": dead, "follower": follower}


def _check_tip_load_statics(state, force_hub):
    """The static blade with the hub-frame tip load ``force_hub`` (N) and no
    other load: the clevis wrench is the tip load and its moment arm; the
    section loads are that force everywhere and its moment about each
    element centre; the hub reactions balance it; the unloaded torque tube
    (floating root) carries nothing."""
    bl = state["beams"]["blade"]
    p = bl["points"]
    force, moment = state["clevis"]["blade"]
    assert _close(force, force_hub, 1e-9), (force, force_hub)
    assert _close(moment, np.cross(p[-1] - p[0], force_hub), 1e-9), (moment, np.cross(p[-1] - p[0], force_hub))
    Fe, Me = _element_values(bl["F"]), _element_values(bl["M"])
    c = 0.5 * (p[1:] + p[:-1])
    assert _close(Fe, np.tile(force_hub, (len(c), 1)), 1e-9), Fe
    assert _close(Me, np.cross(p[-1] - c, force_hub), 1e-9), (Me, np.cross(p[-1] - c, force_hub))
    # the clevis wrench from the first element's loads moved to the clevis node (nothing in between here)
    assert _close(moment, Me[0] + np.cross(c[0] - p[0], Fe[0]), 1e-9)
    # the hub reactions on the two flexbeam roots balance the tip load, moments about the hub centre
    hub_f = sum(f for f, _ in state["hub"].values())
    hub_m = sum(m + np.cross(state["beams"][name]["points"][0], f) for name, (f, m) in state["hub"].items())
    assert _close(hub_f, -force_hub, 1e-9), hub_f
    assert _close(hub_m, -np.cross(p[-1], force_hub), 1e-9), (hub_m, -np.cross(p[-1], force_hub))
    tube = state["beams"]["torque_tube"]
    assert np.abs(tube["F"]).max() <= 1e-9 * np.abs(force_hub).max(), tube["F"]
    assert np.abs(tube["M"]).max() <= 1e-9 * np.abs(force_hub).max(), tube["M"]


def test_a_dead_tip_load_by_statics(static_run):
    """`blade/tip/hub_aligned` (dead, hub-frame components) on the static,
    non-rotating light rotor: clevis wrench, section loads along the whole
    blade and hub reactions are the tip load and its moment arms, by statics
    of the deformed blade (published positions), to 1e-9 x max(1, magnitude)
    (N, N m); the blade did deform (tip up 0.4 m)."""
    state = static_run["dead"]
    _check_tip_load_statics(state, LOAD)
    assert state["beams"]["blade"]["points"][-1, 2] > 0.3


def test_a_follower_tip_load_turns_with_the_tip(static_run):
    """`blade/tip` (follower, section-frame components) with the components
    of the dead load before: its hub-frame force is the published tip
    orientation applied to them, R(q_tip) (0, 0, F); the tip pitched by
    beta about hub y (the load is in the x-z plane and so is the
    deformation) this is F (sin beta, 0, cos beta): the clevis force gains
    an inboard component F sin beta and loses F (1 - cos beta) of its flap
    component against the dead load, and the statics of
    ``test_a_dead_tip_load_by_statics`` hold with the turned force."""
    dead, state = static_run["dead"], static_run["follower"]
    q_tip = state["beams"]["blade"]["quats"][-1]
    turned = _rotation(q_tip) @ LOAD
    _check_tip_load_statics(state, turned)
    # the planar closed form: q_tip = (cos beta/2, 0, sin beta/2, 0)
    assert np.abs(q_tip[[1, 3]]).max() <= 1e-9, q_tip
    beta = 2.0 * np.arctan2(q_tip[2], q_tip[0])
    assert _close(turned, LOAD[2] * np.array([np.sin(beta), 0.0, np.cos(beta)]), 1e-12)
    diff = state["clevis"]["blade"][0] - dead["clevis"]["blade"][0]
    assert _close(diff, LOAD[2] * np.array([np.sin(beta), 0.0, np.cos(beta) - 1.0]), 1e-9), (diff, beta)
    # the tip flaps up, so its section z axis leans inboard: the follower pulls the tip in (beta < 0 about +y)
    assert beta < -0.25 and diff[0] < -0.25 * LOAD[2]


@pytest.mark.parametrize("case", ["dead", "follower"])
def test_pose_orientations_follow_the_published_reference_line(static_run, case):
    """Every node's section x axis (the first column of its published
    quaternion's rotation) lies along the tangent of the published reference
    line, for the deformed static rotor of both tip loads.

    Reference: an element's chord p_{i+1} - p_i lies along its centre
    section's x axis (shear-rigid sections, formulation F1), and a node's
    section is turned from its elements' centres by half an element of
    curvature, kappa dL / 2 each way.  So the angle bisector of the two unit
    chords at an interior node (at an end node: the chord extrapolated half
    the angle between the first two chords back) misses the node's x axis by
    dL (kappa_j - kappa_{j-1}) / 4 = dL^2 |dM/ds| / (4 EI), and |dM/ds| is
    the shear force, at most the tip load (the blade) or half of it (each
    flexbeam: the two share it by symmetry); tolerance 1.2 x that
    (second-order terms of the large rotation).  The torque tube carries
    nothing (floating root): it is straight, tolerance 1e-9.  The load and
    the deformation lie in the hub x-z plane, so every section's y axis is
    hub y (1e-9).  A conjugated quaternion would miss by twice the rotation
    (0.6 rad at the blade tip), another node's by kappa dL (> 3e-3 rad)."""
    state = static_run[case]
    shear = {"blade": np.linalg.norm(LOAD), "flexbeam_1": 0.5 * np.linalg.norm(LOAD),
             "flexbeam_2": 0.5 * np.linalg.norm(LOAD), "torque_tube": 0.0}
    for name, b in state["beams"].items():
        p, q = b["points"], b["quats"]
        x = np.array([_rotation(v)[:, 0] for v in q])
        y = np.array([_rotation(v)[:, 1] for v in q])
        t = np.diff(p, axis=0)
        t /= np.linalg.norm(t, axis=1)[:, None]
        est = [_slerp(t[0], t[1], -0.5)] + [_slerp(a, b2, 0.5) for a, b2 in zip(t[:-1], t[1:])] \
            + [_slerp(t[-1], t[-2], -0.5)]
        angle = np.arccos(np.clip(np.einsum("ij,ij->i", x, np.array(est)), -1.0, 1.0))
        tol = 1.2 * ELEMENT[name] ** 2 * shear[name] / (4.0 * SECTIONS[name]["EI_flap"]) + 1e-9
        assert angle.max() <= tol, (name, angle, tol)
        assert np.abs(y - [0.0, 1.0, 0.0]).max() <= 1e-9, (name, y)
    tip_turn = 2.0 * np.arccos(min(1.0, abs(state["beams"]["blade"]["quats"][-1, 0])))
    assert tip_turn > 0.3                              # a deformed blade: the check is not of a straight line


def _slerp(a, b, f):
    """The unit vector at fraction ``f`` of the way from unit vector ``a`` to
    ``b`` along their great circle (f < 0: beyond ``a``, away from ``b``)."""
    angle = np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))
    if angle < 1e-12:
        return a
    return (np.sin((1.0 - f) * angle) * a + np.sin(f * angle) * b) / np.sin(angle)
