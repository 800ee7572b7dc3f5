"""Plain result arrays of a solved state, per beam and per joint.

All positions, displacements and rotations are in the hub frame *a* (m, rad);
element forces and moments are in the deformed section frame *B* (N, N m)
and, for convenience, also in *a*.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from numba import njit

from ..mechanics import element as el
from ..mechanics.rotations import (
    azimuth_matrix,
    azimuth_quaternion,
    matrix_to_quaternion,
    quaternion_multiply,
    quaternion_to_matrix,
    wm_to_quaternion,
)
from ..mechanics.system import Inputs, StructuralSystem

__all__ = ["BeamResult", "JointLoad", "ConnectionLoad", "beam_results", "beam_results_and_states",
           "joint_loads", "clevis_loads", "hub_reactions", "applied_point_loads", "global_balance", "Probe",
           "quaternion_to_rotation_vector"]


class _Plain:
    """Mixin: the dataclass as plain JSON-ready data (arrays as lists)."""

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}



def quaternion_to_rotation_vector(q: np.ndarray) -> np.ndarray:
    """Principal rotation vector (rad, angle <= pi) of a unit quaternion."""
    q = np.asarray(q, dtype=float)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-15:
        return 2.0 * q[1:]
    return (2.0 * np.arctan2(s, q[0]) / s) * q[1:]


@dataclass
class BeamResult(_Plain):
    """Deformed state of one beam.

    s : (N+1,) arc length of the points (m)
    points : (N+1, 3) deformed point positions (m)
    displacements : (N+1, 3) point displacements (m)
    rotations : (N+1, 3) rotation vectors of the sections, b to B (rad)
    orientations : (N+1, 4) quaternions (w, x, y, z) of the deformed section
        frames B relative to the hub frame
    s_elements : (N,) arc length of element centres (m)
    forces, moments : (N, 3) internal force (N) and moment (N m), frame B
    forces_hub, moments_hub : (N, 3) the same in frame a
    """

    name: str
    s: np.ndarray
    points: np.ndarray
    displacements: np.ndarray
    rotations: np.ndarray
    orientations: np.ndarray
    s_elements: np.ndarray
    forces: np.ndarray
    moments: np.ndarray
    forces_hub: np.ndarray
    moments_hub: np.ndarray

    @property
    def tip_displacement(self) -> np.ndarray:
        """Displacement (3,) of the last point (m)."""
        return self.displacements[-1]



@dataclass
class JointLoad(_Plain):
    """Load a joint exerts on its slave beam (hub frame a, and slave section frame).

    ``force``/``moment`` (N, N m) act on the slave beam at its joint point;
    the slave beam transmits the opposite to the joint (clevis or hub).
    ``force_local``/``moment_local`` are the same in the slave point's deformed
    section frame B.
    """

    name: str
    slave: str
    master: str | None
    force: np.ndarray
    moment: np.ndarray
    force_local: np.ndarray
    moment_local: np.ndarray



def _beam_plan(system: StructuralSystem) -> tuple:
    """Index arrays of ``_beam_arrays`` for all beams at once (cached on the
    system: layouts, meshes and charts are fixed): per beam its first point
    and element in the concatenated arrays, each element's unknown columns,
    the undeformed points and the undeformed section frames of points and
    elements, and the chart row of every point and element."""
    plan = getattr(system, "_beam_plan_cache", None)
    if plan is None:
        p_off, e_off = [0], [0]
        cols, xp, pf, ef, pch, ech, erow = [], [], [], [], [], [], []
        for lay in system.layouts:
            b = lay.beam
            erows, prows = system.chart_rows(b.name)
            cols.append(lay.elem_cols)
            xp.append(b.mesh.x_points)
            pf.append(b.mesh.point_frames)
            ef.append(b.mesh.frames)
            pch.append(prows)
            ech.append(erows)
            erow.append(np.arange(lay.elem_slice.start, lay.elem_slice.stop))
            p_off.append(p_off[-1] + b.n_points)
            e_off.append(e_off[-1] + b.n_elements)
        cat = np.concatenate
        plan = (np.asarray(p_off, dtype=np.int64), np.asarray(e_off, dtype=np.int64),
                np.ascontiguousarray(cat(cols)).astype(np.int64), np.ascontiguousarray(cat(xp), dtype=float),
                np.ascontiguousarray(cat(pf), dtype=float), np.ascontiguousarray(cat(ef), dtype=float),
                cat(pch).astype(np.int64), cat(ech).astype(np.int64), cat(erow).astype(np.int64))
        system._beam_plan_cache = plan
    return plan


@njit(cache=True, error_model="numpy")
def _frame(qc, p, C, A):
    """``A = R(qc q(p)) C`` (3, 3): the section frame of chart ``qc`` (4,),
    WM parameters ``p`` (3,) and undeformed frame ``C`` (3, 3) (the
    rotations.py products written out: no temporaries, no BLAS call)."""
    s = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / 16.0
    d = 1.0 / (1.0 + s)
    b0, b1, b2, b3 = (1.0 - s) * d, 0.5 * p[0] * d, 0.5 * p[1] * d, 0.5 * p[2] * d
    w = qc[0] * b0 - qc[1] * b1 - qc[2] * b2 - qc[3] * b3
    x = qc[0] * b1 + qc[1] * b0 + qc[2] * b3 - qc[3] * b2
    y = qc[0] * b2 - qc[1] * b3 + qc[2] * b0 + qc[3] * b1
    z = qc[0] * b3 + qc[1] * b2 - qc[2] * b1 + qc[3] * b0
    r00, r01, r02 = w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)
    r10, r11, r12 = 2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)
    r20, r21, r22 = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z
    for c in range(3):
        A[0, c] = r00 * C[0, c] + r01 * C[1, c] + r02 * C[2, c]
        A[1, c] = r10 * C[0, c] + r11 * C[1, c] + r12 * C[2, c]
        A[2, c] = r20 * C[0, c] + r21 * C[1, c] + r22 * C[2, c]
    return w, x, y, z


@njit(cache=True, error_model="numpy", nogil=True)
def _beam_arrays(x, res, charts, p_off, e_off, cols, x_points, point_frames, elem_frames, p_chart, e_chart,
                 e_row, R, qz, disp, theta, points, rot, orient, forces, moments, forces_hub, moments_hub):
    """All beams' result arrays in one pass (``beam_results``; the arrays are
    the concatenation of the beams in layout order).

    Point kinematics by the half-element extrapolation of the element rows
    ``res`` (``StructuralSystem.point_states``): point 0 of a beam from the
    start rows of its first element, point j >= 1 from the end rows of
    element j-1 (``u = -f_F^e``, ``theta = -f_M^e``); ``disp``/``theta`` get
    them in the blade frame and the point's chart.  The section frames
    ``A = R0 R(theta) C^ab`` (docs/theory.md (T10)) give ``orient`` (quaternions with
    w >= 0 before the azimuth, ``rotations.matrix_to_quaternion``), ``rot``
    (rotation vectors b to B, angle <= pi) and the element loads in frame a.
    Hub-frame outputs are those of a blade at azimuth psi: vectors times
    ``R`` = Rz(psi), orientations ``qz(psi) q`` (``rotations.azimuth_quaternion``);
    psi = 0 gives the blade frame."""
    A = np.empty((3, 3))
    th = np.empty(3)
    nb = p_off.shape[0] - 1
    for b in range(nb):
        e0 = e_off[b]
        for j in range(p_off[b + 1] - p_off[b]):
            i = p_off[b] + j
            if j == 0:
                r = e_row[e0]
                for c in range(3):
                    disp[i, c] = res[r, 6 + c]            # ROW_FF_S
                    theta[i, c] = res[r, 9 + c]           # ROW_FM_S
            else:
                r = e_row[e0 + j - 1]
                for c in range(3):
                    disp[i, c] = -res[r, 18 + c]          # ROW_FF_E
                    theta[i, c] = -res[r, 21 + c]         # ROW_FM_E
            w, qx, qy, qzz = _frame(charts[p_chart[i]], theta[i], point_frames[i], A)
            if w < 0.0:
                w, qx, qy, qzz = -w, -qx, -qy, -qzz
            sn = np.sqrt(qx * qx + qy * qy + qzz * qzz)
            f = 2.0 if sn < 1e-15 else 2.0 * np.arctan2(sn, w) / sn
            qa = matrix_to_quaternion(A)
            orient[i, 0] = qz[0] * qa[0] - qz[3] * qa[3]
            orient[i, 1] = qz[0] * qa[1] - qz[3] * qa[2]
            orient[i, 2] = qz[0] * qa[2] + qz[3] * qa[1]
            orient[i, 3] = qz[0] * qa[3] + qz[3] * qa[0]
            y0, y1, y2 = x_points[i, 0] + disp[i, 0], x_points[i, 1] + disp[i, 1], x_points[i, 2] + disp[i, 2]
            v0, v1, v2 = f * qx, f * qy, f * qzz
            for c in range(3):
                points[i, c] = R[c, 0] * y0 + R[c, 1] * y1 + R[c, 2] * y2
                rot[i, c] = R[c, 0] * v0 + R[c, 1] * v1 + R[c, 2] * v2
        for j in range(e_off[b + 1] - e_off[b]):
            i = e0 + j
            for c in range(3):
                th[c] = x[cols[i, 3 + c]]                 # THETA
                forces[i, c] = x[cols[i, 6 + c]]          # F
                moments[i, c] = x[cols[i, 9 + c]]         # M
            _frame(charts[e_chart[i]], th, elem_frames[i], A)
            f0 = A[0, 0] * forces[i, 0] + A[0, 1] * forces[i, 1] + A[0, 2] * forces[i, 2]
            f1 = A[1, 0] * forces[i, 0] + A[1, 1] * forces[i, 1] + A[1, 2] * forces[i, 2]
            f2 = A[2, 0] * forces[i, 0] + A[2, 1] * forces[i, 1] + A[2, 2] * forces[i, 2]
            m0 = A[0, 0] * moments[i, 0] + A[0, 1] * moments[i, 1] + A[0, 2] * moments[i, 2]
            m1 = A[1, 0] * moments[i, 0] + A[1, 1] * moments[i, 1] + A[1, 2] * moments[i, 2]
            m2 = A[2, 0] * moments[i, 0] + A[2, 1] * moments[i, 1] + A[2, 2] * moments[i, 2]
            for c in range(3):
                forces_hub[i, c] = R[c, 0] * f0 + R[c, 1] * f1 + R[c, 2] * f2
                moments_hub[i, c] = R[c, 0] * m0 + R[c, 1] * m1 + R[c, 2] * m2


def beam_results(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray,
                 states: dict | None = None, azimuth: float = 0.0, res: np.ndarray | None = None
                 ) -> dict[str, BeamResult]:
    """Per-beam result arrays of state ``x`` in the charts ``q_ref``, seen
    from the hub frame of a blade at ``azimuth`` psi (rad; 0: the blade
    frame): vectors rotated by Rz(psi), orientations by qz(psi), element
    loads in frame B unchanged (``rotor.snapshot`` rotates a blade's snapshot this
    way).  One compiled pass over all beams (``_beam_arrays``); ``res``: the
    element rows ``system.element_values(x, q_ref=q_ref)`` when the caller
    has them.  ``states`` (``system.point_states``) is accepted for the
    callers that have it and otherwise unused: the kernel extrapolates the
    point kinematics from the same rows."""
    del states
    return beam_results_and_states(system, x, q_ref, azimuth, res)[0]


def beam_results_and_states(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray, azimuth: float = 0.0,
                            res: np.ndarray | None = None) -> tuple[dict[str, BeamResult], dict]:
    """``beam_results`` and, from the same compiled pass, the point states
    ``system.point_states(x, q_ref, res)`` (per beam: displacements and
    rotation parameters (N+1, 3) in the blade frame and the points' charts,
    the same values: the kernel extrapolates them from the same rows), so
    that a caller needing both (the runtime's snapshot: connection loads
    need the point states) evaluates them once."""
    res = system.element_values(x, q_ref=q_ref) if res is None else res
    p_off, e_off, cols, xp, pf, ef, pch, ech, erow = _beam_plan(system)
    charts = system.full_chart(q_ref)
    n_p, n_e = int(p_off[-1]), int(e_off[-1])
    R = azimuth_matrix(azimuth)
    qz = azimuth_quaternion(azimuth)
    pts = np.empty((5, n_p, 3))
    orient = np.empty((n_p, 4))
    ele = np.empty((4, n_e, 3))
    disp, theta, points, rot = pts[0], pts[1], pts[2], pts[3]
    _beam_arrays(np.ascontiguousarray(x, dtype=float), res, charts, p_off, e_off, cols, xp, pf, ef, pch, ech,
                 erow, R, qz, disp, theta, points, rot, orient, ele[0], ele[1], ele[2], ele[3])
    blade_disp = disp
    if azimuth != 0.0:
        np.matmul(disp, R.T, out=pts[4])
        disp = pts[4]
    else:
        blade_disp = pts[4]
        blade_disp[:] = disp        # the point states own their arrays (the results' may be changed)
    out, states = {}, {}
    for k, lay in enumerate(system.layouts):
        b = lay.beam
        ps, es = slice(p_off[k], p_off[k + 1]), slice(e_off[k], e_off[k + 1])
        out[b.name] = BeamResult(name=b.name, s=b.mesh.s_points.copy(), points=points[ps],
                                 displacements=disp[ps], rotations=rot[ps], orientations=orient[ps],
                                 s_elements=b.mesh.s_centres.copy(), forces=ele[0][es], moments=ele[1][es],
                                 forces_hub=ele[2][es], moments_hub=ele[3][es])
        states[b.name] = (blade_disp[ps], theta[ps])
    return out, states


def joint_loads(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray) -> dict[str, JointLoad]:
    """Multipliers of every joint as loads on the slave beam (frame a and B)."""
    states = system.point_states(x, q_ref)
    out = {}
    for j, cols in zip(system.joints, system.joint_cols):
        lam = x[cols]
        nt = j.n_translation
        f = np.asarray(j.axes, dtype=float).T @ lam[:nt]
        m = lam[nt:] if j.rotation else np.zeros(3)
        AB = _point_rotation(system, states, q_ref, j.slave)
        out[j.name] = JointLoad(j.name, j.slave.beam, None if j.master is None else j.master.beam,
                                f, m, AB.T @ f, AB.T @ m)
    return out


@dataclass
class ConnectionLoad(_Plain):
    """Load at a beam's connection point (clevis or hub).

    For the clevis: the force (N) and moment (N m, about the beam's own clevis
    point) that the beam transmits *to* the clevis.  For the hub: the reaction
    the hub exerts *on* the beam at its root.  ``force``/``moment`` in hub
    frame a; ``force_local``/``moment_local`` in the connection frame (clevis:
    the deformed blade-root section frame; hub: the undeformed root section
    frame, which the clamp keeps).  ``position`` is the deformed point (m).
    """

    beam: str
    point: int
    position: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    force_local: np.ndarray
    moment_local: np.ndarray



def _point_rotation(system, states, q_ref, ref) -> np.ndarray:
    """Deformed section frame (3, 3) at a point: R0 R(theta) C^ab, in the
    point's chart."""
    _, th = states[ref.beam]
    cab = system.layout(ref.beam).beam.mesh.point_frames[ref.point]
    q = np.asarray(q_ref, dtype=float)
    q0 = q if q.shape == (4,) else system.full_chart(q)[system.point_chart(ref)]
    return quaternion_to_matrix(quaternion_multiply(q0, wm_to_quaternion(th[ref.point]))) @ cab


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ~20x more for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _clevis_joints(system: StructuralSystem) -> list:
    """Per clevis, its member joints and their multiplier columns (cached on
    the system: the expansion of a clevis into joints is fixed)."""
    cached = getattr(system, "_clevis_joint_cache", None)
    if cached is None:
        by_name = {j.name: (j, cols) for j, cols in zip(system.joints, system.joint_cols)}
        cached = [(c, [by_name[j.name] for j in c.joints({r: system.undeformed_position(r)
                                                          for r in (c.master, *c.members)})])
                  for c in system.clevises]
        system._clevis_joint_cache = cached
    return cached


def clevis_loads(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray,
                 states: dict | None = None) -> dict[str, dict[str, ConnectionLoad]]:
    """Per clevis, per beam: the load the beam transmits to the clevis.

    From the multipliers (docs/theory.md (T22)): member beam k receives
    ``(f_k, m_k)`` from the clevis, so it transmits ``-(f_k, m_k)``; the
    master (blade root) receives ``-f_k`` and ``-m_k - (R d_k) x f_k`` from
    every member joint, so it transmits the negative of their sum.
    """
    states = system.point_states(x, q_ref) if states is None else states
    out = {}
    for c, members in _clevis_joints(system):
        frame = _point_rotation(system, states, q_ref, c.master)
        u_m = states[c.master.beam][0][c.master.point]
        x_m = system.undeformed_position(c.master) + u_m
        loads = {}
        f_master = np.zeros(3)
        m_master = np.zeros(3)
        for j, cols in members:
            lam = x[cols]
            f, m = lam[0:3], lam[3:6]
            u_s = states[j.slave.beam][0][j.slave.point]
            x_s = system.undeformed_position(j.slave) + u_s
            loads[j.slave.beam] = ConnectionLoad(j.slave.beam, j.slave.point, x_s, -f, -m,
                                                 frame.T @ -f, frame.T @ -m)
            f_master += f
            m_master += m + _cross3(x_s - x_m, f)
        loads[c.master.beam] = ConnectionLoad(c.master.beam, c.master.point, x_m, f_master, m_master,
                                              frame.T @ f_master, frame.T @ m_master)
        out[c.name] = loads
    return out


def hub_reactions(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray,
                  states: dict | None = None) -> dict[str, ConnectionLoad]:
    """Reaction of the hub on every cantilevered beam root ((T21), (T22) multipliers)."""
    states = system.point_states(x, q_ref) if states is None else states
    out = {}
    for j, cols in zip(system.joints, system.joint_cols):
        if j.role != "hub":
            continue
        lam = x[cols]
        f = np.asarray(j.axes, dtype=float).T @ lam[:j.n_translation]
        m = lam[j.n_translation:] if j.rotation else np.zeros(3)
        cab = system.layout(j.slave.beam).beam.mesh.point_frames[j.slave.point]
        pos = system.undeformed_position(j.slave) + states[j.slave.beam][0][j.slave.point]
        out[j.slave.beam] = ConnectionLoad(j.slave.beam, j.slave.point, pos, f, m, cab.T @ f, cab.T @ m)
    return out


def applied_point_loads(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray,
                        inputs: Inputs = Inputs()) -> dict[str, np.ndarray]:
    """External loads per beam point (N+1, 6) = (force, moment) in frame a.

    Point loads (dead, and follower turned with the section) plus the
    distributed loads, gravity and the built-in air loads (at zero rates)
    lumped half to each element end exactly as the element equations lump
    them (docs/theory.md (T16): fbar, mbar); a hub
    acceleration ``a`` (``inputs.hub_acceleration``) counts as the gravity
    ``-a`` it is (element.py "Hub motion").
    """
    lf = float(inputs.load_factor)
    states = system.point_states(x, q_ref)
    R0 = system.chart_matrix(q_ref)
    out = {lay.beam.name: np.zeros((lay.beam.n_points, 6)) for lay in system.layouts}
    for ld in system.point_loads:
        fm = np.concatenate([np.asarray(ld.force, float), np.asarray(ld.moment, float)]) * lf
        if ld.follower:
            A = _point_rotation(system, states, q_ref, _ref(ld.beam, ld.point))
            fm = np.concatenate([A @ fm[0:3], A @ fm[3:6]])
        out[ld.beam][ld.point] += fm
    fd, md, ff, mf = system.dist_loads
    g = lf * (system.gravity - np.asarray(inputs.hub_acceleration, dtype=float))
    for lay in system.layouts:
        sl = lay.elem_slice
        xe = x[lay.elem_cols]
        for i, e in enumerate(range(sl.start, sl.stop)):
            A = R0[e] @ quaternion_to_matrix(wm_to_quaternion(xe[i, el.THETA:el.THETA + 3])) @ system.frames[e]
            h = system.half_lengths[e]
            mu = system.mass[e, 0, 0]
            f = h * (lf * fd[e] + mu * g + A @ (lf * ff[e]))
            m = h * (lf * md[e] + A @ (lf * mf[e]) + np.cross(A @ system.first_mass_moment[e], g))
            out[lay.beam.name][i, 0:3] += f
            out[lay.beam.name][i, 3:6] += m
            out[lay.beam.name][i + 1, 0:3] += f
            out[lay.beam.name][i + 1, 3:6] += m
    air = system.aero_state(x, None, inputs, q_ref)        # built-in air loads (at rest: no rates), half per end
    if air is not None:
        for e, f, m in zip(air.elements, air.force, air.moment):
            lay = next(lay for lay in system.layouts if lay.elem_slice.start <= e < lay.elem_slice.stop)
            i = e - lay.elem_slice.start
            for j in (i, i + 1):
                out[lay.beam.name][j, 0:3] += 0.5 * f
                out[lay.beam.name][j, 3:6] += 0.5 * m
    return out


def _ref(beam, point):
    from ..mechanics.connections import PointRef
    return PointRef(beam, point)


def global_balance(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray,
                   inputs: Inputs = Inputs()) -> tuple[np.ndarray, float]:
    """Static balance of the whole model about the hub origin.

    Returns the sum (6,) of all ground reactions (joints to the ground) and
    applied loads, forces and moments about the origin of frame a (deformed
    positions), and the magnitude of the applied loads for a relative check.
    Snubbers and beam-to-beam joints are internal and drop out; pitch links
    are external (the swashplate's reaction on the horn).
    """
    states = system.point_states(x, q_ref)
    total = np.zeros(6)
    scale = 0.0
    for name, loads in applied_point_loads(system, x, q_ref, inputs).items():
        pos = system.layout(name).beam.mesh.x_points + states[name][0]
        total[0:3] += loads[:, 0:3].sum(axis=0)
        total[3:6] += (np.cross(pos, loads[:, 0:3]) + loads[:, 3:6]).sum(axis=0)
        scale = max(scale, np.abs(loads).max(initial=0.0),
                    np.abs(np.cross(pos, loads[:, 0:3])).max(initial=0.0))
    for j, cols in zip(system.joints, system.joint_cols):
        if j.master is not None:
            continue
        lam = x[cols]
        f = np.asarray(j.axes, dtype=float).T @ lam[:j.n_translation]
        m = lam[j.n_translation:] if j.rotation else np.zeros(3)
        pos = system.undeformed_position(j.slave) + states[j.slave.beam][0][j.slave.point]
        total[0:3] += f
        total[3:6] += np.cross(pos, f) + m
    for pl, st in zip(system.pitch_links, system.pitch_link_states(x, inputs=inputs, q_ref=q_ref).values()):
        pos = system.undeformed_position(pl.horn) + states[pl.horn.beam][0][pl.horn.point]
        total[0:3] += st["force"]                    # the swashplate's reaction on the horn
        total[3:6] += np.cross(pos, st["force"]) + st["moment"]
    return total, scale


class Probe:
    """Cheap per-step sampling of the key outputs of a time run.

    Reads tip displacements, clevis loads and hub reactions straight from the
    unknowns (beam ends are exposed points, joint loads are multipliers), in
    hub frame a, without re-evaluating the residual.

    ``names`` lists the quantities of ``sample``'s flat vector:
    ``tip/<beam>/{x,y,z}`` (m), ``clevis/<beam>/{fx,..,mz}`` (load the beam
    transmits to the clevis, N and N m about its clevis point) and
    ``hub/<beam>/{fx,..,mz}`` (hub reaction on the beam), and for models
    with them ``hinge/<name>/angle`` (rad, ``StructuralSystem.hinge_states``)
    and ``pitch_link/<name>/{tension,command}`` (N; rad, the commanded pitch
    at the blade's azimuth), which need the rates and inputs (``sample``),
    and with built-in aerodynamics ``aero/{thrust,torque,power,induced_velocity}``
    (N, N m, W, m/s; one blade, ``StructuralSystem.aero_state``).
    """

    def __init__(self, system: StructuralSystem) -> None:
        self.system = system
        names, self._tips = [], []
        for lay in system.layouts:
            n = lay.beam.n_elements
            self._tips.append(lay.point_cols[n][0:3])
            names += [f"tip/{lay.beam.name}/{c}" for c in "xyz"]
        comps = ("fx", "fy", "fz", "mx", "my", "mz")
        by_name = {j.name: cols for j, cols in zip(system.joints, system.joint_cols)}
        self._clevis = []
        for c in system.clevises:
            xm0 = system.undeformed_position(c.master)
            mcols = system.point_columns(c.master)
            members = []
            for m in c.members:
                members.append((by_name[f"{c.name}/{m.beam}"], system.point_columns(m),
                                system.undeformed_position(m) - xm0))
                names += [f"{c.name}/{m.beam}/{k}" for k in comps]
            names += [f"{c.name}/{c.master.beam}/{k}" for k in comps]
            self._clevis.append((mcols, members))
        self._hub = [(cols, j) for j, cols in zip(system.joints, system.joint_cols) if j.role == "hub"]
        names += [f"hub/{j.slave.beam}/{k}" for _, j in self._hub for k in comps]
        names += [f"hinge/{h.name}/angle" for h in system.hinges]
        names += [f"pitch_link/{p.name}/{k}" for p in system.pitch_links for k in ("tension", "command")]
        if system.has_aerodynamics:
            names += [f"aero/{k}" for k in ("thrust", "torque", "power", "induced_velocity")]
        self.names = names

    def sample(self, x: np.ndarray, xdot: np.ndarray | None = None, inputs: Inputs | None = None,
               q_ref=None) -> np.ndarray:
        """The quantities of ``names`` at state ``x`` (rates ``xdot``, pitch
        controls ``inputs`` and charts ``q_ref`` for the hinges and pitch
        links), shape (len(names),)."""
        out = [x[c] for c in self._tips]
        for mcols, members in self._clevis:
            um = x[mcols[0:3]]
            f_m = np.zeros(3)
            m_m = np.zeros(3)
            for jcols, scols, d in members:
                lam = x[jcols]
                out.append(-lam)
                sep = d + x[scols[0:3]] - um          # deformed slave - master position
                f_m += lam[0:3]
                m_m += lam[3:6] + np.cross(sep, lam[0:3])
            out.append(np.concatenate([f_m, m_m]))
        for cols, j in self._hub:
            lam = x[cols]
            f = np.asarray(j.axes, dtype=float).T @ lam[:j.n_translation]
            m = lam[j.n_translation:] if j.rotation else np.zeros(3)
            out.append(np.concatenate([f, m]))
        sys_ = self.system
        if sys_.hinges:
            out.append(np.array([a for a, _, _ in sys_.hinge_states(x, xdot, q_ref).values()]))
        if sys_.pitch_links:
            st = sys_.pitch_link_states(x, xdot, inputs, q_ref)
            out.append(np.array([v for s in st.values() for v in (s["tension"], s["pitch_command"])]))
        if sys_.has_aerodynamics:
            air = sys_.aero_state(x, xdot, inputs, q_ref)
            out.append(np.array([air.thrust, air.torque, air.power, air.induced_velocity]))
        return np.concatenate(out) if out else np.zeros(0)
