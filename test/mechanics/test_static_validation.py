"""Static validation cases for one beam (issue: solver core).

Each test names its reference and tolerance.  "Rigid" means EA, GA = 1e12 N
(inextensible, shear-rigid) unless stated.
"""
import numpy as np
import pytest
from scipy.integrate import quad

from bearingless_ros.analyses.newton import NewtonOptions
from bearingless_ros.analyses.static import StaticOptions, solve_static
from bearingless_ros.mechanics.beam import Beam, DistributedLoad, PointLoad
from bearingless_ros.mechanics.connections import Joint, PointRef
from bearingless_ros.mechanics.geometry import Arc, Polyline
from bearingless_ros.mechanics.rotations import quaternion_to_matrix
from bearingless_ros.mechanics.section import diagonal_section
from bearingless_ros.mechanics.system import StructuralSystem

from testkit import cantilever, straight_beam


def _tip(sol, beam="beam"):
    return sol.beams[beam]


# --------------------------------------------------------------------- linear
@pytest.mark.validation
def test_linear_tip_force():
    """w = P L^3 / 3 EI (Euler-Bernoulli), within 0.1 %, tiny load."""
    L, EI, P = 2.0, 3.0e4, 1e-3
    sol = solve_static(cantilever(straight_beam(length=L, elements=20, EI=EI), tip_force=(0, 0, P)))
    assert sol.report.converged
    assert _tip(sol).tip_displacement[2] == pytest.approx(P * L**3 / (3 * EI), rel=1e-3)


@pytest.mark.validation
def test_linear_tip_force_with_shear():
    """Timoshenko: w = P L^3 / 3 EI + P L / GA, within 0.1 %."""
    L, EI, GA, P = 1.0, 100.0, 2.0e3, 1e-4
    sol = solve_static(cantilever(straight_beam(length=L, elements=20, EI=EI, GA=GA), tip_force=(0, P, 0)))
    assert _tip(sol).tip_displacement[1] == pytest.approx(P * L**3 / (3 * EI) + P * L / GA, rel=1e-3)


@pytest.mark.validation
def test_linear_tip_moment():
    """w = M L^2 / 2 EI, slope M L / EI, within 0.1 %."""
    L, EI, M = 1.5, 20.0, 1e-4
    sol = solve_static(cantilever(straight_beam(length=L, elements=20, EI=EI), tip_moment=(0, -M, 0)))
    b = _tip(sol)
    assert b.tip_displacement[2] == pytest.approx(M * L**2 / (2 * EI), rel=1e-3)
    assert -b.rotations[-1][1] == pytest.approx(M * L / EI, rel=1e-3)


@pytest.mark.validation
def test_linear_distributed_load():
    """Uniform q: w = q L^4 / 8 EI, within 0.1 %."""
    L, EI, q = 1.0, 10.0, 1e-4
    beam = straight_beam(length=L, elements=40, EI=EI)
    sol = solve_static(cantilever(beam, dist=DistributedLoad(force=np.array([0.0, 0.0, q]))))
    assert _tip(sol).tip_displacement[2] == pytest.approx(q * L**4 / (8 * EI), rel=1e-3)
    # hub reaction balances the load: -q L
    assert sol.joints["hub/beam"].force[2] == pytest.approx(-q * L, rel=1e-12)


@pytest.mark.validation
def test_prescribed_end_displacement_propped_cantilever():
    """Clamped start, end displaced by d along z with free rotation and axial
    sliding: end force 3 EI d / L^3 (linear propped cantilever), within 0.1 %."""
    L, EI, d = 1.0, 5.0, 1e-5
    beam = straight_beam(length=L, elements=20, EI=EI)
    joints = [Joint("hub/beam", PointRef("beam", 0)),
              Joint("support", PointRef("beam", 20), None, axes=np.eye(3)[[2]], rotation=False,
                    prescribed_displacement=np.array([0.0, 0.0, d]))]
    sol = solve_static(StructuralSystem([beam], joints))
    assert sol.beams["beam"].tip_displacement[2] == pytest.approx(d, rel=1e-9)
    assert sol.joints["support"].force[2] == pytest.approx(3 * EI * d / L**3, rel=1e-3)


@pytest.mark.validation
def test_prescribed_end_rotation_guided_cantilever():
    """Tip force with the end rotation held at zero: w = P L^3 / 12 EI,
    within 0.1 % (40 elements; the one-point rule's O(h^2) error is 0.25 % at 20)."""
    L, EI, P = 1.0, 5.0, 1e-5
    beam = straight_beam(length=L, elements=40, EI=EI)
    joints = [Joint("hub/beam", PointRef("beam", 0)),
              Joint("guide", PointRef("beam", 40), None, axes=np.zeros((0, 3)), rotation=True)]
    loads = [PointLoad("beam", 40, np.array([0.0, 0.0, P]))]
    sol = solve_static(StructuralSystem([beam], joints, [], loads))
    assert sol.beams["beam"].tip_displacement[2] == pytest.approx(P * L**3 / (12 * EI), rel=1e-3)


# --------------------------------------------------------------------- nonlinear
# Mattiasson (1981), inextensible elastica, dead transverse tip load, L = 1,
# lambda = P L^2 / EI: (-u/L, w/L, tip rotation).
MATTIASSON = {
    1.0: (0.05643, 0.30172, 0.46135),
    2.0: (0.16064, 0.49346, 0.78175),
    5.0: (0.38763, 0.71379, 1.21537),
    10.0: (0.55500, 0.81061, 1.43029),
}


@pytest.mark.parametrize("lam", sorted(MATTIASSON))
@pytest.mark.validation
def test_mattiasson_elastica(lam):
    """Large-deflection cantilever vs Mattiasson's table, within 0.5 %."""
    u_ref, w_ref, th_ref = MATTIASSON[lam]
    sol = solve_static(cantilever(straight_beam(elements=40, EI=1.0), tip_force=(0, 0, lam)))
    assert sol.report.converged, sol.report.summary()
    b = _tip(sol)
    assert -b.tip_displacement[0] == pytest.approx(u_ref, rel=5e-3)
    assert b.tip_displacement[2] == pytest.approx(w_ref, rel=5e-3)
    assert -b.rotations[-1][1] == pytest.approx(th_ref, rel=5e-3)


@pytest.mark.parametrize("lam", [0.25, 0.5, 1.0, 1.5, 1.9, 2.0])
@pytest.mark.validation
def test_tip_moment_roll_up(lam):
    """M = lam pi EI / L rolls the beam into an arc of angle t = lam pi:
    u/L = sin t / t - 1, v/L = (1 - cos t)/t (exact); within 1e-3 L with 40
    elements, tip orientation within 1e-3 rad, up to the full circle lam = 2
    (where the rotation parameters of a fixed chart would be singular)."""
    L, EI = 1.0, 1.0
    t = lam * np.pi
    sol = solve_static(cantilever(straight_beam(elements=40, EI=EI), tip_moment=(0, 0, t * EI / L)))
    assert sol.report.converged, sol.report.summary()
    b = _tip(sol)
    assert b.tip_displacement[0] == pytest.approx(L * (np.sin(t) / t - 1), abs=1e-3)
    assert b.tip_displacement[1] == pytest.approx(L * (1 - np.cos(t)) / t, abs=1e-3)
    # tip section turned by t about z (as a rotation, so modulo 2 pi)
    Rz = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    assert np.allclose(quaternion_to_matrix(b.orientations[-1]), Rz, atol=1e-3)
    if lam > 1.0:
        assert sol.report.recentrings >= 1


@pytest.mark.validation
def test_mesh_convergence_is_second_order():
    """The one-point (midpoint) rule is second order: halving the element
    length divides the tip error by ~4.  Reference: the exact semicircle of
    the tip-moment roll-up (lam = 1).  Observed order within [1.8, 2.2]."""
    t = np.pi
    errs = []
    ns = [5, 10, 20, 40]
    for n in ns:
        sol = solve_static(cantilever(straight_beam(elements=n), tip_moment=(0, 0, t)))
        u = sol.beams["beam"].tip_displacement
        errs.append(np.hypot(u[0] - (np.sin(t) / t - 1), u[1] - (1 - np.cos(t)) / t))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 1.8) & (orders < 2.2)), (errs, orders)


@pytest.mark.validation
def test_mesh_convergence_tip_force_elastica():
    """Same order on the tip-force elastica (lam = 2), reference = Richardson
    extrapolation of the two finest meshes; also agrees with Mattiasson."""
    ws = []
    ns = [5, 10, 20, 40, 80]
    for n in ns:
        sol = solve_static(cantilever(straight_beam(elements=n), tip_force=(0, 0, 2.0)))
        ws.append(sol.beams["beam"].tip_displacement[2])
    ws = np.array(ws)
    w_inf = ws[-1] + (ws[-1] - ws[-2]) / 3.0
    assert w_inf == pytest.approx(MATTIASSON[2.0][1], rel=2e-4)
    err = np.abs(ws[:-1] - w_inf)
    orders = np.log2(err[:-1] / err[1:])
    assert np.all((orders > 1.8) & (orders < 2.2)), orders


@pytest.mark.validation
def test_bathe_bolourchi_curved_cantilever():
    """45-degree bend, R = 100 in, tip load 600 lb out of plane.
    Reference: Bathe & Bolourchi (1979) tip displacement magnitudes
    (23.5, 13.4, 53.4) along (initial tangent, in-plane, out-of-plane), the tip
    moving back along the tangent and away from the centre of curvature; the
    spectrally converged values of the same section (BeamDyn/kynema test
    docs) are (23.65, 13.72, 53.58).  Here the arc turns towards +y, so the
    expected signs are (-, -, +).  Within 1 % of the converged values with 32
    elements, 2.5 % of Bathe's three-digit figures."""
    sec = diagonal_section(EA=1.0e7, GA2=4.16667e6, GA3=4.16667e6, GJ=8.333e5,
                           EI_flap=8.333e5, EI_lag=8.333e5)
    line = Arc(start=np.zeros(3), tangent=np.array([1.0, 0, 0]), axis=np.array([0, 0, 1.0]),
               radius=100.0, angle=np.pi / 4)
    beam = Beam("beam", line, 32, sec)
    system = cantilever(beam, tip_force=(0, 0, 600.0))
    sol = solve_static(system, options=StaticOptions(load_steps=2))
    assert sol.report.converged, sol.report.summary()
    u = sol.beams["beam"].tip_displacement
    ref = np.array([-23.65, -13.72, 53.58])
    assert np.allclose(u, ref, rtol=1e-2, atol=0.0), u
    assert np.allclose(u, [-23.5, -13.4, 53.4], rtol=2.5e-2, atol=0.0)


def test_follower_tip_force_is_self_consistent():
    """A follower tip force F_B gives the same state as the dead force
    R_tip C^ab F_B evaluated at that solution (fixed point), to 1e-9, and it
    differs clearly from the dead force F_B."""
    F_B = np.array([0.0, 0.0, 3.0])     # along the section's e3, turns with it
    fol = solve_static(cantilever(straight_beam(elements=20), tip_force=F_B, follower=True))
    assert fol.report.converged
    tip = fol.beams["beam"]
    A = quaternion_to_matrix(tip.orientations[-1])
    dead = solve_static(cantilever(straight_beam(elements=20), tip_force=A @ F_B))
    assert np.allclose(dead.beams["beam"].points, tip.points, atol=1e-9)
    plain = solve_static(cantilever(straight_beam(elements=20), tip_force=F_B))
    assert np.abs(plain.beams["beam"].tip_displacement - tip.tip_displacement).max() > 0.05


def test_follower_distributed_load_equals_pressure():
    """A follower distributed load along e3 on a beam under a follower tip
    moment (torque and flap, turning with the tip section): the solution equals the
    one under the dead equivalents evaluated at it -- A_i q_B on each element
    and A_tip M_B at the tip -- (fixed point, 1e-8 m), and the follower
    moment changes the shape clearly against the same dead moment M_B."""
    q_B = np.array([0.0, 0.0, 1.5])
    M_B = np.array([0.3, -0.8, 0.0])
    beam = straight_beam(elements=10)
    beam.distributed_loads.append(DistributedLoad(force=q_B, follower=True))
    sol = solve_static(cantilever(beam, tip_moment=M_B, follower=True))
    assert sol.report.converged
    # rebuild with dead loads equal to A_i q_B per element and A_tip M_B at the tip
    x = sol.x
    elem = sol.system.layouts[0].elem_cols
    from bearingless_ros.mechanics.rotations import rotation_matrix
    frames = sol.system.frames
    dead_beam = straight_beam(elements=10)
    for i in range(10):
        A = rotation_matrix(x[elem[i, 3:6]]) @ frames[i]
        s0, s1 = dead_beam.mesh.s_points[i], dead_beam.mesh.s_points[i + 1]
        dead_beam.distributed_loads.append(DistributedLoad(force=A @ q_B, s_start=s0 + 1e-9, s_end=s1 - 1e-9))
    A_tip = quaternion_to_matrix(sol.beams["beam"].orientations[-1])
    dsol = solve_static(cantilever(dead_beam, tip_moment=A_tip @ M_B))
    assert np.allclose(dsol.beams["beam"].points, sol.beams["beam"].points, atol=1e-8)
    plain = straight_beam(elements=10)
    plain.distributed_loads.append(DistributedLoad(force=q_B, follower=True))
    dead_moment = solve_static(cantilever(plain, tip_moment=M_B))
    assert np.abs(dead_moment.beams["beam"].points - sol.beams["beam"].points).max() > 1e-3


@pytest.mark.validation
def test_pretwisted_beam_linear_reference():
    """Uniformly pretwisted beam (0 -> 90 degrees), EI_flap != EI_lag, small
    tip force along z.  Reference: linear Euler-Bernoulli theory integrated by
    quadrature with the section axes turned by the pretwist,
    w_tip = int_0^L (L - x)^2 P [cos^2 phi / EI_flap + sin^2 phi / EI_lag] dx
    (v likewise); within 0.2 %."""
    L, P, EIf, EIl = 1.0, 1e-4, 1.0, 10.0
    twist = np.pi / 2
    sec = diagonal_section(EA=1e12, GA2=1e12, GA3=1e12, GJ=1.0, EI_flap=EIf, EI_lag=EIl)
    line = Polyline(keypoints=np.array([[0, 0, 0], [L, 0, 0.0]]), twist_stations=np.array([0.0, L]),
                    twist_angles=np.array([0.0, twist]))
    beam = Beam("beam", line, 40, sec)
    sol = solve_static(cantilever(beam, tip_force=(0, 0, P)))
    u = sol.beams["beam"].tip_displacement

    def phi(x):
        return twist * x / L
    # moment about hub y: M_y = -P (L - x); section axes e2, e3 turned by phi about x
    w = quad(lambda x: (L - x) ** 2 * P * (np.cos(phi(x)) ** 2 / EIf + np.sin(phi(x)) ** 2 / EIl), 0, L)[0]
    v = quad(lambda x: (L - x) ** 2 * P * np.sin(phi(x)) * np.cos(phi(x)) * (1 / EIl - 1 / EIf), 0, L)[0]
    assert u[2] == pytest.approx(w, rel=2e-3)
    assert u[1] == pytest.approx(v, rel=2e-3)


@pytest.mark.validation
def test_table1_config_tip_force(tmp_path):
    """Shipped config of the paper's Table 1 beam (1 m, 50 N tip force):
    P L^2 / EI_flap = 1, so Mattiasson's lam = 1 values apply (0.5 %)."""
    from bearingless_ros import build_system, load_config
    from testkit import ROOT
    system, inputs, options = build_system(load_config(ROOT / "config" / "table1_cantilever.yaml"))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged
    u = sol.beams["beam"].tip_displacement
    assert -u[0] == pytest.approx(0.05643, rel=5e-3)
    assert u[2] == pytest.approx(0.30172, rel=5e-3)
    # equilibrium: the hub reaction balances the tip load
    assert np.allclose(sol.joints["hub/beam"].force, [0, 0, -50.0], atol=1e-9)


def test_nonconvergence_is_reported_with_last_good_state():
    """A solve that cannot converge says so, how far it got and why."""
    opts = StaticOptions(load_steps=1, max_cutbacks=2,
                         newton=NewtonOptions(max_iterations=2))
    sol = solve_static(cantilever(straight_beam(elements=10), tip_force=(0, 0, 10.0)), options=opts)
    rep = sol.report
    assert not rep.converged
    assert rep.load_factor < 1.0
    assert "cut-backs" in rep.reason and "failed" in rep.reason
    assert rep.cutbacks == 3
    assert np.all(np.isfinite(sol.x))
