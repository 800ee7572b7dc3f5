"""The mixed-form element (formulation F1): exact Jacobian, pattern, rest state.

Reference for the Jacobian: central finite differences of the residual
(step 1e-6) on random states with every term active (rotation chart, hub
rotation, gravity, follower loads, full 6x6 compliance and mass, structural
damping per strain component on all but one element); tolerance
1e-7 absolute on entries of order 1.
"""
import numpy as np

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
                damping=np.abs(r(n, 6)) * 0.2)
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
                      args.get("damping", np.zeros((n, 6))))
    return res, J, Jd


def test_jacobian_matches_finite_differences(rng):
    x, xd, args = _random_case(rng)
    res, J, Jd = _eval(x, xd, args, True)
    eps = 1e-6
    for c in range(18):
        e = np.zeros_like(x)
        e[:, c] = eps
        fd_x = (_eval(x + e, xd, args)[0] - _eval(x - e, xd, args)[0]) / (2 * eps)
        fd_xd = (_eval(x, xd + e, args)[0] - _eval(x, xd - e, args)[0]) / (2 * eps)
        assert np.max(np.abs(J[:, :, c] - fd_x)) < 1e-7, f"d res / d x[{c}]"
        assert np.max(np.abs(Jd[:, :, c] - fd_xd)) < 1e-7, f"d res / d xdot[{c}]"
    # the residual-only path gives the same residual
    assert np.array_equal(_eval(x, xd, args)[0], res)


def test_jacobian_vanishes_outside_declared_pattern(rng):
    pat = jacobian_pattern()
    for _ in range(3):
        x, xd, args = _random_case(rng)
        _, J, Jd = _eval(x, xd, args, True)
        assert np.all(J[:, ~pat] == 0.0)
        assert np.all(Jd[:, ~pat] == 0.0)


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
