"""Compiled assembly of the global residual and Jacobian values (docs/theory.md (T18)).

``indices.SystemIndices`` fixes the layout; every physics term packs its
arrays into a named record (``NamedTuple``) built in one place, its own
module, beside its residual and Jacobian kernel and the declaration of its
Jacobian entries (``*_pattern``)::

    elements, identities   ElementPack, PointIdentityPack   here, element.py
    distributed loads      DistributedLoadPack              distributed.py
    point loads            PointLoadPack                    point_loads.py
    joints                 JointPack                        joints.py
    snubbers               SnubberPack                      snubbers.py
    axial dampers          DamperPack                       dampers.py
    hinges                 HingePack                        hinges.py
    pitch links            PitchLinkPack                    pitch_links.py
    aerodynamics, inflow   AeroPack                         aerodynamics.py, inflow.py
    pitch controls         controls (N_CONTROLS,)           controls.py

``SystemPack`` holds them all (with gravity and the control state).
``assemble`` adds each contribution into the residual ``r`` and writes its
Jacobian entries into the COO value arrays ``vx`` (d/dx) and ``vxd``
(d/dxdot) *in the order of the pattern* ``jacobian_pattern`` declares (one
block after another: elements, point identities, follower loads, joints,
snubbers, axial dampers, hinges, pitch links, the momentum or Pitt-Peters
inflow or the blade-element momentum rows).  Each term kernel returns the next free position in the value
arrays.

The kernels take the model in its plain form (``SystemPack.plain``: the same
arrays in tuples of tuples) and name it again inside (``named``): numba's
dispatcher types a named tuple argument by encoding every field name on
each call (about 0.1 us per field, some 9 us for the ~90 arrays here, per
kernel call from Python), a plain tuple by its arrays alone; inside compiled
code the names cost nothing.

Rotation charts (``R0`` (k, 3, 3), ``q_ref`` (k, 4), one row per chart,
``charts.RotationCharts``): every element has its own chart, and so has
every beam point.  The element kernel writes its rows ``f_M`` (the rotations
of its two end points) in the element's chart; ``chart_transfers`` turns
them into the charts of those points, so that the compatibility rows of a
point compare rotations in one chart, whatever the charts of the two
elements that meet there.  Where the charts agree (one chart for the whole
model) nothing is done.  Follower loads, joints and snubbers use the charts
of their points (points tied by a joint or a snubber share one).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import element as el
from .dampers import DamperPack, assemble_dampers, damper_pattern
from .distributed import DistributedLoadPack
from .hinges import HingePack, assemble_hinges, hinge_pattern
from .inflow import AIR_DENSITY, AeroPack, air_velocity, assemble_inflow, element_induced, inflow_pattern
from .joints import JointPack, assemble_joints, joint_pattern
from .pitch_links import PitchLinkPack, assemble_pitch_links, pitch_link_pattern
from .point_loads import PointLoadPack, assemble_follower_loads, point_load_pattern
from .rotations import chart_transfer
from .snubbers import SnubberPack, assemble_snubbers, snubber_pattern

__all__ = ["ElementPack", "PointIdentityPack", "SystemPack", "stack_elements", "jacobian_pattern", "named",
           "assemble", "scatter_elements", "chart_transfers", "point_identities"]


class ElementPack(NamedTuple):
    """Every beam's elements, stacked in global element order (n_elem).

    cols, rows : (n_elem, 18), (n_elem, 30) global columns and rows
        (``indices.SystemIndices.elem_cols, elem_rows``)
    pattern_rows, pattern_cols : (k,) the element Jacobian's declared
        entries (``element.jacobian_pattern``), local rows and columns
    frames : (n_elem, 3, 3) ``C^ab`` at the centres
    compliance, mass : (n_elem, 6, 6) sectional compliance and mass matrix
    half_lengths : (n_elem,) ``h`` (m);  centres : (n_elem, 3) (m, frame a)
    first_mass_moment : (n_elem, 3) ``mu xi`` (kg), frame B
    damping : (n_elem, 6) structural damping ``mu`` (s) per strain component
    chart_start, chart_end : (n_elem,) chart rows of the end points
    """

    cols: np.ndarray
    rows: np.ndarray
    pattern_rows: np.ndarray
    pattern_cols: np.ndarray
    frames: np.ndarray
    compliance: np.ndarray
    mass: np.ndarray
    half_lengths: np.ndarray
    centres: np.ndarray
    first_mass_moment: np.ndarray
    damping: np.ndarray
    chart_start: np.ndarray
    chart_end: np.ndarray


class PointIdentityPack(NamedTuple):
    """The ``+/- u_hat, theta_hat`` terms of the compatibility rows of exposed
    points (``indices.py``): rows, columns and signs, each (k,)."""

    rows: np.ndarray
    cols: np.ndarray
    signs: np.ndarray


class SystemPack(NamedTuple):
    """The whole model as the compiled assembly reads it (module docstring).

    gravity : (3,) gravitational acceleration (m/s^2, frame a)
    controls : (N_CONTROLS,) the control state, written per evaluation
        (``controls.py``)
    """

    elements: ElementPack
    distributed: DistributedLoadPack
    gravity: np.ndarray
    identities: PointIdentityPack
    point_loads: PointLoadPack
    joints: JointPack
    snubbers: SnubberPack
    dampers: DamperPack
    hinges: HingePack
    pitch_links: PitchLinkPack
    aero: AeroPack
    controls: np.ndarray

    def plain(self) -> tuple:
        """The same arrays as a tuple of tuples, in field order: what the
        kernels take (module docstring; ``named`` is the inverse)."""
        return tuple(tuple(f) if isinstance(f, tuple) else f for f in self)


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def named(model):
    """The ``SystemPack`` of its plain form ``model`` (``SystemPack.plain``)."""
    return SystemPack(ElementPack(*model[0]), DistributedLoadPack(*model[1]), model[2], PointIdentityPack(*model[3]),
                      PointLoadPack(*model[4]), JointPack(*model[5]), SnubberPack(*model[6]), DamperPack(*model[7]),
                      HingePack(*model[8]), PitchLinkPack(*model[9]), AeroPack(*model[10]), model[11])


def stack_elements(beams, indices, charts) -> ElementPack:
    """The ``ElementPack`` of ``beams`` (``beam.Beam``) laid out by
    ``indices`` with charts ``charts`` (``charts.RotationCharts``); its
    pattern empty until ``jacobian_pattern``."""
    comp, mass, frames, h, centres, damp = [], [], [], [], [], []
    for b in beams:
        c, m = b.element_sections()
        comp.append(c)
        mass.append(m)
        frames.append(b.mesh.frames)
        h.append(0.5 * b.mesh.lengths)
        centres.append(b.mesh.x_centres)
        damp.append(b.element_damping())
    mass = np.ascontiguousarray(np.concatenate(mass))
    m12 = mass[:, 0:3, 3:6]
    empty = np.zeros(0, dtype=np.int64)
    return ElementPack(cols=indices.elem_cols, rows=indices.elem_rows, pattern_rows=empty, pattern_cols=empty,
                       frames=np.ascontiguousarray(np.concatenate(frames)),
                       compliance=np.ascontiguousarray(np.concatenate(comp)), mass=mass,
                       half_lengths=np.concatenate(h), centres=np.ascontiguousarray(np.concatenate(centres)),
                       first_mass_moment=np.ascontiguousarray(np.stack([m12[:, 1, 2], m12[:, 2, 0], m12[:, 0, 1]],
                                                                       axis=1)),
                       damping=np.ascontiguousarray(np.concatenate(damp)),
                       chart_start=charts.element_start, chart_end=charts.element_end)


def jacobian_pattern(P: SystemPack, indices, frame_acceleration: bool) -> tuple[np.ndarray, ...]:
    """``(rows, cols, element rows, element cols)``: the COO pattern (k,) of
    the system Jacobian in the order ``assemble`` writes its values, and
    the element block's local entries (``ElementPack.pattern_rows, _cols``;
    ``frame_acceleration``: with the entries of a frame angular
    acceleration, ``element.jacobian_pattern``)."""
    aerodynamic = P.aero.elements.size > 0
    lr, lc = np.nonzero(el.jacobian_pattern(frame_acceleration, aerodynamic))
    blocks = [(indices.elem_rows[:, lr].ravel(), indices.elem_cols[:, lc].ravel()),
              (indices.identity_rows, indices.identity_cols)]
    blocks += point_load_pattern(P.point_loads, indices.elem_cols)
    blocks += joint_pattern(P.joints)
    blocks += snubber_pattern(P.snubbers)
    blocks += damper_pattern(P.dampers)
    blocks += hinge_pattern(P.hinges)
    blocks += pitch_link_pattern(P.pitch_links)
    blocks += inflow_pattern(P.aero, indices.elem_rows, indices.elem_cols, indices.inflow_cols, indices.inflow_rows)
    rows = np.concatenate([b[0] for b in blocks]).astype(np.int64)
    cols = np.concatenate([b[1] for b in blocks]).astype(np.int64)
    return rows, cols, lr, lc


# --------------------------------------------------------------------- kernels
@njit(cache=True, error_model="numpy")
def scatter_elements(res, jx, jxd, elem_rows, lr, lc, r, vx, vxd, want):
    """Element rows into ``r``; masked element Jacobian entries into the
    first ``n_elements * len(lr)`` value slots."""
    n = res.shape[0]
    for e in range(n):
        for a in range(el.N_ELEMENT_ROWS):
            r[elem_rows[e, a]] += res[e, a]
    k = 0
    if want:
        for e in range(n):
            for m in range(lr.shape[0]):
                vx[k] = jx[e, lr[m], lc[m]]
                vxd[k] = jxd[e, lr[m], lc[m]]
                k += 1
    return k


@njit(cache=True, error_model="numpy")
def chart_transfers(res, jx, q_ref, chart_s, chart_e, want):
    """Rows ``f_M`` of every element from its own chart into the charts of
    its start (``chart_s``) and end (``chart_e``) points, with their
    Jacobian rows (``f_M`` does not depend on rates: ``jxd`` is unchanged).

    Start side: ``f_M^s = theta^s`` becomes ``T(theta^s)``; end side:
    ``f_M^e = -theta^e`` becomes ``-T(theta^e)``; either way the new rows'
    derivatives are ``dT/dp`` times the old ones (``rotations.chart_transfer``).
    """
    ne = res.shape[0]
    same = True
    for e in range(ne):
        for c in (chart_s[e], chart_e[e]):
            if (q_ref[c, 0] != q_ref[e, 0] or q_ref[c, 1] != q_ref[e, 1]
                    or q_ref[c, 2] != q_ref[e, 2] or q_ref[c, 3] != q_ref[e, 3]):
                same = False
    if same:                        # one chart for all: nothing to turn (the usual small-rotation case)
        return
    dq = np.empty(4)
    th = np.empty(3)
    out = np.empty(3)
    J = np.empty((3, 3))
    Q = np.empty((3, 3))
    Qi = np.empty((3, 3))
    scratch = np.empty((3, 3, 3))
    rows = np.empty((3, el.N_ELEMENT_UNKNOWNS))
    for e in range(ne):
        for side in range(2):
            c = chart_s[e] if side == 0 else chart_e[e]
            if (q_ref[c, 0] == q_ref[e, 0] and q_ref[c, 1] == q_ref[e, 1]
                    and q_ref[c, 2] == q_ref[e, 2] and q_ref[c, 3] == q_ref[e, 3]):
                continue
            # dq = conj(q_point) q_element
            a0, a1, a2, a3 = q_ref[c, 0], -q_ref[c, 1], -q_ref[c, 2], -q_ref[c, 3]
            b0, b1, b2, b3 = q_ref[e, 0], q_ref[e, 1], q_ref[e, 2], q_ref[e, 3]
            dq[0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
            dq[1] = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
            dq[2] = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
            dq[3] = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
            row0 = el.ROW_FM_S if side == 0 else el.ROW_FM_E
            sg = 1.0 if side == 0 else -1.0
            for a in range(3):
                th[a] = sg * res[e, row0 + a]
            chart_transfer(dq, th, out, J, want, Q, Qi, scratch)
            for a in range(3):
                res[e, row0 + a] = sg * out[a]
            if want:
                for a in range(3):
                    for j in range(el.N_ELEMENT_UNKNOWNS):
                        rows[a, j] = jx[e, row0 + a, j]
                for a in range(3):
                    for j in range(el.N_ELEMENT_UNKNOWNS):
                        jx[e, row0 + a, j] = J[a, 0] * rows[0, j] + J[a, 1] * rows[1, j] + J[a, 2] * rows[2, j]


@njit(cache=True, error_model="numpy")
def point_identities(x, rows, cols, vals, r, vx, vxd, k, want):
    """The +/- u_hat, theta_hat terms of the point compatibility rows."""
    for i in range(rows.shape[0]):
        r[rows[i]] += vals[i] * x[cols[i]]
        if want:
            vx[k] = vals[i]
            vxd[k] = 0.0
            k += 1
    return k


@njit(cache=True, error_model="numpy", nogil=True)     # the node's snapshots run on the stepping thread beside Python
def assemble(x, xdot, rotor_speed, lf, R0, q_ref, want, model, res, jx, jxd, xe, xde, r, vx, vxd, hub):
    """The whole system residual ``r`` (and Jacobian values) in one call.

    ``model`` is the packed model in its plain form (``SystemPack.plain``,
    ``StructuralSystem.packed``); ``R0`` (k, 3, 3) and ``q_ref`` (k, 4) the
    rotation charts (module docstring); ``res, jx, jxd, xe, xde`` are element
    work arrays.  ``hub`` (3, 3) is the hub motion beyond the spin, frame-a
    components (``Inputs.hub_motion``): rows body angular velocity (rad/s,
    added to ``rotor_speed e3``), frame angular acceleration for rate-free
    analyses (rad/s^2; zero in time integration) and the origin's inertial
    acceleration (m/s^2, acts as gravity ``-a``; element.py "Hub motion").
    Returns the number of value slots written (the pattern length when
    ``want``).
    """
    P = named(model)
    E = P.elements
    D = P.distributed
    A = P.aero
    ctl = P.controls
    ne = E.cols.shape[0]
    for e in range(ne):
        for a in range(el.N_ELEMENT_UNKNOWNS):
            c = E.cols[e, a]
            xe[e, a] = x[c]
            xde[e, a] = xdot[c]
    omega = np.empty(3)
    g_eff = np.empty(3)
    for a in range(3):
        omega[a] = hub[0, a]
        g_eff[a] = P.gravity[a] - hub[2, a]
    omega[2] += rotor_speed
    air_w = np.empty(4)                 # air density and the uniform air velocity (a), inflow.py
    air_w[0] = A.air[AIR_DENSITY]
    vi = air_velocity(A.air, ctl, x, air_w[1:4])
    air_dz = np.empty(ne)               # minus the Pitt-Peters or bemt induced velocity per element (m/s)
    element_induced(x, A.air, ctl, E.centres, A.elements, air_dz)
    el.element_residuals(xe, xde, E.frames, E.compliance, E.mass, E.half_lengths, E.centres, D.dead_force,
                         D.dead_moment, D.follower_force, D.follower_moment, E.first_mass_moment, R0, omega, g_eff,
                         lf, want, res, jx, jxd, E.damping, hub[1], A.sections, A.tables, air_w, A.out, air_dz)
    chart_transfers(res, jx, q_ref, E.chart_start, E.chart_end, want)
    dead = P.point_loads.dead
    for i in range(r.shape[0]):
        r[i] = lf * dead[i]
    k = scatter_elements(res, jx, jxd, E.rows, E.pattern_rows, E.pattern_cols, r, vx, vxd, want)
    k = point_identities(x, P.identities.rows, P.identities.cols, P.identities.signs, r, vx, vxd, k, want)
    k = assemble_follower_loads(res, jx, R0, lf, P.point_loads, r, vx, vxd, k, want)
    k = assemble_joints(x, R0, q_ref, lf, P.joints, r, vx, vxd, k, want)
    # a term the model does not have is not called: a call costs ~0.35 us by its pack's arrays alone
    if P.snubbers.t_cols.shape[0] > 0:
        k = assemble_snubbers(x, xdot, R0, P.snubbers, r, vx, vxd, k, want)
    if P.dampers.a_cols.shape[0] > 0:
        k = assemble_dampers(x, xdot, P.dampers, r, vx, vxd, k, want)
    if P.hinges.slave_cols.shape[0] > 0:
        k = assemble_hinges(x, xdot, R0, P.hinges, r, vx, vxd, k, want)
    k = assemble_pitch_links(x, xdot, R0, P.pitch_links, ctl, r, vx, vxd, k, want)
    return assemble_inflow(x, xdot, A, ctl, vi, E.centres, E.cols, rotor_speed, r, vx, vxd, k, want)
