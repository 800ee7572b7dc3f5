"""The typed inputs of a running rotor: point load targets, airload
distributions, hub motion, and the rotor-level inputs a failed batch can
fall back on.

Point load targets are beam points named ``<beam>/node_<k>`` (k = 0..N),
with the aliases ``<beam>/root`` (k = 0) and ``<beam>/tip`` (k = N).  A load
given in the target's own frame is a follower load (it turns with the
section); in ``<target>/hub_aligned`` it is a dead load with hub-frame
(``rotor_hub``) components.  Both act at the point.

Airloads: a distributed load per unit length on one beam of a blade, given
at arc-length stations and interpolated linearly onto the elements
(``mechanics.distributed``: each element gets the exact mean of the
piecewise-linear load over it), in ``rotor_hub`` components (dead) or in the
section frame ``<beam>/section`` (follower).

Hub (fuselage) motion (docs/theory.md (T34) - (T36)): the shaft's linear and angular
velocity and acceleration in the non-rotating shaft frame ``rotor_shaft`` (z
along the rotor axis; it coincides with ``rotor_hub`` at azimuth 0, t = 0).
The body rate follows the last angular acceleration from the time it was
given (``w(t) = w_k + alpha (t - t_k)``, limited to ``max_body_rate``), so
that a stack publishing both messages gets a rate history consistent with
its accelerations.  Each step turns them into each blade's frame at the
rotor azimuth ``psi = int Omega dt`` plus the blade's ``psi_k``.

Rotor speed and pitch commands (``speed_command``, ``pitch_command``) are
checked against their limits and start a ramp (``schedules``) from the value
in effect.

Loads in bulk: many point loads of one blade in one input, each on a
target of the list the input names (``cloud_targets``: the ``;``-separated
target frame ids of a load cloud's ``header.frame_id``), checked as a whole
(``load_set``): all of them are applied, as the same loads one by one, or
none is.

Every refusal is an ``InputError`` whose ``reason`` is a key of
``status.REJECT_REASONS``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

import numpy as np

from ..codec import LOAD_TARGET_SEPARATOR
from ..mechanics.distributed import element_means, scan_distribution
from ..mechanics.system import StructuralSystem
from .schedules import PitchRamp, SpeedRamp

__all__ = ["SHAFT_FRAME", "AIRLOAD_HUB_FRAME", "TARGET_SEPARATOR", "InputError", "parse_target", "target_frame",
           "cloud_targets", "load_set", "HubMotionState", "AirloadDistribution", "airload_distribution", "HeldInput",
           "speed_command", "pitch_command", "load_values"]

SHAFT_FRAME = "rotor_shaft"        # the non-rotating shaft frame of hub motion inputs
#: frame id of airloads with ``rotor_hub`` components (dead loads); ``<beam>/section`` = follower
AIRLOAD_HUB_FRAME = "rotor_hub"
#: separates the target frame ids in the ``header.frame_id`` of a load cloud
TARGET_SEPARATOR = LOAD_TARGET_SEPARATOR
_TARGET = re.compile(r"^(?P<beam>[A-Za-z][A-Za-z0-9_]*)/(?P<node>root|tip|node_(?P<k>\d+))(?P<hub>/hub_aligned)?$")


class InputError(ValueError):
    """An input (speed command, load) that cannot be applied; the message
    says why, ``reason`` is one of ``REJECT_REASONS``."""

    def __init__(self, message: str, reason: str = "") -> None:
        super().__init__(message)
        self.reason = reason


def parse_target(system: StructuralSystem, frame_id: str) -> tuple[str, int, bool]:
    """``(beam, point, follower)`` of a load frame id, or ``InputError``
    listing the valid forms."""
    m = _TARGET.match(frame_id or "")
    if m is None or m.group("beam") not in system.beam_index:
        names = ", ".join(f"{b}/{{root,tip,node_0..node_{system.beams[i].n_elements}}}"
                          for b, i in system.beam_index.items())
        raise InputError(f"unknown load target {frame_id!r}; valid targets: {names} "
                         "(append /hub_aligned for hub-frame components)", "unknown_target")
    beam = system.beams[system.beam_index[m.group("beam")]]
    node = m.group("node")
    point = 0 if node == "root" else beam.n_elements if node == "tip" else int(m.group("k"))
    if point > beam.n_elements:
        raise InputError(f"load target {frame_id!r}: beam '{beam.name}' has nodes 0..{beam.n_elements}",
                         "unknown_target")
    return beam.name, point, m.group("hub") is None


def target_frame(system: StructuralSystem, key: tuple[str, int, bool]) -> str:
    """The frame id of a load target ``(beam, point, follower)``, the
    inverse of ``parse_target`` (``root`` and ``tip`` for the end points)."""
    beam, point, follower = key
    n = system.layout(beam).beam.n_elements
    node = "root" if point == 0 else "tip" if point == n else f"node_{point}"
    return f"{beam}/{node}" + ("" if follower else "/hub_aligned")


def _exceeds(fx, fy, fz, mx, my, mz, max_force: float, max_moment: float) -> bool:
    """|F| > ``max_force`` or |M| > ``max_moment`` for one point load (at the
    limit is accepted); ``math.hypot``: no overflow to inf for components near
    the float limit (1e200**2)."""
    return math.hypot(fx, fy, fz) > max_force or math.hypot(mx, my, mz) > max_moment


def load_values(target: str, force, moment, max_force: float, max_moment: float) -> tuple[float, ...]:
    """The six components (fx, fy, fz N, mx, my, mz N m) of one point load
    on ``target`` (its frame id, for the message), checked: ``InputError``
    ``non_finite`` for what is not three finite numbers each, ``over_limit``
    beyond |F| <= ``max_force``, |M| <= ``max_moment`` (at the limit is
    accepted)."""
    # plain floats: this runs once per input message (thousands per second from a stack)
    if force.__class__ is tuple and moment.__class__ is tuple and len(force) == 3 and len(moment) == 3 \
            and all(v.__class__ is float for v in (*force, *moment)):
        (fx, fy, fz), (mx, my, mz) = force, moment          # as ``codec`` decodes them
    else:
        try:
            fx, fy, fz = (float(v) for v in force)
            mx, my, mz = (float(v) for v in moment)
        except (TypeError, ValueError):
            raise InputError(f"load on {target!r}: force and moment must be three numbers each", "non_finite") \
                from None
    if not math.isfinite(fx + fy + fz + mx + my + mz) and not all(map(math.isfinite, (fx, fy, fz, mx, my, mz))):
        raise InputError(f"load on {target!r} has non-finite components", "non_finite")
    if _exceeds(fx, fy, fz, mx, my, mz, max_force, max_moment):
        raise InputError(f"load on {target!r} exceeds the limits |F| <= {max_force:g} N, "
                         f"|M| <= {max_moment:g} N m", "over_limit")
    return fx, fy, fz, mx, my, mz


def cloud_targets(frame_id: str) -> list[str]:
    """The target frame ids a load cloud's ``header.frame_id`` lists,
    separated by ``;`` (spaces around each are dropped; "" lists none)."""
    return [t.strip() for t in frame_id.split(TARGET_SEPARATOR)] if frame_id.strip() else []


def load_set(target, targets, index, force, moment, max_force: float, max_moment: float,
             max_loads: int) -> tuple[list, list]:
    """``(keys, values)`` of a set of n point loads given at once, checked
    as a whole: ``keys[i]`` the ``(beam, point, follower)`` of load i on
    ``targets[index[i]]`` (``index`` None: on ``targets[i]``), resolved by
    ``target`` (``parse_target`` of the blade), ``values[i]`` its six plain
    floats as given (force N, moment N m).  ``InputError`` for the first
    problem, in this order: more than ``max_loads`` loads (``over_limit``),
    arrays of other shapes or an index that is not an integer
    (``bad_layout``), an index outside the list or a target the model does
    not have, used or not (``unknown_target``), NaN or inf (``non_finite``),
    |F| > ``max_force`` or |M| > ``max_moment`` (``over_limit``, at the limit
    is accepted): the checks of one ``set_load`` per load."""
    try:
        f = np.asarray(force, dtype=np.float64)
        m = np.asarray(moment, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("loads: force and moment must be numbers", "non_finite") from None
    n = f.shape[0] if f.ndim == 2 else -1
    if n > max_loads:
        raise InputError(f"{n} loads in one message, more than max_bulk_loads = {max_loads}", "over_limit")
    idx = np.arange(max(n, 0)) if index is None else np.asarray(index)
    if n < 0 or f.shape != (n, 3) or m.shape != (n, 3) or idx.shape != (n,) or \
            (n and not np.issubdtype(idx.dtype, np.integer)):
        raise InputError(f"loads: force and moment must be (n, 3) and the target index (n,) integers; got "
                         f"{f.shape}, {m.shape}, {idx.shape} {idx.dtype}", "bad_layout")
    keys = [target(t) for t in targets]
    if n and (int(idx.min()) < 0 or int(idx.max()) >= len(keys)):
        bad = int(idx.min()) if int(idx.min()) < 0 else int(idx.max())
        raise InputError(f"load target index {bad} is not in the list of {len(keys)} target(s) "
                         f"{TARGET_SEPARATOR.join(targets)!r}", "unknown_target")
    if n and not (np.isfinite(f).all() and np.isfinite(m).all()):
        i = int(np.flatnonzero(~(np.isfinite(f).all(axis=1) & np.isfinite(m).all(axis=1)))[0])
        raise InputError(f"load {i} on {targets[idx[i]]!r} has non-finite components", "non_finite")
    rows = np.concatenate([f, m], axis=1).tolist()
    for i, r in enumerate(rows):
        if _exceeds(*r, max_force, max_moment):             # per load, as ``set_load`` checks it
            raise InputError(f"load {i} on {targets[idx[i]]!r} exceeds the limits |F| <= {max_force:g} N, "
                             f"|M| <= {max_moment:g} N m", "over_limit")
    return [keys[k] for k in idx.tolist()], rows


def _shaft_frame(frame_id: str, kind: str) -> None:
    if frame_id != SHAFT_FRAME:
        raise InputError(f"hub {kind} in frame {frame_id!r}; it must be given in {SHAFT_FRAME!r} (the non-rotating "
                         "shaft frame)", "wrong_frame")


def _hub_vector(value, what: str, limit: float, unit: str) -> tuple[float, float, float]:
    """Three finite floats of magnitude at most ``limit`` (in ``unit``) from
    ``value`` (hub ``what``, for the message), or ``InputError``."""
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"hub {what} must be three numbers", "non_finite") from None
    if not all(map(math.isfinite, (x, y, z))):
        raise InputError(f"hub {what} has non-finite components", "non_finite")
    if math.hypot(x, y, z) > limit:
        raise InputError(f"hub {what} |{math.hypot(x, y, z):g}| {unit} exceeds the limit {limit:g} {unit}",
                         "out_of_range")
    return (x, y, z)


@dataclass(frozen=True)
class HubMotionState:
    """Hub motion inputs in the shaft frame ``rotor_shaft``: linear velocity
    (m/s), origin acceleration (m/s^2), the body rate ``rate`` (rad/s) given
    at ``rate_time`` (s) and the angular acceleration (rad/s^2) it follows."""

    velocity: tuple = (0.0, 0.0, 0.0)
    acceleration: tuple = (0.0, 0.0, 0.0)
    rate: tuple = (0.0, 0.0, 0.0)
    rate_time: float = 0.0
    angular_acceleration: tuple = (0.0, 0.0, 0.0)

    @property
    def used(self) -> bool:
        """Whether any of it is non-zero (else the plain stepping path)."""
        return any(v != 0.0 for f in (self.velocity, self.acceleration, self.rate, self.angular_acceleration)
                   for v in f)

    def body_rate(self, t: float, limit: float) -> np.ndarray:
        """Body rate at ``t``: ``rate + angular_acceleration (t - rate_time)``,
        its magnitude limited to ``limit``."""
        w = np.asarray(self.rate, dtype=float) + (t - self.rate_time) * np.asarray(self.angular_acceleration)
        m = float(np.linalg.norm(w))
        return w * (limit / m) if m > limit else w

    def with_twist(self, linear, angular, frame_id: str, t: float, max_velocity: float,
                   max_body_rate: float) -> HubMotionState:
        """This motion with the shaft's linear velocity (m/s) and angular
        velocity (rad/s) given at ``t`` (s) in frame ``frame_id``, or
        ``InputError`` if that is not ``rotor_shaft`` or a value is not
        finite or beyond ``max_velocity`` / ``max_body_rate``."""
        _shaft_frame(frame_id, "twist")
        v = _hub_vector(linear, "linear velocity", max_velocity, "m/s")
        w = _hub_vector(angular, "angular velocity", max_body_rate, "rad/s")
        return replace(self, velocity=v, rate=w, rate_time=t)

    def with_accel(self, linear, angular, frame_id: str, t: float, max_acceleration: float,
                   max_body_acceleration: float, max_body_rate: float) -> HubMotionState:
        """This motion with the shaft's linear acceleration (m/s^2, inertial,
        of the hub origin) and angular acceleration (rad/s^2) given at ``t``
        (s) in frame ``frame_id``, the body rate following it from its value
        at ``t`` (limited to ``max_body_rate``); ``InputError`` as
        ``with_twist``, limits ``max_acceleration`` / ``max_body_acceleration``."""
        _shaft_frame(frame_id, "accel")
        a = _hub_vector(linear, "linear acceleration", max_acceleration, "m/s^2")
        al = _hub_vector(angular, "angular acceleration", max_body_acceleration, "rad/s^2")
        return replace(self, acceleration=a, angular_acceleration=al,
                       rate=tuple(float(c) for c in self.body_rate(t, max_body_rate)), rate_time=t)

    def blade_steps(self, t0: float, psi0: float, speed0: float, speeds: np.ndarray, dt: float,
                    limit: float) -> np.ndarray:
        """(n, 2, 3) body rate (rad/s) and origin acceleration (m/s^2) in a
        blade's frame at the end of each of the n = ``len(speeds)`` steps of
        ``dt`` (s) from time ``t0`` (s), the blade's frame at azimuth
        ``psi0`` (rad, its psi_k included) turning at ``speed0`` then
        ``speeds`` (rad/s, trapezoidal azimuth); the rate limited to
        ``limit`` (rad/s) at every step."""
        n = len(speeds)
        sp = np.empty(n + 1)
        sp[0] = speed0
        sp[1:] = speeds
        psi = psi0 + dt * np.cumsum(0.5 * (sp[:-1] + sp[1:]))
        t = t0 + dt * np.arange(1, n + 1)
        w = np.asarray(self.rate) + np.outer(t - self.rate_time, self.angular_acceleration)
        big = np.linalg.norm(w, axis=1) > limit
        if big.any():
            w[big] *= (limit / np.linalg.norm(w[big], axis=1))[:, None]
        a = np.broadcast_to(np.asarray(self.acceleration), (n, 3))
        c, s = np.cos(psi), np.sin(psi)
        out = np.empty((n, 2, 3))
        for k, v in ((0, w), (1, a)):             # shaft -> blade frame: Rz(psi + psi_k)^T
            out[:, k, 0] = c * v[:, 0] + s * v[:, 1]
            out[:, k, 1] = c * v[:, 1] - s * v[:, 0]
            out[:, k, 2] = v[:, 2]
        return out


@dataclass(frozen=True)
class AirloadDistribution:
    """An airload distribution in effect on one beam of a blade, as given:
    ``frame`` (``rotor_hub`` or ``<beam>/section``), stations ``s`` (n,) m,
    ``force`` (n, 3) N/m and ``moment`` (n, 3) N m/m; ``element_values``
    (n_elem, 6) the element means (force, moment) that the elements receive,
    in the blade's own frame (dead loads turned by Rz(-psi_k) for blade k)."""

    frame: str
    s: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    element_values: np.ndarray

    @property
    def follower(self) -> bool:
        return self.frame != AIRLOAD_HUB_FRAME


def airload_distribution(system: StructuralSystem, beam: str, s, force, moment, frame: str,
                         hub_to_blade: tuple[float, float] | None, max_force: float, max_moment: float,
                         max_points: int) -> AirloadDistribution | None:
    """The checked distribution of airloads on ``beam`` (``RotorRuntime.set_airloads``
    gives the rules), None for no stations (the beam's airloads removed),
    or ``InputError``.  ``hub_to_blade`` (cos psi_k, sin psi_k) turns dead
    loads into the blade's frame by Rz(-psi_k) (None: blade 0's frame)."""
    if beam not in system.beam_index:
        raise InputError(f"airloads on beam {beam!r}: the model has beams {', '.join(system.beam_index)}",
                         "unknown_target")
    if frame == AIRLOAD_HUB_FRAME:
        follower = False
    elif frame == f"{beam}/section":
        follower = True
    else:
        raise InputError(f"airloads on beam {beam!r} in frame {frame!r}: use {AIRLOAD_HUB_FRAME!r} (dead, hub-frame "
                         f"components) or '{beam}/section' (follower, section-frame components)", "unknown_frame")
    try:
        s = np.ascontiguousarray(s, dtype=np.float64)
        f = np.ascontiguousarray(force, dtype=np.float64)
        m = np.ascontiguousarray(moment, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"airloads on beam {beam!r}: s, force and moment must be numbers", "non_finite") from None
    n = s.shape[0] if s.ndim == 1 else -1
    if n < 0 or f.shape != (n, 3) or m.shape != (n, 3):
        raise InputError(f"airloads on beam {beam!r}: s must be (n,), force and moment (n, 3); got {s.shape}, "
                         f"{f.shape}, {m.shape}", "bad_layout")
    if n == 0:
        return None
    if n > max_points:
        raise InputError(f"airloads on beam {beam!r}: {n} stations, more than max_airload_points = "
                         f"{max_points}", "over_limit")
    finite, increasing, fmax, mmax = scan_distribution(s, f, m)
    if not finite:
        raise InputError(f"airloads on beam {beam!r} have non-finite values", "non_finite")
    mesh = system.beams[system.beam_index[beam]].mesh
    length = float(mesh.s_points[-1])
    tol = 1e-9 * max(length, 1.0)
    if n < 2 or not increasing or s[0] < -tol or s[-1] > length + tol:
        raise InputError(f"airloads on beam {beam!r}: stations s must be at least two, non-decreasing and within "
                         f"[0, {length:.9g}] m (got {n} from {s[0]:.9g} to {s[-1]:.9g} m)", "out_of_range")
    if not (fmax <= max_force and mmax <= max_moment):
        raise InputError(f"airloads on beam {beam!r} exceed the limits |f| <= {max_force:g} N/m, "
                         f"|m| <= {max_moment:g} N m/m (largest {fmax:.6g}, {mmax:.6g})", "over_limit")
    vals = element_means(mesh.s_points, s, f, m)
    if not follower and hub_to_blade is not None:
        c, sn = hub_to_blade                               # hub -> blade frame: Rz(-psi_k)
        v = vals.reshape(-1, 2, 3)
        x, y = v[:, :, 0].copy(), v[:, :, 1].copy()
        v[:, :, 0], v[:, :, 1] = c * x + sn * y, c * y - sn * x
    return AirloadDistribution(frame, s.copy(), f.copy(), m.copy(), vals)


def speed_command(value, current: float, now: float, max_speed: float, acceleration: float) -> SpeedRamp:
    """The ramp from speed ``current`` at ``now`` (s) to the commanded
    ``value`` (rad/s) at peak acceleration ``acceleration`` (rad/s^2);
    ``InputError`` unless ``value`` is a finite number in [0, ``max_speed``]."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"rotor speed command {value!r} is not a finite number", "non_finite")
    if value < 0.0 or value > max_speed:
        raise InputError(f"rotor speed command {value:g} rad/s is outside [0, {max_speed:g}] rad/s", "out_of_range")
    duration = 0.5 * math.pi * abs(value - current) / acceleration
    return SpeedRamp(current, float(value), now, duration)


def pitch_command(vals: tuple, current: np.ndarray, now: float, max_pitch: float, rate: float,
                  has_pitch_links: bool) -> PitchRamp:
    """The ramp from the pitch controls ``current`` at ``now`` (s) to the
    commanded ``vals`` (theta0, theta1c, theta1s; rad) at peak rate ``rate``
    (rad/s); ``InputError`` unless they are finite numbers within
    ``max_pitch`` and the model has pitch links."""
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in vals):
        raise InputError(f"pitch command {vals!r} has components that are not finite numbers", "non_finite")
    if not has_pitch_links:
        raise InputError("pitch command for a model without pitch links (pitch_links in the model file)",
                         "out_of_range")
    if max(abs(v) for v in vals) > max_pitch:
        raise InputError(f"pitch command ({', '.join(f'{v:.4g}' for v in vals)}) rad exceeds "
                         f"max_pitch = {max_pitch:.4g} rad", "out_of_range")
    target = tuple(float(v) for v in vals)
    duration = 0.5 * math.pi * float(np.max(np.abs(np.asarray(target) - current))) / rate
    return PitchRamp(tuple(current), target, now, duration)


class HeldInput:
    """A rotor-level input in effect (the speed or the pitch programme, the
    hub motion) and, until a step has used it, the one it replaced: what a
    failed batch falls back on (``recovery``).  ``kinds`` names the inputs
    that replaced it since (``speed``, ``pitch``, hub ``twist``/``accel``),
    each counted once if they are rejected."""

    __slots__ = ("value", "before", "kinds")

    def __init__(self, value) -> None:
        self.value = value
        self.before = None
        self.kinds: set[str] = set()

    @property
    def pending(self) -> bool:
        """Whether it was replaced since a step last used it."""
        return self.before is not None

    def replace(self, value, kind: str) -> None:
        """Put ``value`` in effect (input ``kind``), keeping the one a step used last."""
        if self.before is None:
            self.before = self.value
        self.kinds.add(kind)
        self.value = value

    def settle(self) -> None:
        """A step has used it (or it was rejected): nothing to fall back on."""
        self.before = None
        self.kinds.clear()
