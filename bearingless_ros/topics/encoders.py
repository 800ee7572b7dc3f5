"""The CDR bytes of every output topic from a rotor state (``Topic.encode``).

Each encoder is ``encode(state, channel, stamp_ns) -> bytes``: ``state`` a
``RotorState`` (or any object with its fields: the node's), ``channel`` the
``layout.Channel`` it writes (blade, element, frame), ``stamp_ns`` the
header stamp.  The values are those of the runtime's snapshots
(``rotor.Snapshot``, hub frame ``rotor_hub``, SI units), written by the
``codec`` encoders.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import codec
from .naming import blade_prefix

__all__ = ["RotorState", "section_table"]


@dataclass
class RotorState:
    """What one publish cycle sends: the rotor at ``time`` (s), its
    ``rotor_speed`` (rad/s), ``pitch`` controls (theta0, theta1c, theta1s,
    rad) and ``snapshots``, one ``rotor.Snapshot`` per blade (objects with
    its fields: ``beams``, ``clevis``, ``hub``, ``pitch_links``,
    ``dampers``, ``aero``)."""

    time: float
    rotor_speed: float
    pitch: tuple
    snapshots: list


def section_table(beam) -> np.ndarray:
    """(n_points, 10) rows ``x, y, z`` (m, rotor_hub), ``s`` (m), ``fx, fy,
    fz`` (N), ``mx, my, mz`` (N m) of a ``BeamResult``: the internal force
    and moment at each node in hub-frame components, the mean of the two
    adjacent elements (the end nodes take their element's value).  The
    content of the ``section_loads`` point cloud (``codec.SECTION_FIELDS``)."""
    n = len(beam.s)
    fh, mh = beam.forces_hub, beam.moments_hub
    node_f = np.empty((n, 3))
    node_m = np.empty((n, 3))
    node_f[0], node_m[0] = fh[0], mh[0]
    node_f[-1], node_m[-1] = fh[-1], mh[-1]
    node_f[1:-1] = 0.5 * (fh[:-1] + fh[1:])
    node_m[1:-1] = 0.5 * (mh[:-1] + mh[1:])
    return np.column_stack([beam.points, beam.s, node_f, node_m]).astype("<f8", copy=False)


# ---------------------------------------------------------------- per beam
def poses(state, ch, ns: int) -> bytes:
    b = state.snapshots[ch.blade].beams[ch.element]
    return codec.pose_array(ns, ch.frame, b.points, b.orientations)


def section_loads(state, ch, ns: int) -> bytes:
    return codec.section_loads(ns, ch.frame, section_table(state.snapshots[ch.blade].beams[ch.element]))


# ---------------------------------------------------------------- per connection
def clevis_wrench(state, ch, ns: int) -> bytes:
    ld = state.snapshots[ch.blade].clevis[ch.group][ch.element]
    return codec.wrench_stamped(ns, ch.frame, ld.force, ld.moment)


def hub_wrench(state, ch, ns: int) -> bytes:
    ld = state.snapshots[ch.blade].hub[ch.element]
    return codec.wrench_stamped(ns, ch.frame, ld.force, ld.moment)


def pitch_link_wrench(state, ch, ns: int) -> bytes:
    ld = state.snapshots[ch.blade].pitch_links[ch.element]
    return codec.wrench_stamped(ns, ch.frame, ld.force, ld.moment)


def damper_wrench(state, ch, ns: int) -> bytes:
    ld = state.snapshots[ch.blade].dampers[ch.element].load
    return codec.wrench_stamped(ns, ch.frame, ld.force, ld.moment)


def damper_state(state, ch, ns: int) -> bytes:
    d = state.snapshots[ch.blade].dampers[ch.element]
    return codec.vector3_stamped(ns, ch.frame, (d.stroke, d.rate, d.tension))


# ---------------------------------------------------------------- built-in aerodynamics
def aero_wrench(state, ch, ns: int) -> bytes:
    a = state.snapshots[ch.blade].aero
    return codec.wrench_stamped(ns, ch.frame, a.hub_force, a.hub_moment)


def aero_inflow(state, ch, ns: int) -> bytes:
    """(v_i, lambda, mu), or with Pitt-Peters its three states (v_0, v_s, v_c), m/s."""
    a = state.snapshots[ch.blade].aero
    inflow = (tuple(float(v) for v in a.inflow_states) if ch.layout.pitt_peters
              else (a.induced_velocity, a.inflow_ratio, a.advance_ratio))
    return codec.vector3_stamped(ns, ch.frame, inflow)


def aero_rotor(state, ch, ns: int) -> bytes:
    """The blades' mean of the rotor values (thrust, torque, power): with N
    blades their sum (each blade's ``rotor_*`` is ``aerodynamics.blades``
    times its own)."""
    rotor = [0.0, 0.0, 0.0]
    n = len(state.snapshots)
    for snap in state.snapshots:
        a = snap.aero
        for j, v in enumerate((a.rotor_thrust, a.rotor_torque, a.rotor_power)):
            rotor[j] += v / n
    return codec.vector3_stamped(ns, ch.frame, rotor)


def hub_total(state, ch, ns: int) -> bytes:
    """The blades' summed hub reactions: ``state.hub_total`` (force N,
    moment N m about the hub centre; ``ros.rotor_sums``)."""
    force, moment = state.hub_total
    return codec.wrench_stamped(ns, ch.frame, force, moment)


# ---------------------------------------------------------------- rotor
def hub_rotor_speed(state, ch, ns: int) -> bytes:
    return codec.float64(state.rotor_speed)


def hub_swashplate(state, ch, ns: int) -> bytes:
    return codec.vector3_stamped(ns, ch.frame, state.pitch)


def markers(state, ch, ns: int) -> bytes:
    """Every beam of every blade, namespaces ``[blade_<k>/]<beam>`` (of a
    split rotor's node, its own blades': a snapshot of None is another's)."""
    n = len(state.snapshots)
    beams = {f"{blade_prefix(k, n)}{name}": b for k, snap in enumerate(state.snapshots) if snap is not None
             for name, b in snap.beams.items()}
    return codec.marker_array(ns, ch.frame, beams)


def clock(state, ch, ns: int) -> bytes:
    return codec.clock(ns)
