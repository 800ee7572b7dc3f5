"""Concentrated loads at beam points (``beam.PointLoad``): dead loads in
hub-frame components and follower loads that turn with the section
(docs/theory.md (T19): ``F* = R0 R(theta_j) C^ab_j F_B``).

A dead load is a constant in the point's equilibrium rows (scaled by the
load factor): all of them together are one vector ``dead`` (n,).  A
follower load needs the point's rotation, which the point does not carry
unless it is exposed: it is taken from the half-element next to it
(``theta_j = -f_M^e`` of element ``j-1``, ``+f_M^s`` of element 0), so its
Jacobian entries lie in the columns (theta, F, M) of that element.

``PointLoadSet`` keeps a model's loads and their ``PointLoadPack`` (the
arrays the compiled assembly reads); a time run changes only the values of
the same targets, every step (``write_values``).
``assemble_follower_loads`` adds the follower loads, ``point_load_pattern``
declares where their Jacobian entries go.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import element as el
from .beam import PointLoad, PointRef
from .rotations import rotation_matrix_and_derivatives

__all__ = ["PointLoadPack", "PointLoadSet", "point_load_pattern", "assemble_follower_loads"]


class PointLoadPack(NamedTuple):
    """The point loads' arrays for the compiled assembly (n_f follower loads).

    dead : (n,) every dead load in its point's equilibrium rows (N, N m)
    follower_rows : (n_f, 6) the equilibrium rows of each follower load's point
    follower_element, follower_sign : (n_f,) the element whose half gives
        the point's rotation, and the sign of its rows ``f_M`` (module docstring)
    follower_frames : (n_f, 3, 3) ``C^ab`` of the points (undeformed section frames)
    follower_values : (n_f, 6) force (N) and moment (N m), section frame B
    follower_charts : (n_f,) chart row of each point
    """

    dead: np.ndarray
    follower_rows: np.ndarray
    follower_element: np.ndarray
    follower_sign: np.ndarray
    follower_frames: np.ndarray
    follower_values: np.ndarray
    follower_charts: np.ndarray


class PointLoadSet:
    """The point loads of a model laid out by ``indices``
    (``indices.SystemIndices``) with charts ``charts``
    (``charts.RotationCharts``).

    ``targets`` are the current loads' ``(beam, point, follower)``, in
    order; ``dead_index, dead_rows`` the dead ones' positions in that order
    and their equilibrium rows (n_dead, 6), ``follower_index`` the follower
    ones'; ``pack`` the ``PointLoadPack``; ``version`` counts changes of
    ``pack``.
    """

    def __init__(self, indices, charts, beams: dict) -> None:
        self._indices, self._charts, self._beams = indices, charts, beams
        self.targets = None
        self.follower_signature = None
        self.version = 0
        self._loads: list[PointLoad] = []
        self._values = None
        self._stale = False
        self._dead_rows_unique = True
        self._pack = None
        self._written = None              # values written since ``pack`` was last made (``write_values``)

    @property
    def pack(self) -> PointLoadPack:
        """The packed loads, with the values last written
        (``write_values``) put in when first read: a time run writes the
        values after every run, the packed model reads them only when it
        is rebuilt."""
        fm = self._written
        if fm is not None:
            self._written = None
            dead = np.zeros(self._indices.n)
            if self.dead_index.size:
                if self._dead_rows_unique:
                    dead[self.dead_rows] = fm[self.dead_index]      # no ufunc.at (5 us) for distinct rows
                else:
                    np.add.at(dead, self.dead_rows, fm[self.dead_index])
            self._pack = self._pack._replace(dead=dead, follower_values=fm[self.follower_index])
        return self._pack

    @pack.setter
    def pack(self, pack: PointLoadPack) -> None:
        self._pack = pack
        self._written = None

    @property
    def loads(self) -> list[PointLoad]:
        """The point loads (the values last written, as ``PointLoad``)."""
        if self._stale:
            v = self._values
            self._loads = [PointLoad(b, p, v[i, :3].copy(), v[i, 3:].copy(), f)
                           for i, (b, p, f) in enumerate(self.targets)]
            self._stale = False
        return self._loads

    def replace(self, loads: list[PointLoad]) -> bool:
        """All loads replaced by ``loads`` (their points already checked);
        returns whether the follower loads' points changed (which changes
        the Jacobian pattern)."""
        targets = tuple((ld.beam, ld.point, bool(ld.follower)) for ld in loads)
        if targets == self.targets:
            self.write_values(np.array([np.concatenate([np.asarray(ld.force, float), np.asarray(ld.moment, float)])
                                        for ld in loads]).reshape(len(loads), 6))
            self._loads, self._stale = list(loads), False
            return False
        self._loads, self._stale = list(loads), False
        self.targets = targets
        dead = np.zeros(self._indices.n)
        follower = []
        dead_idx, dead_rows, fol_idx = [], [], []
        for i, ld in enumerate(loads):
            rows = self._indices.point_rows(PointRef(ld.beam, ld.point))
            fm = np.concatenate([np.asarray(ld.force, float), np.asarray(ld.moment, float)])
            if ld.follower:
                follower.append((ld, rows, fm))
                fol_idx.append(i)
            else:
                dead[rows] += fm
                dead_idx.append(i)
                dead_rows.append(rows)
        self.dead_index = np.array(dead_idx, dtype=np.int64)
        self.dead_rows = np.array(dead_rows, dtype=np.int64).reshape(len(dead_idx), 6)
        # one dead load per point (the usual case): its values are written, not summed (``write_values``)
        self._dead_rows_unique = len(np.unique(self.dead_rows)) == self.dead_rows.size
        self.follower_index = np.array(fol_idx, dtype=np.int64)
        nf = len(follower)
        src = [self._follower_source(ld) for ld, _, _ in follower]
        self.pack = PointLoadPack(
            dead=dead,
            follower_rows=np.array([eq for _, eq, _ in follower], dtype=np.int64).reshape(nf, 6),
            follower_element=np.array([e for e, _ in src], dtype=np.int64),
            follower_sign=np.array([sg for _, sg in src], dtype=np.int64),
            follower_frames=np.array([self._beams[ld.beam].mesh.point_frames[ld.point]
                                      for ld, _, _ in follower]).reshape(nf, 3, 3),
            follower_values=np.array([fm for _, _, fm in follower], dtype=float).reshape(nf, 6),
            follower_charts=np.array([self._charts.point(PointRef(ld.beam, ld.point)) for ld, _, _ in follower],
                                     dtype=np.int64).reshape(nf))
        self.version += 1
        signature = tuple((ld.beam, ld.point) for ld, _, _ in follower)
        if signature != self.follower_signature:
            self.follower_signature = signature
            return True
        return False

    def write_values(self, fm: np.ndarray, keep: bool = False) -> None:
        """Values (n_loads, 6) (force N, moment N m) of the current targets,
        in their order, for a new dead-load vector and new follower values
        (``pack``); ``keep``: remember them as the loads (``loads`` builds
        them when asked)."""
        fm = np.array(fm, dtype=float)          # (a copy: the caller may reuse its array)
        self._written = fm
        self.version += 1
        if keep:
            self._values, self._stale = fm, True

    def _follower_source(self, ld: PointLoad) -> tuple[int, int]:
        """(global element index, sign) whose half-element gives the point's
        rotation: theta_j = -f_M^e of element j-1, or +f_M^s of element 0."""
        e0 = self._indices.first_element(ld.beam)
        if ld.point == 0:
            return e0, +1
        return e0 + ld.point - 1, -1


def point_load_pattern(F: PointLoadPack, elem_cols: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the follower loads' Jacobian entries in the
    order ``assemble_follower_loads`` writes them: the point's equilibrium
    rows x (theta, F, M) of the source element (``elem_cols`` (n_elem, 18))."""
    out = []
    for i in range(F.follower_rows.shape[0]):
        src = elem_cols[F.follower_element[i], el.THETA:el.M + 3]
        out.append((np.repeat(F.follower_rows[i], len(src)), np.tile(src, 6)))
    return out


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy")
def assemble_follower_loads(res, jx, R0, lf, F, r, vx, vxd, k, want):
    """Follower point loads ``F_a = R0 R(theta_j) C^ab_j F_B`` (T19), with the
    point rotation from its source half-element (``theta_j = -/+ f_M``) in
    the point's chart (row ``charts[i]`` of ``R0``); ``F`` the
    ``PointLoadPack``, ``res, jx`` the element rows and their Jacobian.
    Pattern order: ``point_load_pattern``."""
    eq_rows, src_elem, src_sign, frames, fm, charts = (F.follower_rows, F.follower_element, F.follower_sign,
                                                       F.follower_frames, F.follower_values, F.follower_charts)
    A = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for i in range(eq_rows.shape[0]):
        e = src_elem[i]
        sg = src_sign[i]
        row0 = el.ROW_FM_E if sg < 0 else el.ROW_FM_S
        theta = np.empty(3)
        for a in range(3):
            theta[a] = sg * res[e, row0 + a]
        R, dR = rotation_matrix_and_derivatives(theta)
        R0i = R0[charts[i]]
        tmp[:] = R0i @ R
        A[:] = tmp @ frames[i]
        for a in range(3):
            fa = 0.0
            ma = 0.0
            for b in range(3):
                fa += A[a, b] * fm[i, b]
                ma += A[a, b] * fm[i, 3 + b]
            r[eq_rows[i, a]] += lf * fa
            r[eq_rows[i, 3 + a]] += lf * ma
        if want:
            dl = np.zeros((6, 3))
            for kk in range(3):
                dA = (R0i @ dR[kk]) @ frames[i]
                for a in range(3):
                    for b in range(3):
                        dl[a, kk] += lf * dA[a, b] * fm[i, b]
                        dl[3 + a, kk] += lf * dA[a, b] * fm[i, 3 + b]
            # chain to (theta, F, M) of the source element: rows of +/- d f_M
            for a in range(6):
                for c in range(9):
                    acc = 0.0
                    for kk in range(3):
                        acc += dl[a, kk] * sg * jx[e, row0 + kk, el.THETA + c]
                    vx[k] = acc
                    vxd[k] = 0.0
                    k += 1
    return k
