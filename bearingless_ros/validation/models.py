"""The small models of the validation cases, built with the mechanics API in SI units.

"Rigid" sections are 1e12 N in tension and shear unless stated (inextensible, shear-rigid), so that
the references of Euler–Bernoulli theory and of rigid-blade rotor dynamics apply.
"""
from __future__ import annotations

import numpy as np

from ..mechanics.aerodynamics import AeroBeam, Aerodynamics, Airfoil
from ..mechanics.beam import Beam, PointLoad
from ..mechanics.connections import Hinge, Joint, PointRef
from ..mechanics.geometry import Polyline
from ..mechanics.section import diagonal_section
from ..mechanics.system import StructuralSystem

__all__ = ["RIGID", "straight_beam", "cantilever", "hinged_blade", "rotor_air", "AIR"]

RIGID = 1e12

# the hover blade of the aerodynamic cases: radius R (m), chord (m), lift slope (1/rad), c_d0,
# rotor speed (rad/s), mass per length (kg/m), air density (kg/m^3), blades
AIR = dict(R=5.0, chord=0.3, slope=5.73, cd0=0.01, omega=40.0, mass=10.0, rho=1.225, blades=4)
STIFF = dict(EI=1e9, EA=1e12, GA=1e12, GJ=1e9)          # first bending mode ~500/rev at 40 rad/s


def straight_beam(name="beam", length=1.0, elements=20, EI=1.0, EA=RIGID, GA=RIGID, GJ=1.0, EI_lag=None,
                  start=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0), mass=0.0, i22=0.0, i33=0.0) -> Beam:
    """A straight uniform beam from ``start`` (m) along ``direction``: flap ``EI``, lag ``EI_lag``
    (default ``EI``), N m^2; ``EA``, ``GA`` N; ``GJ`` N m^2; ``mass`` kg/m."""
    p0 = np.asarray(start, dtype=float)
    p1 = p0 + length * np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    sec = diagonal_section(EA=EA, GJ=GJ, EI_flap=EI, EI_lag=EI if EI_lag is None else EI_lag, GA2=GA, GA3=GA,
                           mass_per_length=mass, i22=i22, i33=i33)
    return Beam(name, Polyline(keypoints=np.array([p0, p1])), elements, sec)


def cantilever(beam: Beam, tip_force=(0.0, 0.0, 0.0), tip_moment=(0.0, 0.0, 0.0)) -> StructuralSystem:
    """``beam`` clamped to the hub at its start, a dead load (N, N m) at its end."""
    load = PointLoad(beam.name, beam.n_elements, np.asarray(tip_force, float), np.asarray(tip_moment, float), False)
    return StructuralSystem([beam], [Joint(f"hub/{beam.name}", PointRef(beam.name, 0), role="hub")], [], [load])


def rotor_air(theta: float, cd0: float | None = None, inflow: str = "momentum", ac_offset: float = 0.0,
              moments: str = "none") -> Aerodynamics:
    """Air on the whole hover blade at pitch ``theta`` (rad), linear lift (stall at 1.5 rad: never
    reached, as the small-angle references assume)."""
    a = AIR
    cd = a["cd0"] if cd0 is None else cd0
    beam = AeroBeam("blade", (0.0, a["R"]), (a["chord"], a["chord"]), (theta, theta), (ac_offset, ac_offset),
                    Airfoil(a["slope"], 0.0, cd, 0.0, 1.5))
    kw = {"inflow_moments": moments} if inflow == "pitt_peters" else {}
    return Aerodynamics(a["rho"], (beam,), inflow=inflow, blades=a["blades"], **kw)


def hinged_blade(aero: Aerodynamics | None = None, e: float = 0.0, axis=(0.0, 1.0, 0.0), length: float | None = None,
                 elements: int = 20, mass: float | None = None, section: dict | None = None) -> StructuralSystem:
    """A practically rigid uniform blade from r = e R to R on a hinge to the hub at r = e R about
    the hub-frame ``axis``, optionally with air ``aero``."""
    R = AIR["R"] if length is None else length
    sec = dict(STIFF if section is None else section)
    b = straight_beam("blade", length=R * (1.0 - e), elements=elements, start=(e * R, 0.0, 0.0),
                      mass=AIR["mass"] if mass is None else mass, **sec)
    hinge = Hinge("hinge", PointRef("blade", 0), None, axis=np.asarray(axis, float))
    return StructuralSystem([b], hinges=[hinge], aerodynamics=aero)


def clamped_blade(aero: Aerodynamics, elements: int = 20) -> StructuralSystem:
    """The stiff hover blade clamped at the hub, with air ``aero``."""
    b = straight_beam("blade", length=AIR["R"], elements=elements, mass=AIR["mass"], **STIFF)
    return StructuralSystem([b], [Joint("hub/blade", PointRef("blade", 0), role="hub")], aerodynamics=aero)


def lock_number() -> float:
    """gamma = rho a c R^4 / I_beta, I_beta = m R^3 / 3 (uniform blade hinged on the axis)."""
    a = AIR
    return a["rho"] * a["slope"] * a["chord"] * a["R"] ** 4 / (a["mass"] * a["R"] ** 3 / 3.0)
