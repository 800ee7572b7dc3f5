"""Rotations of any size (issue 14): per-element and per-point rotation charts.

The Wiener–Milenkovic parameters of one chart are singular at 2 pi; the
static solver and the time integrator re-centre a chart per element and per
point (``StructuralSystem.local_chart`` / ``rechart``), so a beam can wind
up any number of turns.  References are analytic:

* a pure end moment on a planar beam (inextensible, shear-rigid) adds a
  uniform curvature ``M / EI`` to the initial one, so a straight cantilever
  rolls into circles of radius ``EI / M`` and a coil of curvature ``k0``
  becomes an arc of curvature ``k0 + M / EI`` (Euler's elastica of pure
  bending);
* a rigid body spinning freely about a fixed pin keeps its angular velocity
  (conservation of angular momentum), so a pinned beam in steady rotation
  turns by ``omega t`` without changing shape.
"""
from __future__ import annotations

import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.static import StaticOptions, chart_angle, solve_static
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.connections import Joint, PointRef
from bearingless_ros.mechanics.rotations import q_inverse, rotation_matrix
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from testkit import cantilever, straight_beam


def _circle(s, kappa):
    """Points (n, 2) of a planar curve of constant curvature from the origin along x."""
    return np.column_stack([np.sin(kappa * s) / kappa, (1.0 - np.cos(kappa * s)) / kappa])


@pytest.mark.parametrize("turns", [1.5, 2.0])
@pytest.mark.validation
def test_tip_moment_rolls_a_cantilever_into_two_loops(turns):
    """M L / EI = 2 pi x turns (3 pi, 4 pi) on an 80-element cantilever:
    every point on the analytic circle of radius EI / M within 1e-3 L (for
    4 pi the tip is back at the root), the tip section turned by M L / EI
    within 2.5e-3 rad: the one-point rule turns each half element by
    4 atan(h kappa / 4) instead of h kappa, a deficit of (h kappa)^3 / 48 per
    half element, 1.6e-3 rad over 4 pi here, which the test also checks to
    20 %.  A single chart cannot hold these fields (the parameters are
    singular at 2 pi); the solve re-centres per element and point."""
    L, EI = 1.0, 1.0
    t = 2.0 * np.pi * turns
    sol = solve_static(cantilever(straight_beam(elements=80, EI=EI), tip_moment=(0, 0, t * EI / L)))
    assert sol.report.converged, sol.report.summary()
    assert sol.report.recentrings >= 2
    b = sol.beams["beam"]
    ref = _circle(b.s, t / L)
    assert np.max(np.abs(b.points[:, :2] - ref)) < 1e-3 * L
    assert np.max(np.abs(b.points[:, 2])) < 1e-12
    q = b.orientations[-1]
    assert np.allclose(q[1:3], 0.0, atol=1e-12)                      # a rotation about z
    err = (2.0 * np.arctan2(q[3], q[0]) - t + np.pi) % (2.0 * np.pi) - np.pi
    hk = 0.5 * L / 80 * t / L
    predicted = -160 * (hk - 4.0 * np.arctan(hk / 4.0))
    assert abs(err) < 2.5e-3
    assert err == pytest.approx(predicted, rel=0.2)
    if turns == 2.0:
        assert np.linalg.norm(b.points[-1]) < 1e-3 * L
    # the state is held in charts of its own: no parameter is far from its reference
    assert chart_angle(sol.system, sol.x) < np.pi
    assert np.shape(sol.q_ref) == (sol.system.n_charts, 4)


COIL = """
name: coil
beams:
  - name: coil
    geometry:
      arc: {{radius: {radius}, angle: {angle}, tangent: [1.0, 0.0, 0.0], axis: [0.0, 0.0, 1.0]}}
      elements: {elements}
    section: {{EA: 1.0e9, GA2: 1.0e9, GA3: 1.0e9, GJ: 1.0, EI_flap: 1.0, EI_lag: 1.0}}
    start: clamped
    point_loads:
      - {{at: end, moment: [0.0, 0.0, {moment}]}}
solver: {{load_steps: 4}}
"""


@pytest.mark.parametrize("factor", [-1.0, 1.0])
def test_three_turn_coil_unrolls_and_winds_up(tmp_path, factor):
    """A coil of three turns (arc of 6 pi, curvature k0 = 6 pi / L, a model
    file beyond the former 2 pi limit of `arc.angle`) under an end moment
    M = factor EI k0: factor -1 unrolls it into a straight beam along its
    initial tangent (the sections turn back by up to 6 pi), factor +1 winds
    it into six turns of half the radius (up to 6 pi further).  Every point on
    the analytic curve of curvature k0 (1 + factor) within 2e-3 L with 360
    elements (3 degrees of initial turn each; the one-point rule on the
    inscribed polygon is second order, ~1e-3 L here)."""
    L, EI, angle = 1.0, 1.0, 6.0 * np.pi
    k0 = angle / L
    path = tmp_path / "coil.yaml"
    path.write_text(COIL.format(radius=1.0 / k0, angle=angle, elements=360, moment=factor * EI * k0))
    system, inputs, options = build_system(load_config(path))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged, sol.report.summary()
    b = sol.beams["coil"]
    k = k0 * (1.0 + factor)
    ref = np.column_stack([b.s, np.zeros_like(b.s)]) if k == 0.0 else _circle(b.s, k)
    assert np.max(np.abs(b.points[:, :2] - ref)) < 2e-3 * L
    assert sol.report.recentrings >= 2


def _spinning_pinned_beam(omega, elements=10):
    """The same radial beam twice: clamped in a frame rotating at ``omega``
    (its steady state) and pinned (translations only) in a frame at rest."""
    def beam():
        return straight_beam(elements=elements, EI=50.0, EA=1e5, GA=1e5, GJ=50.0, mass=1.0,
                             i22=1e-3, i33=1e-3)
    rotating = StructuralSystem([beam()], [Joint("hub/beam", PointRef("beam", 0), role="hub")])
    pinned = StructuralSystem([beam()], [Joint("pin", PointRef("beam", 0), rotation=False)])
    return rotating, pinned


def _spin(per_rev, revolutions=3, batch=10):
    """Spin the pinned beam for ``revolutions`` at ``per_rev`` steps per
    revolution; returns (phase errors of the tip after each batch (rad), tip
    radii (m), root force magnitudes (N), the integrator, the steady
    solution)."""
    omega = 2.0 * np.pi
    rotating, pinned = _spinning_pinned_beam(omega)
    steady = solve_static(rotating, Inputs(rotor_speed=omega))
    assert steady.report.converged
    nb = rotating.n_beam_unknowns
    x0 = np.concatenate([steady.x[:nb], steady.x[nb:nb + 3]])      # the pin: the clamp's force multipliers
    assert np.allclose(steady.x[nb + 3:nb + 6], 0.0, atol=1e-9)       # no clamp moment on a radial beam
    # rates of the rigid rotation seen from the frame at rest
    xd0 = np.zeros(pinned.n)
    w = np.array([0.0, 0.0, omega])
    lay = pinned.layout("beam")
    mesh = lay.beam.mesh
    kin = [(lay.elem_cols[i, 0:3], lay.elem_cols[i, 3:6], mesh.x_centres[i]) for i in range(mesh.n_elements)]
    kin += [(pc[0:3], pc[3:6], mesh.x_points[j]) for j, pc in lay.point_cols.items()]
    for cu, ct, r in kin:
        xd0[cu] = np.cross(w, r + x0[cu])
        p = x0[ct]
        xd0[ct] = q_inverse(p) @ rotation_matrix(p).T @ w          # Q theta_dot = R^T omega (body rate)
    xd0[nb:nb + 3] = np.cross(w, x0[nb:nb + 3])                   # the pin force turns with the beam
    r0, _, _ = pinned.residual(x0, xd0, Inputs(), steady.q_ref)
    assert np.max(np.abs(r0 / pinned.row_scale)) < 1e-9               # a consistent start
    integ = Integrator(pinned, x0, xd0, steady.q_ref, Inputs(), options=TimeOptions(rho_inf=0.8))
    tip_cols = lay.point_cols[mesh.n_elements][0:3]
    phase, radius, force = [], [], []
    for _ in range(revolutions * per_rev // batch):
        integ.run(1.0 / per_rev, batch)
        tip = mesh.x_points[-1] + integ.x[tip_cols]
        phase.append((np.arctan2(tip[1], tip[0]) - omega * integ.t + np.pi) % (2.0 * np.pi) - np.pi)
        radius.append(np.hypot(tip[0], tip[1]))
        force.append(np.linalg.norm(integ.x[nb:nb + 3]))
    assert integ.t == pytest.approx(revolutions, abs=1e-9)
    return np.array(phase), np.array(radius), np.array(force), integ, steady, mesh.x_points[-1, 0] + x0[tip_cols][0]


def test_integrator_spins_a_pinned_beam_through_three_revolutions():
    """A radial beam pinned at the hub, spinning freely at omega = 2 pi rad/s
    in a frame at rest, for 3 revolutions (the section rotations reach 6 pi;
    the parameters of any one chart are singular at 2 pi).  Start: the steady
    state of the same beam clamped in a frame rotating at omega (centrifugal
    tension), carried to the frame at rest with the rigid-rotation rates
    (residual < 1e-9).  Reference: conservation of angular momentum, the beam
    turns rigidly by omega t at constant radius and tension.  After 3
    revolutions at 200 steps per revolution the tip's phase error is below
    5e-3 rad and it is the integrator's own second-order period error: 3.5 to
    4.5 times that at 100 steps per revolution; the tip radius stays within
    5e-4 L of its steady value throughout and the root (pin) force averages
    within 2 % of the steady tension (it oscillates: the stiff axial modes,
    EA = 1e5 N, feel the O(dt^2) mismatch of the interpolated displacements
    and rotations of a fast rigid rotation).  The integrator re-centres its
    charts between runs (every ~0.75 pi of rotation), carrying the rotation
    rates with them."""
    ph200, rad, force, integ, steady, r_tip = _spin(200)
    ph100 = _spin(100)[0]
    assert abs(ph200[-1]) < 5e-3
    assert 3.5 < ph100[-1] / ph200[-1] < 4.5
    assert np.max(np.abs(rad - r_tip)) < 5e-4
    f0 = np.linalg.norm(steady.x[steady.system.n_beam_unknowns:][:3])
    assert abs(force.mean() / f0 - 1.0) < 2e-2
    assert integ.recentrings >= 7
    assert chart_angle(integ.system, integ.x) < np.pi


def test_answer_does_not_depend_on_the_load_path():
    """With charts per element the discrete equations depend (at second
    order, through the one-point rule) on the charts; the final state is
    re-centred on itself, so 1, 3 or 8 initial load steps (different
    re-centring histories) give the same 4 pi roll-up to 1e-12 L."""
    tips = []
    for steps in (1, 3, 8):
        sol = solve_static(cantilever(straight_beam(elements=80), tip_moment=(0, 0, 4 * np.pi)),
                           options=StaticOptions(load_steps=steps))
        assert sol.report.converged
        assert chart_angle(sol.system, sol.x) < 1e-8
        tips.append(sol.beams["beam"].points[-1])
    assert np.max(np.abs(np.array(tips) - tips[0])) < 1e-12


TWIST = """
name: twist
beams:
  - name: shaft
    geometry: {{keypoints: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], elements: {elements}}}
    section: {{EA: 1.0e9, GA2: 1.0e9, GA3: 1.0e9, GJ: 2.0, EI_flap: 5.0, EI_lag: 5.0}}
    start: {{type: prescribed, displacement: [0.0, 0.0, 0.0], rotation: [{angle}, 0.0, 0.0]}}
    end: clamped
solver: {{load_steps: 4}}
"""


@pytest.mark.validation
def test_root_twisted_by_two_turns():
    """A shaft clamped at its tip and turned at its root by a prescribed
    rotation of 4 pi about its axis (a model file: rotations beyond 2 pi are
    accepted): uniform torsion, the section at s turned by 4 pi (1 - s/L),
    internal torque M1 = -GJ phi / L (continuum, within 2e-4), exactly the
    discrete value GJ (4/h) tan(-phi / (8 N)) of the one-point rule in
    charts centred per element (N elements of length 2h, within 1e-9), the
    axis unmoved (1e-9 L)."""
    import tempfile
    from pathlib import Path
    L, GJ, phi, n = 1.0, 2.0, 4.0 * np.pi, 80
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "twist.yaml"
        path.write_text(TWIST.format(elements=n, angle=phi))
        system, inputs, options = build_system(load_config(path))
    sol = solve_static(system, inputs, options)
    assert sol.report.converged, sol.report.summary()
    b = sol.beams["shaft"]
    assert np.max(np.abs(b.displacements)) < 1e-9 * L
    h = 0.5 * L / n
    discrete = GJ * (4.0 / h) * np.tan(-phi / (8 * n))
    assert np.allclose(b.moments[:, 0], discrete, rtol=1e-9)
    assert np.allclose(b.moments[:, 0], -GJ * phi / L, rtol=2e-4)
    q = b.orientations
    assert np.allclose(q[:, 2:], 0.0, atol=1e-9)
    ang = 2.0 * np.arctan2(q[:, 1], q[:, 0])                       # about x, modulo 2 pi
    err = (ang - phi * (1 - b.s / L) + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(err)) < 1e-9
