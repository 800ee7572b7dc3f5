"""The mixed-form element (formulation F1): exact Jacobian, pattern, rest state.

Reference for the Jacobian: central finite differences of the residual
(step 1e-6) on random states with every term active (rotation chart, hub
rotation about any axis, frame angular acceleration of hub motion, gravity,
follower loads, full 6x6 compliance and mass, structural damping per strain
component on all but one element); tolerance 1e-7 absolute on entries of
order 1.
"""
import numpy as np

from bearingless_ros.mechanics.aerodynamics import AERO_SECTION_N
from bearingless_ros.mechanics.element import element_residuals, jacobian_pattern
from bearingless_ros.mechanics.geometry import Arc, mesh_reference_line
from bearingless_ros.mechanics.rotations import rotation_matrix


def _random_case(rng, n=6):
    def r(*s):
        return rng.normal(size=s)
    frames = np.array([rotation_matrix(r(3)) for _ in range(n)])
    S = r(n, 6, 6) * 0.1
    Mm = r(n, 6, 6) * 0.3
    args = dict(frames=frames, compliance=S, mass=Mm, half_lengths=np.abs(r(n)) + 0.1,
                centres=r(n, 3), f_dead=r(n, 3), m_dead=r(n, 3), f_follower=r(n, 3),
                m_follower=r(n, 3), first_mass_moment=r(n, 3),
                R0=np.array([rotation_matrix(r(3)) for _ in range(n)]),      # one chart per element
                omega=r(3), gravity=r(3),
                damping=np.abs(r(n, 6)) * 0.2, alpha=r(3))
    args["damping"][0] = 0.0             # one undamped element (the skipped path)
    args["damping"][1, :3] = 0.0         # moment damping only
    return r(n, 18) * 0.5, r(n, 18) * 0.5, args


def _eval(x, xd, args, jac=False):
    n = x.shape[0]
    res, J, Jd = np.zeros((n, 30)), np.zeros((n, 30, 18)), np.zeros((n, 30, 18))
    element_residuals(x, xd, args["frames"], args["compliance"], args["mass"], args["half_lengths"],
                      args["centres"], args["f_dead"], args["m_dead"], args["f_follower"],
                      args["m_follower"], args["first_mass_moment"], args["R0"], args["omega"],
                      args["gravity"], args.get("load_factor", 0.7), jac, res, J, Jd,
                      args.get("damping", np.zeros((n, 6))), args.get("alpha", np.zeros(3)),
                      args.get("aero_sec", np.zeros((n, AERO_SECTION_N))), args.get("aero_tab", np.zeros((1, 4))),
                      args.get("air_w", np.zeros(4)),
                      np.zeros((n, 25)), np.zeros(n))
    return res, J, Jd


def _assert_fd(x, xd, args, J, Jd, tol, eps=1e-6):
    """The exact Jacobians ``J`` (d res/d x) and ``Jd`` (d res/d xdot) of the
    element rows equal central differences of step ``eps``, column by
    column, to ``tol`` absolute."""
    for c in range(18):
        e = np.zeros_like(x)
        e[:, c] = eps
        fd_x = (_eval(x + e, xd, args)[0] - _eval(x - e, xd, args)[0]) / (2 * eps)
        fd_xd = (_eval(x, xd + e, args)[0] - _eval(x, xd - e, args)[0]) / (2 * eps)
        assert np.max(np.abs(J[:, :, c] - fd_x)) < tol, f"d res / d x[{c}]"
        assert np.max(np.abs(Jd[:, :, c] - fd_xd)) < tol, f"d res / d xdot[{c}]"


def test_jacobian_matches_finite_differences(rng):
    x, xd, args = _random_case(rng)
    res, J, Jd = _eval(x, xd, args, True)
    _assert_fd(x, xd, args, J, Jd, 1e-7)
    # the residual-only path gives the same residual
    assert np.array_equal(_eval(x, xd, args)[0], res)


def test_jacobian_without_frame_acceleration_matches_finite_differences(rng):
    """The same check with ``alpha`` = 0 (the skipped path of the explicit
    frame-acceleration term)."""
    x, xd, args = _random_case(rng)
    args["alpha"] = np.zeros(3)
    res, J, _ = _eval(x, xd, args, True)
    eps = 1e-6
    for c in range(18):
        e = np.zeros_like(x)
        e[:, c] = eps
        fd_x = (_eval(x + e, xd, args)[0] - _eval(x - e, xd, args)[0]) / (2 * eps)
        assert np.max(np.abs(J[:, :, c] - fd_x)) < 1e-7, f"d res / d x[{c}]"


def test_frame_acceleration_is_the_momentum_rate_at_a_frozen_state(rng):
    """Reference: the explicit term is ``d/dt(A P)`` of the mass law at a
    frozen state, i.e. the residual with ``alpha`` equals the residual with
    ``P_dot, H_dot`` set to ``M d(V, Omega)/d omega . alpha`` (found by
    central differences of the centre rows in ``omega``, step 1e-6);
    tolerance 1e-7."""
    x, xd, args = _random_case(rng)
    al = args["alpha"]
    args0 = dict(args, alpha=np.zeros(3), damping=np.zeros_like(args["damping"]))
    eps = 1e-6
    rp = _eval(x, xd, dict(args0, omega=args["omega"] + eps * al))[0]
    rm = _eval(x, xd, dict(args0, omega=args["omega"] - eps * al))[0]
    # f_P = P - M (V, Omega): d/d omega of -M (V, Omega) along alpha
    dPH = -(rp[:, 24:30] - rm[:, 24:30]) / (2 * eps)
    xd2 = xd.copy()
    xd2[:, 12:18] += dPH
    ref = _eval(x, xd2, args0)[0]
    got = _eval(x, xd, dict(args0, alpha=al))[0]
    assert np.max(np.abs(got - ref)) < 1e-7


def test_jacobian_vanishes_outside_declared_pattern(rng):
    for accelerating in (True, False):
        pat = jacobian_pattern(frame_acceleration=accelerating)
        for _ in range(3):
            x, xd, args = _random_case(rng)
            if not accelerating:
                args["alpha"] = np.zeros(3)
            _, J, Jd = _eval(x, xd, args, True)
            assert np.all(J[:, ~pat] == 0.0)
            assert np.all(Jd[:, ~pat] == 0.0)
    assert jacobian_pattern(True).sum() > jacobian_pattern().sum()


def test_undeformed_curved_twisted_beam_is_at_rest():
    """Zero unknowns solve the element equations for any initial curvature and
    twist when nothing loads the beam (no spurious initial strain)."""
    line = Arc(start=np.zeros(3), tangent=np.array([1.0, 0, 0]), axis=np.array([0.0, 0.3, 1.0]) / np.hypot(0.3, 1),
               radius=2.0, angle=1.2, twist_stations=np.array([0.0, 2.4]),
               twist_angles=np.array([0.0, 0.8]))
    mesh = mesh_reference_line(line, 12)
    n = mesh.n_elements
    z = np.zeros((n, 3))
    args = dict(frames=mesh.frames, compliance=np.repeat(np.eye(6)[None], n, 0),
                mass=np.repeat(np.eye(6)[None], n, 0), half_lengths=mesh.lengths / 2,
                centres=mesh.x_centres, f_dead=z, m_dead=z, f_follower=z, m_follower=z,
                first_mass_moment=z, R0=np.repeat(np.eye(3)[None], n, 0), omega=np.zeros(3), gravity=np.zeros(3))
    res, _, _ = _eval(np.zeros((n, 18)), np.zeros((n, 18)), args)
    assert np.max(np.abs(res)) < 1e-15


def _aero_case(rng):
    """The random element case with air loads on all but the first element:
    random chord, twist, aerodynamic-centre offset, airfoil constants and
    air velocity (the state's random V, Omega make every angle of attack),
    Prandtl tip loss on half the elements."""
    x, xd, args = _random_case(rng)
    n = x.shape[0]
    sec = np.zeros((n, AERO_SECTION_N))
    sec[:, 0] = 1.0
    sec[0, 0] = 0.0                                     # one element without air (the skipped path)
    sec[:, 1] = rng.uniform(0.1, 0.5, n)                # chord m
    sec[:, 2] = rng.uniform(-0.3, 0.3, n)               # twist rad
    sec[:, 3] = rng.uniform(-0.05, 0.1, n)              # aerodynamic-centre offset m
    sec[:, 4] = rng.uniform(5.0, 6.5, n)                # lift slope 1/rad
    sec[:, 5] = rng.uniform(-0.05, 0.05, n)             # alpha_0 rad
    sec[:, 6] = rng.uniform(0.005, 0.02, n)             # c_d0
    sec[:, 7] = rng.uniform(-0.02, 0.02, n)             # c_m0
    sec[:, 8] = 0.25                                    # stall angle rad
    sec[n // 2:, 11] = 4.0                              # Prandtl tip loss on the outer half: N_b,
    sec[n // 2:, 12] = rng.uniform(0.6, 0.95, n - n // 2)   # r / R
    args["aero_sec"] = sec
    args["air_w"] = np.array([1.2, *rng.normal(scale=2.0, size=3)])
    return x, xd, args


def test_air_load_jacobian_matches_finite_differences(rng):
    """Air loads (aerodynamics.py, F5) in the element rows: the exact
    Jacobians d res/d x and d res/d xdot equal central differences (step
    1e-6) to 1e-6 absolute (entries O(1)), and the air loads are not zero."""
    x, xd, args = _aero_case(rng)
    res, J, Jd = _eval(x, xd, args, True)
    noair = _eval(x, xd, dict(args, aero_sec=np.zeros_like(args["aero_sec"])))[0]
    assert np.abs(res - noair)[1:].max() > 1e-2
    assert np.array_equal(res[0], noair[0])
    _assert_fd(x, xd, args, J, Jd, 1e-6)
    pat = jacobian_pattern(True, aerodynamic=True)
    assert np.all(J[:, ~pat] == 0.0) and np.all(Jd[:, ~pat] == 0.0)
    assert np.any(J[:, ~jacobian_pattern(False)] != 0.0)       # air loads need the u block of the force rows
