"""What a running rotor reports of one blade at one time: ``Snapshot``, its
per-beam arrays, clevis loads, hub reactions, pitch link and damper loads in
the hub frame ``rotor_hub``.

Each blade is solved in its own blade-aligned frame; ``snapshot`` sees its
beams from the hub frame in the results kernel's pass
(``beam_results_and_states(azimuth=psi_k)``) and turns the connection loads
after (``_to_hub_frame``): the only places where a blade's results are
rotated.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..analyses.dynamics import Integrator
from ..analyses.results import ConnectionLoad, beam_results_and_states, clevis_loads, hub_reactions
from ..mechanics.system import Inputs, StructuralSystem
from .arrangement import azimuth_matrix

if TYPE_CHECKING:
    from .blade import Blade

__all__ = ["Snapshot", "DamperState", "blade_snapshot"]


def blade_snapshot(b: Blade, detail: bool = True) -> Snapshot:
    """Blade ``b``'s per-beam arrays, clevis loads and hub reactions of its
    current state, in the hub frame ``rotor_hub``: one residual evaluation
    for the point kinematics, the beams in one compiled pass seen from the
    blade's azimuth (``beam_results``), the connection loads rotated after
    (``_to_hub_frame``).  ``detail`` False: without the pitch links,
    dampers and air loads (``Snapshot.detail``: what the state topics do
    not need); the rest is the same, bit for bit."""
    integ = b.integrator
    sys_ = b.system
    air = sys_.has_aerodynamics     # then at the state's rates and inputs: the air loads of Snapshot.aero
    # (the same evaluation with or without detail: the point states and beams must not depend on it)
    res = sys_.element_values(integ.x, integ.xdot if air else None, integ.air_inputs if air else Inputs(),
                              integ.q_ref)
    beams, states = beam_results_and_states(sys_, integ.x, integ.q_ref, azimuth=b.azimuth, res=res)
    snap = Snapshot(integ.t, integ.inputs.rotor_speed, beams,
                    clevis_loads(sys_, integ.x, integ.q_ref, states),
                    hub_reactions(sys_, integ.x, integ.q_ref, states), b.index, b.azimuth,
                    _pitch_link_loads(sys_, integ, states) if detail else {},
                    _damper_states(sys_, integ) if detail else {},
                    integ.aero_state(evaluate=False) if detail else None, detail)
    return _to_hub_frame(snap) if b.azimuth != 0.0 else snap


@dataclass
class Snapshot:
    """State of one blade of a running rotor at one time (hub frame
    ``rotor_hub``, SI units); ``blade`` k at ``azimuth`` psi_k (rad)."""

    time: float
    rotor_speed: float
    beams: dict = field(default_factory=dict)
    clevis: dict = field(default_factory=dict)
    hub: dict = field(default_factory=dict)
    blade: int = 0
    azimuth: float = 0.0
    pitch_links: dict = field(default_factory=dict)   # name -> ConnectionLoad: the link's load on its horn point
    dampers: dict = field(default_factory=dict)       # name -> DamperState
    aero: object = None     # built-in aerodynamics (mechanics.system.AeroState; its per-element arrays in the blade
    #                         frame, its resultant hub_force, hub_moment in rotor_hub)
    detail: bool = True     # False: taken for the state topics only (no pitch_links, dampers, aero)


@dataclass(frozen=True)
class DamperState:
    """An axial damper's state (``mechanics.connections.Damper``): ``stroke``
    s (m, elongation from the undeformed length), ``rate`` s_dot (m/s),
    ``tension`` T = K s + c s_dot (N, positive pulls the points together),
    and ``load`` its load on its first point ``a`` (``ConnectionLoad``: force
    T n towards the other point, N; no moment)."""

    stroke: float
    rate: float
    tension: float
    load: ConnectionLoad


def _damper_states(system: StructuralSystem, integ: Integrator) -> dict:
    """Per axial damper: its ``DamperState`` at the integrator's state and
    rates (blade frame)."""
    if not system.dampers:
        return {}
    st = system.damper_states(integ.x, integ.xdot)
    out = {}
    for i, dp in enumerate(system.dampers):
        stroke, rate, tension = st[dp.name]
        xa, xb = system.damper_points(i, integ.x)
        n = xb - xa
        n = n / np.linalg.norm(n)
        cab = system.layout(dp.a.beam).beam.mesh.point_frames[dp.a.point]
        f = tension * n
        out[dp.name] = DamperState(stroke, rate, tension,
                                   ConnectionLoad(dp.a.beam, dp.a.point, xa, f, np.zeros(3), cab.T @ f, np.zeros(3)))
    return out


def _pitch_link_loads(system: StructuralSystem, integ: Integrator, states: dict) -> dict:
    """Per pitch link: its load on the horn's beam point (force N, moment N m
    about the point, blade frame; ``force_local``/``moment_local`` in the
    point's section frame), at the integrator's state and pitch controls
    (the swashplate's rate from the rotation; that of a pitch ramp in
    progress is left out of the link's damping force)."""
    if not system.pitch_links:
        return {}
    out = {}
    st = system.pitch_link_states(integ.x, integ.xdot, integ.inputs, integ.q_ref)
    for pl in system.pitch_links:
        v = st[pl.name]
        ref = pl.horn
        cab = system.layout(ref.beam).beam.mesh.point_frames[ref.point]
        pos = system.undeformed_position(ref) + states[ref.beam][0][ref.point]
        out[pl.name] = ConnectionLoad(ref.beam, ref.point, pos, v["force"], v["moment"], cab.T @ v["force"],
                                      cab.T @ v["moment"])
    return out


def _to_hub_frame(snap: Snapshot) -> Snapshot:
    """The connection loads of a snapshot whose beams are already seen from
    the hub frame (``beam_results(azimuth=psi)``) rotated the same way: every
    hub-frame vector by Rz(psi); values in section or connection frames turn
    with the blade and stay as they are.  With ``beam_results`` the one place
    where a blade's results are rotated.  (All the loads' position, force and
    moment rows are rotated in one product: the snapshot is taken at every
    publish slot of every blade.)"""
    RT = azimuth_matrix(snap.azimuth).T
    loads = [ld for c in snap.clevis.values() for ld in c.values()]
    loads += snap.hub.values()
    loads += snap.pitch_links.values()
    loads += [d.load for d in snap.dampers.values()]
    rows = np.array([v for ld in loads for v in (ld.position, ld.force, ld.moment)], dtype=float).reshape(-1, 3)
    rows = rows @ RT                      # row vectors (..., 3): v Rz^T = (Rz v^T)^T
    turned = iter([ConnectionLoad(ld.beam, ld.point, rows[3 * i], rows[3 * i + 1], rows[3 * i + 2], ld.force_local,
                                  ld.moment_local) for i, ld in enumerate(loads)])
    clevis = {c: {beam: next(turned) for beam in members} for c, members in snap.clevis.items()}
    hub = {beam: next(turned) for beam in snap.hub}
    links = {name: next(turned) for name in snap.pitch_links}
    dampers = {name: replace(d, load=next(turned)) for name, d in snap.dampers.items()}
    aero = snap.aero
    if aero is not None:
        hub_rows = np.array([aero.hub_force, aero.hub_moment], dtype=float) @ RT
        aero = replace(aero, hub_force=hub_rows[0], hub_moment=hub_rows[1])
    return replace(snap, clevis=clevis, hub=hub, pitch_links=links, dampers=dampers, aero=aero)
