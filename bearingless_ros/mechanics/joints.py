"""Rigid joints (Lagrange multipliers): the clevis, the hub clamps, supports
and the translations of hinges.

Joint (docs/theory.md (T20) – (T22); the paper's Eqs. 7–9)
    A slave point is tied to a master point (or to the ground = hub) with a
    constant offset ``d = X_slave - X_master`` (undeformed, frame *a*)::

        C_u = n_k . (u_s - u_m - (R_m - I) d) = 0     (T21), k over axes
        C_theta = theta_s - theta_m = 0                 (T21)

    For the ground ``u_m = u_p`` (prescribed, default 0) and ``theta_m`` is the
    chart parameter of a prescribed rotation ((T21) for a cantilever).
    The multipliers are loads: ``f = sum_k lambda_k n_k`` (N) and
    ``m = lambda_theta`` (N m) act on the slave; the master receives ``-f``
    and ``-m - (R_m d) x f`` so that the rigid link is in equilibrium.  Hence
    ``(f, m)`` is the load the joint exerts on the slave beam and ``-(f, m)``
    is what the slave beam transmits to the clevis (or to the hub).

A ``Clevis`` expands into one full joint per member; the rotor's clevis, its
hub, an extra flexbeam are all instances of ``Joint`` (docs/theory.md (T20); the paper: "simply
adding individual energy equations").  ``pack_joints`` turns them into the
``JointPack`` the compiled assembly reads; ``assemble_joints`` adds their
rows and loads, ``joint_pattern`` declares where its Jacobian entries go.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from .beam import PointRef
from .linalg3 import cross, mm, mv, skew_into
from .rotations import (quaternion_conjugate, quaternion_multiply, quaternion_to_wm, rotation_into,
                        rotation_vector_to_quaternion)

__all__ = ["Joint", "Clevis", "JointPack", "pack_joints", "joint_pattern", "joint_equations", "assemble_joints"]


@dataclass(frozen=True)
class Joint:
    """Rigid joint of ``slave`` to ``master`` (``None`` = ground/hub).

    Attributes
    ----------
    name : label used in results (e.g. ``clevis/flexbeam_1``, ``hub/flexbeam_1``)
    slave, master : points joined
    offset : (3,) ``d = X_slave - X_master`` in frame *a* (m); ignored for ground
    axes : (k, 3) unit vectors (frame *a*) of the constrained translations;
        default all three hub axes
    rotation : whether the three rotations are tied (T21)
    prescribed_displacement : (3,) ground displacement (m), scaled by the
        load factor
    prescribed_rotation : (3,) ground rotation vector (rad), scaled likewise
    role : ``hub`` (cantilever at the hub, (T21)), ``clevis`` ((T21)),
        ``support`` or ``joint``; only used to report results
    """

    name: str
    slave: PointRef
    master: PointRef | None = None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    rotation: bool = True
    prescribed_displacement: np.ndarray = field(default_factory=lambda: np.zeros(3))
    prescribed_rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    role: str = "joint"

    @property
    def n_rows(self) -> int:
        return len(self.axes) + (3 if self.rotation else 0)

    @property
    def n_translation(self) -> int:
        return len(self.axes)


@dataclass(frozen=True)
class Clevis:
    """Rigid clevis (paper Sec. 2.2): the blade root (``master``) and the
    outboard ends of the flexbeams and the torque tube (``members``) move as
    one rigid body.  Expands into one full joint per member ((T21)) with
    the constant offset taken from the undeformed geometry; their multipliers
    are the clevis loads.
    """

    name: str
    master: PointRef
    members: tuple[PointRef, ...]

    def joints(self, positions: dict[PointRef, np.ndarray]) -> list[Joint]:
        """Joints tying each member to the master; ``positions`` are the
        undeformed positions (3,) of the points (m, frame a)."""
        x0 = positions[self.master]
        return [Joint(f"{self.name}/{m.beam}", m, self.master, offset=positions[m] - x0, role="clevis")
                for m in self.members]


class JointPack(NamedTuple):
    """Every joint's arrays for the compiled assembly (n_j joints, a joint's
    unused slots -1).

    slave, master : (n_j, 6) columns of the points' (u, theta); master -1: ground
    multipliers, rows : (n_j, 6) multiplier columns and constraint rows (the first n_rows)
    n_translation : (n_j,) constrained translations;  rotation : (n_j,) rotations tied
    axes : (n_j, 3, 3) rows: the constrained translation directions (frame a)
    offset : (n_j, 3) arm d = X_slave - X_master (m, frame a)
    prescribed_displacement, prescribed_rotation : (n_j, 3) ground motion (m, rad)
    slave_rows, master_rows : (n_j, 6) the points' equilibrium rows
    charts : (n_j,) chart row the joint's points share
    """

    slave: np.ndarray
    master: np.ndarray
    multipliers: np.ndarray
    rows: np.ndarray
    n_translation: np.ndarray
    rotation: np.ndarray
    axes: np.ndarray
    offset: np.ndarray
    prescribed_displacement: np.ndarray
    prescribed_rotation: np.ndarray
    slave_rows: np.ndarray
    master_rows: np.ndarray
    charts: np.ndarray


def pack_joints(joints: list[Joint], indices, charts) -> JointPack:
    """The ``JointPack`` of ``joints`` in the layout ``indices``
    (``indices.SystemIndices``) and charts ``charts``
    (``charts.RotationCharts``)."""
    nj = len(joints)
    p = JointPack(
        slave=np.zeros((nj, 6), dtype=np.int64), master=np.full((nj, 6), -1, dtype=np.int64),
        multipliers=np.full((nj, 6), -1, dtype=np.int64), rows=np.full((nj, 6), -1, dtype=np.int64),
        n_translation=np.zeros(nj, dtype=np.int64), rotation=np.zeros(nj, dtype=np.bool_),
        axes=np.zeros((nj, 3, 3)), offset=np.zeros((nj, 3)), prescribed_displacement=np.zeros((nj, 3)),
        prescribed_rotation=np.zeros((nj, 3)), slave_rows=np.zeros((nj, 6), dtype=np.int64),
        master_rows=np.full((nj, 6), -1, dtype=np.int64),
        charts=np.array([charts.point(j.slave) for j in joints], dtype=np.int64))
    for i, (j, jc, jr) in enumerate(zip(joints, indices.joint_cols, indices.joint_rows)):
        p.slave[i] = indices.point_columns(j.slave)
        p.slave_rows[i] = indices.point_rows(j.slave)
        if j.master is not None:
            p.master[i] = indices.point_columns(j.master)
            p.master_rows[i] = indices.point_rows(j.master)
        p.multipliers[i, :len(jc)] = jc
        p.rows[i, :len(jr)] = jr
        p.n_translation[i] = j.n_translation
        p.rotation[i] = j.rotation
        p.axes[i, :j.n_translation] = np.asarray(j.axes, dtype=float).reshape(-1, 3)
        p.offset[i] = j.offset
        p.prescribed_displacement[i] = j.prescribed_displacement
        p.prescribed_rotation[i] = j.prescribed_rotation
    return p


def joint_pattern(J: JointPack) -> list[tuple[np.ndarray, np.ndarray]]:
    """(rows, cols) blocks of the joints' Jacobian entries in the order
    ``assemble_joints`` writes them: per joint its constraint rows x the
    points' (u, theta), the points' equilibrium rows x the multipliers and,
    with a master, those rows x the master's rotation."""
    out = []
    for i in range(J.slave.shape[0]):
        n = int(J.n_translation[i]) + (3 if J.rotation[i] else 0)
        jr, jc = J.rows[i, :n], J.multipliers[i, :n]
        grounded = J.master[i, 0] < 0
        kin = J.slave[i] if grounded else np.concatenate([J.slave[i], J.master[i]])
        eq = J.slave_rows[i] if grounded else np.concatenate([J.slave_rows[i], J.master_rows[i]])
        out.append((np.repeat(jr, len(kin)), np.tile(kin, len(jr))))
        out.append((np.repeat(eq, len(jc)), np.tile(jc, len(eq))))
        if not grounded:
            out.append((np.repeat(eq, 3), np.tile(J.master[i, 3:6], len(eq))))
    return out


# --------------------------------------------------------------------- kernels
JOINT_WORK = 81              # float64 scratch of ``_joint_equations``


@njit(cache=True, error_model="numpy")
def joint_equations(us, ths, um, thm, lam, R0, u_ground, theta_ground, axes, nt, rotation, offset,
                    grounded, c, dc, loads, dl, dthm):
    """Constraint residual and joint loads ((T21), (T22)) with their derivatives.

    Inputs: slave/master displacement (m) and chart rotation parameters (3,),
    multipliers ``lam`` (n_rows,), chart reference ``R0``, ground motion
    ``u_ground``/``theta_ground`` (used when ``grounded``), ``axes`` (>= nt, 3)
    of the constrained translations, ``rotation`` flag, arm ``offset`` d.
    Outputs (overwritten): ``c`` (n_rows,), ``dc`` (n_rows, 12) w.r.t.
    (us, ths, um, thm); ``loads`` (12,) on slave (f, m) and master (f, m);
    ``dl`` (12, n_rows) w.r.t. lam; ``dthm`` (12, 3) w.r.t. thm.
    """
    want = c.size > 0          # a runtime True: a literal would be its own numba type (another compile)
    return _joint_equations(us, ths, um, thm, lam, R0, u_ground, theta_ground, axes, nt, rotation, offset,
                            grounded, c, dc, loads, dl, dthm, np.empty(JOINT_WORK), want)


@njit(cache=True, error_model="numpy", inline="always")      # a call costs ~0.35 us by its arguments alone
def _joint_equations(us, ths, um, thm, lam, R0, u_ground, theta_ground, axes, nt, rotation, offset,
                     grounded, c, dc, loads, dl, dthm, wk, want):
    """``joint_equations`` on the scratch ``wk`` (``JOINT_WORK`` floats: no
    allocation, it runs every residual); ``want`` False leaves ``dc, dl,
    dthm`` unwritten (the residual alone, the same arithmetic for ``c`` and
    ``loads``)."""
    n = nt + (3 if rotation else 0)
    c[:] = 0.0
    loads[:] = 0.0
    if want:
        dc[:] = 0.0
        dl[:] = 0.0
        dthm[:] = 0.0
    du = wk[0:3]
    rd = wk[3:6]
    f = wk[6:9]
    m = wk[9:12]
    rxf = wk[12:15]
    col = wk[15:18]
    drd = wk[18:27].reshape(3, 3)
    R = wk[27:36].reshape(3, 3)
    Rt = wk[36:45].reshape(3, 3)
    tmp = wk[45:54].reshape(3, 3)
    dR = wk[54:81].reshape(3, 3, 3)
    if grounded:
        for a in range(3):
            du[a] = us[a] - u_ground[a]
    else:
        rotation_into(thm, R, dR, want)
        mm(R0, R, Rt)
        mv(Rt, offset, rd)
        if want:
            for k in range(3):
                mm(R0, dR[k], tmp)
                mv(tmp, offset, col)
                for a in range(3):
                    drd[a, k] = col[a]
        for a in range(3):
            du[a] = us[a] - um[a] - (rd[a] - offset[a])
    for i in range(nt):
        acc = 0.0
        for a in range(3):
            acc += axes[i, a] * du[a]
            if want:
                dc[i, a] = axes[i, a]
                if not grounded:
                    dc[i, 6 + a] = -axes[i, a]
                    t = 0.0
                    for b in range(3):
                        t += axes[i, b] * drd[b, a]
                    dc[i, 9 + a] = -t
        c[i] = acc
    if rotation:
        for a in range(3):
            other = theta_ground[a] if grounded else thm[a]
            c[nt + a] = ths[a] - other
            if want:
                dc[nt + a, 3 + a] = 1.0
                if not grounded:
                    dc[nt + a, 9 + a] = -1.0
    for a in range(3):
        f[a] = 0.0
        m[a] = 0.0
    for i in range(nt):
        for a in range(3):
            f[a] += axes[i, a] * lam[i]
            if want:
                dl[a, i] = axes[i, a]
    if rotation:
        for a in range(3):
            m[a] = lam[nt + a]
            if want:
                dl[3 + a, nt + a] = 1.0
    for a in range(3):
        loads[a] = f[a]
        loads[3 + a] = m[a]
    if not grounded:
        cross(rd, f, rxf)
        for a in range(3):
            loads[6 + a] = -f[a]
            loads[9 + a] = -m[a] - rxf[a]
        if want:
            sr = tmp                          # (tmp is free now)
            skew_into(rd, sr)
            sf = Rt
            skew_into(f, sf)
            for a in range(3):
                for i in range(nt):
                    dl[6 + a, i] = -axes[i, a]
                    t = 0.0
                    for b in range(3):
                        t += sr[a, b] * axes[i, b]
                    dl[9 + a, i] = -t
                if rotation:
                    dl[9 + a, nt + a] = -1.0
                for k in range(3):
                    t = 0.0
                    for b in range(3):
                        t += sf[a, b] * drd[b, k]
                    dthm[9 + a, k] = t
    return n


@njit(cache=True, error_model="numpy")
def _ground_rotation(q_chart, lf, phi, out):
    """``out`` (3,): the chart parameters of the prescribed ground rotation
    ``lf phi`` (rotation vector, rad) in the chart of quaternion ``q_chart``,
    ``wm(conj(q_chart) q(lf phi))``.  A zero rotation (the usual hub clamp)
    skips the quaternion of ``lf phi``: it is exactly (1, 0, 0, 0)."""
    if phi[0] == 0.0 and phi[1] == 0.0 and phi[2] == 0.0:
        den = 1.0 + q_chart[0]
        for i in range(3):
            out[i] = 4.0 * -q_chart[i + 1] / den
        return
    qc = quaternion_conjugate(q_chart)
    th = quaternion_to_wm(quaternion_multiply(qc, rotation_vector_to_quaternion(lf * phi)))
    for i in range(3):
        out[i] = th[i]


@njit(cache=True, error_model="numpy")
def assemble_joints(x, R0, q_ref, lf, J, r, vx, vxd, k, want):
    """All joints ((T21), (T22)): constraint rows and multiplier loads, in the
    chart (row ``charts[j]``) that the joint's points share; ``J`` the
    ``JointPack``.  Pattern order: ``joint_pattern``."""
    slave, master, lam_cols, con_rows = J.slave, J.master, J.multipliers, J.rows
    nt, rot, axes, offset, u_pres, rot_pres = (J.n_translation, J.rotation, J.axes, J.offset,
                                                J.prescribed_displacement, J.prescribed_rotation)
    eq_s, eq_m, charts = J.slave_rows, J.master_rows, J.charts
    nj = slave.shape[0]
    wk = np.empty(JOINT_WORK)
    c = np.empty(6)
    dc = np.empty((6, 12))
    loads = np.empty(12)
    dl = np.empty((12, 6))
    dthm = np.empty((12, 3))
    lam = np.empty(6)
    us = np.empty(3)
    ths = np.empty(3)
    um = np.empty(3)
    thm = np.empty(3)
    unused = np.zeros(3)
    ground = np.empty(6)
    for j in range(nj):
        grounded = master[j, 0] < 0
        n = nt[j] + (3 if rot[j] else 0)
        for i in range(6):
            lam[i] = 0.0
        for i in range(n):
            lam[i] = x[lam_cols[j, i]]
        for a in range(3):
            us[a] = x[slave[j, a]]
            ths[a] = x[slave[j, 3 + a]]
            um[a] = 0.0
            thm[a] = 0.0
            if not grounded:
                um[a] = x[master[j, a]]
                thm[a] = x[master[j, 3 + a]]
        # the ground's motion only where the equations read it (a grounded joint; its rotation
        # only for a rotation joint): four small allocations fewer per joint otherwise
        ug = unused
        th_g = unused
        if grounded:
            for a in range(3):
                ground[a] = lf * u_pres[j, a]
            ug = ground
        if grounded and rot[j]:
            _ground_rotation(q_ref[charts[j]], lf, rot_pres[j], ground[3:6])
            th_g = ground[3:6]
        _joint_equations(us, ths, um, thm, lam, R0[charts[j]], ug, th_g, axes[j], nt[j], rot[j], offset[j], grounded,
                         c, dc, loads, dl, dthm, wk, want)
        neq = 6 if grounded else 12
        for i in range(n):
            r[con_rows[j, i]] += c[i]
        for a in range(6):
            r[eq_s[j, a]] += loads[a]
            if not grounded:
                r[eq_m[j, a]] += loads[6 + a]
        if want:
            nkin = 6 if grounded else 12
            for i in range(n):
                for q in range(nkin):
                    vx[k] = dc[i, q]
                    vxd[k] = 0.0
                    k += 1
            for a in range(neq):
                for i in range(n):
                    vx[k] = dl[a, i]
                    vxd[k] = 0.0
                    k += 1
            if not grounded:
                for a in range(12):
                    for q in range(3):
                        vx[k] = dthm[a, q]
                        vxd[k] = 0.0
                        k += 1
    return k
