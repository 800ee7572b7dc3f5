"""Plain result arrays of a solved state, per beam and per joint.

All positions, displacements and rotations are in the hub frame *a* (m, rad);
element forces and moments are in the deformed section frame *B* (N, N m)
and, for convenience, also in *a*.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mechanics import element as el
from ..mechanics.rotations import (
    matrix_to_quaternion,
    quaternion_multiply,
    quaternion_to_matrix,
    wm_to_quaternion,
)
from ..mechanics.system import StructuralSystem

__all__ = ["BeamResult", "JointLoad", "beam_results", "joint_loads", "quaternion_to_rotation_vector"]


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
class BeamResult:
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

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


@dataclass
class JointLoad:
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

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def _total_quaternions(q_ref: np.ndarray, params: np.ndarray) -> np.ndarray:
    return np.array([quaternion_multiply(q_ref, wm_to_quaternion(p)) for p in params])


def beam_results(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray) -> dict[str, BeamResult]:
    """Per-beam result arrays of state ``x`` in chart ``q_ref``."""
    states = system.point_states(x, q_ref)
    out = {}
    R0 = quaternion_to_matrix(q_ref)
    for lay in system.layouts:
        b = lay.beam
        u, th = states[b.name]
        qt = _total_quaternions(q_ref, th)
        rot = np.array([quaternion_to_rotation_vector(q) for q in qt])
        orient = np.array([matrix_to_quaternion(quaternion_to_matrix(q) @ cab)
                           for q, cab in zip(qt, b.mesh.point_frames)])
        xe = x[lay.elem_cols]
        F = xe[:, el.F:el.F + 3]
        M = xe[:, el.M:el.M + 3]
        A = np.array([R0 @ quaternion_to_matrix(wm_to_quaternion(p)) @ cab
                      for p, cab in zip(xe[:, el.THETA:el.THETA + 3], b.mesh.frames)])
        out[b.name] = BeamResult(
            name=b.name,
            s=b.mesh.s_points.copy(),
            points=b.mesh.x_points + u,
            displacements=u,
            rotations=rot,
            orientations=orient,
            s_elements=b.mesh.s_centres.copy(),
            forces=F.copy(),
            moments=M.copy(),
            forces_hub=np.einsum("nij,nj->ni", A, F),
            moments_hub=np.einsum("nij,nj->ni", A, M),
        )
    return out


def joint_loads(system: StructuralSystem, x: np.ndarray, q_ref: np.ndarray) -> dict[str, JointLoad]:
    """Multipliers of every joint as loads on the slave beam (frame a and B)."""
    states = system.point_states(x, q_ref)
    out = {}
    for j, cols in zip(system.joints, system.joint_cols):
        lam = x[cols]
        nt = j.n_translation
        f = np.asarray(j.axes, dtype=float).T @ lam[:nt]
        m = lam[nt:] if j.rotation else np.zeros(3)
        _, th = states[j.slave.beam]
        qt = quaternion_multiply(q_ref, wm_to_quaternion(th[j.slave.point]))
        cab = system.layout(j.slave.beam).beam.mesh.point_frames[j.slave.point]
        AB = quaternion_to_matrix(qt) @ cab
        out[j.name] = JointLoad(j.name, j.slave.beam, None if j.master is None else j.master.beam,
                                f, m, AB.T @ f, AB.T @ m)
    return out
