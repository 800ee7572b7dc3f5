"""A running rotor simulation: the solver API a ROS node (or a script) drives.

``RotorRuntime`` owns the structural system and its time integrator and keeps
the inputs of a live run: the commanded rotor speed (approached along a
smooth ramp), and point loads on named targets that hold until replaced.
``advance(t)`` steps the simulation up to time ``t``; a step that fails after
the integrator's cut-backs does not stop the run: the last good state is
kept, the failure is reported in ``status``, and stepping is retried once the
inputs change (or when the caller asks for a retry).

Targets are beam points named ``<beam>/node_<k>`` (k = 0..N), with the
aliases ``<beam>/root`` (k = 0) and ``<beam>/tip`` (k = N).  A load given in
the target's own frame is a follower load (it turns with the section); in
``<target>/hub_aligned`` it is a dead load with hub-frame components.  Both
act at the point.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .analyses.dynamics import IntegrationError, Integrator, TimeOptions
from .analyses.results import Probe, beam_results, clevis_loads, hub_reactions
from .analyses.static import StaticOptions
from .mechanics.beam import PointLoad
from .mechanics.system import Inputs, StructuralSystem

__all__ = ["RotorRuntime", "SpeedRamp", "RuntimeStatus", "InputError", "parse_target"]

_TARGET = re.compile(r"^(?P<beam>[A-Za-z][A-Za-z0-9_]*)/(?P<node>root|tip|node_(?P<k>\d+))(?P<hub>/hub_aligned)?$")


class InputError(ValueError):
    """An input (speed command, load) that cannot be applied; the message says why."""


def parse_target(system: StructuralSystem, frame_id: str) -> tuple[str, int, bool]:
    """``(beam, point, follower)`` of a load frame id, or ``InputError``
    listing the valid forms."""
    m = _TARGET.match(frame_id or "")
    if m is None or m.group("beam") not in system.beam_index:
        names = ", ".join(f"{b}/{{root,tip,node_0..node_{system.beams[i].n_elements}}}"
                          for b, i in system.beam_index.items())
        raise InputError(f"unknown load target {frame_id!r}; valid targets: {names} "
                         "(append /hub_aligned for hub-frame components)")
    beam = system.beams[system.beam_index[m.group("beam")]]
    node = m.group("node")
    point = 0 if node == "root" else beam.n_elements if node == "tip" else int(m.group("k"))
    if point > beam.n_elements:
        raise InputError(f"load target {frame_id!r}: beam '{beam.name}' has nodes 0..{beam.n_elements}")
    return beam.name, point, m.group("hub") is None


@dataclass
class SpeedRamp:
    """Cosine ramp of the rotor speed from ``start`` to ``target`` (rad/s)
    beginning at ``t0`` (s) and lasting ``duration`` (s): zero angular
    acceleration at both ends, peak ``pi/2 |target - start| / duration``."""

    start: float
    target: float
    t0: float
    duration: float

    def __call__(self, t: float) -> float:
        if self.duration <= 0 or t >= self.t0 + self.duration:
            return self.target
        if t <= self.t0:
            return self.start
        s = (t - self.t0) / self.duration
        return self.start + (self.target - self.start) * 0.5 * (1.0 - math.cos(math.pi * s))


@dataclass
class RuntimeStatus:
    """Solver state for diagnostics."""

    level: str = "OK"                 # OK, WARN, ERROR
    message: str = "running"
    last_iterations: int = 0
    last_residual: float = 0.0
    steps: int = 0
    failures: int = 0
    rejected_inputs: int = 0
    superseded_inputs: int = 0        # replaced by a newer input on the same target before a step used them
    applied_inputs: int = 0           # load inputs that a step has used
    cutbacks: int = 0                 # steps halved to converge (all time)
    last_error: str = ""
    substeps: int = 0


class RotorRuntime:
    """Live simulation of a rotor model.

    Parameters
    ----------
    system : the structural model (its point loads are the initial loads)
    dt : integrator time step (s)
    rotor_acceleration : peak angular acceleration of speed changes (rad/s^2)
    max_rotor_speed : largest accepted speed command (rad/s)
    max_force, max_moment : largest accepted load magnitudes (N, N m)
    initial_speed : rotor speed of the initial steady state (rad/s)
    """

    def __init__(self, system: StructuralSystem, dt: float, rotor_acceleration: float = 20.0,
                 max_rotor_speed: float = 100.0, max_force: float = 1e5, max_moment: float = 1e5,
                 initial_speed: float = 0.0, options: TimeOptions = TimeOptions(),
                 static_options: StaticOptions = StaticOptions()) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"time step must be positive, got {dt}")
        self.system = system
        self.dt = float(dt)
        self.rotor_acceleration = float(rotor_acceleration)
        self.max_rotor_speed = float(max_rotor_speed)
        self.max_force, self.max_moment = float(max_force), float(max_moment)
        self._loads: dict[tuple[str, int, bool], PointLoad] = {}
        for ld in system.point_loads:
            self._loads[(ld.beam, ld.point, bool(ld.follower))] = ld
        self._load_list = list(self._loads.values())
        self.integrator = Integrator.from_steady(system, Inputs(rotor_speed=initial_speed), self._load_list,
                                                 options, static_options)
        self.integrator.warm_up(self.dt)
        self.ramp = SpeedRamp(initial_speed, initial_speed, 0.0, 0.0)
        self.status = RuntimeStatus()
        self._stalled_since: float | None = None
        self._inputs_changed = False
        self._pending: set = set()
        self._targets: dict[str, tuple[str, int, bool]] = {}     # parsed load frame ids
        self.probe = Probe(system)

    # ------------------------------------------------------------------ inputs
    @property
    def time(self) -> float:
        return self.integrator.t

    @property
    def rotor_speed(self) -> float:
        """Current hub speed (rad/s)."""
        return self.integrator.inputs.rotor_speed

    def command_rotor_speed(self, value: float) -> None:
        """Ramp the hub speed to ``value`` (rad/s) from now."""
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            self._reject(f"rotor speed command {value!r} is not a finite number")
        if value < 0.0 or value > self.max_rotor_speed:
            self._reject(f"rotor speed command {value:g} rad/s is outside [0, {self.max_rotor_speed:g}] rad/s")
        now = self.time
        current = self.ramp(now)
        duration = 0.5 * math.pi * abs(value - current) / self.rotor_acceleration
        self.ramp = SpeedRamp(current, float(value), now, duration)
        self._inputs_changed = True

    def set_load(self, target: str, force, moment) -> tuple[str, int, bool]:
        """Apply (replace) the point load on a target frame id; returns
        ``(beam, point, follower)``.  Force in N, moment in N m."""
        parsed = self._targets.get(target)
        if parsed is None:
            try:
                parsed = parse_target(self.system, target)
            except InputError as exc:
                self._reject(str(exc))
            if len(self._targets) < 10000:
                self._targets[target] = parsed
        beam, point, follower = parsed
        f = np.asarray(force, dtype=float).reshape(3)
        m = np.asarray(moment, dtype=float).reshape(3)
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(m))):
            self._reject(f"load on {target!r} has non-finite components")
        if np.linalg.norm(f) > self.max_force or np.linalg.norm(m) > self.max_moment:
            self._reject(f"load on {target!r} exceeds the limits |F| <= {self.max_force:g} N, "
                         f"|M| <= {self.max_moment:g} N m")
        key = (beam, point, follower)
        if key in self._pending:
            self.status.superseded_inputs += 1
        self._pending.add(key)
        self._loads[key] = PointLoad(beam, point, f, m, follower)
        self._load_list = list(self._loads.values())
        self._inputs_changed = True
        return beam, point, follower

    def _reject(self, why: str):
        self.status.rejected_inputs += 1
        raise InputError(why)

    @property
    def loads(self) -> list[PointLoad]:
        return list(self._load_list)

    # ------------------------------------------------------------------ stepping
    def advance(self, t_end: float, max_steps: int | None = None, retry: bool = False) -> int:
        """Step until the simulated time reaches ``t_end`` (s); returns the
        number of steps taken.  The steps run as one compiled batch
        (``Integrator.run``): inputs set before the call are reached at the
        end of the first step and held, the rotor speed follows its ramp step
        by step.  Never raises for solver trouble: after a failed step the
        runtime is *stalled* and tries again only when the inputs change or
        ``retry`` is given."""
        n = int(math.floor((t_end - self.time) / self.dt + 0.5))
        if max_steps is not None:
            n = min(n, int(max_steps))
        if n <= 0:
            return 0
        if self._stalled_since is not None and not (self._inputs_changed or retry):
            return 0
        t0 = self.time
        speeds = np.array([self.ramp(t0 + (k + 1) * self.dt) for k in range(n)])
        try:
            rep = self.integrator.run(self.dt, n, speeds, self._load_list)
        except IntegrationError as exc:
            done = int(round((self.time - t0) / self.dt))
            self._count_applied(done)
            self.status.steps += done
            self.status.level = "ERROR"
            self.status.message = "solver diverged; holding the last good state"
            self.status.last_error = str(exc)
            self.status.failures += 1
            self.status.last_residual = exc.residual
            if self._stalled_since is None:
                self._stalled_since = self.time
            self._inputs_changed = False
            return done
        self._count_applied(n)
        self._inputs_changed = False
        self._stalled_since = None
        self.status.steps += n
        self.status.last_iterations = rep.iterations
        self.status.last_residual = rep.residual_norm
        self.status.substeps = rep.substeps
        self.status.cutbacks += rep.cutbacks
        if rep.cutbacks:
            self.status.level = "WARN"
            self.status.message = f"{rep.cutbacks} step(s) cut back (halved) to converge"
        else:
            self.status.level, self.status.message = "OK", "running"
        return n

    def _count_applied(self, steps: int) -> None:
        """Pending load inputs count as applied once a step has used them."""
        if steps > 0 and self._pending:
            self.status.applied_inputs += len(self._pending)
            self._pending.clear()

    @property
    def stalled(self) -> bool:
        return self._stalled_since is not None

    # ------------------------------------------------------------------ outputs
    def snapshot(self) -> "Snapshot":
        """Per-beam arrays, clevis loads and hub reactions of the current state."""
        integ = self.integrator
        states = self.system.point_states(integ.x, integ.q_ref)
        return Snapshot(self.time, self.rotor_speed, beam_results(self.system, integ.x, integ.q_ref, states),
                        clevis_loads(self.system, integ.x, integ.q_ref, states),
                        hub_reactions(self.system, integ.x, integ.q_ref, states))


@dataclass
class Snapshot:
    """State of a running rotor at one time (hub frame a, SI units)."""

    time: float
    rotor_speed: float
    beams: dict = field(default_factory=dict)
    clevis: dict = field(default_factory=dict)
    hub: dict = field(default_factory=dict)
