"""Cross-section properties: 6x6 compliance and 6x6 mass per unit length.

Section frame *b*: ``e1`` along the beam reference line, ``e2`` in-plane (lag
direction for a blade), ``e3`` out of plane (flap direction).  Strains and
stress resultants are ordered ``(gamma_11, 2 gamma_12, 2 gamma_13, kappa_1,
kappa_2, kappa_3)`` and ``(F1, F2, F3, M1, M2, M3)``; the constitutive law is
``(gamma, kappa) = S (F, M)`` (docs/theory.md (T5)).  Bending about ``e2`` (curvature ``kappa_2``) deflects the beam along
``e3``: that is the *flap* stiffness; bending about ``e3`` is *lag*.

The mass matrix relates velocities to momenta, ``(P, H) = M (V, Omega)``, with
``M = [[mu I, -mu xi~], [mu xi~, I_s]]`` (``xi`` = centre-of-mass offset in the
section, ``I_s`` = sectional inertia per unit length about the reference line).

Units: N, N m^2 (stiffness), kg/m, kg m (inertia per unit length), m.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Section", "diagonal_section"]


@dataclass(frozen=True)
class Section:
    """Sectional properties of a beam station.

    Attributes
    ----------
    compliance : (6, 6) ndarray
        ``S``, inverse of the 6x6 stiffness; zero rows/columns mean rigid
        (e.g. inextensible, shear-rigid).
    mass : (6, 6) ndarray
        Sectional mass matrix per unit length.
    """

    compliance: np.ndarray
    mass: np.ndarray

    def __post_init__(self) -> None:
        s = np.asarray(self.compliance, dtype=float).reshape(6, 6)
        m = np.asarray(self.mass, dtype=float).reshape(6, 6)
        object.__setattr__(self, "compliance", s)
        object.__setattr__(self, "mass", m)

    @classmethod
    def from_stiffness(cls, stiffness: np.ndarray, mass: np.ndarray | None = None) -> "Section":
        """Section from a full symmetric positive-definite 6x6 stiffness."""
        k = np.asarray(stiffness, dtype=float).reshape(6, 6)
        return cls(np.linalg.inv(k), np.zeros((6, 6)) if mass is None else mass)

    @property
    def mass_per_length(self) -> float:
        """``mu`` (kg/m)."""
        return float(self.mass[0, 0])

    @property
    def first_mass_moment(self) -> np.ndarray:
        """``mu xi`` (kg), from ``M[0:3, 3:6] = -mu xi~``, shape (3,)."""
        m12 = self.mass[0:3, 3:6]
        return np.array([m12[1, 2], m12[2, 0], m12[0, 1]])

    def interpolate(self, other: "Section", t: float) -> "Section":
        """Section a fraction ``t`` in [0, 1] of the way to ``other``.

        Stiffness and mass are interpolated linearly (the way sectional data
        are tabulated); where a section is rigid in some mode (singular
        compliance) the compliance is interpolated instead.
        """
        mass = (1 - t) * self.mass + t * other.mass
        try:
            ka = np.linalg.inv(self.compliance)
            kb = np.linalg.inv(other.compliance)
        except np.linalg.LinAlgError:
            return Section((1 - t) * self.compliance + t * other.compliance, mass)
        if np.linalg.cond(self.compliance) > 1e14 or np.linalg.cond(other.compliance) > 1e14:
            return Section((1 - t) * self.compliance + t * other.compliance, mass)
        return Section(np.linalg.inv((1 - t) * ka + t * kb), mass)


def _inverse_or_rigid(value: float | None) -> float:
    return 0.0 if value is None or np.isinf(value) else 1.0 / value


def diagonal_section(
    EA: float,
    GJ: float,
    EI_flap: float,
    EI_lag: float,
    GA2: float | None = None,
    GA3: float | None = None,
    mass_per_length: float = 0.0,
    i11: float | None = None,
    i22: float = 0.0,
    i33: float = 0.0,
    mass_offset: tuple[float, float] = (0.0, 0.0),
) -> Section:
    """Section from the diagonal shorthand.

    Parameters
    ----------
    EA, GJ, EI_flap, EI_lag : float
        Axial (N), torsional (N m^2), flap (about e2) and lag (about e3)
        bending stiffness (N m^2).
    GA2, GA3 : float or None
        Shear stiffness (N); ``None`` or ``inf`` = shear-rigid.
    mass_per_length : float
        ``mu`` (kg/m).
    i11, i22, i33 : float
        Mass moments of inertia per unit length about e1 (polar), e2, e3
        (kg m); ``i11`` defaults to ``i22 + i33``.
    mass_offset : (float, float)
        Centre-of-mass offset ``(xi2, xi3)`` from the reference line (m).
    """
    s = np.diag([
        _inverse_or_rigid(EA),
        _inverse_or_rigid(GA2),
        _inverse_or_rigid(GA3),
        _inverse_or_rigid(GJ),
        _inverse_or_rigid(EI_flap),
        _inverse_or_rigid(EI_lag),
    ])
    mu = float(mass_per_length)
    xi = np.array([0.0, mass_offset[0], mass_offset[1]])
    xk = np.array([[0.0, -xi[2], xi[1]], [xi[2], 0.0, -xi[0]], [-xi[1], xi[0], 0.0]])
    m = np.zeros((6, 6))
    m[0:3, 0:3] = mu * np.eye(3)
    m[0:3, 3:6] = -mu * xk
    m[3:6, 0:3] = mu * xk
    i_polar = (i22 + i33) if i11 is None else i11
    m[3:6, 3:6] = np.diag([i_polar, i22, i33])
    return Section(s, m)
