"""Where every unknown and every equation of a model sits in the global
vectors (after GXBeam's ``SystemIndices``): built once per model, asked by
everything else.  Nothing outside counts positions by hand.

Beams are assembled by adding their equations (docs/theory.md (T20)): every beam
keeps its own unknowns (T9), joints add constraint rows and one multiplier
per row, hinges two more, the inflow model of the built-in aerodynamics one
or three.

Unknowns of one beam (columns), in this order::

    [pt_0 (6)], el_0 (18), [pt_1 (6)], el_1 (18), ..., el_{N-1} (18), [pt_N (6)]

``pt_j = (u_hat_j, theta_hat_j)`` exists for *exposed* points: both ends
always (18N + 12 unknowns) and any interior point that a joint, a
snubber, a damper or a pitch link attaches to.  The end loads ``F_hat,
M_hat`` of the paper's unknowns are not separate unknowns: at a supported end they are
joint multipliers ((T21) as a joint to the ground), at a free end they are
the applied load.

Equations (rows) per beam, (T18) with the sign convention of
``element.py`` ("sum of element contributions + external load = 0")::

    point j: equilibrium (6): f_u^e(j-1) + f_u^s(j) + F*_j = 0, same for f_psi
             compatibility (6): f_F^e(j-1) + f_F^s(j) = 0, same for f_M
               - at an exposed interior point, two blocks of 6 instead:
                 f_F^e(j-1) + u_hat_j = 0 and f_F^s(j) - u_hat_j = 0
               - at the start point: f_F^s(0) - u_hat_0 = 0
               - at the end point:   f_F^e(N-1) + u_hat_N = 0
    element i: centre equations f_P, f_H (6)

The ``+/- u_hat, theta_hat`` terms of the compatibility rows are the point
identities (``identity_rows, identity_cols, identity_signs``).  After all
beams: every joint's multipliers and rows (``joint_cols, joint_rows``), every
hinge's two (``hinge_cols, hinge_rows``), then the inflow unknowns
(``inflow_cols, inflow_rows``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .beam import Beam, PointRef

__all__ = ["BeamLayout", "SystemIndices"]


@dataclass
class BeamLayout:
    """Global indices of one beam's unknowns and equations."""

    beam: Beam
    elem_cols: np.ndarray          # (N, 18)
    elem_rows: np.ndarray          # (N, 30)
    point_cols: dict[int, np.ndarray]   # exposed point -> (6,) columns (u_hat, theta_hat)
    eq_rows: np.ndarray            # (N+1, 6) equilibrium rows of every point
    elem_slice: slice              # this beam's elements in the stacked element arrays


class SystemIndices:
    """The global layout of a model (module docstring).

    Parameters
    ----------
    beams : the beams, in model order
    exposed : per beam name, the points that have their own unknowns (the
        ends are always exposed)
    joint_rows : the number of constraint rows of each joint, in order
    n_hinges : hinges (two rotation rows each)
    n_inflow : inflow unknowns (0, 1 momentum, 3 Pitt-Peters)

    Attributes
    ----------
    beams : one ``BeamLayout`` per beam; ``beam(name)`` by name
    n : unknowns (= equations)
    n_beam_unknowns : the beams' unknowns (before the multipliers)
    elem_cols, elem_rows : (n_elem, 18) and (n_elem, 30), every element in
        global element order (beam by beam)
    identity_rows, identity_cols, identity_signs : (k,) the point identities
    joint_cols, joint_rows : per joint (n_rows,) multiplier columns and
        constraint rows
    hinge_cols, hinge_rows : per hinge (2,) rotation multipliers (N m) and rows
    inflow_cols, inflow_rows : (n_inflow,) the inflow unknowns and their rows
    """

    def __init__(self, beams: list[Beam], exposed: dict[str, set[int]], joint_rows: list[int], n_hinges: int,
                 n_inflow: int) -> None:
        self.beam_index = {b.name: i for i, b in enumerate(beams)}
        col = row = e0 = 0
        self.beams: list[BeamLayout] = []
        ident_rows, ident_cols, ident_vals = [], [], []
        for b in beams:
            n = b.n_elements
            elem_cols = np.zeros((n, 18), dtype=np.int64)
            elem_rows = np.zeros((n, 30), dtype=np.int64)
            point_cols: dict[int, np.ndarray] = {}
            eq_rows = np.zeros((n + 1, 6), dtype=np.int64)
            left = np.zeros((n + 1, 6), dtype=np.int64)
            right = np.zeros((n + 1, 6), dtype=np.int64)
            centre = np.zeros((n, 6), dtype=np.int64)
            for j in range(n + 1):
                if j in exposed[b.name]:
                    point_cols[j] = np.arange(col, col + 6)
                    col += 6
                if j < n:
                    elem_cols[j] = np.arange(col, col + 18)
                    col += 18
                eq_rows[j] = np.arange(row, row + 6)
                row += 6
                if j in exposed[b.name] and 0 < j < n:
                    left[j] = np.arange(row, row + 6)
                    right[j] = np.arange(row + 6, row + 12)
                    row += 12
                else:
                    left[j] = right[j] = np.arange(row, row + 6)
                    row += 6
                if j < n:
                    centre[j] = np.arange(row, row + 6)
                    row += 6
            for i in range(n):
                elem_rows[i] = np.concatenate([eq_rows[i], right[i], eq_rows[i + 1], left[i + 1], centre[i]])
            for j, pc in point_cols.items():
                if j == 0:
                    blocks = [(right[0], -1.0)]
                elif j == n:
                    blocks = [(left[n], 1.0)]
                else:
                    blocks = [(left[j], 1.0), (right[j], -1.0)]
                for rows, sign in blocks:
                    ident_rows.append(rows)
                    ident_cols.append(pc)
                    ident_vals.append(np.full(6, sign))
            self.beams.append(BeamLayout(b, elem_cols, elem_rows, point_cols, eq_rows, slice(e0, e0 + n)))
            e0 += n
        self.n_beam_unknowns = col
        if row != col:  # pragma: no cover - guarded by construction
            raise RuntimeError(f"layout mismatch: {row} equations for {col} unknowns")
        self.joint_cols: list[np.ndarray] = []
        self.joint_rows: list[np.ndarray] = []
        for k in joint_rows:
            self.joint_cols.append(np.arange(col, col + k))
            self.joint_rows.append(np.arange(row, row + k))
            col += k
            row += k
        self.hinge_cols: list[np.ndarray] = []
        self.hinge_rows: list[np.ndarray] = []
        for _ in range(n_hinges):
            self.hinge_cols.append(np.arange(col, col + 2))
            self.hinge_rows.append(np.arange(row, row + 2))
            col += 2
            row += 2
        self.inflow_cols = np.arange(col, col + n_inflow, dtype=np.int64)
        self.inflow_rows = np.arange(row, row + n_inflow, dtype=np.int64)
        col += n_inflow
        self.n = col
        self.identity_rows = np.concatenate(ident_rows)
        self.identity_cols = np.concatenate(ident_cols)
        self.identity_signs = np.concatenate(ident_vals)
        self.elem_cols = np.concatenate([lay.elem_cols for lay in self.beams])
        self.elem_rows = np.concatenate([lay.elem_rows for lay in self.beams])
        self.n_elements = self.elem_cols.shape[0]

    def beam(self, name: str) -> BeamLayout:
        """The layout of beam ``name``."""
        return self.beams[self.beam_index[name]]

    def point_columns(self, ref: PointRef) -> np.ndarray:
        """Columns (6,) of an exposed point's (u_hat, theta_hat)."""
        return self.beam(ref.beam).point_cols[ref.point]

    def point_rows(self, ref: PointRef) -> np.ndarray:
        """Equilibrium rows (6,) of a point (force, then moment): where every
        load on the point goes."""
        return self.beam(ref.beam).eq_rows[ref.point]

    def first_element(self, beam: str) -> int:
        """Global index of the first element of ``beam``."""
        return self.beam(beam).elem_slice.start

    def scales(self, length: float, force: float, momentum: float, n_translation: list[int],
               inflow_velocity: float) -> tuple[np.ndarray, np.ndarray]:
        """``(col_scale, row_scale)`` (n,): the reference of every unknown
        and residual row (Newton's scaled variables), from a length (m), a
        force (N) and a momentum (kg m/s per m) reference, the translation
        rows of each joint (its other rows are rotations) and the inflow
        velocity reference (m/s)."""
        L, Fs, Ps = length, force, momentum
        col = np.ones(self.n)
        row = np.ones(self.n)
        col[self.elem_cols] = np.repeat([L, 1.0, Fs, Fs * L, Ps, Ps * L], 3)[None, :]
        row[self.elem_rows] = np.concatenate([np.repeat([Fs, Fs * L, L, 1.0], 3)] * 2
                                             + [np.repeat([Ps, Ps * L], 3)])[None, :]
        per_point_col = np.repeat([L, 1.0], 3)
        for lay in self.beams:
            for pc in lay.point_cols.values():
                col[pc] = per_point_col
        for nt, cols, rows in zip(n_translation, self.joint_cols, self.joint_rows):
            col[cols[:nt]] = Fs
            col[cols[nt:]] = Fs * L
            row[rows[:nt]] = L
            row[rows[nt:]] = 1.0
        for cols, rows in zip(self.hinge_cols, self.hinge_rows):
            col[cols] = Fs * L
            row[rows] = 1.0
        col[self.inflow_cols] = inflow_velocity
        row[self.inflow_rows] = inflow_velocity
        return col, row
