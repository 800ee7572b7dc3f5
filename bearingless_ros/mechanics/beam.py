"""One beam of a model: meshed reference line, sections and distributed loads."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Mesh, ReferenceLine, mesh_reference_line
from .section import Section

__all__ = ["Beam", "PointRef", "PointLoad", "DistributedLoad"]


@dataclass(frozen=True)
class PointRef:
    """Point ``point`` (0..N) of beam ``beam``."""

    beam: str
    point: int

    def __str__(self) -> str:
        return f"{self.beam}[{self.point}]"


@dataclass(frozen=True)
class DistributedLoad:
    """Uniform load per unit length on the elements whose centre lies in
    ``[s_start, s_end]`` (m).  Dead loads are in hub-frame *a* components,
    follower loads in deformed section-frame *B* components.

    ``force`` in N/m, ``moment`` in N m/m.
    """

    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    follower: bool = False
    s_start: float = 0.0
    s_end: float = np.inf


@dataclass(frozen=True)
class PointLoad:
    """Concentrated load at point ``point`` (0..N) of beam ``beam``.

    Dead: ``force`` (N) and ``moment`` (N m) in hub-frame *a* components.
    Follower: in the deformed section frame *B* of that point, so the load
    turns with the section (docs/theory.md (T19): ``F* = C^T C^{ab} F_follower``).
    """

    beam: str
    point: int
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    follower: bool = False


@dataclass
class Beam:
    """A geometrically exact beam (N elements, N + 1 points).

    Parameters
    ----------
    name : unique name (``blade``, ``flexbeam_1``, ``torque_tube``, ...)
    line : reference line with pretwist
    elements : element count (total, or one per segment)
    sections : either one Section (uniform) or a list of ``(s, Section)``
        stations; element properties are interpolated linearly in ``s`` at
        the element centres (constant beyond the first/last station).
    distributed_loads : loads per unit length on ranges of the beam
    damping : structural (stiffness-proportional, Kelvin-Voigt) damping
        coefficient ``mu`` (s): a scalar for all six strain components or a
        6-vector per component (gamma_1, gamma_2, gamma_3, kappa_1, kappa_2,
        kappa_3), BeamDyn's ``mu``; 0 = undamped (docs/theory.md (T32)).  A uniform
        beam's mode of circular frequency omega then has damping ratio
        ``zeta = mu omega / 2``.
    """

    name: str
    line: ReferenceLine
    elements: int | list[int]
    sections: Section | list[tuple[float, Section]]
    distributed_loads: list[DistributedLoad] = field(default_factory=list)
    damping: float | np.ndarray = 0.0
    mesh: Mesh = field(init=False)

    def __post_init__(self) -> None:
        self.mesh = mesh_reference_line(self.line, self.elements)
        mu = np.asarray(self.damping, dtype=float)
        if mu.shape not in ((), (6,)):
            raise ValueError(f"beam '{self.name}': damping must be a number or 6 numbers (s), got shape {mu.shape}")
        if not np.all(np.isfinite(mu)) or np.any(mu < 0):
            raise ValueError(f"beam '{self.name}': damping must be finite and >= 0 s, got {self.damping!r}")

    def element_damping(self) -> np.ndarray:
        """Structural damping ``mu`` (s) per element and strain component, (N, 6)."""
        mu = np.broadcast_to(np.asarray(self.damping, dtype=float), (6,))
        return np.repeat(mu[None], self.n_elements, axis=0)

    @property
    def n_elements(self) -> int:
        return self.mesh.n_elements

    @property
    def n_points(self) -> int:
        return self.mesh.n_elements + 1

    @property
    def length(self) -> float:
        """Arc length (m)."""
        return float(self.line.length)

    def element_sections(self) -> tuple[np.ndarray, np.ndarray]:
        """Compliance and mass per element, each (N, 6, 6)."""
        if isinstance(self.sections, Section):
            n = self.n_elements
            return (np.repeat(self.sections.compliance[None], n, axis=0),
                    np.repeat(self.sections.mass[None], n, axis=0))
        stations = sorted(self.sections, key=lambda t: t[0])
        s_st = np.array([t[0] for t in stations])
        comp = np.empty((self.n_elements, 6, 6))
        mass = np.empty((self.n_elements, 6, 6))
        for i, sc in enumerate(self.mesh.s_centres):
            k = int(np.searchsorted(s_st, sc, side="right"))
            if k == 0:
                sec = stations[0][1]
            elif k == len(stations):
                sec = stations[-1][1]
            else:
                (s0, a), (s1, b) = stations[k - 1], stations[k]
                sec = a.interpolate(b, (sc - s0) / (s1 - s0))
            comp[i] = sec.compliance
            mass[i] = sec.mass
        return comp, mass

    def distributed_load_arrays(self) -> tuple[np.ndarray, ...]:
        """Per-element (N, 3) arrays: dead force, dead moment, follower force,
        follower moment (per unit length)."""
        n = self.n_elements
        out = [np.zeros((n, 3)) for _ in range(4)]
        sc = self.mesh.s_centres
        for load in self.distributed_loads:
            sel = (sc >= load.s_start) & (sc <= load.s_end)
            k = 2 if load.follower else 0
            out[k][sel] += np.asarray(load.force, dtype=float)
            out[k + 1][sel] += np.asarray(load.moment, dtype=float)
        return tuple(out)

    def point_at(self, s: float, tol: float = 1e-9) -> int:
        """Index of the mesh point at arc length ``s`` (m); ``ValueError`` if
        no point lies there (the message lists the nearest points)."""
        d = np.abs(self.mesh.s_points - s)
        j = int(np.argmin(d))
        if d[j] > tol * max(1.0, self.length):
            near = ", ".join(f"{v:.6g}" for v in self.mesh.s_points[max(0, j - 1):j + 2])
            raise ValueError(f"beam '{self.name}' has no mesh point at s = {s:g} m "
                             f"(nearest points at s = {near} m)")
        return j
