"""Shared helpers for the tests: paths and small model builders with SI inputs.

Test files import these as ``from testkit import ...``: pytest.ini puts the
test folders on the import path (``pythonpath``), so nothing here depends on
where a test file sits or on the working directory.  Paths are taken from
this file, which stays at the top of ``test/``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bearingless_ros.mechanics.beam import Beam, PointLoad
from bearingless_ros.mechanics.connections import Joint, PointRef
from bearingless_ros.mechanics.geometry import Polyline
from bearingless_ros.mechanics.section import diagonal_section
from bearingless_ros.mechanics.system import StructuralSystem

TEST_DIR = Path(__file__).resolve().parent
ROOT = TEST_DIR.parent
DATA = TEST_DIR / "data"

RIGID = 1e12

# The test being run (a pytest item), set by conftest.py before its setup:
# lets a helper insist on the marker its kind of test must carry.
current_test = None


def require_marker(marker: str, what: str) -> None:
    """Fail the running test unless it (or its module) carries ``marker``:
    a helper that needs ROS calls this, so ``-m "not ros"`` never starts a
    node (``what`` says what the test was about to do)."""
    item = current_test
    if item is not None and item.get_closest_marker(marker) is None:
        raise RuntimeError(f"{item.nodeid} {what}: mark it `{marker}` "
                           f"(pytestmark = pytest.mark.{marker} or @pytest.mark.{marker})")


def straight_beam(name="beam", length=1.0, elements=20, EI=1.0, EA=RIGID, GA=RIGID, GJ=1.0,
                  EI_lag=None, start=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0), mass=0.0, **kw):
    """Straight beam from ``start`` along ``direction`` with an isotropic section."""
    p0 = np.asarray(start, dtype=float)
    p1 = p0 + length * np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    sec = diagonal_section(EA=EA, GJ=GJ, EI_flap=EI, EI_lag=EI if EI_lag is None else EI_lag,
                           GA2=GA, GA3=GA, mass_per_length=mass, i22=kw.pop("i22", 0.0),
                           i33=kw.pop("i33", 0.0))
    return Beam(name, Polyline(keypoints=np.array([p0, p1]), **kw), elements, sec)


def cantilever(beam, tip_force=(0, 0, 0), tip_moment=(0, 0, 0), follower=False, dist=None):
    """System: ``beam`` clamped at its start, loaded at its end."""
    loads = [PointLoad(beam.name, beam.n_elements, np.asarray(tip_force, float),
                       np.asarray(tip_moment, float), follower)]
    if dist is not None:
        beam.distributed_loads.append(dist)
    return StructuralSystem([beam], [Joint(f"hub/{beam.name}", PointRef(beam.name, 0))], [], loads)


def without_air(cfg):
    """A loaded model file (``ModelConfig``) with its built-in aerodynamics
    switched off (``aerodynamics: {enabled: false}``): for tests of other
    physics whose references predate the shipped files' air blocks."""
    if cfg.data.get("aerodynamics") is not None:
        cfg.data["aerodynamics"]["enabled"] = False
    return cfg


def assert_jacobians_match_fd(system, x, xd, inputs, q, eps: float = 1e-6, tol: float = 1e-6) -> None:
    """The exact Jacobians d r / d x and d r / d xdot of ``system.residual``
    at ``(x, xd, inputs, q)`` equal central finite differences (step
    ``eps``) to ``tol`` of the largest entry of d r / d x."""
    _, vx, vxd = system.residual(x, xd, inputs, q, True)
    Jx = system.csc(vx.copy(), scaled=False).toarray()
    Jxd = system.csc(vxd.copy(), scaled=False).toarray()
    fdx = np.zeros_like(Jx)
    fdxd = np.zeros_like(Jx)
    for c in range(system.n):
        e = np.zeros(system.n)
        e[c] = eps
        fdx[:, c] = (system.residual(x + e, xd, inputs, q)[0] - system.residual(x - e, xd, inputs, q)[0]) / (2 * eps)
        fdxd[:, c] = (system.residual(x, xd + e, inputs, q)[0] - system.residual(x, xd - e, inputs, q)[0]) / (2 * eps)
    scale = np.abs(Jx).max()
    assert np.abs(Jx - fdx).max() < tol * scale
    assert np.abs(Jxd - fdxd).max() < tol * scale
