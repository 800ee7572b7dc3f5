"""Result arrays of a state (analyses/results.py ``beam_results``).

``beam_results`` computes every beam's arrays in one compiled pass; these
tests hold it to the definitions, evaluated here point by point with the
rotation functions of mechanics/rotations.py (formulation F1: the deformed
section frame of a point or element is ``A = R0 R(theta) C^ab``, its
orientation the quaternion of A, its rotation the principal rotation vector
(angle <= pi) of ``q0 q(theta)``, element loads in frame a are ``A F``,
``A M``) at random states and random charts, so that large rotations and
every chart row are exercised.  Tolerance 1e-13 relative (round-off).
"""
from __future__ import annotations

import numpy as np
import pytest

from bearingless_ros.analyses.results import beam_results, beam_results_and_states
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.rotations import (
    matrix_to_quaternion,
    quaternion_multiply,
    quaternion_to_matrix,
    wm_to_quaternion,
)

from testkit import ROOT

TOL = 1e-13


def _rotation_vector(q):
    """Principal rotation vector (angle <= pi) of a unit quaternion."""
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    return 2.0 * q[1:] if s < 1e-15 else 2.0 * np.arctan2(s, q[0]) / s * q[1:]


def _close(a, b, what):
    scale = max(float(np.abs(b).max(initial=0.0)), 1.0)
    err = float(np.abs(np.asarray(a) - np.asarray(b)).max(initial=0.0)) / scale
    assert err <= TOL, f"{what}: error {err:.2e} (relative to {scale:.3g})"


def _random_state(system, rng):
    """A random state (rotation parameters up to ~2 rad, loads of kN) and one
    random chart per chart row (points that must share one, share it)."""
    x = rng.normal(scale=1.0, size=system.n)
    x[system.rotation_columns().ravel()] = rng.uniform(-1.5, 1.5, size=system.rotation_columns().size)
    q = rng.normal(size=(system.n_charts, 4))
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return x * 1.0, np.ascontiguousarray(q[system.charts.rep])


@pytest.mark.parametrize("config", ["bo105_bmr.yaml", "three_beam.yaml"])
def test_beam_results_equal_their_definitions(config):
    """Points X + u, displacements u, orientations (as matrices: the
    quaternion sign is free), rotation vectors, element loads in frames B and
    a, stations: each equal to its definition evaluated per point/element
    from ``point_states`` and the element unknowns, for three random states
    and charts; and seen from azimuth psi every hub-frame vector is Rz(psi)
    times the blade-frame one, every orientation Rz(psi) times it."""
    system, _, _ = build_system(load_config(ROOT / "config" / config))
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, q_ref = _random_state(system, rng)
        res = beam_results(system, x, q_ref)
        states = system.point_states(x, q_ref)
        charts = system.full_chart(q_ref)
        for lay in system.layouts:
            b = lay.beam
            r = res[b.name]
            u, th = states[b.name]
            erows, prows = system.chart_rows(b.name)
            _close(r.s, b.mesh.s_points, "s")
            _close(r.s_elements, b.mesh.s_centres, "s_elements")
            _close(r.displacements, u, "displacements")
            _close(r.points, b.mesh.x_points + u, "points")
            for j in range(b.n_points):
                q = quaternion_multiply(charts[prows[j]], wm_to_quaternion(th[j]))
                A = quaternion_to_matrix(q) @ b.mesh.point_frames[j]
                _close(quaternion_to_matrix(r.orientations[j]), A, f"{b.name} orientation {j}")
                assert abs(np.linalg.norm(r.orientations[j]) - 1.0) < 1e-14
                assert r.orientations[j][0] >= 0.0               # w >= 0 in the blade frame
                _close(r.rotations[j], _rotation_vector(q), f"{b.name} rotation {j}")
            xe = x[lay.elem_cols]
            for e in range(b.n_elements):
                q = quaternion_multiply(charts[erows[e]], wm_to_quaternion(xe[e, 3:6]))
                A = quaternion_to_matrix(q) @ b.mesh.frames[e]
                _close(r.forces[e], xe[e, 6:9], "forces")
                _close(r.moments[e], xe[e, 9:12], "moments")
                _close(r.forces_hub[e], A @ xe[e, 6:9], f"{b.name} forces_hub {e}")
                _close(r.moments_hub[e], A @ xe[e, 9:12], f"{b.name} moments_hub {e}")
        psi = rng.uniform(0.0, 2.0 * np.pi)
        c, s = np.cos(psi), np.sin(psi)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        hub = beam_results(system, x, q_ref, azimuth=psi)
        for name, r in res.items():
            h = hub[name]
            for f in ("points", "displacements", "rotations", "forces_hub", "moments_hub"):
                _close(getattr(h, f), getattr(r, f) @ Rz.T, f"{name}.{f} at psi")
            for f in ("forces", "moments", "s", "s_elements"):
                _close(getattr(h, f), getattr(r, f), f"{name}.{f} at psi")
            for j in range(len(r.s)):
                _close(quaternion_to_matrix(h.orientations[j]), Rz @ quaternion_to_matrix(r.orientations[j]),
                       f"{name} orientation {j} at psi")


@pytest.mark.parametrize("psi", [0.0, 2.0])
def test_point_states_of_the_one_pass_are_those_of_the_system(psi):
    """``beam_results_and_states`` (the runtime's snapshot: one compiled pass
    for the results and the connection loads' point states): its results are
    ``beam_results`` and its point states ``system.point_states`` of the same
    state, bit for bit (the same extrapolation of the same element rows), in
    the blade frame at any azimuth, in arrays of their own."""
    system, _, _ = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    x, q_ref = _random_state(system, np.random.default_rng(11))
    res = system.element_values(x, q_ref=q_ref)
    beams, states = beam_results_and_states(system, x, q_ref, azimuth=psi, res=res)
    want = system.point_states(x, q_ref, res=res)
    alone = beam_results(system, x, q_ref, azimuth=psi, res=res)
    assert list(states) == list(want) == list(beams)
    for name, (u, th) in want.items():
        assert np.array_equal(states[name][0], u) and np.array_equal(states[name][1], th), name
        for f in ("points", "displacements", "rotations", "orientations", "forces", "moments", "forces_hub",
                  "moments_hub", "s", "s_elements"):
            assert np.array_equal(getattr(beams[name], f), getattr(alone[name], f)), (name, f)
        assert not np.shares_memory(states[name][0], beams[name].displacements)


def test_orientation_quaternions_are_those_of_the_frames():
    """The orientation of the undeformed blade frame (x = 0, one identity
    chart) is the quaternion of its section frame C^ab, w >= 0
    (``matrix_to_quaternion``), exactly."""
    system, _, _ = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    r = beam_results(system, system.zero_state(), np.array([1.0, 0.0, 0.0, 0.0]))
    for lay in system.layouts:
        for j, C in enumerate(lay.beam.mesh.point_frames):
            assert np.allclose(r[lay.beam.name].orientations[j], matrix_to_quaternion(C), atol=1e-15, rtol=0)
