"""Multibody bearingless rotor (issue 3; paper Sec. 2.2-2.3, Eqs. 7-14).

References: the constraint equations themselves (Eqs. 7-8, residual below
1e-10), global static equilibrium (1e-9 relative), exact equivalences
(split beam, parallel beams), an independent linear matrix-structural
solution of the 3-beam model (Euler-Bernoulli 3D frame elements with a
rigid-link transformation, exact for end loads; 0.5 %), and the paper's
Sec. 3.3 findings on the snubber.
"""
import copy
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from bearingless_ros.analyses.results import global_balance
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config, read_yaml
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Clevis, Joint, PointRef
from bearingless_ros.mechanics.rotations import quaternion_multiply, quaternion_to_matrix, wm_to_quaternion
from bearingless_ros.mechanics.system import StructuralSystem

from conftest import ROOT, straight_beam

CONFIGS = ["three_beam", "bo105_bmr", "bo105_bmr_snubber"]


def _solve(name, **kw):
    system, inputs, options = build_system(load_config(ROOT / "config" / f"{name}.yaml"))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged, sol.report.summary()
    return sol


@pytest.fixture(scope="module")
def solutions():
    return {n: _solve(n) for n in CONFIGS}


def _point(sol, ref):
    u, th = sol.system.point_states(sol.x, sol.q_ref)[ref.beam]
    return u[ref.point], th[ref.point]


@pytest.mark.parametrize("name", CONFIGS)
def test_clevis_constraints_hold(solutions, name):
    """Eq. 7 (equal rotations) and Eq. 8 (u_i = u_bl + (C^T - I) s_i) below 1e-10."""
    sol = solutions[name]
    for c in sol.system.clevises:
        u_m, th_m = _point(sol, c.master)
        R_m = quaternion_to_matrix(quaternion_multiply(sol.q_ref, wm_to_quaternion(th_m)))
        for m in c.members:
            u, th = _point(sol, m)
            s = sol.system.undeformed_position(m) - sol.system.undeformed_position(c.master)
            assert np.abs(th - th_m).max() < 1e-10
            assert np.abs(u - (u_m + (R_m - np.eye(3)) @ s)).max() < 1e-10


@pytest.mark.parametrize("name", CONFIGS)
def test_clevis_points_move_as_one_rigid_body(solutions, name):
    """All beams' clevis points keep their mutual distances and the sections
    there turn by the same rotation (displacement compatibility, Sec. 3.1)."""
    sol = solutions[name]
    for c in sol.system.clevises:
        refs = (c.master, *c.members)
        X = np.array([sol.system.undeformed_position(r) for r in refs])
        x = X + np.array([_point(sol, r)[0] for r in refs])
        d0 = np.linalg.norm(X[:, None] - X[None], axis=2)
        d1 = np.linalg.norm(x[:, None] - x[None], axis=2)
        assert np.abs(d1 - d0).max() < 1e-10
        rots = [quaternion_to_matrix(quaternion_multiply(sol.q_ref, wm_to_quaternion(_point(sol, r)[1])))
                for r in refs]
        for R in rots[1:]:
            assert np.abs(R - rots[0]).max() < 1e-10


@pytest.mark.parametrize("name", CONFIGS)
def test_global_equilibrium(solutions, name):
    """Sum of hub reactions + applied loads = 0, forces and moments about the
    hub, to 1e-9 relative (non-rotating static solutions)."""
    sol = solutions[name]
    total, scale = global_balance(sol.system, sol.x, sol.q_ref, sol.inputs)
    assert np.abs(total).max() < 1e-9 * scale, (total, scale)


@pytest.mark.parametrize("name", CONFIGS)
def test_clevis_is_in_equilibrium(solutions, name):
    """The massless rigid clevis: the loads all beams transmit to it sum to
    zero (moments about the blade root point), 1e-9 relative."""
    sol = solutions[name]
    for c in sol.system.clevises:
        loads = sol.clevis_loads[c.name]
        root = loads[c.master.beam].position
        F = sum(ld.force for ld in loads.values())
        M = sum(ld.moment + np.cross(ld.position - root, ld.force) for ld in loads.values())
        scale = max(np.abs(ld.force).max() for ld in loads.values())
        assert np.abs(F).max() < 1e-9 * scale and np.abs(M).max() < 1e-9 * scale


def _split_vs_single(lam):
    whole = straight_beam("whole", elements=30)
    single = StructuralSystem([whole], [Joint("hub/whole", PointRef("whole", 0), role="hub")], [],
                              [PointLoad("whole", 30, np.array([0.0, 0.3 * lam, lam]))])
    a = straight_beam("a", length=0.4, elements=12)
    b = straight_beam("b", length=0.6, elements=18, start=(0.4, 0, 0))
    split = StructuralSystem([a, b], [Joint("hub/a", PointRef("a", 0), role="hub")], [],
                             [PointLoad("b", 18, np.array([0.0, 0.3 * lam, lam]))],
                             clevises=[Clevis("clevis", PointRef("b", 0), (PointRef("a", 12),))])
    s1, s2 = solve_static(single), solve_static(split)
    assert s1.report.converged and s2.report.converged
    return s1, s2


@pytest.mark.parametrize("lam", [1e-3, 3.0])
def test_split_beam_rejoined_by_clevis_equals_single_beam(lam):
    """One beam split in two and rejoined by a zero-offset clevis gives the
    single beam's solution (same mesh), linear and nonlinear, to 1e-9 m."""
    s1, s2 = _split_vs_single(lam)
    p1 = s1.beams["whole"].points
    p2 = np.vstack([s2.beams["a"].points, s2.beams["b"].points[1:]])
    assert np.abs(p1 - p2).max() < 1e-9
    assert np.abs(s1.beams["whole"].forces[12:] - s2.beams["b"].forces).max() < 1e-8


def test_parallel_beams_share_load_and_match_doubled_stiffness():
    """Two identical parallel beams at zero offset carry half the load each and
    match one beam with doubled stiffness (nonlinear, to 1e-9)."""
    P = np.array([0.0, 0.5, 2.0])
    kw = dict(length=0.5, elements=10, EI=1.0, GJ=1.0, EA=1e5, GA=1e5)
    f1, f2 = straight_beam("f1", **kw), straight_beam("f2", **kw)
    out = straight_beam("out", length=0.5, elements=10, start=(0.5, 0, 0))
    hub = [Joint("hub/f1", PointRef("f1", 0), role="hub"), Joint("hub/f2", PointRef("f2", 0), role="hub")]
    two = StructuralSystem([f1, f2, out], hub, [], [PointLoad("out", 10, P)],
                           clevises=[Clevis("clevis", PointRef("out", 0), (PointRef("f1", 10), PointRef("f2", 10)))])
    d = straight_beam("d", length=0.5, elements=10, EI=2.0, GJ=2.0, EA=2e5, GA=2e5)
    out1 = straight_beam("out", length=0.5, elements=10, start=(0.5, 0, 0))
    one = StructuralSystem([d, out1], [Joint("hub/d", PointRef("d", 0), role="hub")], [], [PointLoad("out", 10, P)],
                           clevises=[Clevis("clevis", PointRef("out", 0), (PointRef("d", 10),))])
    s2, s1 = solve_static(two), solve_static(one)
    assert np.abs(s2.beams["out"].points - s1.beams["out"].points).max() < 1e-9
    h2, h1 = s2.hub_reactions, s1.hub_reactions
    for b in ("f1", "f2"):
        assert np.allclose(h2[b].force, 0.5 * h1["d"].force, atol=1e-9)
        assert np.allclose(h2[b].moment, 0.5 * h1["d"].moment, atol=1e-9)


# ----------------------------------------------------------------- matrix structural reference
def _frame_element_stiffness(L, EA, GJ, EIy, EIz):
    """12x12 Euler-Bernoulli space-frame element along x (dofs u,v,w,rx,ry,rz per node)."""
    k = np.zeros((12, 12))
    k[0, 0] = k[6, 6] = EA / L
    k[0, 6] = k[6, 0] = -EA / L
    k[3, 3] = k[9, 9] = GJ / L
    k[3, 9] = k[9, 3] = -GJ / L
    # bending in x-y (v, rz) with EIz; in x-z (w, ry) with EIy
    for (d1, r1, EI, sgn) in ((1, 5, EIz, 1.0), (2, 4, EIy, -1.0)):
        idx = [d1, r1, d1 + 6, r1 + 6]
        kb = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                   [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
        S = np.diag([1.0, sgn, 1.0, sgn])
        kb = S @ kb @ S
        for a in range(4):
            for b in range(4):
                k[idx[a], idx[b]] += kb[a, b]
    return k


def _three_beam_matrix_solution(load):
    """Linear 3-beam model (config/three_beam.yaml) by the stiffness method:
    nodes 0..5 = inboard_1 root/tip, inboard_2 root/tip, outer root/tip; each
    beam one exact element; the inboard tips are rigidly linked to the outer
    root (u_s = u_m + theta_m x d, theta_s = theta_m)."""
    EA, GJ, EIf, EIl = 1.0e6, 50.0, 50.0, 1.0e3     # Table 1 (flap = about y, lag = about z)
    K = np.zeros((36, 36))
    for n0, L in ((0, 0.5), (2, 0.5), (4, 1.0)):
        k = _frame_element_stiffness(L, EA, GJ, EIf, EIl)
        idx = np.r_[6 * n0:6 * n0 + 6, 6 * n0 + 6:6 * n0 + 12]
        K[np.ix_(idx, idx)] += k
    # independent dofs: outer root (node 4) and outer tip (node 5); roots clamped
    T = np.zeros((36, 12))
    for node, d in ((1, np.array([0.0, 0.02, 0.0])), (3, np.array([0.0, -0.02, 0.0])), (4, np.zeros(3))):
        T[6 * node:6 * node + 3, 0:3] = np.eye(3)
        T[6 * node:6 * node + 3, 3:6] = -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        T[6 * node + 3:6 * node + 6, 3:6] = np.eye(3)
    T[30:36, 6:12] = np.eye(6)
    Kr = T.T @ K @ T
    f = np.zeros(12)
    f[6:12] = load
    q = np.linalg.solve(Kr, f)
    return q[6:9], q[9:12]


def test_three_beam_linear_matches_matrix_structural_solution(tmp_path):
    """Small tip loads (force y, z and torque x) on the 3-beam model: tip
    displacement and rotation within 0.5 % of the stiffness-method solution;
    z-load alone also against the hand formula
    w = w_c + theta_c b + P b^3 / 3EI with the clevis carried by two
    cantilevers (shear P/2 and moment P b / 2 each)."""
    load = np.array([0.0, 0.02, 0.01, 0.004, 0.0, 0.0])
    d = read_yaml(ROOT / "config" / "three_beam.yaml")
    d["beams"][2]["point_loads"] = [{"at": "end", "force": load[:3].tolist(), "moment": load[3:].tolist()}]
    p = tmp_path / "three_linear.yaml"
    p.write_text(yaml.safe_dump({k: v for k, v in d.items() if k != "extends"}))
    system, inputs, options = build_system(load_config(p))
    sol = solve_static(system, inputs, options)
    tip = sol.beams["outer"]
    u_ref, r_ref = _three_beam_matrix_solution(load)
    assert np.allclose(tip.tip_displacement, u_ref, rtol=5e-3, atol=5e-3 * np.abs(u_ref).max())
    assert np.allclose(tip.rotations[-1], r_ref, rtol=5e-3, atol=5e-3 * np.abs(r_ref).max())
    # hand formula for the z-load alone
    P, a, b, EI = 0.01, 0.5, 1.0, 50.0
    w_c = (P / 2) * a**3 / (3 * EI) + (P * b / 2) * a**2 / (2 * EI)
    th_c = (P / 2) * a**2 / (2 * EI) + (P * b / 2) * a / EI
    w_hand = w_c + th_c * b + P * b**3 / (3 * EI)
    u_z, _ = _three_beam_matrix_solution(np.array([0, 0, P, 0, 0, 0.0]))
    assert u_z[2] == pytest.approx(w_hand, rel=1e-3)


# ----------------------------------------------------------------- snubber (Sec. 3.3)
def test_floating_torque_tube_carries_no_load_without_snubber(solutions):
    """Without a snubber the floating torque tube is unloaded (internal forces
    ~0) and does not deform: it moves rigidly with the clevis."""
    sol = solutions["bo105_bmr"]
    tt = sol.beams["torque_tube"]
    peak = max(np.abs(b.forces).max() for b in sol.beams.values())
    assert np.abs(tt.forces).max() < 1e-9 * peak
    assert np.abs(tt.moments).max() < 1e-9 * peak
    # rigid motion: distances between its points are unchanged, sections all turned alike
    X = sol.system.layout("torque_tube").beam.mesh.x_points
    d0 = np.linalg.norm(X - X[-1], axis=1)
    d1 = np.linalg.norm(tt.points - tt.points[-1], axis=1)
    assert np.abs(d1 - d0).max() < 1e-10
    q = tt.orientations
    assert np.abs(np.abs(q @ q[-1]) - 1.0).max() < 1e-12
    load = sol.clevis_loads["clevis"]["torque_tube"]
    assert np.abs(load.force).max() < 1e-9 * peak


def test_snubber_loads_torque_tube_and_changes_flexbeam_deflection(solutions):
    """With the snubber the torque tube is loaded at both ends (clevis and
    snubber) and the flexbeam deflection changes (paper Figs. 11-12)."""
    plain, snub = solutions["bo105_bmr"], solutions["bo105_bmr_snubber"]
    tt = snub.clevis_loads["clevis"]["torque_tube"]
    assert np.linalg.norm(tt.force) > 1.0                      # N, loaded at the clevis end
    assert np.abs(snub.beams["torque_tube"].moments).max() > 1.0   # and bending along it
    # the snubber force at the inboard end (from the spring law)
    k = np.array([2.0e5, 1.0e6, 1.0e6])
    du = snub.beams["torque_tube"].displacements[0] - snub.beams["flexbeam_1"].displacements[1]
    assert np.linalg.norm(k * du) > 1.0
    w0 = plain.beams["flexbeam_1"].tip_displacement[2]
    w1 = snub.beams["flexbeam_1"].tip_displacement[2]
    assert abs(w1 - w0) > 0.1 * abs(w0)


# ----------------------------------------------------------------- configuration
def _bo105():
    return read_yaml(ROOT / "config" / "bo105_bmr.yaml")


def _write(tmp_path, d):
    p = tmp_path / "m.yaml"
    d = {k: v for k, v in d.items() if k != "extends"}
    p.write_text(yaml.safe_dump(d))
    return p


@pytest.mark.parametrize("n_flex", [1, 3])
def test_number_of_flexbeams_comes_from_the_config(tmp_path, n_flex):
    d = _bo105()
    fb = d["beams"][0]
    others = [b for b in d["beams"] if not b["name"].startswith("flexbeam")]
    flex = []
    for i in range(n_flex):
        b = copy.deepcopy(fb)
        b["name"] = f"flexbeam_{i + 1}"
        y = 0.035 * (i - (n_flex - 1) / 2)
        b["geometry"]["keypoints"] = [[0.25, y, 0.0], [0.90, y, 0.0]]
        flex.append(b)
    d["beams"] = flex + others
    d["clevis"]["members"] = [{"beam": f"flexbeam_{i + 1}", "at": "end"} for i in range(n_flex)] + \
        [{"beam": "torque_tube", "at": "end"}]
    system, inputs, options = build_system(load_config(_write(tmp_path, d)))
    assert len(system.clevises[0].members) == n_flex + 1
    sol = solve_static(system, inputs, options)
    assert sol.report.converged
    assert set(sol.hub_reactions) == {f"flexbeam_{i + 1}" for i in range(n_flex)}
    total, scale = global_balance(sol.system, sol.x, sol.q_ref)
    assert np.abs(total).max() < 1e-9 * scale


def test_pitch_link_is_a_config_change(tmp_path):
    """A pitch link (torque-tube inboard end held along z by the ground) is
    one more joint in the file; its constraint holds and its multiplier is
    the link load."""
    d = _bo105()
    d["joints"] = [{"name": "pitch_link", "slave": {"beam": "torque_tube", "at": "start"},
                    "axes": [[0.0, 0.0, 1.0]], "rotation": False}]
    system, inputs, options = build_system(load_config(_write(tmp_path, d)))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged
    assert abs(sol.beams["torque_tube"].displacements[0][2]) < 1e-12
    link = sol.joints["pitch_link"]
    assert abs(link.force[2]) > 1.0 and np.abs(link.force[:2]).max() == 0.0
    total, scale = global_balance(sol.system, sol.x, sol.q_ref)
    assert np.abs(total).max() < 1e-9 * scale


@pytest.mark.parametrize("where,path", [
    ("clevis", "clevis.members[1].beam"),
    ("snubber", "snubbers[0].flexbeam.beam"),
    ("joint", "joints[0].slave.beam"),
])
def test_wrong_beam_name_is_a_clear_error(tmp_path, where, path):
    d = _bo105()
    if where == "clevis":
        d["clevis"]["members"][1]["beam"] = "flexbem_2"
    elif where == "snubber":
        d["snubbers"] = [{"torque_tube": {"beam": "torque_tube", "at": "start"},
                          "flexbeam": {"beam": "flexbem_2", "at": 1},
                          "stiffness_translation": [1, 1, 1], "stiffness_rotation": [1, 1, 1]}]
    else:
        d["joints"] = [{"name": "pl", "slave": {"beam": "flexbem_2", "at": "start"}}]
    with pytest.raises(ConfigError) as exc:
        build_system(load_config(_write(tmp_path, d)))
    msg = str(exc.value)
    assert path in msg and "'flexbem_2'" in msg
    assert "flexbeam_1, flexbeam_2, torque_tube, blade" in msg


def test_snubber_point_must_be_a_mesh_point(tmp_path):
    d = read_yaml(ROOT / "config" / "bo105_bmr_snubber.yaml")
    d["snubbers"][0]["flexbeam"] = {"beam": "flexbeam_1", "s": 0.07}
    with pytest.raises(ConfigError, match=r"snubbers\[0\]\.flexbeam\.s: .*no mesh point at s = 0.07"):
        build_system(load_config(_write(tmp_path, d)))


def test_cli_three_beam_json_has_clevis_loads_and_hub_reactions(tmp_path):
    out = tmp_path / "out.json"
    proc = subprocess.run([sys.executable, "-m", "bearingless_ros", "static",
                           str(ROOT / "config" / "three_beam.yaml"), "--json", str(out)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "clevis loads" in proc.stdout and "hub reactions" in proc.stdout
    d = json.loads(out.read_text())
    assert set(d["clevis"]["clevis"]) == {"inboard_1", "inboard_2", "outer"}
    assert set(d["hub"]) == {"inboard_1", "inboard_2"}
    for beam in ("inboard_1", "inboard_2"):
        ld = d["clevis"]["clevis"][beam]
        assert set(ld) >= {"force", "moment", "force_local", "moment_local", "position"}
        assert ld["force"][2] == pytest.approx(-25.0, rel=1e-9)   # each inboard beam carries half
    assert sum(d["hub"][b]["force"][2] for b in ("inboard_1", "inboard_2")) == pytest.approx(-50.0, rel=1e-12)
    assert len(d["beams"]["outer"]["points"]) == 21
