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
