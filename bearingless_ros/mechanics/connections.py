"""Connections between beam points: rigid joints (Lagrange multipliers) and snubbers.

A connection is described once here, in terms of the kinematics of the points
it joins, and turned into rows and columns of the sparse system by
``system.StructuralSystem``.  The rotor's clevis, its hub, a pitch link or an
extra flexbeam are all instances of ``Joint`` (paper Eq. 12: "simply adding
individual energy equations").

Joint (paper Eqs. 7–9, formulation "Multibody")
    A slave point is tied to a master point (or to the ground = hub) with a
    constant offset ``d = X_slave - X_master`` (undeformed, frame *a*)::

        C_u = n_k . (u_s - u_m - (R_m - I) d) = 0     (Eq. 8), k over axes
        C_theta = theta_s - theta_m = 0                 (Eq. 7)

    For the ground ``u_m = u_p`` (prescribed, default 0) and ``theta_m`` is the
    chart parameter of a prescribed rotation (Eq. 9 for a cantilever).
    The multipliers are loads: ``f = sum_k lambda_k n_k`` (N) and
    ``m = lambda_theta`` (N m) act on the slave; the master receives ``-f``
    and ``-m - (R_m d) x f`` so that the rigid link is in equilibrium.  Hence
    ``(f, m)`` is the load the joint exerts on the slave beam and ``-(f, m)``
    is what the slave beam transmits to the clevis (or to the hub).

Snubber (paper Eqs. 13–14)
    A 6-DOF spring and damper between points *t* (torque tube) and *f*
    (flexbeam), diagonal in the snubber axes ``E`` (columns, frame *a*, given
    in the undeformed configuration).  The snubber is mounted on the
    flexbeam: the offset ``d = X_t - X_f`` is a rigid arm carried by the
    flexbeam section (as for the clevis, Eq. 8) and the axes turn with that
    section (``R_f``, the flexbeam point's rotation)::

        du       = u_t - u_f - (R_f - I) d                 relative displacement
        du_dot   = u_t_dot - u_f_dot - R_f (w_f x d),      w_f = Q(th_f) th_f_dot
        du_obj   = du_dot - omega_f x du,                  omega_f = R_f w_f
        K_a = R_f E K_u E^T R_f^T,  C_a likewise
        F_t = -K_a du - C_a du_obj,       M_t = -E K_th E^T dth - E C_th E^T dth_dot
        F_f = -F_t,                        M_f = -M_t - (x_t - x_f) x F_t

    with ``dth = th_t - th_f`` (the paper's Eq. 13 on rotation parameters) and
    ``x`` the deformed positions.  Because the spring energy
    ``1/2 du . K_a du`` does not change under a rigid rotation of both points,
    the loads are in exact moment balance, and the translational damper's
    power is exactly ``-du_obj . C_a du_obj``.  The rotational part is
    balanced and energy consistent to first order in the rotations.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rotations import q_matrix_and_derivatives, rotation_matrix_and_derivatives, skew

__all__ = ["PointRef", "Joint", "Snubber", "Clevis"]


@dataclass(frozen=True)
class PointRef:
    """Point ``point`` (0..N) of beam ``beam``."""

    beam: str
    point: int

    def __str__(self) -> str:
        return f"{self.beam}[{self.point}]"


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
    rotation : whether the three rotations are tied (Eq. 7)
    prescribed_displacement : (3,) ground displacement (m), scaled by the
        load factor
    prescribed_rotation : (3,) ground rotation vector (rad), scaled likewise
    role : ``hub`` (cantilever at the hub, Eq. 9), ``clevis`` (Eqs. 7-8),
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

    def equations(self, us, ths, um, thm, lam, R0, u_ground, theta_ground):
        """Constraint residual and joint loads with their derivatives.

        Parameters
        ----------
        us, ths : slave displacement (m) and rotation parameters (3,)
        um, thm : master ones (ignored for ground)
        lam : (n_rows,) multipliers
        R0 : (3, 3) chart reference rotation
        u_ground : (3,) prescribed ground displacement (m), for ground joints
        theta_ground : (3,) chart parameters of the prescribed ground rotation

        Returns
        -------
        c : (n_rows,) constraint residual
        dc : (n_rows, 12) d c / d (us, ths, um, thm)
        loads : (12,) loads on slave (f, m) and master (f, m), frame *a*
        dloads_dlam : (12, n_rows)
        dloads_dthm : (12, 3) derivative of the loads w.r.t. the master rotation
        """
        nt = self.n_translation
        n = self.n_rows
        ax = np.asarray(self.axes, dtype=float)
        c = np.zeros(n)
        dc = np.zeros((n, 12))
        if self.master is None:
            du = us - u_ground
            rd = np.zeros(3)
            drd = np.zeros((3, 3))
        else:
            R, dR = rotation_matrix_and_derivatives(thm)
            d = np.asarray(self.offset, dtype=float)
            rd = R0 @ R @ d                                   # R_m d
            drd = np.column_stack([R0 @ dR[k] @ d for k in range(3)])
            du = us - um - (rd - d)
        c[:nt] = ax @ du
        dc[:nt, 0:3] = ax
        if self.master is not None:
            dc[:nt, 6:9] = -ax
            dc[:nt, 9:12] = -ax @ drd
        if self.rotation:
            other = theta_ground if self.master is None else thm
            c[nt:] = ths - other
            dc[nt:, 3:6] = np.eye(3)
            if self.master is not None:
                dc[nt:, 9:12] = -np.eye(3)
        f = ax.T @ lam[:nt]
        m = lam[nt:] if self.rotation else np.zeros(3)
        loads = np.zeros(12)
        dl = np.zeros((12, n))
        loads[0:3] = f
        loads[3:6] = m
        dl[0:3, :nt] = ax.T
        if self.rotation:
            dl[3:6, nt:] = np.eye(3)
        dthm = np.zeros((12, 3))
        if self.master is not None:
            loads[6:9] = -f
            loads[9:12] = -m - np.cross(rd, f)
            dl[6:9, :nt] = -ax.T
            dl[9:12, :nt] = -skew(rd) @ ax.T
            if self.rotation:
                dl[9:12, nt:] = -np.eye(3)
            dthm[9:12] = skew(f) @ drd
        return c, dc, loads, dl, dthm


@dataclass(frozen=True)
class Snubber:
    """Elastomeric snubber between torque-tube point ``t`` and flexbeam point ``f``.

    Stiffness ``k_u`` (N/m), ``k_theta`` (N m/rad), damping ``c_u`` (N s/m),
    ``c_theta`` (N m s/rad), each per axis of ``axes`` (rows = unit vectors in
    frame *a*; default hub axes).
    """

    name: str
    t: PointRef
    f: PointRef
    k_u: np.ndarray = field(default_factory=lambda: np.zeros(3))
    k_theta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    c_u: np.ndarray = field(default_factory=lambda: np.zeros(3))
    c_theta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))

    def matrices(self):
        """(K_u, K_theta, C_u, C_theta), each (3, 3) in frame *a*."""
        e = np.asarray(self.axes, dtype=float).T
        return tuple(e @ np.diag(np.asarray(v, dtype=float)) @ e.T
                     for v in (self.k_u, self.k_theta, self.c_u, self.c_theta))

    def equations(self, qt, qf, qt_dot, qf_dot, offset, R0):
        """Snubber loads and derivatives.

        ``q = (u, theta)`` (6,) of each point, ``q_dot`` their rates, ``offset``
        the arm ``d = X_t - X_f`` (3,), ``R0`` the chart reference rotation.
        Returns ``loads`` (12,) = loads on t (f, m) then on f (f, m), frame a;
        ``dq`` (12, 12) w.r.t. ``(q_t, q_f)`` and ``dq_dot`` (12, 12) w.r.t.
        ``(q_t_dot, q_f_dot)``.  Column blocks: 0:3 u_t, 3:6 th_t, 6:9 u_f,
        9:12 th_f.
        """
        Kb, Kt, Cb, Ct = self.matrices()
        d = np.asarray(offset, dtype=float)
        thf, thf_dot = qf[3:6], qf_dot[3:6]
        Rl, dRl = rotation_matrix_and_derivatives(thf)
        Q, dQ = q_matrix_and_derivatives(thf)
        R = R0 @ Rl                                      # R_f
        dR = [R0 @ dRl[k] for k in range(3)]
        arm = R @ d
        w = Q @ thf_dot
        om = R @ w                                       # spatial angular velocity of f
        du = qt[0:3] - qf[0:3] - (arm - d)
        dud = qt_dot[0:3] - qf_dot[0:3] - R @ np.cross(w, d)
        v = dud - np.cross(om, du)                       # objective relative rate
        Ka, Ca = R @ Kb @ R.T, R @ Cb @ R.T
        dth = qt[3:6] - qf[3:6]
        dthd = qt_dot[3:6] - qf_dot[3:6]
        Ft = -Ka @ du - Ca @ v
        Mt = -Kt @ dth - Ct @ dthd
        sep = d + qt[0:3] - qf[0:3]                      # x_t - x_f
        loads = np.concatenate([Ft, Mt, -Ft, -Mt - np.cross(sep, Ft)])

        # d du: (3, 12)
        ddu = np.zeros((3, 12))
        ddu[:, 0:3] = np.eye(3)
        ddu[:, 6:9] = -np.eye(3)
        ddu[:, 9:12] = -np.column_stack([dR[k] @ d for k in range(3)])
        # d v / d q and d v / d q_dot: (3, 12)
        dv = -skew(om) @ ddu
        dvd = np.zeros((3, 12))
        dvd[:, 0:3] = np.eye(3)
        dvd[:, 6:9] = -np.eye(3)
        for k in range(3):
            dwk = dQ[k] @ thf_dot
            d_dud = -(dR[k] @ np.cross(w, d) + R @ np.cross(dwk, d))
            d_om = dR[k] @ w + R @ dwk
            dv[:, 9 + k] += d_dud - np.cross(d_om, du)
        dvd[:, 9:12] = R @ skew(d) @ Q + skew(du) @ R @ Q
        # d F_t = -(dKa du + Ka ddu) - (dCa v + Ca dv)
        dF = -Ka @ ddu - Ca @ dv
        dFd = -Ca @ dvd
        for k in range(3):
            dKa = dR[k] @ Kb @ R.T + R @ Kb @ dR[k].T
            dCa = dR[k] @ Cb @ R.T + R @ Cb @ dR[k].T
            dF[:, 9 + k] -= dKa @ du + dCa @ v
        dq = np.zeros((12, 12))
        dqd = np.zeros((12, 12))
        dq[0:3], dqd[0:3] = dF, dFd
        dq[3:6, 3:6], dq[3:6, 9:12] = -Kt, Kt
        dqd[3:6, 3:6], dqd[3:6, 9:12] = -Ct, Ct
        dq[6:9], dqd[6:9] = -dF, -dFd
        # M_f = -M_t - sep x F_t:  d(-sep x F_t) = F_t~ d(sep) - sep~ d(F_t)
        ss = skew(sep)
        dq[9:12] = -dq[3:6] - ss @ dF
        dq[9:12, 0:3] += skew(Ft)
        dq[9:12, 6:9] -= skew(Ft)
        dqd[9:12] = -dqd[3:6] - ss @ dFd
        return loads, dq, dqd

    def relative_motion(self, qt, qf, qt_dot, qf_dot, offset, R0):
        """``(du, dth, du_obj, dth_dot, K_a, C_a)`` as the spring and damper
        see them (for energy and dissipation bookkeeping)."""
        Kb, _, Cb, _ = self.matrices()
        d = np.asarray(offset, dtype=float)
        R = R0 @ rotation_matrix_and_derivatives(qf[3:6])[0]
        w = q_matrix_and_derivatives(qf[3:6])[0] @ qf_dot[3:6]
        du = qt[0:3] - qf[0:3] - (R @ d - d)
        dud = qt_dot[0:3] - qf_dot[0:3] - R @ np.cross(w, d)
        v = dud - np.cross(R @ w, du)
        return du, qt[3:6] - qf[3:6], v, qt_dot[3:6] - qf_dot[3:6], R @ Kb @ R.T, R @ Cb @ R.T


@dataclass(frozen=True)
class Clevis:
    """Rigid clevis (paper Sec. 2.2): the blade root (``master``) and the
    outboard ends of the flexbeams and the torque tube (``members``) move as
    one rigid body.  Expands into one full joint per member (Eqs. 7-8) with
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
