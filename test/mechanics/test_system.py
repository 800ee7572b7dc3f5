"""Assembled system (formulation F2, paper Eqs. 6-14): layout and exact Jacobian.

The assembled Jacobian, with joints (Lagrange multipliers, offsets), a ground
support with prescribed motion, follower point loads, a snubber, gravity and
hub rotation all active, is checked against central finite differences of the
assembled residual (step 1e-6, tolerance 1e-6 relative to the largest entry);
likewise with structural damping (scalar and per-component ``mu``) and axial
dampers between two beams and to the hub, and with hub motion (body rate,
frame angular acceleration, origin acceleration), steady and time-domain
forms.
"""
import numpy as np

from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Damper, Joint, PointRef, Snubber
from bearingless_ros.mechanics.system import Inputs, StructuralSystem
from bearingless_ros.mechanics.rotations import rotation_vector_to_wm, wm_to_quaternion

from testkit import assert_jacobians_match_fd, straight_beam


def _model(damped=False):
    a = straight_beam("a", length=1.0, elements=4, EI=2.0, EA=50.0, GA=40.0, GJ=3.0, mass=0.7, i22=0.01, i33=0.02)
    b = straight_beam("b", length=0.8, elements=3, EI=1.5, EA=60.0, GA=30.0, GJ=2.0, mass=0.4,
                      start=(1.0, 0.1, 0.0), direction=(1.0, 0.2, 0.1))
    c = straight_beam("c", length=0.9, elements=3, EI=1.0, EA=70.0, GA=20.0, GJ=1.0, mass=0.2,
                      start=(0.0, 0.3, 0.0))
    joints = [
        Joint("hub/a", PointRef("a", 0)),
        Joint("clevis/b", PointRef("b", 0), PointRef("a", 4), offset=np.array([0.0, 0.1, 0.0])),
        Joint("support/c", PointRef("c", 0), None, axes=np.eye(3)[[0, 2]], rotation=True,
              prescribed_displacement=np.array([0.01, 0.0, -0.02]),
              prescribed_rotation=np.array([0.0, 0.05, 0.0])),
    ]
    snub = [Snubber("s", PointRef("c", 3), PointRef("a", 2), k_u=np.array([5.0, 6.0, 7.0]),
                    k_theta=np.array([1.0, 2.0, 3.0]), c_u=np.array([0.5, 0.6, 0.7]),
                    c_theta=np.array([0.1, 0.2, 0.3]))]
    loads = [PointLoad("a", 2, np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.0, 0.2]), True),
             PointLoad("b", 3, np.array([0.0, 0.0, 1.0]), np.zeros(3), False),
             PointLoad("c", 0, np.array([0.2, 0.1, 0.0]), np.array([0.0, 0.1, 0.0]), True)]
    dampers = []
    if damped:
        a.damping = 0.05
        b.damping = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
        dampers = [Damper("lag", PointRef("a", 3), PointRef("c", 2), stiffness=4.0, damping=0.8),
                   Damper.elastomeric("to_hub", PointRef("b", 2), None, storage_stiffness=3.0, loss_factor=0.5,
                                      reference_frequency_hz=0.2, hub_point=np.array([0.5, -0.4, 0.2]))]
    return StructuralSystem([a, b, c], joints, snub, loads, gravity=(0.0, 0.0, -9.81), dampers=dampers)


def test_unknown_count_is_18n_plus_12_per_beam_plus_multipliers():
    sys_ = _model()
    # beam a has an exposed interior point (snubber at point 2): +6 unknowns
    expected = (18 * 4 + 12 + 6) + (18 * 3 + 12) + (18 * 3 + 12) + (6 + 6 + 5)
    assert sys_.n == expected
    assert sys_.n_beam_unknowns == expected - 17


def test_assembled_jacobian_matches_finite_differences(rng):
    _check_jacobian(_model(), rng)


def test_damped_assembled_jacobian_matches_finite_differences(rng):
    sys_ = _model(damped=True)
    assert len(sys_.dampers) == 2 and sys_.damping[:4].max() == 0.05
    _check_jacobian(sys_, rng)


def test_hub_motion_assembled_jacobian_matches_finite_differences(rng):
    inp = Inputs(rotor_speed=3.0, load_factor=0.7, hub_velocity=(1.0, -2.0, 0.5), hub_acceleration=(2.0, -1.0, 4.0),
                 body_rate=(0.4, -0.7, 0.3), body_acceleration=(1.5, 0.8, -0.6))
    sys_ = _model(damped=True)
    _check_jacobian(sys_, rng, inp)
    _check_jacobian(sys_, rng, inp, steady=False)


def test_zero_hub_motion_reproduces_the_residual_bit_for_bit(rng):
    """Reference: the residual and Jacobian without hub-motion inputs (the
    code path of before hub motion existed); tolerance: exact equality."""
    sys_ = _model(damped=True)
    x, xd = rng.normal(size=sys_.n) * 0.2, rng.normal(size=sys_.n) * 0.2
    q = wm_to_quaternion(rotation_vector_to_wm(np.array([0.2, -0.4, 0.9])))
    plain = [a.copy() for a in sys_.residual(x, xd, Inputs(3.0, 0.7), q, True)]
    zero = Inputs(3.0, 0.7, (0.0, 0.0, 0.0), np.zeros(3), [0.0, 0.0, 0.0], (0, 0, 0))
    for steady in (True, False):
        got = sys_.residual(x, xd, zero, q, True, steady=steady)
        for a, b in zip(plain, got):
            assert np.array_equal(a, b)


def test_frame_angular_acceleration_includes_the_turning_spin_axis():
    """Reference: d/dt (w_b + Omega e3) = alpha_b + Omega w_b x e3 (e3 turns
    with the body at w_b); exact."""
    inp = Inputs(rotor_speed=40.0, body_rate=(0.1, -0.2, 0.3), body_acceleration=(1.0, 2.0, 3.0))
    assert np.allclose(inp.frame_angular_acceleration,
                       np.array([1.0, 2.0, 3.0]) + 40.0 * np.cross([0.1, -0.2, 0.3], [0, 0, 1]), rtol=0, atol=1e-14)
    assert np.array_equal(inp.omega, [0.1, -0.2, 40.3])
    # shaft to hub frame at azimuth psi: v_a = Rz(psi)^T v_shaft
    psi = 0.7
    sh = Inputs.from_shaft(40.0, psi, angular_velocity=(0.0, 0.5, 0.0), acceleration=(1.0, 0.0, -2.0))
    Rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    assert np.allclose(sh.body_rate, Rz.T @ [0.0, 0.5, 0.0], atol=1e-15)
    assert np.allclose(sh.hub_acceleration, Rz.T @ [1.0, 0.0, -2.0], atol=1e-15)


def _check_jacobian(sys_, rng, inp=None, steady=True):
    x = rng.normal(size=sys_.n) * 0.2
    xd = rng.normal(size=sys_.n) * 0.2
    q = wm_to_quaternion(rotation_vector_to_wm(np.array([0.2, -0.4, 0.9])))
    inp = Inputs(rotor_speed=3.0, load_factor=0.7) if inp is None else inp
    if not steady:
        import functools
        res = functools.partial(sys_.residual, steady=False)
    else:
        res = sys_.residual
    r, vx, vxd = res(x, xd, inp, q, True)
    Jx = sys_.csc(vx.copy(), scaled=False).toarray()
    Jxd = sys_.csc(vxd.copy(), scaled=False).toarray()
    eps = 1e-6
    fdx = np.zeros_like(Jx)
    fdxd = np.zeros_like(Jx)
    for c in range(sys_.n):
        e = np.zeros(sys_.n)
        e[c] = eps
        fdx[:, c] = (res(x + e, xd, inp, q)[0] - res(x - e, xd, inp, q)[0]) / (2 * eps)
        fdxd[:, c] = (res(x, xd + e, inp, q)[0] - res(x, xd - e, inp, q)[0]) / (2 * eps)
    scale = np.abs(Jx).max()
    assert np.abs(Jx - fdx).max() < 1e-6 * scale
    assert np.abs(Jxd - fdxd).max() < 1e-6 * scale
    # scaled matrix = D_r^-1 J D_c
    Js = sys_.csc(vx.copy(), scaled=True).toarray()
    assert np.allclose(Js, Jx * sys_.col_scale[None, :] / sys_.row_scale[:, None], rtol=1e-12, atol=0)


def test_rest_state_without_loads_is_a_solution():
    sys_ = _model()
    sys_.set_point_loads([])
    sys_.gravity = np.zeros(3)
    r, _, _ = sys_.residual(np.zeros(sys_.n), np.zeros(sys_.n), Inputs(load_factor=0.0),
                            np.array([1.0, 0, 0, 0]))
    assert np.abs(r).max() < 1e-15


def _rescaled(sys_, rng):
    """A random state (x, xdot) in charts of its own per element and point:
    charts centred on a random state (``local_chart``), then new random
    parameters (up to ~1 rad) in them, so every element and point chart
    differs from its neighbours' and from the identity."""
    x = rng.normal(size=sys_.n) * 0.2
    q0 = wm_to_quaternion(rotation_vector_to_wm(np.array([0.2, -0.4, 0.9])))
    big = sys_.rechart(x, q0, q0)
    cols = sys_.rotation_columns()
    big[cols] = rng.normal(size=cols.shape) * 2.0                    # rotations of ~1 rad and more
    q = sys_.local_chart(big, q0)
    x = sys_.rechart(big, q0, q)
    x[cols] += rng.normal(size=cols.shape) * 0.2
    return x, rng.normal(size=sys_.n) * 0.2, q


def test_assembled_jacobian_is_exact_in_per_element_and_point_charts(rng):
    """The same finite-difference check (step 1e-6, tolerance 1e-6 relative
    to the largest entry) on a state whose rotation parameters are rescaled:
    every element and every point in a chart of its own (``local_chart``),
    so the chart transfer of the compatibility rows, the follower loads,
    the joints and the snubber all use point charts."""
    sys_ = _model()
    x, xd, q = _rescaled(sys_, rng)
    assert q.shape == (sys_.n_charts, 4)
    assert len({tuple(np.round(r, 12)) for r in q}) > 0.8 * sys_.n_charts   # (nearly) all charts differ
    inp = Inputs(rotor_speed=3.0, load_factor=0.7)
    assert_jacobians_match_fd(sys_, x, xd, inp, q)


def test_point_charts_do_not_change_the_solution():
    """Points carry their rotations in charts of their own; re-expressing a
    converged state's points in arbitrary other charts (element charts
    kept, so the discrete equations are the same) leaves it converged
    (scaled residual < 1e-9) with the same deformed shape and loads.
    Reference: the solution of the undeformed-chart solve.  The snubber's
    two points keep their chart: its rotational spring acts on the
    difference of their parameters (paper Eq. 13), which is chart-dependent
    beyond first order."""
    from bearingless_ros.analyses.static import solve_static
    from bearingless_ros.analyses.results import beam_results, joint_loads

    sys_ = _model()
    sol = solve_static(sys_, Inputs(rotor_speed=3.0))
    assert sol.report.converged
    rng = np.random.default_rng(7)
    q = sys_.full_chart(sol.q_ref).copy()
    ne = sys_.n_elements
    turns = rng.normal(size=(sys_.n_charts - ne, 3)) * 1.5
    q[ne:] = np.array([wm_to_quaternion(rotation_vector_to_wm(t)) for t in turns])
    q[ne:] = q[ne:][sys_.charts.rep[ne:] - ne]                         # tied points share a chart
    for sn in sys_.snubbers:
        for ref in (sn.t, sn.f):
            q[sys_.point_chart(ref)] = sys_.full_chart(sol.q_ref)[0]
    x = sys_.rechart(sol.x, sol.q_ref, q)
    assert not np.allclose(x, sol.x)
    r, _, _ = sys_.residual(x, np.zeros(sys_.n), Inputs(rotor_speed=3.0), q)
    assert np.max(np.abs(r / sys_.row_scale)) < 1e-9
    a, b = beam_results(sys_, sol.x, sol.q_ref), beam_results(sys_, x, q)
    for name in a:
        assert np.allclose(a[name].points, b[name].points, atol=1e-12)
        assert np.allclose(a[name].orientations, b[name].orientations, atol=1e-12)
    ja, jb = joint_loads(sys_, sol.x, sol.q_ref), joint_loads(sys_, x, q)
    for name in ja:
        assert np.allclose(ja[name].force_local, jb[name].force_local, atol=1e-9)


def test_recharted_rates_keep_the_inertial_terms():
    """``rechart_rates`` carries a state and its rates to new charts (the
    integrator's re-centring): the element rotations and their body angular
    velocities are unchanged, so every residual row that does not hold a
    rotation in parameters (all but the rotation-compatibility rows and the
    joints' rotation rows) is the same to round-off, inertial terms
    (momentum rates, Coriolis) included.  Model without the snubber (its
    rotational law compares parameters)."""
    sys_ = _model()
    sys_ = StructuralSystem(sys_.beams, sys_.joints, [], sys_.point_loads, gravity=(0.0, 0.0, -9.81))
    rng = np.random.default_rng(3)
    x = rng.normal(size=sys_.n) * 0.3
    xd = rng.normal(size=sys_.n) * 0.3
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = sys_.local_chart(x, q0)
    x1, xd1 = sys_.rechart_rates(x, xd, q0, q1)
    inp = Inputs(rotor_speed=2.0, load_factor=0.5)
    r0 = sys_.residual(x, xd, inp, q0)[0]
    r1 = sys_.residual(x1, xd1, inp, q1)[0]
    changed = set(sys_.elem_rows[:, 9:12].ravel()) | set(sys_.elem_rows[:, 21:24].ravel())
    for j, rows in zip(sys_.joints, sys_.joint_rows):
        changed |= set(rows[j.n_translation:])
    # follower point loads turn with the point rotation, which the one-point
    # rule computes from the element chart: leave their rows out too
    for ld in sys_.point_loads:
        if ld.follower:
            changed |= set(sys_.layout(ld.beam).eq_rows[ld.point])
    keep = np.array(sorted(set(range(sys_.n)) - changed))
    assert len(keep) > 0.6 * sys_.n
    assert np.abs(r1[keep] - r0[keep]).max() < 1e-12 * max(1.0, np.abs(r0).max())
    assert np.abs(r1 - r0).max() > 1e-6                                # the others do change


def test_damper_states_report_stroke_rate_and_force():
    """Stroke, rate and tension of an axial damper against a hand calculation:
    moving point a[3] by (0, 0, dz) and at velocity (0, 0, vz) against the
    fixed point c[2]: l = |X_c - X_a - dz e3|, rate = n . (-vz e3),
    T = K (l - L0) + c rate."""
    sys_ = _model(damped=True)
    x = np.zeros(sys_.n)
    xd = np.zeros(sys_.n)
    cols = sys_.point_columns(PointRef("a", 3))
    x[cols[2]] = 0.01
    xd[cols[2]] = 0.3
    Xa = sys_.undeformed_position(PointRef("a", 3))
    Xc = sys_.undeformed_position(PointRef("c", 2))
    d = Xc - Xa - np.array([0.0, 0.0, 0.01])
    L0 = np.linalg.norm(Xc - Xa)
    n = d / np.linalg.norm(d)
    rate = -0.3 * n[2]
    s, v, t = sys_.damper_states(x, xd)["lag"]
    assert abs(s - (np.linalg.norm(d) - L0)) < 1e-15
    assert abs(v - rate) < 1e-15
    assert abs(t - (4.0 * s + 0.8 * rate)) < 1e-14
    # the elastomeric one: c = eta K' / (2 pi f_ref)
    assert abs(sys_.dampers[1].damping - 0.5 * 3.0 / (2 * np.pi * 0.2)) < 1e-15
    assert sys_.damper_states(np.zeros(sys_.n))["to_hub"] == (0.0, 0.0, 0.0)
