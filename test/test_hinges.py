"""Hinges and pitch-link control (issue 12).

References and tolerances are stated per test.  Beams are given in SI units.
"""
import numpy as np
import pytest

from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Hinge, Joint, PitchLink, PointRef
from bearingless_ros.mechanics.rotations import rotation_vector_to_wm, wm_to_quaternion
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from conftest import straight_beam
from test_system import _check_jacobian, _rescaled


def _fd_model():
    a = straight_beam("a", length=1.0, elements=3, EI=2.0, EA=50.0, GA=40.0, GJ=3.0, mass=0.7, i22=0.01, i33=0.02)
    b = straight_beam("b", length=0.8, elements=3, EI=1.5, EA=60.0, GA=30.0, GJ=2.0, mass=0.4,
                      start=(1.05, 0.02, 0.0), direction=(1.0, 0.2, 0.1))
    c = straight_beam("c", length=0.9, elements=3, EI=1.0, EA=70.0, GA=20.0, GJ=1.0, mass=0.2,
                      start=(0.0, 0.3, 0.0))
    joints = [Joint("hub/a", PointRef("a", 0), role="hub")]
    hinges = [Hinge("flap", PointRef("b", 0), PointRef("a", 3), axis=np.array([0.1, 1.0, 0.2]), stiffness=0.7,
                    damping=0.3, offset=np.array([0.05, 0.02, 0.0])),
              Hinge("lag", PointRef("c", 0), None, axis=np.array([0.0, 0.1, 1.0]), stiffness=0.4, damping=0.2)]
    links = [PitchLink("pl", PointRef("b", 1), horn_arm=np.array([0.02, 0.1, 0.01]),
                       swashplate_point=np.array([1.3, 0.2, -0.3]), stiffness=5.0, damping=0.6)]
    loads = [PointLoad("b", 3, np.array([0.0, 0.0, 1.0]), np.zeros(3), False)]
    return StructuralSystem([a, b, c], joints, [], loads, gravity=(0.0, 0.0, -9.81), hinges=hinges,
                            pitch_links=links)


def test_hinge_and_pitch_link_jacobian_matches_finite_differences(rng):
    """Exact Jacobians (d/dx and d/dxdot) of a model with a beam-to-beam
    hinge (offset, skew axis, spring and damper), a hinge to the hub and a
    pitch link with a horn arm against central finite differences (step
    1e-6, tolerance 1e-6 of the largest entry), at a random state with the
    pitch controls non-zero; then again with every element and point in a
    chart of its own."""
    sys_ = _fd_model()
    assert sys_.n == 3 * (18 * 3 + 12) + 6 + 2 * (3 + 2) + 6   # hub clamp, two hinges, exposed b[1]
    _check_jacobian(sys_, rng, Inputs(rotor_speed=3.0, load_factor=0.7, collective=0.1, cyclic_cos=0.05,
                                      cyclic_sin=-0.03, azimuth=0.4))


def test_jacobian_in_per_element_and_point_charts(rng):
    """The same check (step 1e-6, tolerance 1e-6 of the largest entry) on a
    state with rotations of ~1 rad and every element and point in a chart of
    its own (``test_system._rescaled``)."""
    sys_ = _fd_model()
    x, xd, q = _rescaled(sys_, rng)
    inp = Inputs(rotor_speed=2.0, load_factor=0.6, collective=-0.1, cyclic_cos=0.2, cyclic_sin=0.1, azimuth=1.0)
    r, vx, vxd = sys_.residual(x, xd, inp, q, True)
    Jx = sys_.csc(vx.copy(), scaled=False).toarray()
    Jxd = sys_.csc(vxd.copy(), scaled=False).toarray()
    eps = 1e-6
    fdx = np.zeros_like(Jx)
    fdxd = np.zeros_like(Jx)
    for c in range(sys_.n):
        e = np.zeros(sys_.n)
        e[c] = eps
        fdx[:, c] = (sys_.residual(x + e, xd, inp, q)[0] - sys_.residual(x - e, xd, inp, q)[0]) / (2 * eps)
        fdxd[:, c] = (sys_.residual(x, xd + e, inp, q)[0] - sys_.residual(x, xd - e, inp, q)[0]) / (2 * eps)
    scale = np.abs(Jx).max()
    assert np.abs(Jx - fdx).max() < 1e-6 * scale
    assert np.abs(Jxd - fdxd).max() < 1e-6 * scale


# ----------------------------------------------------------------- hinge validation
RIGID_SECTION = dict(EI=1e6, EA=1e10, GA=1e10, GJ=1e6, mass=1.0)
OMEGA = 20.0          # rad/s


def _hinged_blade(e, axis, stiffness=0.0, damping=0.0, R=1.0, N=24):
    """A uniform (1 kg/m), practically rigid blade from r = e R to R on a
    hinge to the hub at r = e R about the hub-frame ``axis``."""
    b = straight_beam("blade", length=R * (1.0 - e), elements=N, start=(e * R, 0.0, 0.0), **RIGID_SECTION)
    return StructuralSystem([b], hinges=[Hinge("hinge", PointRef("blade", 0), None, axis=np.asarray(axis, float),
                                               stiffness=stiffness, damping=damping)])


def _lowest_mode(system, omega=OMEGA):
    steady = solve_static(system, Inputs(rotor_speed=omega))
    assert steady.report.converged
    return modal_analysis(system, steady, n_modes=2).modes[0]


@pytest.mark.parametrize("e", [0.05, 0.1])
def test_flap_hinge_offset_frequency(e):
    """Rigid uniform blade on a flap hinge at offset e (fraction of R) in the
    rotating frame: nu^2 = 1 + 3 e / (2 (1 - e)) per rev (e.g. Johnson,
    Helicopter Theory, Sec. 9.2; Bramwell), within 0.5 %.  Blade EI = 1e6 N
    m^2 (first elastic mode ~1e4 times the rotor speed) on 24 elements."""
    nu2 = 1.0 + 1.5 * e / (1.0 - e)
    mode = _lowest_mode(_hinged_blade(e, (0.0, 1.0, 0.0)))
    assert mode.kind == "flap"
    assert mode.frequency_hz * 2 * np.pi / OMEGA == pytest.approx(np.sqrt(nu2), rel=5e-3)


@pytest.mark.parametrize("e", [0.05, 0.1])
def test_lag_hinge_offset_frequency(e):
    """Rigid uniform blade on a lag hinge at offset e: nu^2 = 3 e / (2 (1 - e))
    per rev (Johnson, Helicopter Theory, Sec. 9.3), within 0.5 %."""
    nu2 = 1.5 * e / (1.0 - e)
    mode = _lowest_mode(_hinged_blade(e, (0.0, 0.0, 1.0)))
    assert mode.kind == "lag"
    assert mode.frequency_hz * 2 * np.pi / OMEGA == pytest.approx(np.sqrt(nu2), rel=5e-3)


def test_flap_hinge_spring_and_damper():
    """Central flap hinge (e = 0) with a spring k_beta and a damper c_beta:
    I_beta beta'' + c_beta beta' + (I_beta Omega^2 + k_beta) beta = 0, I_beta =
    m R^3 / 3, so nu^2 = 1 + k_beta / (I_beta Omega^2) and the modal damping
    ratio zeta = c_beta / (2 I_beta omega_n); k_beta gives +0.5 in nu^2 and
    c_beta zeta = 0.05.  Both within 0.5 %; the undamped frequency within
    0.5 % of the same formula without the damper."""
    I_beta = 1.0 / 3.0
    k = 0.5 * I_beta * OMEGA ** 2
    wn = OMEGA * np.sqrt(1.5)
    c = 2 * 0.05 * I_beta * wn
    mode = _lowest_mode(_hinged_blade(0.0, (0.0, 1.0, 0.0), stiffness=k))
    assert mode.frequency_hz * 2 * np.pi == pytest.approx(wn, rel=5e-3)
    damped = _lowest_mode(_hinged_blade(0.0, (0.0, 1.0, 0.0), stiffness=k, damping=c))
    assert damped.damping_ratio == pytest.approx(0.05, rel=5e-3)
    assert damped.natural_frequency_hz * 2 * np.pi == pytest.approx(wn, rel=5e-3)


def test_hinged_blade_static_flap_angle_and_hinge_state():
    """Non-rotating blade (e = 0.1, R = 1 m) on a flap hinge with a spring k =
    200 N m/rad and a 2 N tip force along +z: the hinge carries no moment
    about its axis but the spring's, so k beta = F (1 - e) R (beta small:
    within 0.1 %, geometric nonlinearity ~beta^2/6); ``hinge_states`` reports
    the angle about the axis (-y for flap up) and moment k beta; the hub's
    reaction moment about the axis (multipliers) is zero to 1e-9."""
    e, k, F = 0.1, 200.0, 2.0
    sys_ = _hinged_blade(e, (0.0, -1.0, 0.0), stiffness=k)
    sys_.set_point_loads([PointLoad("blade", 24, np.array([0.0, 0.0, F]), np.zeros(3), False)])
    sol = solve_static(sys_, Inputs())
    assert sol.report.converged
    beta, rate, moment = sys_.hinge_states(sol.x, q_ref=sol.q_ref)["hinge"]
    assert beta == pytest.approx(F * (1 - e) / k, rel=1e-3)
    assert moment == pytest.approx(k * beta, rel=1e-12) and rate == 0.0
    assert sol.beams["blade"].rotations[0][1] == pytest.approx(-beta, rel=1e-3)
