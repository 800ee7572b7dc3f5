"""The assembled structural system: unknown layout, residual and sparse Jacobian.

Beams are assembled by adding their equations (paper Eqs. 10–12): every beam
keeps its own unknowns (Eq. 6), joints add constraint rows and one multiplier
per row, snubbers and point loads add terms to the point equilibrium rows.

Unknowns of one beam (columns), in this order::

    [pt_0 (6)], el_0 (18), [pt_1 (6)], el_1 (18), ..., el_{N-1} (18), [pt_N (6)]

``pt_j = (u_hat_j, theta_hat_j)`` exists for *exposed* points: both ends
always (18N + 12 unknowns, Eq. 6) and any interior point that a joint or a
snubber attaches to.  The end loads ``F_hat, M_hat`` of Eq. (6) are not
separate unknowns: at a supported end they are joint multipliers (Eq. 9 as a
joint to the ground), at a free end they are the applied load.

Equations (rows) per beam, formulation F2 with the sign convention of
``element.py`` ("sum of element contributions + external load = 0")::

    point j: equilibrium (6): f_u^e(j-1) + f_u^s(j) + F*_j = 0, same for f_psi
             compatibility (6): f_F^e(j-1) + f_F^s(j) = 0, same for f_M
               - at an exposed interior point, two blocks of 6 instead:
                 f_F^e(j-1) + u_hat_j = 0 and f_F^s(j) - u_hat_j = 0
               - at the start point: f_F^s(0) - u_hat_0 = 0
               - at the end point:   f_F^e(N-1) + u_hat_N = 0
    element i: centre equations f_P, f_H (6)

Time rates: the residual depends on ``xdot`` (rates in frame *a*) only through
the element kernel and the snubber dampers; ``d res/d xdot`` is returned
alongside ``d res/d x`` on one common sparsity pattern.

Scaling: residual rows and unknowns are scaled by a force, length and momentum
reference so that Newton tolerances are dimensionless (``row_scale``,
``col_scale``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import element as el
from .beam import Beam, PointLoad
from .connections import Clevis, Joint, PointRef, Snubber
from .rotations import (
    quaternion_conjugate,
    quaternion_multiply,
    quaternion_to_matrix,
    quaternion_to_wm,
    rotation_matrix,
    rotation_matrix_and_derivatives,
    rotation_vector_to_wm,
    wm_to_quaternion,
)

__all__ = ["Inputs", "StructuralSystem", "BeamLayout"]


@dataclass(frozen=True)
class Inputs:
    """Operating inputs of one evaluation.

    rotor_speed : hub angular speed Omega about hub z (rad/s)
    load_factor : multiplies every applied load, gravity and prescribed
        support motion (used for load stepping; 1 = full load)
    """

    rotor_speed: float = 0.0
    load_factor: float = 1.0

    @property
    def omega(self) -> np.ndarray:
        """Angular velocity of frame a, (3,) rad/s."""
        return np.array([0.0, 0.0, float(self.rotor_speed)])


@dataclass
class BeamLayout:
    """Global indices of one beam's unknowns and equations."""

    beam: Beam
    elem_cols: np.ndarray          # (N, 18)
    elem_rows: np.ndarray          # (N, 30)
    point_cols: dict[int, np.ndarray]   # exposed point -> (6,) columns (u_hat, theta_hat)
    eq_rows: np.ndarray            # (N+1, 6) equilibrium rows of every point
    elem_slice: slice              # this beam's elements in the stacked element arrays


def _skew_rows(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class StructuralSystem:
    """A multibody model of beams, joints, snubbers and point loads.

    Parameters
    ----------
    beams : beams with unique names
    joints : rigid joints (clevis, hub clamps, supports)
    snubbers : spring-dampers between points
    point_loads : concentrated loads
    gravity : (3,) gravitational acceleration in frame a (m/s^2)
    name : model name
    clevises : rigid clevises, expanded into joints (role ``clevis``)
    """

    def __init__(self, beams: list[Beam], joints: list[Joint] = (),
                 snubbers: list[Snubber] = (), point_loads: list[PointLoad] = (),
                 gravity=(0.0, 0.0, 0.0), name: str = "model",
                 clevises: list[Clevis] = ()) -> None:
        self.name = name
        self.beams = list(beams)
        self.beam_index = {b.name: i for i, b in enumerate(self.beams)}
        if len(self.beam_index) != len(self.beams):
            raise ValueError("beam names must be unique")
        self.clevises = list(clevises)
        joints = list(joints)
        for c in self.clevises:
            for ref in (c.master, *c.members):
                self._check_ref(ref)
            joints.extend(c.joints({r: self.undeformed_position(r) for r in (c.master, *c.members)}))
        self.joints = joints
        slaves = [j.slave for j in self.joints]
        for i, r in enumerate(slaves):
            if r in slaves[:i]:
                raise ValueError(f"point {r} is the constrained (slave) point of two joints; "
                                 "constrain it once (redundant constraints make the system singular)")
        self.snubbers = list(snubbers)
        self.gravity = np.asarray(gravity, dtype=float)
        for ref in self._all_refs():
            self._check_ref(ref)
        self._build_layout()
        self._stack_element_data()
        self._build_scaling()
        self.point_loads: list[PointLoad] = []
        self.set_point_loads(point_loads)

    # ------------------------------------------------------------------ layout
    def _all_refs(self):
        for j in self.joints:
            yield j.slave
            if j.master is not None:
                yield j.master
        for s in self.snubbers:
            yield s.t
            yield s.f

    def undeformed_position(self, ref: PointRef) -> np.ndarray:
        """Undeformed position (3,) of a point, frame a (m)."""
        return self.beams[self.beam_index[ref.beam]].mesh.x_points[ref.point].copy()

    def _check_ref(self, ref: PointRef) -> None:
        if ref.beam not in self.beam_index:
            raise KeyError(f"unknown beam '{ref.beam}' (beams: {', '.join(self.beam_index)})")
        b = self.beams[self.beam_index[ref.beam]]
        if not 0 <= ref.point <= b.n_elements:
            raise IndexError(f"beam '{ref.beam}' has points 0..{b.n_elements}, not {ref.point}")

    def _build_layout(self) -> None:
        exposed = {b.name: {0, b.n_elements} for b in self.beams}
        for ref in self._all_refs():
            exposed[ref.beam].add(ref.point)
        col = 0
        row = 0
        self.layouts: list[BeamLayout] = []
        ident_rows, ident_cols, ident_vals = [], [], []
        e0 = 0
        for b in self.beams:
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
                elem_rows[i] = np.concatenate([eq_rows[i], right[i], eq_rows[i + 1],
                                               left[i + 1], centre[i]])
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
            self.layouts.append(BeamLayout(b, elem_cols, elem_rows, point_cols, eq_rows,
                                           slice(e0, e0 + n)))
            e0 += n
        self.n_beam_unknowns = col
        if row != col:  # pragma: no cover - guarded by construction
            raise RuntimeError(f"layout mismatch: {row} equations for {col} unknowns")
        self.joint_cols: list[np.ndarray] = []
        self.joint_rows: list[np.ndarray] = []
        for j in self.joints:
            self.joint_cols.append(np.arange(col, col + j.n_rows))
            self.joint_rows.append(np.arange(row, row + j.n_rows))
            col += j.n_rows
            row += j.n_rows
        self.n = col
        self._ident_rows = np.concatenate(ident_rows)
        self._ident_cols = np.concatenate(ident_cols)
        self._ident_vals = np.concatenate(ident_vals)
        self.elem_cols = np.concatenate([lay.elem_cols for lay in self.layouts])
        self.elem_rows = np.concatenate([lay.elem_rows for lay in self.layouts])

    def layout(self, beam: str) -> BeamLayout:
        return self.layouts[self.beam_index[beam]]

    def point_columns(self, ref: PointRef) -> np.ndarray:
        """Columns (6,) of an exposed point's (u_hat, theta_hat)."""
        return self.layout(ref.beam).point_cols[ref.point]

    def _stack_element_data(self) -> None:
        comp, mass, frames, h, centres = [], [], [], [], []
        loads = [[], [], [], []]
        for b in self.beams:
            c, m = b.element_sections()
            comp.append(c)
            mass.append(m)
            frames.append(b.mesh.frames)
            h.append(0.5 * b.mesh.lengths)
            centres.append(b.mesh.x_centres)
            for k, arr in enumerate(b.distributed_load_arrays()):
                loads[k].append(arr)
        self.compliance = np.ascontiguousarray(np.concatenate(comp))
        self.mass = np.ascontiguousarray(np.concatenate(mass))
        self.frames = np.ascontiguousarray(np.concatenate(frames))
        self.half_lengths = np.concatenate(h)
        self.centres = np.ascontiguousarray(np.concatenate(centres))
        self.dist_loads = [np.ascontiguousarray(np.concatenate(a)) for a in loads]
        m12 = self.mass[:, 0:3, 3:6]
        self.first_mass_moment = np.ascontiguousarray(
            np.stack([m12[:, 1, 2], m12[:, 2, 0], m12[:, 0, 1]], axis=1))
        self.n_elements = len(self.half_lengths)
        self._res = np.zeros((self.n_elements, 30))
        self._jx = np.zeros((self.n_elements, 30, 18))
        self._jxd = np.zeros((self.n_elements, 30, 18))

    def _build_scaling(self) -> None:
        self.length_scale = max(b.length for b in self.beams)
        stiff = []
        for k in (3, 4, 5):
            d = self.compliance[:, k, k]
            stiff.extend(1.0 / d[d > 0])
        ei = max(stiff) if stiff else 1.0
        self.force_scale = ei / self.length_scale ** 2
        mu = float(self.mass[:, 0, 0].max())
        self.momentum_scale = mu * self.length_scale if mu > 0 else 1.0
        L, Fs, Ps = self.length_scale, self.force_scale, self.momentum_scale
        col = np.ones(self.n)
        row = np.ones(self.n)
        per_elem_col = np.repeat([L, 1.0, Fs, Fs * L, Ps, Ps * L], 3)
        col[self.elem_cols] = per_elem_col[None, :]
        per_point_col = np.repeat([L, 1.0], 3)
        per_elem_row = np.concatenate([np.repeat([Fs, Fs * L, L, 1.0], 3)] * 2
                                      + [np.repeat([Ps, Ps * L], 3)])
        row[self.elem_rows] = per_elem_row[None, :]
        for lay in self.layouts:
            for pc in lay.point_cols.values():
                col[pc] = per_point_col
        for j, cols, rows in zip(self.joints, self.joint_cols, self.joint_rows):
            nt = j.n_translation
            col[cols[:nt]] = Fs
            col[cols[nt:]] = Fs * L
            row[rows[:nt]] = L
            row[rows[nt:]] = 1.0
        self.col_scale = col
        self.row_scale = row

    # ------------------------------------------------------------------ loads
    def set_point_loads(self, loads: list[PointLoad]) -> None:
        """Replace all point loads (validated against the beams)."""
        for ld in loads:
            self._check_ref(PointRef(ld.beam, ld.point))
        self.point_loads = list(loads)
        dead = np.zeros(self.n)
        follower = []
        for ld in self.point_loads:
            rows = self.layout(ld.beam).eq_rows[ld.point]
            fm = np.concatenate([np.asarray(ld.force, float), np.asarray(ld.moment, float)])
            if ld.follower:
                follower.append((ld, rows, fm))
            else:
                dead[rows] += fm
        self._dead_point = dead
        signature = tuple((ld.beam, ld.point) for ld, _, _ in follower)
        self._follower = follower
        if signature != getattr(self, "_follower_signature", None):
            self._follower_signature = signature
            self._build_pattern()   # new follower targets change the sparsity pattern

    def _follower_source(self, ld: PointLoad) -> tuple[int, int]:
        """(global element index, sign) whose half-element gives the point's
        rotation: theta_j = -f_M^e of element j-1, or +f_M^s of element 0."""
        lay = self.layout(ld.beam)
        e0 = lay.elem_slice.start
        if ld.point == 0:
            return e0, +1
        return e0 + ld.point - 1, -1

    # ------------------------------------------------------------------ pattern
    def _build_pattern(self) -> None:
        pat = el.jacobian_pattern()
        lr, lc = np.nonzero(pat)
        self._elem_lr, self._elem_lc = lr, lc
        rows = [self.elem_rows[:, lr].ravel(), self._ident_rows]
        cols = [self.elem_cols[:, lc].ravel(), self._ident_cols]
        # follower point loads: equilibrium rows x (theta, F, M) of the source element
        for ld, eq, _ in self._follower:
            e, _ = self._follower_source(ld)
            src = self.elem_cols[e, el.THETA:el.M + 3]
            rows.append(np.repeat(eq, len(src)))
            cols.append(np.tile(src, 6))
        # joints
        for j, jc, jr in zip(self.joints, self.joint_cols, self.joint_rows):
            kin = self._joint_kin_cols(j)
            rows.append(np.repeat(jr, len(kin)))
            cols.append(np.tile(kin, len(jr)))
            eq = self._joint_eq_rows(j)
            rows.append(np.repeat(eq, len(jc)))
            cols.append(np.tile(jc, len(eq)))
            if j.master is not None:
                thm = self.point_columns(j.master)[3:6]
                rows.append(np.repeat(eq, 3))
                cols.append(np.tile(thm, len(eq)))
        # snubbers
        for s in self.snubbers:
            kin = np.concatenate([self.point_columns(s.t), self.point_columns(s.f)])
            eq = np.concatenate([self.layout(s.t.beam).eq_rows[s.t.point],
                                 self.layout(s.f.beam).eq_rows[s.f.point]])
            rows.append(np.repeat(eq, 12))
            cols.append(np.tile(kin, 12))
        self._coo_rows = np.concatenate(rows).astype(np.int64)
        self._coo_cols = np.concatenate(cols).astype(np.int64)
        nnz_coo = len(self._coo_rows)
        # CSC structure with duplicates summed; map COO entries to CSC slots
        key = self._coo_cols * self.n + self._coo_rows
        uniq, inv = np.unique(key, return_inverse=True)
        self._coo_to_csc = inv.astype(np.int64)
        csc_cols = uniq // self.n
        self._csc_indices = (uniq % self.n).astype(np.int32)
        self._csc_indptr = np.searchsorted(csc_cols, np.arange(self.n + 1)).astype(np.int32)
        self.nnz = len(uniq)
        self._entry_scale = (self.col_scale[csc_cols] / self.row_scale[self._csc_indices])
        self._vals_x = np.zeros(nnz_coo)
        self._vals_xd = np.zeros(nnz_coo)
        self.pattern_version = getattr(self, "pattern_version", 0) + 1

    def _joint_kin_cols(self, j: Joint) -> np.ndarray:
        s = self.point_columns(j.slave)
        m = self.point_columns(j.master) if j.master is not None else np.full(6, -1)
        return np.concatenate([s, m]) if j.master is not None else s

    def _joint_eq_rows(self, j: Joint) -> np.ndarray:
        s = self.layout(j.slave.beam).eq_rows[j.slave.point]
        if j.master is None:
            return s
        return np.concatenate([s, self.layout(j.master.beam).eq_rows[j.master.point]])

    # ------------------------------------------------------------------ charts
    @staticmethod
    def chart_matrix(q_ref: np.ndarray) -> np.ndarray:
        """Reference rotation ``R0`` (3, 3) of a chart quaternion."""
        return quaternion_to_matrix(np.asarray(q_ref, dtype=float))

    @staticmethod
    def chart_parameters(q_ref: np.ndarray, rotation_vector: np.ndarray) -> np.ndarray:
        """Chart parameters ``p`` with ``R0 R(p)`` = the given rotation."""
        q = wm_to_quaternion(rotation_vector_to_wm(np.asarray(rotation_vector, float)))
        return quaternion_to_wm(quaternion_multiply(quaternion_conjugate(q_ref), q))

    # ------------------------------------------------------------------ evaluation
    def residual(self, x, xdot, inputs: Inputs, q_ref, want_jacobian: bool = False):
        """Residual (n,) and, if asked, the COO values of ``d/dx`` and ``d/dxdot``.

        The value arrays are views into buffers reused by the next call.
        """
        R0 = self.chart_matrix(q_ref)
        lf = float(inputs.load_factor)
        omega = inputs.omega
        xe = x[self.elem_cols]
        xde = xdot[self.elem_cols]
        fd, md, ff, mf = self.dist_loads
        res, jx, jxd = self._res, self._jx, self._jxd
        el.element_residuals(xe, xde, self.frames, self.compliance, self.mass,
                             self.half_lengths, self.centres, lf * fd, lf * md, lf * ff,
                             lf * mf, self.first_mass_moment, R0, omega,
                             lf * self.gravity, want_jacobian, res, jx, jxd)
        r = np.bincount(self.elem_rows.ravel(), weights=res.ravel(), minlength=self.n)
        r[self._ident_rows] += self._ident_vals * x[self._ident_cols]
        r += lf * self._dead_point
        vx, vxd = self._vals_x, self._vals_xd
        if want_jacobian:
            ne = self.n_elements * len(self._elem_lr)
            vx[:ne] = jx[:, self._elem_lr, self._elem_lc].ravel()
            vxd[:ne] = jxd[:, self._elem_lr, self._elem_lc].ravel()
            k = ne + len(self._ident_rows)
            vx[ne:k] = self._ident_vals
            vxd[ne:k] = 0.0
        else:
            k = 0
        k = self._follower_terms(r, res, jx, R0, lf, want_jacobian, k)
        k = self._joint_terms(x, r, R0, q_ref, lf, want_jacobian, k)
        k = self._snubber_terms(x, xdot, r, R0, want_jacobian, k)
        if want_jacobian and k != len(vx):  # pragma: no cover - pattern bookkeeping
            raise RuntimeError("Jacobian pattern bookkeeping error")
        return r, vx, vxd

    def _follower_terms(self, r, res, jx, R0, lf, want_jacobian, k):
        for ld, eq, fm in self._follower:
            e, sign = self._follower_source(ld)
            rows = slice(el.ROW_FM_E, el.ROW_FM_E + 3) if sign < 0 else slice(el.ROW_FM_S, el.ROW_FM_S + 3)
            theta = sign * res[e, rows]
            cab = self.layout(ld.beam).beam.mesh.point_frames[ld.point]
            R, dR = rotation_matrix_and_derivatives(theta)
            A = R0 @ R @ cab
            f_a = lf * (A @ fm[0:3])
            m_a = lf * (A @ fm[3:6])
            r[eq[0:3]] += f_a
            r[eq[3:6]] += m_a
            if want_jacobian:
                # d(load)/d theta_point (6, 3), then chain to (theta, F, M) of e
                dl = np.zeros((6, 3))
                for kk in range(3):
                    dA = R0 @ dR[kk] @ cab
                    dl[0:3, kk] = lf * (dA @ fm[0:3])
                    dl[3:6, kk] = lf * (dA @ fm[3:6])
                dtheta = sign * jx[e, rows, el.THETA:el.M + 3]   # (3, 9)
                blk = dl @ dtheta                                 # (6, 9)
                nn = blk.size
                self._vals_x[k:k + nn] = blk.ravel()
                self._vals_xd[k:k + nn] = 0.0
                k += nn
        return k

    def _joint_terms(self, x, r, R0, q_ref, lf, want_jacobian, k):
        for j, jc, jr in zip(self.joints, self.joint_cols, self.joint_rows):
            qs = x[self.point_columns(j.slave)]
            qm = x[self.point_columns(j.master)] if j.master is not None else np.zeros(6)
            if j.master is None:
                u_g = lf * np.asarray(j.prescribed_displacement, dtype=float)
                th_g = self.chart_parameters(q_ref, lf * np.asarray(j.prescribed_rotation))
            else:
                u_g = th_g = np.zeros(3)
            c, dc, loads, dl, dthm = j.equations(qs[0:3], qs[3:6], qm[0:3], qm[3:6],
                                                  x[jc], R0, u_g, th_g)
            eq = self._joint_eq_rows(j)
            r[jr] += c
            nl = len(eq)
            r[eq] += loads[:nl]
            if want_jacobian:
                blk = dc if j.master is not None else dc[:, 0:6]
                nn = blk.size
                self._vals_x[k:k + nn] = blk.ravel()
                self._vals_xd[k:k + nn] = 0.0
                k += nn
                blk = dl[:nl]
                nn = blk.size
                self._vals_x[k:k + nn] = blk.ravel()
                self._vals_xd[k:k + nn] = 0.0
                k += nn
                if j.master is not None:
                    nn = dthm.size
                    self._vals_x[k:k + nn] = dthm.ravel()
                    self._vals_xd[k:k + nn] = 0.0
                    k += nn
        return k

    def _snubber_terms(self, x, xdot, r, R0, want_jacobian, k):
        for s in self.snubbers:
            ct, cf = self.point_columns(s.t), self.point_columns(s.f)
            arm = self.undeformed_position(s.t) - self.undeformed_position(s.f)
            loads, dq, dqd = s.equations(x[ct], x[cf], xdot[ct], xdot[cf], arm, R0)
            eq = np.concatenate([self.layout(s.t.beam).eq_rows[s.t.point],
                                 self.layout(s.f.beam).eq_rows[s.f.point]])
            r[eq] += loads
            if want_jacobian:
                self._vals_x[k:k + 144] = dq.ravel()
                self._vals_xd[k:k + 144] = dqd.ravel()
                k += 144
        return k

    def csc(self, values: np.ndarray, scaled: bool = True) -> sp.csc_matrix:
        """Sparse matrix (CSC) from COO values on the system pattern."""
        data = np.bincount(self._coo_to_csc, weights=values, minlength=self.nnz)
        if scaled:
            data *= self._entry_scale
        return sp.csc_matrix((data, self._csc_indices, self._csc_indptr), shape=(self.n, self.n))

    # ------------------------------------------------------------------ state
    def zero_state(self) -> np.ndarray:
        """The undeformed state (all unknowns zero), shape (n,)."""
        return np.zeros(self.n)

    def rechart(self, x: np.ndarray, q_ref: np.ndarray, q_new: np.ndarray) -> np.ndarray:
        """Re-express every rotation unknown of ``x`` in the chart ``q_new``.

        ``R0_old R(p) = R0_new R(p')``: ``q(p') = conj(q_new) q_old q(p)``; the
        quaternion product keeps the branch, so the field stays continuous.
        """
        out = x.copy()
        dq = quaternion_multiply(quaternion_conjugate(q_new), q_ref)
        cols = [self.elem_cols[:, el.THETA:el.THETA + 3]]
        for lay in self.layouts:
            cols.extend(pc[None, 3:6] for pc in lay.point_cols.values())
        for c in np.concatenate(cols):
            out[c] = quaternion_to_wm(quaternion_multiply(dq, wm_to_quaternion(x[c])))
        return out

    def rotation_columns(self) -> np.ndarray:
        """All (k, 3) column triples that hold rotation parameters."""
        cols = [self.elem_cols[:, el.THETA:el.THETA + 3]]
        for lay in self.layouts:
            cols.extend(pc[None, 3:6] for pc in lay.point_cols.values())
        return np.concatenate(cols)

    def element_values(self, x, xdot=None, inputs: Inputs = Inputs(), q_ref=None):
        """Raw element residual rows (n_elements, 30) at ``x`` (no Jacobian);
        used to recover point kinematics by the half-element extrapolation."""
        q_ref = np.array([1.0, 0, 0, 0]) if q_ref is None else q_ref
        xdot = np.zeros_like(x) if xdot is None else xdot
        self.residual(x, xdot, inputs, q_ref, want_jacobian=False)
        return self._res.copy()

    def point_states(self, x, q_ref):
        """Per beam: point displacements (N+1, 3) and chart parameters (N+1, 3).

        Point ``j >= 1`` from the end side of element ``j-1`` (``u = -f_F^e``,
        ``theta = -f_M^e``), point 0 from the start side of element 0; these
        equal the point unknowns where a point is exposed.
        """
        res = self.element_values(x, q_ref=q_ref)
        out = {}
        for lay in self.layouts:
            e = res[lay.elem_slice]
            u = np.vstack([e[0:1, el.ROW_FF_S:el.ROW_FF_S + 3],
                           -e[:, el.ROW_FF_E:el.ROW_FF_E + 3]])
            th = np.vstack([e[0:1, el.ROW_FM_S:el.ROW_FM_S + 3],
                            -e[:, el.ROW_FM_E:el.ROW_FM_E + 3]])
            out[lay.beam.name] = (u, th)
        return out
