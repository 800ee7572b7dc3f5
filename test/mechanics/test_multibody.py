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
from bearingless_ros.analyses.static import StaticOptions, solve_static
from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config, read_yaml
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Clevis, Joint, PointRef
from bearingless_ros.mechanics.rotations import quaternion_multiply, quaternion_to_matrix, wm_to_quaternion
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from testkit import ROOT, straight_beam

CONFIGS = ["three_beam", "bo105_bmr", "bo105_bmr_snubber"]


def _paper_config(name):
    """A shipped model as the paper's Sec. 3.2-3.3 case: its floating torque
    tube without the pitch link the shipped BO-105 files add (pitch control,
    test_hinges.py)."""
    cfg = load_config(ROOT / "config" / f"{name}.yaml")
    cfg.data["pitch_links"] = []
    return cfg


def _solve(name, **kw):
    system, inputs, options = build_system(_paper_config(name))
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
    hub, to 1e-9 relative (non-rotating static solutions), by the package's
    own bookkeeping (`global_balance`)."""
    sol = solutions[name]
    total, scale = global_balance(sol.system, sol.x, sol.q_ref, sol.inputs)
    assert np.abs(total).max() < 1e-9 * scale, (total, scale)


def _section_values(beam_cfg, key, s):
    """A section property (config units) at arc lengths ``s``: the single
    section, or linear between stations, constant beyond them."""
    if "section" in beam_cfg:
        return np.full(len(s), float(beam_cfg["section"].get(key, 0.0)))
    st = beam_cfg["sections"]
    return np.interp(s, [x["s"] for x in st], [float(x.get(key, 0.0)) for x in st])


@pytest.mark.parametrize("path,omega", [("test/data/small_rotor.yaml", 20.0),
                                        ("config/bo105_bmr_snubber.yaml", 44.506)],
                         ids=["small_rotor", "bo105_bmr_snubber"])
def test_rotating_global_balance_from_the_inputs(path, omega):
    """Steady rotation at Omega about hub z: the hub reactions balance the
    applied point loads (from the model file), the pitch link's load on its
    horn and the inertial loads of the
    deformed shape, all computed here from the inputs, forces and moments
    about the hub origin.  Per element (one-point rule, length 2h, centre x_c
    = mean of its deformed end points): centrifugal force
    mu Omega^2 (x_c, y_c, 0) 2h (the discrete integral of mu Omega^2 r dr)
    and the rotary-inertia moment -w x (A diag(i11, i22, i33) A^T w) 2h with
    w = Omega e_z and A the section frame (mean of the end orientations).
    To 1e-8 of the largest term (the element-centre frame is an
    approximation of order (h kappa)^2 in a term ~1e-3 of the total)."""
    from testkit import without_air
    cfg = read_yaml(ROOT / path)
    system, _, options = build_system(without_air(load_config(ROOT / path)))     # the inertial and applied loads
    sol = solve_static(system, Inputs(rotor_speed=omega), options)
    assert sol.report.converged, sol.report.summary()
    beams = sol.beams
    w = np.array([0.0, 0.0, omega])
    F, M, terms = np.zeros(3), np.zeros(3), []
    F_cf = np.zeros(3)
    for bc in cfg["beams"]:
        b = beams[bc["name"]]
        s_c = 0.5 * (b.s[1:] + b.s[:-1])
        length = np.diff(b.s)
        mu = _section_values(bc, "mass_per_length", s_c)
        inertia = np.column_stack([_section_values(bc, k, s_c) for k in ("i11", "i22", "i33")])
        x_c = 0.5 * (b.points[1:] + b.points[:-1])
        f = (mu * length)[:, None] * omega**2 * np.column_stack([x_c[:, 0], x_c[:, 1], np.zeros(len(s_c))])
        q = b.orientations[1:] + np.sign(np.sum(b.orientations[1:] * b.orientations[:-1], axis=1))[:, None] \
            * b.orientations[:-1]
        m = np.zeros_like(f)
        for e in range(len(s_c)):
            A = quaternion_to_matrix(q[e] / np.linalg.norm(q[e]))
            m[e] = -np.cross(w, A @ (inertia[e] * (A.T @ w))) * length[e]
        F += f.sum(axis=0)
        F_cf += f.sum(axis=0)
        M += (np.cross(x_c, f) + m).sum(axis=0)
        terms += [np.abs(f).max(), np.abs(np.cross(x_c, f)).max()]
        for ld in bc.get("point_loads", []):
            at = {"start": 0, "end": len(b.s) - 1}.get(ld["at"], ld["at"])
            assert not ld.get("follower", False)
            fp, mp = np.array(ld.get("force", [0.0] * 3)), np.array(ld.get("moment", [0.0] * 3))
            F += fp
            M += np.cross(b.points[at], fp) + mp
            terms += [np.abs(fp).max(), np.abs(np.cross(b.points[at], fp)).max()]
    for name, r in sol.hub_reactions.items():
        assert np.array_equal(r.position, beams[name].points[0])
        F += r.force
        M += np.cross(r.position, r.force) + r.moment
    for pl, st in zip(system.pitch_links, system.pitch_link_states(sol.x, inputs=sol.inputs, q_ref=sol.q_ref).values()):
        pos = beams[pl.horn.beam].points[pl.horn.point]     # the swashplate's reaction on the horn
        F += st["force"]
        M += np.cross(pos, st["force"]) + st["moment"]
        terms += [np.abs(st["force"]).max()]
    scale = max(terms)
    assert np.linalg.norm(F_cf) > 10.0 * max(abs(ld) for bc in cfg["beams"] for p in bc.get("point_loads", [])
                                             for ld in p.get("force", [0.0]))   # centrifugal load dominates
    assert np.abs(F).max() < 1e-8 * scale and np.abs(M).max() < 1e-8 * scale, (F, M, scale)


def _end_loads(beam, end):
    """Internal force (N) and moment (N m, hub frame a) at an end point of a
    beam, from its own end element alone: with no distributed load the
    element force is constant and M(x) = M_c - (x - x_c) x F, with x_c the
    deformed element centre (the mean of its end points, as the one-point
    rule's two half-element relations make it)."""
    k, p = (0, 0) if end == "start" else (-1, -1)
    F, Mc = beam.forces_hub[k], beam.moments_hub[k]
    xc = 0.5 * (beam.points[k] + beam.points[k - 1 if end == "end" else 1])
    return F, Mc - np.cross(beam.points[p] - xc, F), beam.points[p]


@pytest.mark.parametrize("name", CONFIGS)
def test_clevis_is_in_equilibrium(solutions, name):
    """The massless rigid clevis is in equilibrium under the loads of the
    beams it joins, each taken from that beam's own end element (not from
    the multipliers): the blade root section load (outboard on inboard)
    minus the member tip section loads sums to zero, moments about the blade
    root point; 1e-9 relative to the largest force x arm or moment.  (No
    distributed loads: these are non-rotating static solutions.)"""
    sol = solutions[name]
    beams = sol.beams
    assert not sol.inputs.rotor_speed
    for c in sol.system.clevises:
        F_root, M_root, x_root = _end_loads(beams[c.master.beam], "start")
        assert c.master.point == 0
        F, M = F_root.copy(), M_root.copy()
        scale = np.abs(M_root).max()
        for m in c.members:
            assert m.point == beams[m.beam].points.shape[0] - 1
            F_tip, M_tip, x_tip = _end_loads(beams[m.beam], "end")
            F -= F_tip
            M -= M_tip + np.cross(x_tip - x_root, F_tip)
            scale = max(scale, np.abs(M_tip).max(), np.abs(np.cross(x_tip - x_root, F_tip)).max())
        assert np.abs(F).max() < 1e-9 * np.abs(F_root).max() and np.abs(M).max() < 1e-9 * scale, (F, M)
        # and the multiplier-based member loads are those same section loads
        for m in c.members:
            F_tip, M_tip, _ = _end_loads(beams[m.beam], "end")
            ld = sol.clevis_loads[c.name][m.beam]
            assert np.abs(ld.force + F_tip).max() < 1e-9 * np.abs(F_root).max()
            assert np.abs(ld.moment + M_tip).max() < 1e-9 * scale


@pytest.mark.parametrize("name", CONFIGS)
def test_master_clevis_load_is_the_blade_root_section_load(solutions, name):
    """The load the blade root (master) transmits to the clevis, as reported
    (``clevis_loads``, from the member multipliers moved to the master point
    by their arms, Eqs. 11-12) and as sampled in time runs (``Probe``), is
    the blade's own root section load from its first element alone
    (``_end_loads``): force and moment about the deformed root point, 1e-9
    relative to the largest force and moment (observed 4e-10).  Then the
    reported loads of all the beams at the clevis balance (massless rigid
    clevis): forces sum to zero and moments, each member's moved by its arm
    ``x_k - x_root``, too, about the root point and about the hub origin."""
    from bearingless_ros.analyses.results import Probe
    sol = solutions[name]
    probe = Probe(sol.system)
    sample = probe.sample(sol.x, np.zeros(sol.system.n), sol.inputs, sol.q_ref)
    for c in sol.system.clevises:
        F_root, M_root, x_root = _end_loads(sol.beams[c.master.beam], "start")
        f_tol, m_tol = 1e-9 * np.abs(F_root).max(), 1e-9 * np.abs(M_root).max()
        loads = sol.clevis_loads[c.name]
        master = loads[c.master.beam]
        assert np.array_equal(master.position, x_root)
        assert np.abs(master.force - F_root).max() < f_tol, (master.force, F_root)
        assert np.abs(master.moment - M_root).max() < m_tol, (master.moment, M_root)
        i = probe.names.index(f"{c.name}/{c.master.beam}/fx")
        assert np.abs(sample[i:i + 3] - F_root).max() < f_tol
        assert np.abs(sample[i + 3:i + 6] - M_root).max() < m_tol, (sample[i + 3:i + 6], M_root)
        arms = [np.abs(np.cross(ld.position - x_root, ld.force)).max() for ld in loads.values()]
        assert max(arms) > 1e3 * m_tol                     # the arms matter at this tolerance
        F = sum(ld.force for ld in loads.values())
        assert np.abs(F).max() < f_tol
        for about in (x_root, np.zeros(3)):
            M = sum(ld.moment + np.cross(ld.position - about, ld.force) for ld in loads.values())
            scale = max(np.abs(M_root).max(), np.abs(np.cross(x_root - about, F_root)).max())
            assert np.abs(M).max() < 1e-9 * scale, (about, M)


@pytest.mark.validation
def test_master_clevis_load_by_hand():
    """Two unequal, offset cantilevers (lengths 1 and 0.8 m, roots at
    y = +0.1 and (0.1, -0.06, 0.03) m, EI = 5 N m^2) carry a rigid clevis at
    the root of a 1 m blade whose tip has a dead force P and moment M_t
    (large deflection: the tip moves ~0.3 m).  The blade is a free body with
    no other load, so what its root transmits to the clevis is, by statics
    about the deformed root point x_r, force P and moment
    M_t + (x_tip - x_r) x P; the clevis in turn balances it with the two
    members' loads, each moved to x_r by its arm.  Both to 1e-12 of |P| L.
    The unequal members take unequal loads, so the arms do not cancel (their
    sum is > 10 % of the master moment)."""
    kw = dict(EI=5.0, GJ=5.0, EA=1e6, GA=1e6)
    fb1 = straight_beam("fb_1", length=1.0, elements=10, start=(0.0, 0.1, 0.0), **kw)
    fb2 = straight_beam("fb_2", length=0.8, elements=8, start=(0.1, -0.06, 0.03), EI_lag=20.0, **kw)
    blade = straight_beam("blade", length=1.0, elements=10, start=(1.0, 0.0, 0.0), **kw)
    P, M_t, L = np.array([0.3, -0.4, 1.5]), np.array([0.2, 0.1, -0.3]), 1.0     # N, N m, m (blade)
    system = StructuralSystem([fb1, fb2, blade], [Joint("hub/fb_1", PointRef("fb_1", 0), role="hub"),
                                                  Joint("hub/fb_2", PointRef("fb_2", 0), role="hub")], [],
                              [PointLoad("blade", 10, P, M_t)],
                              clevises=[Clevis("clevis", PointRef("blade", 0),
                                               (PointRef("fb_1", 10), PointRef("fb_2", 8)))])
    sol = solve_static(system, options=StaticOptions(load_steps=2))
    assert sol.report.converged, sol.report.summary()
    b = sol.beams["blade"]
    assert np.linalg.norm(b.tip_displacement) > 0.3                  # nonlinear: deformed arms
    x_r = b.points[0]
    M_hand = M_t + np.cross(b.points[-1] - x_r, P)
    tol = 1e-12 * np.linalg.norm(P) * L
    loads = sol.clevis_loads["clevis"]
    master = loads["blade"]
    assert np.array_equal(master.position, x_r)
    assert np.abs(master.force - P).max() < tol, master.force
    assert np.abs(master.moment - M_hand).max() < tol, (master.moment, M_hand)
    members = [loads[k] for k in ("fb_1", "fb_2")]
    arm = sum(np.cross(ld.position - x_r, ld.force) for ld in members)
    assert np.linalg.norm(arm) > 0.1 * np.linalg.norm(M_hand)
    assert np.abs(P + sum(ld.force for ld in members)).max() < tol
    assert np.abs(M_hand + sum(ld.moment for ld in members) + arm).max() < tol
    # the members' loads are their own tip section loads (as test_clevis_is_in_equilibrium)
    for ld in members:
        F_tip, M_tip, x_tip = _end_loads(sol.beams[ld.beam], "end")
        assert np.array_equal(ld.position, x_tip)
        assert np.abs(ld.force + F_tip).max() < 1e-9 * np.abs(F_tip).max()
        assert np.abs(ld.moment + M_tip).max() < 1e-9 * np.abs(M_tip).max()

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


@pytest.mark.validation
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


def _three_beam_with_tip_load(tmp_path, load):
    d = read_yaml(ROOT / "config" / "three_beam.yaml")
    d["beams"][2]["point_loads"] = [{"at": "end", "force": list(map(float, load[:3])),
                                     "moment": list(map(float, load[3:]))}]
    p = tmp_path / "three_linear.yaml"
    p.write_text(yaml.safe_dump({k: v for k, v in d.items() if k != "extends"}))
    system, inputs, options = build_system(load_config(p))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged, sol.report.summary()
    return sol.beams["outer"]


@pytest.mark.validation
def test_three_beam_linear_matches_matrix_structural_solution(tmp_path):
    """Small tip loads (force y, z and torque x) on the 3-beam model: every
    nonzero component of the tip displacement and rotation within 0.2 % of
    the stiffness-method solution, each relative to itself (observed
    <= 7e-4: the 20/10-element meshes' second-order error); the axial
    displacement, zero in the linear reference, below 1e-3 of |u| (it is the
    second-order shortening, ~6e-5 of |u| here)."""
    load = np.array([0.0, 0.02, 0.01, 0.004, 0.0, 0.0])
    tip = _three_beam_with_tip_load(tmp_path, load)
    u_ref, r_ref = _three_beam_matrix_solution(load)
    u, r = tip.tip_displacement, tip.rotations[-1]
    assert np.all(np.abs(u_ref[1:]) > 1e-6) and np.all(np.abs(r_ref) > 1e-6)   # all checked relatively
    for k in (1, 2):
        assert u[k] == pytest.approx(u_ref[k], rel=2e-3), (k, u, u_ref)
    for k in range(3):
        assert r[k] == pytest.approx(r_ref[k], rel=2e-3), (k, r, r_ref)
    assert abs(u[0]) < 1e-3 * np.linalg.norm(u)


@pytest.mark.validation
def test_three_beam_tip_force_matches_hand_formula(tmp_path):
    """z tip force P alone, solved by the solver: the clevis is carried by
    two cantilevers of length a (shear P/2 and moment P b / 2 each), so
    w_c = (P/2) a^3/3EI + (P b/2) a^2/2EI, theta_c = (P/2) a^2/2EI + (P b/2) a/EI,
    w_tip = w_c + theta_c b + P b^3/3EI and theta_tip = theta_c + P b^2/2EI
    (Euler-Bernoulli, Table 1 EI_flap = 50 N m^2).  Within 0.1 % on w
    (observed 3.6e-4, mesh error) and 1e-6 on the rotation (the midpoint
    rule integrates the linear moment exactly); the in-plane and torsional
    components stay zero."""
    P, a, b, EI = 0.01, 0.5, 1.0, 50.0
    w_c = (P / 2) * a**3 / (3 * EI) + (P * b / 2) * a**2 / (2 * EI)
    th_c = (P / 2) * a**2 / (2 * EI) + (P * b / 2) * a / EI
    w_hand = w_c + th_c * b + P * b**3 / (3 * EI)
    th_hand = th_c + P * b**2 / (2 * EI)
    tip = _three_beam_with_tip_load(tmp_path, np.array([0, 0, P, 0, 0, 0.0]))
    assert tip.tip_displacement[2] == pytest.approx(w_hand, rel=1e-3)
    assert -tip.rotations[-1][1] == pytest.approx(th_hand, rel=1e-6)   # flap: about -y for +z
    assert abs(tip.tip_displacement[1]) < 1e-12 and np.abs(tip.rotations[-1][[0, 2]]).max() < 1e-12
    # the reference of the previous test agrees with the same formula
    u_z, _ = _three_beam_matrix_solution(np.array([0, 0, P, 0, 0, 0.0]))
    assert u_z[2] == pytest.approx(w_hand, rel=1e-12)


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


def test_snubber_spring_law_and_torque_tube_balance(solutions):
    """With the snubber (config/bo105_bmr_snubber.yaml: torque-tube root to
    flexbeam_1 point 1, r = 0.30 m, default hub axes) the snubber load is
    recomputed here from the solved point motions by the spring law in the
    snubber axes, which turn with the flexbeam section R_f: relative motion
    du = u_t - u_f - (R_f - I) d with the arm d = X_t - X_f, force on the
    torque tube F_t = -R_f diag(k_u) R_f^T du, moment M_t = -diag(k_th)
    (th_t - th_f) on the rotation parameters (Eq. 13).  The torque tube is
    held only by the clevis and the snubber (no distributed load in this
    non-rotating static case), so the load it transmits to the clevis must be
    that snubber load moved to its clevis point, to 1e-9 relative."""
    from bearingless_ros.mechanics.rotations import quaternion_to_wm
    snub = solutions["bo105_bmr_snubber"]
    cfg = read_yaml(ROOT / "config" / "bo105_bmr_snubber.yaml")["snubbers"][0]
    k_u, k_th = np.array(cfg["stiffness_translation"]), np.array(cfg["stiffness_rotation"])
    beams = snub.beams
    tt, fb = beams["torque_tube"], beams["flexbeam_1"]
    assert fb.s[1] == pytest.approx(0.05)                       # the snubber's flexbeam point
    x_t0 = tt.points[0] - tt.displacements[0]
    x_f0 = fb.points[1] - fb.displacements[1]
    d = x_t0 - x_f0
    assert np.allclose(d, [0.0, -0.035, 0.0], atol=1e-12)
    # both beams are straight along hub x with no twist there: section frame = point rotation
    R_f = quaternion_to_matrix(fb.orientations[1])
    du = tt.displacements[0] - fb.displacements[1] - (R_f - np.eye(3)) @ d
    F_t = -R_f @ (k_u * (R_f.T @ du))                           # k . Delta in the snubber axes
    th_t = quaternion_to_wm(tt.orientations[0])
    th_f = quaternion_to_wm(fb.orientations[1])
    M_t = -k_th * (th_t - th_f)
    assert np.linalg.norm(F_t) > 10.0 and np.linalg.norm(M_t) > 0.01   # N, N m: the snubber works
    clevis = snub.clevis_loads["clevis"]["torque_tube"]         # what the tube transmits to the clevis
    moved = M_t + np.cross(tt.points[0] - clevis.position, F_t)
    assert np.allclose(clevis.position, tt.points[-1], atol=1e-15)
    assert np.abs(clevis.force - F_t).max() < 1e-9 * np.abs(F_t).max()
    assert np.abs(clevis.moment - moved).max() < 1e-9 * np.abs(moved).max()
    # and the tube's own section loads carry it: root element force = -F_t
    # (the snubber pushes the root, the outboard part holds it)
    assert np.abs(tt.forces_hub[0] + F_t).max() < 1e-9 * np.abs(F_t).max()


def test_snubber_changes_flexbeam_deflection(solutions):
    """The snubber stiffens the flexbeam: its tip deflection changes by more
    than 10 % (paper Figs. 11-12), and the torque tube, unloaded without the
    snubber, bends along its length with it."""
    plain, snub = solutions["bo105_bmr"], solutions["bo105_bmr_snubber"]
    assert np.abs(snub.beams["torque_tube"].moments).max() > 1.0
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
    d.pop("pitch_links")                 # the shipped axial link replaced by a rigid one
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
