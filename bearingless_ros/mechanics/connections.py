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

from numba import njit

from .linalg3 import cross, mm, mv
from .rotations import q_matrix_and_derivatives, rotation_matrix_and_derivatives

__all__ = ["PointRef", "Joint", "Snubber", "Clevis", "Damper", "joint_equations", "snubber_equations",
           "snubber_relative_motion", "damper_equations"]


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


@dataclass(frozen=True)
class Damper:
    """Axial spring-damper (lag damper) between beam point ``a`` and beam
    point ``b`` or, when ``b`` is ``None``, the fixed hub point ``hub_point``
    (m, frame a).

    It acts along the line joining the two deformed attachment points
    ``x = X + u`` (frame a)::

        d = x_b - x_a,  l = |d|,  n = d / l
        stroke  s     = l - L0                  (L0: undeformed distance), m
        rate    s_dot = n . (u_b_dot - u_a_dot), m/s
        tension T     = K s + c s_dot,          N (positive pulls the points together)
        load on a: +T n,   load on b: -T n      (frame a)

    ``s_dot`` is the objective elongation rate: the hub-frame rotation adds
    ``omega x d`` to the relative velocity, which is normal to ``n``.  The
    loads lie on the line of the points, so they are in exact moment balance
    and the damper dissipates exactly ``c s_dot^2``.

    ``stiffness`` K (N/m) and ``damping`` c (N s/m); ``Damper.elastomeric``
    builds them from an elastomer's storage stiffness K', loss factor eta and
    reference frequency: K = K', c = eta K' / omega_ref (the loss stiffness
    K'' = eta K' matched at omega_ref).
    """

    name: str
    a: PointRef
    b: PointRef | None = None
    stiffness: float = 0.0
    damping: float = 0.0
    hub_point: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @staticmethod
    def elastomeric(name: str, a: PointRef, b: PointRef | None, storage_stiffness: float, loss_factor: float,
                    reference_frequency_hz: float, hub_point=(0.0, 0.0, 0.0)) -> "Damper":
        """An elastomeric damper: ``K = K'`` (N/m), ``c = eta K' / (2 pi f_ref)`` (N s/m)."""
        if reference_frequency_hz <= 0:
            raise ValueError("the reference frequency must be positive")
        c = loss_factor * storage_stiffness / (2.0 * np.pi * reference_frequency_hz)
        return Damper(name, a, b, float(storage_stiffness), float(c), np.asarray(hub_point, dtype=float))


# --------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def _skew_into(v, out):
    out[0, 0] = 0.0
    out[0, 1] = -v[2]
    out[0, 2] = v[1]
    out[1, 0] = v[2]
    out[1, 1] = 0.0
    out[1, 2] = -v[0]
    out[2, 0] = -v[1]
    out[2, 1] = v[0]
    out[2, 2] = 0.0


@njit(cache=True)
def joint_equations(us, ths, um, thm, lam, R0, u_ground, theta_ground, axes, nt, rotation, offset,
                    grounded, c, dc, loads, dl, dthm):
    """Constraint residual and joint loads (Eqs. 7-9) with their derivatives.

    Inputs: slave/master displacement (m) and chart rotation parameters (3,),
    multipliers ``lam`` (n_rows,), chart reference ``R0``, ground motion
    ``u_ground``/``theta_ground`` (used when ``grounded``), ``axes`` (>= nt, 3)
    of the constrained translations, ``rotation`` flag, arm ``offset`` d.
    Outputs (overwritten): ``c`` (n_rows,), ``dc`` (n_rows, 12) w.r.t.
    (us, ths, um, thm); ``loads`` (12,) on slave (f, m) and master (f, m);
    ``dl`` (12, n_rows) w.r.t. lam; ``dthm`` (12, 3) w.r.t. thm.
    """
    n = nt + (3 if rotation else 0)
    c[:] = 0.0
    dc[:] = 0.0
    loads[:] = 0.0
    dl[:] = 0.0
    dthm[:] = 0.0
    du = np.empty(3)
    rd = np.zeros(3)
    drd = np.zeros((3, 3))
    if grounded:
        for a in range(3):
            du[a] = us[a] - u_ground[a]
    else:
        R, dR = rotation_matrix_and_derivatives(thm)
        Rt = np.empty((3, 3))
        mm(R0, R, Rt)
        mv(Rt, offset, rd)
        tmp = np.empty((3, 3))
        col = np.empty(3)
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
            dc[nt + a, 3 + a] = 1.0
            if not grounded:
                dc[nt + a, 9 + a] = -1.0
    f = np.zeros(3)
    m = np.zeros(3)
    for i in range(nt):
        for a in range(3):
            f[a] += axes[i, a] * lam[i]
            dl[a, i] = axes[i, a]
    if rotation:
        for a in range(3):
            m[a] = lam[nt + a]
            dl[3 + a, nt + a] = 1.0
    for a in range(3):
        loads[a] = f[a]
        loads[3 + a] = m[a]
    if not grounded:
        rxf = np.empty(3)
        cross(rd, f, rxf)
        sr = np.empty((3, 3))
        _skew_into(rd, sr)
        sf = np.empty((3, 3))
        _skew_into(f, sf)
        for a in range(3):
            loads[6 + a] = -f[a]
            loads[9 + a] = -m[a] - rxf[a]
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


@njit(cache=True)
def snubber_relative_motion(qt, qf, qt_dot, qf_dot, offset, R0, Kb, Cb):
    """``(du, dth, du_obj, dth_dot, K_a, C_a)`` of a snubber as its spring and
    damper see them (module docstring; energy and dissipation bookkeeping)."""
    R, _ = rotation_matrix_and_derivatives(qf[3:6])
    Q, _ = q_matrix_and_derivatives(qf[3:6])
    Rt = R0 @ R
    w = Q @ qf_dot[3:6]
    du = qt[0:3] - qf[0:3] - (Rt @ offset - offset)
    dud = qt_dot[0:3] - qf_dot[0:3] - Rt @ np.cross(w, offset)
    v = dud - np.cross(Rt @ w, du)
    return du, qt[3:6] - qf[3:6], v, qt_dot[3:6] - qf_dot[3:6], Rt @ Kb @ Rt.T, Rt @ Cb @ Rt.T


@njit(cache=True)
def snubber_equations(qt, qf, qt_dot, qf_dot, offset, R0, Kb, Kt, Cb, Ct, loads, dq, dqd):
    """Snubber loads (Eqs. 13-14, module docstring) and their derivatives.

    ``q = (u, theta)`` (6,) of each point and their rates; ``offset`` the arm
    d = X_t - X_f; ``Kb, Cb`` translational stiffness/damping in the
    undeformed axes, ``Kt, Ct`` rotational (3, 3 each).  Outputs
    (overwritten): ``loads`` (12,) on t (f, m) then on f (f, m), frame a;
    ``dq``/``dqd`` (12, 12) w.r.t. (u_t, th_t, u_f, th_f) and their rates.
    """
    d = offset
    thf = qf[3:6]
    thf_dot = qf_dot[3:6]
    Rl, dRl = rotation_matrix_and_derivatives(thf)
    Q, dQ = q_matrix_and_derivatives(thf)
    R = R0 @ Rl
    dR = np.empty((3, 3, 3))
    for k in range(3):
        dR[k] = R0 @ dRl[k]
    arm = R @ d
    w = Q @ thf_dot
    om = R @ w
    du = qt[0:3] - qf[0:3] - (arm - d)
    dud = qt_dot[0:3] - qf_dot[0:3] - R @ np.cross(w, d)
    v = dud - np.cross(om, du)
    Ka = R @ Kb @ R.T
    Ca = R @ Cb @ R.T
    dth = qt[3:6] - qf[3:6]
    dthd = qt_dot[3:6] - qf_dot[3:6]
    Ft = -(Ka @ du) - Ca @ v
    Mt = -(Kt @ dth) - Ct @ dthd
    sep = d + qt[0:3] - qf[0:3]
    sxf = np.cross(sep, Ft)
    for a in range(3):
        loads[a] = Ft[a]
        loads[3 + a] = Mt[a]
        loads[6 + a] = -Ft[a]
        loads[9 + a] = -Mt[a] - sxf[a]
    eye = np.eye(3)
    ddu = np.zeros((3, 12))
    ddu[:, 0:3] = eye
    ddu[:, 6:9] = -eye
    for k in range(3):
        ddu[:, 9 + k] = -(dR[k] @ d)
    som = np.empty((3, 3))
    _skew_into(om, som)
    dv = -(som @ ddu)
    dvd = np.zeros((3, 12))
    dvd[:, 0:3] = eye
    dvd[:, 6:9] = -eye
    for k in range(3):
        dwk = dQ[k] @ thf_dot
        d_dud = -(dR[k] @ np.cross(w, d) + R @ np.cross(dwk, d))
        d_om = dR[k] @ w + R @ dwk
        dv[:, 9 + k] += d_dud - np.cross(d_om, du)
    sd = np.empty((3, 3))
    _skew_into(d, sd)
    sdu = np.empty((3, 3))
    _skew_into(du, sdu)
    dvd[:, 9:12] = R @ sd @ Q + sdu @ R @ Q
    dF = -(Ka @ ddu) - Ca @ dv
    dFd = -(Ca @ dvd)
    for k in range(3):
        dKa = dR[k] @ Kb @ R.T + R @ Kb @ dR[k].T
        dCa = dR[k] @ Cb @ R.T + R @ Cb @ dR[k].T
        dF[:, 9 + k] -= dKa @ du + dCa @ v
    dq[:] = 0.0
    dqd[:] = 0.0
    dq[0:3] = dF
    dqd[0:3] = dFd
    dq[3:6, 3:6] = -Kt
    dq[3:6, 9:12] = Kt
    dqd[3:6, 3:6] = -Ct
    dqd[3:6, 9:12] = Ct
    dq[6:9] = -dF
    dqd[6:9] = -dFd
    ss = np.empty((3, 3))
    _skew_into(sep, ss)
    sF = np.empty((3, 3))
    _skew_into(Ft, sF)
    dq[9:12] = -dq[3:6] - ss @ dF
    dq[9:12, 0:3] += sF
    dq[9:12, 6:9] -= sF
    dqd[9:12] = -dqd[3:6] - ss @ dFd


@njit(cache=True)
def damper_equations(xa, xb, va, vb, free_length, K, c, loads, G, Gd):
    """Axial damper (``Damper``): tension and its derivatives.

    ``xa, xb`` deformed positions (3,), ``va, vb`` their rates (frame a).
    Outputs (overwritten): ``loads`` (6,) = force on a then on b;
    ``G = d(T n)/d d`` and ``Gd = d(T n)/d d_dot`` (3, 3), ``d = xb - xa``
    (so d loads_a / d u_b = G, d loads_a / d u_a = -G, and opposite for b).
    Returns ``(stroke, rate, tension)``.
    """
    l2 = 0.0
    for i in range(3):
        l2 += (xb[i] - xa[i]) ** 2
    ln = np.sqrt(l2)
    n = np.empty(3)
    dd = np.empty(3)
    for i in range(3):
        n[i] = (xb[i] - xa[i]) / ln
        dd[i] = vb[i] - va[i]
    rate = n[0] * dd[0] + n[1] * dd[1] + n[2] * dd[2]
    stroke = ln - free_length
    T = K * stroke + c * rate
    dT = np.empty(3)
    for i in range(3):
        dT[i] = K * n[i] + c * (dd[i] - n[i] * rate) / ln
    for i in range(3):
        loads[i] = T * n[i]
        loads[3 + i] = -T * n[i]
        for j in range(3):
            p = (1.0 if i == j else 0.0) - n[i] * n[j]
            G[i, j] = n[i] * dT[j] + T * p / ln
            Gd[i, j] = c * n[i] * n[j]
    return stroke, rate, T
