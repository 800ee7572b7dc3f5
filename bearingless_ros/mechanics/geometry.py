"""Beam reference lines (straight segments or circular arcs) with pretwist.

A reference line is parametrised by its arc length ``s`` (m) from the beam's
start point.  It gives, in hub-frame *a* components,

* ``position(s)`` — the undeformed reference-line point, shape (n, 3);
* ``frame(s)`` — the undeformed section frame ``C^{ab}(s)``, shape (n, 3, 3),
  whose columns are ``e1`` (tangent), ``e2``, ``e3``.

The section axes without twist are fixed by a reference direction for ``e3``
(``normal``, default hub ``z``): ``e3`` is its component normal to the tangent
and ``e2 = e3 x e1``.  A blade along hub ``x`` therefore has ``b = a``: ``e2``
in-plane (lag), ``e3`` up (flap).  Pretwist ``twist(s)`` (rad, right-handed
about ``e1``) rotates ``e2, e3`` about the tangent; it is interpolated linearly
in ``s`` between the given stations.

Initial curvature and twist enter the element equations only through
``C^{ab}`` at the element centres (docs/theory.md (T10) -
(T16)), so curved and twisted
beams need nothing else.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ReferenceLine", "Polyline", "Arc", "Mesh", "mesh_reference_line"]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _base_frame(tangent: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Columns (e1, e2, e3) for a tangent and an e3 reference direction."""
    e1 = _unit(tangent)
    e3 = normal - np.dot(normal, e1) * e1
    n3 = np.linalg.norm(e3)
    if n3 < 1e-8:
        raise ValueError("the e3 reference direction is parallel to the beam axis")
    e3 = e3 / n3
    e2 = np.cross(e3, e1)
    return np.column_stack([e1, e2, e3])


def _twist_matrices(angles: np.ndarray) -> np.ndarray:
    """Rotations about e1 by ``angles`` (rad), shape (n, 3, 3)."""
    c, s = np.cos(angles), np.sin(angles)
    out = np.zeros((len(angles), 3, 3))
    out[:, 0, 0] = 1.0
    out[:, 1, 1] = c
    out[:, 1, 2] = -s
    out[:, 2, 1] = s
    out[:, 2, 2] = c
    return out


@dataclass(frozen=True)
class ReferenceLine(ABC):
    """Base class: a curve with section frames and a pretwist law."""

    twist_stations: np.ndarray = field(default_factory=lambda: np.zeros(1))
    twist_angles: np.ndarray = field(default_factory=lambda: np.zeros(1))

    @property
    @abstractmethod
    def length(self) -> float:
        """Arc length of the whole line (m)."""

    @abstractmethod
    def position(self, s: np.ndarray) -> np.ndarray:
        """Undeformed points (n, 3) at arc lengths ``s`` (m)."""

    @abstractmethod
    def _untwisted_frame(self, s: np.ndarray, side: int) -> np.ndarray:
        """Section frames (n, 3, 3) before pretwist."""

    def breakpoints(self) -> np.ndarray:
        """Arc lengths where the mesh must have a point (segment ends)."""
        return np.array([0.0, self.length])

    def twist(self, s: np.ndarray) -> np.ndarray:
        """Pretwist (rad) at arc lengths ``s``."""
        return np.interp(s, self.twist_stations, self.twist_angles)

    def frame(self, s: np.ndarray, side: int = 1) -> np.ndarray:
        """Section frames ``C^{ab}`` (n, 3, 3) including pretwist."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return self._untwisted_frame(s, side) @ _twist_matrices(self.twist(s))


@dataclass(frozen=True)
class Polyline(ReferenceLine):
    """Straight segments between keypoints ``(k, 3)`` (m)."""

    keypoints: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "keypoints", np.asarray(self.keypoints, dtype=float))
        object.__setattr__(self, "normal", np.asarray(self.normal, dtype=float))

    @property
    def _segment_lengths(self) -> np.ndarray:
        return np.linalg.norm(np.diff(self.keypoints, axis=0), axis=1)

    @property
    def length(self) -> float:
        return float(self._segment_lengths.sum())

    def breakpoints(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self._segment_lengths)])

    def _segment_of(self, s: np.ndarray, side: int) -> np.ndarray:
        bp = self.breakpoints()
        # side=+1: a point on a kink belongs to the outgoing segment (its frame);
        # side=-1: to the incoming one.
        idx = np.searchsorted(bp, s, side="right" if side > 0 else "left") - 1
        return np.clip(idx, 0, len(bp) - 2)

    def position(self, s: np.ndarray) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        bp = self.breakpoints()
        seg = self._segment_of(s, 1)
        d = np.diff(self.keypoints, axis=0) / self._segment_lengths[:, None]
        return self.keypoints[seg] + (s - bp[seg])[:, None] * d[seg]

    def _untwisted_frame(self, s: np.ndarray, side: int) -> np.ndarray:
        seg = self._segment_of(s, side)
        d = np.diff(self.keypoints, axis=0)
        frames = np.array([_base_frame(t, self.normal) for t in d])
        return frames[seg]


@dataclass(frozen=True)
class Arc(ReferenceLine):
    """Circular arc from ``start`` with initial ``tangent``, turning about ``axis``.

    The arc turns right-handedly about ``axis`` (which must be normal to the
    tangent) through ``angle`` (rad) on a circle of ``radius`` (m).
    """

    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tangent: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    radius: float = 1.0
    angle: float = 0.5
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        t = _unit(np.asarray(self.tangent, dtype=float))
        n = _unit(np.asarray(self.axis, dtype=float))
        if abs(np.dot(t, n)) > 1e-8:
            raise ValueError("the arc axis must be normal to its initial tangent")
        object.__setattr__(self, "tangent", t)
        object.__setattr__(self, "axis", n)
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float))
        object.__setattr__(self, "normal", np.asarray(self.normal, dtype=float))

    @property
    def length(self) -> float:
        return float(self.radius * self.angle)

    def _turn(self, s: np.ndarray) -> np.ndarray:
        """Rotations about ``axis`` by ``s / radius``, shape (n, 3, 3)."""
        a = s / self.radius
        n = self.axis
        nk = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
        c, si = np.cos(a), np.sin(a)
        return (np.eye(3)[None] + si[:, None, None] * nk[None]
                + (1.0 - c)[:, None, None] * (nk @ nk)[None])

    def position(self, s: np.ndarray) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        inward = np.cross(self.axis, self.tangent)
        centre = self.start + self.radius * inward
        return centre[None] + self._turn(s) @ (-self.radius * inward)

    def _untwisted_frame(self, s: np.ndarray, side: int) -> np.ndarray:
        return self._turn(s) @ _base_frame(self.tangent, self.normal)[None]


@dataclass(frozen=True)
class Mesh:
    """Discretised reference line of one beam (N elements, N+1 points).

    Attributes
    ----------
    s_points : (N+1,) arc length of the element end points (m)
    s_centres : (N,) arc length of the element centres (m)
    lengths : (N,) element lengths ``Delta L`` (m): the chord between the
        element's end points (equal to the arc length on straight segments)
    x_points : (N+1, 3) undeformed point positions in *a* (m)
    x_centres : (N, 3) undeformed element-centre positions in *a* (m)
    frames : (N, 3, 3) ``C^{ab}`` at the element centres
    point_frames : (N+1, 3, 3) ``C^{ab}`` at the points
    """

    s_points: np.ndarray
    s_centres: np.ndarray
    lengths: np.ndarray
    x_points: np.ndarray
    x_centres: np.ndarray
    frames: np.ndarray
    point_frames: np.ndarray

    @property
    def n_elements(self) -> int:
        return len(self.lengths)


def mesh_reference_line(line: ReferenceLine, elements: int | list[int]) -> Mesh:
    """Uniform elements on each segment of ``line``.

    ``elements`` is either a total count (spread over segments in proportion to
    their length, at least one each) or one count per segment.
    """
    bp = line.breakpoints()
    seg_len = np.diff(bp)
    if isinstance(elements, (int, np.integer)):
        if len(seg_len) == 1:
            counts = [int(elements)]
        else:
            counts = [max(1, int(round(elements * L / line.length))) for L in seg_len]
    else:
        counts = [int(c) for c in elements]
        if len(counts) != len(seg_len):
            raise ValueError(f"{len(counts)} element counts for {len(seg_len)} segments")
    pts = [np.array([0.0])]
    for a, b, n in zip(bp[:-1], bp[1:], counts):
        pts.append(np.linspace(a, b, n + 1)[1:])
    s_pts = np.concatenate(pts)
    s_c = 0.5 * (s_pts[:-1] + s_pts[1:])
    frames = line.frame(s_c)
    pf = np.concatenate([line.frame(s_pts[:-1], side=1), line.frame(s_pts[-1:], side=-1)])
    x_pts = line.position(s_pts)
    # Elements are straight between their end points: Delta L is the chord,
    # and the centre tangent must lie along it (true for segments and for
    # circular arcs).  Then the discrete reference geometry closes exactly
    # (x_{j+1} - x_j = Delta L C^{ab} e1), so discrete equilibrium of
    # moments holds to round-off for curved beams too.
    chord = np.diff(x_pts, axis=0)
    lengths = np.linalg.norm(chord, axis=1)
    along = np.einsum("ni,ni->n", chord / lengths[:, None], frames[:, :, 0])
    if np.any(along < 1.0 - 1e-12):  # pragma: no cover - only for new curve types
        raise ValueError("element chord is not along the centre tangent")
    return Mesh(
        s_points=s_pts,
        s_centres=s_c,
        lengths=lengths,
        x_points=x_pts,
        x_centres=line.position(s_c),
        frames=frames,
        point_frames=pf,
    )
