"""The assembled structural system: a multibody model, its residual and its
sparse Jacobian.

``StructuralSystem`` checks a model's beams and connections and puts it
together: the layout of its unknowns and equations (``indices.py``), the
rotation charts (``charts.py``), the named arrays of every physics term
(one module each, ``assembly.py`` lists them), the Jacobian pattern, and
the compiled evaluation (``assembly.assemble``) that every analysis calls
through ``residual``.

Time rates: the residual depends on ``xdot`` (rates in frame *a*) only through
the element kernel (inertia and structural damping), the snubbers, the axial
dampers, the hinges, the pitch links and the Pitt-Peters inflow;
``d res/d xdot`` is returned alongside ``d res/d x`` on one common sparsity
pattern.

Scaling: residual rows and unknowns are scaled by a force, length and momentum
reference so that Newton tolerances are dimensionless (``row_scale``,
``col_scale``).

Parts of the class live beside it: ``system_charts`` (chart views and
re-charting), ``system_pattern`` (Jacobian pattern, CSC matrices, the
identically zero entries), ``system_reports`` (point states and the
connection and air reports).
"""
from __future__ import annotations

import numpy as np

from . import assembly as asm
from . import element as el
from .aerodynamics import Aerodynamics
from .beam import Beam, PointLoad, PointRef
from .charts import RotationCharts
from .controls import N_CONTROLS, write_controls
from .dampers import Damper, pack_dampers
from .distributed import element_load_rows, stack_distributed_loads, write_element_loads
from .hinges import Hinge, pack_hinges
from .indices import BeamLayout, SystemIndices
from .inflow import INFLOW_VELOCITY_SCALE, AeroState, inflow_unknowns, pack_aerodynamics, set_freestream
from .inputs import Inputs
from .joints import Clevis, Joint, pack_joints
from .pitch_links import PitchLink, pack_pitch_links
from .point_loads import PointLoadSet
from .snubbers import Snubber, pack_snubbers
from .system_charts import ChartViews
from .system_pattern import JacobianPattern
from .system_reports import SystemReports

__all__ = ["Inputs", "StructuralSystem", "BeamLayout", "AeroState"]


class StructuralSystem(ChartViews, JacobianPattern, SystemReports):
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
    dampers : axial spring-dampers (lag dampers) between points or a point
        and the hub (``dampers.Damper``)
    hinges : hinges (``hinges.Hinge``): each adds a translation joint
        (role ``hinge``, in ``joints``) and two rotation rows
    pitch_links : pitch links to the swashplate (``pitch_links.PitchLink``),
        driven by the pitch controls of ``Inputs``
    aerodynamics : built-in blade-element aerodynamics and inflow
        (``aerodynamics.Aerodynamics``; None = no air): air loads on the
        aerodynamic beams' elements and, for ``inflow="momentum"``, one more
        unknown (the induced velocity ``v_i``, m/s, column ``inflow_col``)
        with its momentum equation (row ``inflow_row``); for
        ``inflow="pitt_peters"`` three (``v_0, v_s, v_c``, m/s, columns
        ``inflow_cols``, rows ``inflow_rows``) with the Pitt-Peters equations;
        for ``inflow="bemt"`` one per aerodynamic element (its annulus'
        induced velocity ``v_e``, m/s) with the annulus' momentum balance

    The layout is ``indices`` (``indices.SystemIndices``), the charts
    ``charts`` (``charts.RotationCharts``), the packed model ``pack``
    (``assembly.SystemPack``).
    """

    def __init__(self, beams: list[Beam], joints: list[Joint] = (),
                 snubbers: list[Snubber] = (), point_loads: list[PointLoad] = (),
                 gravity=(0.0, 0.0, 0.0), name: str = "model",
                 clevises: list[Clevis] = (), dampers: list[Damper] = (),
                 hinges: list[Hinge] = (), pitch_links: list[PitchLink] = (),
                 aerodynamics: Aerodynamics | None = None) -> None:
        self.name = name
        self.aerodynamics = aerodynamics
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
        self.hinges = list(hinges)
        self.pitch_links = list(pitch_links)
        for nm in (*[h.name for h in self.hinges], *[p.name for p in self.pitch_links]):
            if [h.name for h in self.hinges].count(nm) + [p.name for p in self.pitch_links].count(nm) > 1:
                raise ValueError(f"hinge/pitch link name {nm!r} is used twice")
        for h in self.hinges:
            for ref in (h.slave, h.master):
                if ref is not None:
                    self._check_ref(ref)
            joints.append(h.translation_joint())
        self.joints = joints
        slaves = [j.slave for j in self.joints]
        for i, r in enumerate(slaves):
            if r in slaves[:i]:
                raise ValueError(f"point {r} is the constrained (slave) point of two joints; "
                                 "constrain it once (redundant constraints make the system singular)")
        self.snubbers = list(snubbers)
        self.dampers = list(dampers)
        names = [d.name for d in self.dampers]
        for i, nm in enumerate(names):
            if nm in names[:i]:
                raise ValueError(f"damper name {nm!r} is used twice")
        self._gravity = np.asarray(gravity, dtype=float)
        exposed = {b.name: {0, b.n_elements} for b in self.beams}
        for ref in self._all_refs():
            self._check_ref(ref)
            exposed[ref.beam].add(ref.point)
        self.indices = SystemIndices(self.beams, exposed, [j.n_rows for j in self.joints], len(self.hinges),
                                     inflow_unknowns(aerodynamics, self.beams))
        ties = [(j.slave, j.master) for j in self.joints if j.master is not None]
        self.charts = RotationCharts(self.indices, ties + [(sn.f, sn.t) for sn in self.snubbers])
        self._elements = asm.stack_elements(self.beams, self.indices, self.charts)
        self._names_of_parts()
        self._distributed = stack_distributed_loads(self.beams)
        # the model file's distributed loads; ``set_airloads`` adds to these in place
        self._model_dist_loads = element_load_rows(self._distributed)
        self._aero, self.rotor_radius = pack_aerodynamics(aerodynamics, self.beams, self.indices)
        self._build_scaling()
        self._packs = dict(
            identities=asm.PointIdentityPack(self.indices.identity_rows, self.indices.identity_cols,
                                             self.indices.identity_signs),
            joints=pack_joints(self.joints, self.indices, self.charts),
            snubbers=pack_snubbers(self.snubbers, self.indices, self.charts, self.undeformed_position),
            dampers=pack_dampers(self.dampers, self.indices, self.undeformed_position, self.length_scale),
            hinges=pack_hinges(self.hinges, self.indices, self.charts),
            pitch_links=pack_pitch_links(self.pitch_links, self.indices, self.charts, self.undeformed_position,
                                         self.length_scale))
        self._controls = np.zeros(N_CONTROLS)       # written per evaluation (controls.py)
        ne = self.n_elements
        self._xe, self._xde = np.zeros((ne, 18)), np.zeros((ne, 18))
        self._res = np.zeros((ne, 30))
        self._jx, self._jxd = np.zeros((ne, 30, 18)), np.zeros((ne, 30, 18))
        self._accel_pattern = False
        self.pattern_version = 0
        self._pack_key = None
        self.point_load_set = PointLoadSet(self.indices, self.charts, {b.name: b for b in self.beams})
        self.set_point_loads(point_loads)

    def _names_of_parts(self) -> None:
        """The layout's and the elements' arrays by the names the analyses
        read (``indices.SystemIndices``, ``assembly.ElementPack``)."""
        ix, E = self.indices, self._elements
        self.n, self.n_beam_unknowns, self.n_elements = ix.n, ix.n_beam_unknowns, ix.n_elements
        self.layouts, self.elem_cols, self.elem_rows = ix.beams, ix.elem_cols, ix.elem_rows
        self.joint_cols, self.joint_rows = ix.joint_cols, ix.joint_rows
        self.hinge_cols, self.hinge_rows = ix.hinge_cols, ix.hinge_rows
        self.inflow_cols, self.inflow_rows = ix.inflow_cols, ix.inflow_rows
        self.inflow_col = int(ix.inflow_cols[0]) if ix.inflow_cols.size else -1
        self.inflow_row = int(ix.inflow_rows[0]) if ix.inflow_rows.size else -1
        self.compliance, self.mass, self.frames = E.compliance, E.mass, E.frames
        self.half_lengths, self.centres, self.damping = E.half_lengths, E.centres, E.damping
        self.first_mass_moment = E.first_mass_moment
        self.n_charts = self.charts.n

    @property
    def gravity(self) -> np.ndarray:
        """Gravitational acceleration (3,) in frame a (m/s^2)."""
        return self._gravity

    @gravity.setter
    def gravity(self, value) -> None:
        self._gravity = np.asarray(value, dtype=float)
        self._pack_key = None          # rebuild the packed model

    # ------------------------------------------------------------------ layout
    def _all_refs(self):
        for j in self.joints:
            yield j.slave
            if j.master is not None:
                yield j.master
        for s in self.snubbers:
            yield s.t
            yield s.f
        for d in self.dampers:
            yield d.a
            if d.b is not None:
                yield d.b
        for p in self.pitch_links:
            yield p.horn

    def undeformed_position(self, ref: PointRef) -> np.ndarray:
        """Undeformed position (3,) of a point, frame a (m)."""
        return self.beams[self.beam_index[ref.beam]].mesh.x_points[ref.point].copy()

    def _check_ref(self, ref: PointRef) -> None:
        if ref.beam not in self.beam_index:
            raise KeyError(f"unknown beam '{ref.beam}' (beams: {', '.join(self.beam_index)})")
        b = self.beams[self.beam_index[ref.beam]]
        if not 0 <= ref.point <= b.n_elements:
            raise IndexError(f"beam '{ref.beam}' has points 0..{b.n_elements}, not {ref.point}")

    def layout(self, beam: str) -> BeamLayout:
        """The layout of beam ``beam``."""
        return self.indices.beam(beam)

    def point_columns(self, ref: PointRef) -> np.ndarray:
        """Columns (6,) of an exposed point's (u_hat, theta_hat)."""
        return self.indices.point_columns(ref)

    @property
    def momentum_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows of the sectional mass law ``f_P, f_H`` and the columns of the
        momenta ``P, H`` of every element, paired ((T15): ``f_P = P - M11 V -
        M12 Omega``, ``f_H = H - M21 V - M22 Omega``): the block of these
        rows and columns in any Newton matrix is a multiple of the identity,
        so the momenta can be eliminated first, without pivoting, and what
        is left to factor is the smaller Schur complement in u, theta, F, M
        (``sparse_lu.SparseLU(first=...)``)."""
        rows = self.elem_rows[:, el.ROW_FP:el.ROW_FH + 3].ravel()
        cols = self.elem_cols[:, el.P:el.H + 3].ravel()
        return rows, cols

    @property
    def last_pairs(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Rows and columns of the inflow unknowns (momentum: one, Pitt-Peters:
        three; dense rows and columns: the thrust depends on every aerodynamic
        element, every element's air load on the inflow), for the sparse
        factorisation to eliminate last (``sparse_lu.SparseLU(last=...)``);
        None without them, and with ``bemt``, whose rows are sparse (each
        annulus and its own element)."""
        if self.inflow_col < 0 or self.aerodynamics.inflow == "bemt":
            return None
        return self.inflow_rows.copy(), self.inflow_cols.copy()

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
        self.col_scale, self.row_scale = self.indices.scales(
            self.length_scale, self.force_scale, self.momentum_scale, [j.n_translation for j in self.joints],
            INFLOW_VELOCITY_SCALE)

    # ------------------------------------------------------------------ controls and air
    @property
    def has_aerodynamics(self) -> bool:
        """Whether the model has built-in aerodynamics."""
        return self.aerodynamics is not None

    def set_air(self, inputs: Inputs, air: np.ndarray | None = None) -> np.ndarray:
        """Write the freestream of ``inputs`` (its hub velocity, turned from
        frame a at ``inputs.azimuth`` into the shaft frame) into the air
        parameters ``air`` (``inflow.AIR_N``; default: the system's own,
        which the packed model holds); returns them."""
        return set_freestream(self._aero.air if air is None else air, inputs)

    def set_pitch_controls(self, inputs: Inputs, rates=(0.0, 0.0, 0.0)) -> None:
        """Write the pitch controls of ``inputs`` (and their rates, rad/s) into
        the control state the compiled assembly reads (``controls.py``); a
        static evaluation has zero rates (the swashplate frozen at
        ``inputs.azimuth``)."""
        write_controls(self._controls, inputs, rates)

    # ------------------------------------------------------------------ loads
    @property
    def point_loads(self) -> list[PointLoad]:
        """The point loads (validated against the beams)."""
        return self.point_load_set.loads

    def set_point_loads(self, loads: list[PointLoad]) -> None:
        """Replace all point loads (validated against the beams).

        When the targets (beam, point, follower) are those of the current
        loads, only the values are updated (the per-step path of a time run).
        """
        loads = list(loads)
        if tuple((ld.beam, ld.point, bool(ld.follower)) for ld in loads) != self.point_load_set.targets:
            for ld in loads:
                self._check_ref(PointRef(ld.beam, ld.point))
        if self.point_load_set.replace(loads):
            self._build_pattern()   # new follower targets change the sparsity pattern

    def set_point_load_values(self, targets, values: np.ndarray) -> None:
        """New values (n, 6) (force N, moment N m) for loads on ``targets``
        ``(beam, point, follower)``; the per-step path of a time run.  When
        the targets are those of the current loads only the values are
        written, else ``set_point_loads`` rebuilds."""
        values = np.asarray(values, dtype=float).reshape(len(targets), 6)
        if targets is not self.point_load_set.targets and tuple(targets) != self.point_load_set.targets:
            self.set_point_loads([PointLoad(b, p, v[:3].copy(), v[3:].copy(), f)
                                  for (b, p, f), v in zip(targets, values)])
            return
        self.point_load_set.write_values(values, keep=True)

    @property
    def dist_loads(self) -> list[np.ndarray]:
        """The distributed loads per element (``distributed.DistributedLoadPack``):
        dead force, dead moment, follower force, follower moment, each (n_elem, 3)."""
        d = self._distributed
        return [d.dead_force, d.dead_moment, d.follower_force, d.follower_moment]

    def set_airloads(self, beam: str, values) -> None:
        """Distributed loads of ``beam`` added to its model-file loads,
        per element (n_elem, 12): dead force (N/m) and moment (N m/m) in
        hub-frame *a* components, then follower force and moment in the
        deformed section frame *B* (the order of ``dist_loads``); ``None``
        removes them.  Written in place (``distributed.write_element_loads``),
        so it acts from the next evaluation on."""
        sl = self.layout(beam).elem_slice
        base = self._model_dist_loads[sl]
        if values is None:
            total = base
        else:
            values = np.asarray(values, dtype=float)
            if values.shape != base.shape:
                raise ValueError(f"airloads of beam {beam!r}: expected shape {base.shape}, got {values.shape}")
            total = base + values
        write_element_loads(self._distributed, sl, total)

    # ------------------------------------------------------------------ pattern
    def _term_pack(self) -> asm.SystemPack:
        return asm.SystemPack(elements=self._elements, distributed=self._distributed, gravity=self._gravity,
                              point_loads=self.point_load_set.pack, aero=self._aero, controls=self._controls,
                              **self._packs)

    # ------------------------------------------------------------------ evaluation
    @property
    def pack(self) -> asm.SystemPack:
        """The model as the compiled assembly reads it (``assembly.SystemPack``;
        rebuilt when loads or the pattern change)."""
        key = (self.point_load_set.version, self.pattern_version)
        if self._pack_key != key:
            self._pack = self._term_pack()
            self._packed = self._pack.plain()
            self._pack_key = key
        return self._pack

    @property
    def packed(self) -> tuple:
        """``pack`` in the plain form the kernels take (``SystemPack.plain``)."""
        self.pack
        return self._packed

    def work_arrays(self) -> tuple:
        """Element work arrays (res, jx, jxd, xe, xde) for ``assembly.assemble``."""
        return self._res, self._jx, self._jxd, self._xe, self._xde

    def residual(self, x, xdot, inputs: Inputs, q_ref, want_jacobian: bool = False, steady: bool = True):
        """Residual (n,) and, if asked, the COO values of ``d/dx`` and ``d/dxdot``.

        ``q_ref``: one chart (4,) or one per chart (n_charts, 4).  ``steady``:
        the rates ``xdot`` do not carry the frame's angular acceleration, so
        the inputs' ``frame_angular_acceleration`` is added explicitly (False
        for a time integrator's rates, ``Inputs.hub_motion``).  The value
        arrays are views into buffers reused by the next call.
        """
        q_full, R0 = self.charts.charts(q_ref)
        if self.pitch_links or self.aerodynamics is not None:
            self.set_pitch_controls(inputs)
        if self.aerodynamics is not None:
            self.set_air(inputs)
        hub = inputs.hub_motion(steady)
        if want_jacobian and not self._accel_pattern and hub[1].any():
            self._accel_pattern = True
            self._build_pattern()
        r = np.empty(self.n)
        k = asm.assemble(np.asarray(x, dtype=float), np.asarray(xdot, dtype=float), float(inputs.rotor_speed),
                         float(inputs.load_factor), R0, q_full, want_jacobian, self.packed, self._res, self._jx,
                         self._jxd, self._xe, self._xde, r, self._vals_x, self._vals_xd, hub)
        if want_jacobian and k != len(self._vals_x):  # pragma: no cover - pattern bookkeeping
            raise RuntimeError("Jacobian pattern bookkeeping error")
        return r, self._vals_x, self._vals_xd

