"""Follower and dead point loads through the model file and the runtime.

Reference: the inextensible, shear-rigid Euler elastica of a cantilever
(length L, bending stiffness EI) under a tip force P normal to the
undeformed beam, k^2 = P / EI, theta(s) the slope of the centre line
(theta(0) = 0, no moment at the tip: theta'(L) = 0), by quadrature:

- dead force, fixed along hub z (Bisshopp & Drucker, Q. Appl. Math. 3,
  1945): EI theta' = P (x_L - x), so theta'' = -k^2 cos theta and
  theta'^2 = 2 k^2 (sin theta_L - sin theta); then
  k L = int_0^theta_L dtheta / sqrt(2 (sin theta_L - sin theta)),
  x_L = sqrt(2 sin theta_L) / k, z_L = int sin theta ds;
- follower force, always along the tip section's normal e3: EI theta' =
  P ((x_L - x) cos theta_L + (z_L - z) sin theta_L), so theta'' =
  -k^2 cos(theta - theta_L) and theta'^2 = 2 k^2 sin(theta_L - theta); then
  k L = int_0^theta_L dphi / sqrt(2 sin phi), x_L, z_L = int (cos, sin) theta ds.

Both with ds = dtheta / theta' (an integrable inverse square root at
theta_L, taken by the algebraic-weight rule of QUADPACK).  At P L^2 / EI = 3
the two tip positions differ by ~0.2 L, so a follower flag turned the wrong
way anywhere between the model file or the runtime's frame ids and the
element equations cannot pass.
"""
import numpy as np
import pytest
import yaml
from scipy.integrate import quad
from scipy.optimize import brentq

from bearingless_ros.analyses.static import solve_static
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.rotations import quaternion_to_matrix
from bearingless_ros.rotor import RotorRuntime

L, EI, P, N = 1.0, 2.0, 6.0, 80          # m, N m^2, N; P L^2 / EI = 3
RIGID = 1e12


def _quad(f, a, b, end):
    """int_a^b f(t) w(t) dt with w = (t - a)^-1/2 (end "a") or (b - t)^-1/2 (end "b")."""
    return quad(f, a, b, weight="alg", wvar=(-0.5, 0.0) if end == "a" else (0.0, -0.5),
                epsabs=1e-14, epsrel=1e-13)[0]


def _dead_elastica():
    """Tip slope theta_L (rad) and tip position (x_L, z_L) (m) under the dead tip force."""
    k = np.sqrt(P / EI)

    def root(thL, th):      # sqrt(2 (sin thL - sin th) / (thL - th)), exact near th = thL
        return np.sqrt(2.0 * np.cos(0.5 * (thL + th)) * np.sinc((thL - th) / (2.0 * np.pi)))

    thL = brentq(lambda t: _quad(lambda th: 1.0 / root(t, th), 0.0, t, "b") / k - L, 1e-3, np.pi / 2 - 1e-3,
                 xtol=1e-15)
    z = _quad(lambda th: np.sin(th) / root(thL, th), 0.0, thL, "b") / k
    return thL, np.sqrt(2.0 * np.sin(thL)) / k, z


def _follower_elastica():
    """Tip slope theta_L (rad) and tip position (x_L, z_L) (m) under the follower tip force."""
    k = np.sqrt(P / EI)

    def root(ph):           # sqrt(2 sin phi / phi), phi = thL - theta
        return np.sqrt(2.0 * np.sinc(ph / np.pi))

    thL = brentq(lambda t: _quad(lambda ph: 1.0 / root(ph), 0.0, t, "a") / k - L, 1e-3, np.pi - 1e-3, xtol=1e-15)
    x = _quad(lambda ph: np.cos(thL - ph) / root(ph), 0.0, thL, "a") / k
    z = _quad(lambda ph: np.sin(thL - ph) / root(ph), 0.0, thL, "a") / k
    return thL, x, z


def _model(tmp_path, point_loads, damping=0.0):
    """A model file: the cantilever along hub x, clamped at x = 0, 80
    elements, massless (a time run then creeps to the static state with
    the Kelvin-Voigt time constant ``damping``, s)."""
    m = {"name": "elastica", "beams": [{
        "name": "beam", "geometry": {"keypoints": [[0.0, 0.0, 0.0], [L, 0.0, 0.0]], "elements": N},
        "section": {"EA": RIGID, "GA2": RIGID, "GA3": RIGID, "GJ": 1.0, "EI_flap": EI, "EI_lag": 10 * EI},
        "damping": damping, "start": "clamped", "point_loads": point_loads}],
        "solver": {"load_steps": 4}}
    p = tmp_path / "elastica.yaml"
    p.write_text(yaml.safe_dump(m))
    return build_system(load_config(p))


def _check_tip(beam, ref, rel=3e-4):
    """Tip position (x, z) and slope against the elastica ``ref``, each
    within ``rel`` (observed <= 1.1e-4 at 80 elements, their O(h^2) error);
    no motion out of the x-z plane."""
    thL, x, z = ref
    tip = beam.points[-1]
    A = quaternion_to_matrix(beam.orientations[-1])
    assert tip[0] == pytest.approx(x, rel=rel) and tip[2] == pytest.approx(z, rel=rel), (tip, ref)
    assert np.arctan2(A[2, 0], A[0, 0]) == pytest.approx(thL, rel=rel)
    assert abs(tip[1]) < 1e-12


def test_elastica_references_differ():
    """The two references: the follower force bends the beam further (it
    keeps pushing normal to the tip), by more than 0.15 L in x."""
    dead, fol = _dead_elastica(), _follower_elastica()
    assert 0.9 < dead[0] < np.pi / 2 and fol[0] > dead[0] + 0.3
    assert dead[1] - fol[1] > 0.15 * L
    # the dead case's tip moment balance, EI theta'(0) = P x_L: with theta'^2(0) = 2 k^2 sin theta_L
    assert EI * np.sqrt(2 * P / EI * np.sin(dead[0])) == pytest.approx(P * dead[1], rel=1e-12)


@pytest.mark.parametrize("follower", [False, True], ids=["dead", "follower"])
@pytest.mark.validation
def test_model_file_tip_force_matches_the_elastica(tmp_path, follower):
    """`point_loads: [{at: end, force: [0, 0, P], follower: ...}]` in a model
    file, solved statically: the dead force gives the dead elastica, the
    follower force the follower elastica."""
    system, inputs, options = _model(tmp_path, [{"at": "end", "force": [0.0, 0.0, P], "follower": follower}])
    sol = solve_static(system, inputs, options)
    assert sol.report.converged, sol.report.summary()
    _check_tip(sol.beams["beam"], _follower_elastica() if follower else _dead_elastica())


@pytest.mark.validation
def test_runtime_load_frames_follower_and_hub_aligned_match_the_elastica(tmp_path):
    """The runtime's load targets: `beam/tip` is a follower load in the tip
    section's frame, `beam/tip/hub_aligned` a dead load in rotor_hub
    components.  A massless cantilever with Kelvin-Voigt damping mu = 0.01 s
    creeps to its static state as exp(-t / mu); after 40 mu (error ~1e-17 L)
    of steps of mu / 2 the tip matches the follower elastica; then the load
    moved to the hub-aligned frame (the follower one set to zero) gives the
    dead elastica after 40 mu more."""
    mu = 0.01
    system, _, options = _model(tmp_path, [], damping=mu)
    with RotorRuntime(system, mu / 2, static_options=options, workers=1) as rt:
        assert rt.set_load("beam/tip", (0.0, 0.0, P), (0.0, 0.0, 0.0)) == ("beam", N, True)
        rt.advance(40 * mu)
        assert rt.status.level == "OK", rt.status.message
        _check_tip(rt.snapshot().beams["beam"], _follower_elastica())
        rt.set_load("beam/tip", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        assert rt.set_load("beam/tip/hub_aligned", (0.0, 0.0, P), (0.0, 0.0, 0.0)) == ("beam", N, False)
        rt.advance(80 * mu)
        assert rt.status.level == "OK", rt.status.message
        _check_tip(rt.snapshot().beams["beam"], _dead_elastica())
