"""A running rotor simulation: the solver API a ROS node (or a script) drives.

``RotorRuntime`` owns the blades of a rotor (``blade.Blade``), each a
structural system with its own time integrator, loads and status, and keeps
the inputs of a live run: the commanded rotor speed and pitch controls (one
for the whole rotor, approached along smooth ramps, ``schedules``), the hub
motion, and point loads and airloads on a blade that hold until replaced
(``inputs``).  Its surface: apply an input (``set_load``, ``set_loads``, ``set_airloads``,
``set_hub_twist``, ``set_hub_accel``, ``command_rotor_speed``,
``command_pitch``), ``advance`` every blade to a time, read a blade's
``snapshot`` (``snapshot``) and the solver ``status`` (``status``).

``advance(t)`` steps every blade up to time ``t``; a step that fails after
the integrator's cut-backs does not stop the run (``recovery`` has the
rules): inputs that arrived for the failed batch are the suspects, and the
batch is taken again without them; if it goes through, they are rejected,
else they were not the cause and stand; failing that, a speed ramp in
progress is stopped at the last good speed; failing that, the last good
state is held and stepping is retried once the inputs change (or when the
caller asks for a retry).  Every rejected input is counted by reason
(``REJECT_REASONS``) in ``status``.

Hub (fuselage) motion (docs/theory.md (T34) - (T36)): ``set_hub_twist`` and
``set_hub_accel`` take the shaft's linear and angular velocity and
acceleration in the non-rotating shaft frame ``rotor_shaft``; they hold
until replaced, the body rate following the last angular acceleration
(``inputs.HubMotionState``).  Each step turns them into each blade's frame
at the rotor azimuth ``psi = int Omega dt`` plus the blade's ``psi_k``
(``hub.HubMotion``); the integrator gets the body rate and the origin's
acceleration (the angular acceleration acts through the rate history: the
integrator differentiates the momenta).  The linear velocity does not load
the structure (only its rate does); it is kept for reporting.

Blades (``rotor.blades`` = N in the model file, docs/config.md): N identical
blades at azimuths ``psi_k = 2 pi k / N`` about hub z in the same rotating
hub frame (``arrangement``).  Each is solved in its own blade-aligned frame,
the model file's frame; ``snapshot(k)`` turns blade k's results into hub
frame components.  The blades step in lock-step: after ``advance`` every
blade is at the same time; when one fails, the others are set back to the
last time all of them reached.  With N > 1 they step in parallel on a
thread pool (the compiled Newton kernel releases the GIL; measurements in
docs/performance.md).

A rotor over processes (``blades``): a runtime may step a subset of the
rotor's blades (``blades=(0, 1)`` of ``rotor_blades`` = 4), each under its
rotor index k, at its rotor azimuth psi_k, with its rotor prefix; another
runtime (another process) steps the rest.  With the hub motion prescribed
the blades are independent, so the subsets' states are those of the whole
rotor's blades, bit for bit (test/rotor/test_split_rotor.py).  What couples the
blades refuses a subset: the rotor inflow (below).

Point loads (``set_load``) on the targets of ``inputs.parse_target``: a
load set on a target is added to the model file's point load of the same
target (beam, point and kind: follower or dead), never replacing it, as
airloads are added to the model file's distributed loads; a new load on a
target replaces only the previous ``set_load`` load there (send zeros to
remove it).  ``loads`` are the sums in effect, ``input_loads`` the
``set_load`` loads alone.  Airloads (``set_airloads``) on a beam replace
the previous distribution there, an empty one removes it.  They act from
the start of the next step and are held (constant over each step, unlike
point loads, which change linearly within the step they are set for).

Rotor inflow (``aerodynamics.inflow_coupling: rotor``, ``analyses.rotor_inflow``):
one inflow state for the rotor instead of one per blade.  Every
``inflow_interval`` steps (default 1) each blade's thrust and shaft-frame
thrust moments at its current state are summed, the rotor's momentum or
Pitt-Peters inflow is updated from them, and every blade's inflow unknowns
are held at it over the next interval (explicit coupling, a delay of one
interval; ``rotor_inflow`` has the state, ``rotor_inflow.loads`` the sums).
It starts from the blades' steady state (identical blades at rest in the
air: the per-blade inflow is the rotor's there).

``start_periodic`` starts the rotor, before its first step, in a periodic
state of steady flight instead (a trim's; ``periodic_start``): each blade
in the state at its own azimuth, the flight's speed, controls and hub
velocity in effect; with the rotor inflow in forward flight the solution's
inflow, which its solve stepped as this coupling does (every step), goes on
from its last value (an ``inflow_interval`` above 1 starts from the
solution's state but couples differently).

Not thread-safe: call the input methods between ``advance`` calls, from the
thread that calls ``advance``.
"""
from __future__ import annotations

import math
import os
from typing import Sequence

import numpy as np

from ..analyses.dynamics import Integrator, TimeOptions
from ..analyses.results import Probe
from ..analyses.static import StaticOptions
from ..mechanics.system import Inputs, StructuralSystem
from .arrangement import blade_azimuth, blade_prefix, blade_set
from .blade import Blade
from .hub import HubMotion
from .inflow_coupling import InflowCoupling, check_interval
from .periodic_start import periodic_integrators
from .inputs import HeldInput, InputError, pitch_command, speed_command
from .load_intake import LoadIntake
from .recovery import LockStep, Recovery
from .schedules import PitchRamp, SpeedRamp
from .snapshot import Snapshot, blade_snapshot
from .status import RejectionCounts, RuntimeStatus, rotor_status

__all__ = ["RotorRuntime"]


def _cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _blade_systems(system) -> list[StructuralSystem]:
    """One ``StructuralSystem`` per blade (``system``: one, or a sequence),
    each its own instance and all of the same model (``ValueError`` else)."""
    systems = [system] if isinstance(system, StructuralSystem) else list(system)
    if not systems:
        raise ValueError("a rotor needs at least one blade system")
    for k, s in enumerate(systems):
        if any(s is o for o in systems[:k]):
            raise ValueError(f"blade {k} shares its StructuralSystem with another blade; "
                             "give one instance per blade (RotorRuntime.from_config builds them)")
        if s.n != systems[0].n or list(s.beam_index) != list(systems[0].beam_index):
            raise ValueError(f"blade {k}'s model differs from blade 0's (the blades must be identical)")
    return systems


def _start_blade(k: int, n: int, system: StructuralSystem, speed: float, dt: float, options: TimeOptions,
                 static_options: StaticOptions) -> Blade:
    """Blade k of n in the steady state at rotor speed ``speed`` (rad/s), its
    integrator warmed up for steps of ``dt`` (s) (with the rotor inflow once
    its rows are pinned: ``_warm_up_pinned``)."""
    b = Blade(k, blade_azimuth(k, n), system)
    # each blade's integrator carries its own azimuth psi_k + Omega t (its cyclic pitch)
    b.integrator = Integrator.from_steady(system, Inputs(rotor_speed=speed, azimuth=b.azimuth), b.loads, options,
                                          static_options)
    if not InflowCoupling.wanted(system):
        b.integrator.warm_up(dt)
    return b


def _warm_up_pinned(blades, dt: float, held=None) -> None:
    """Warm the blades' integrators up for steps of ``dt`` (s) with their
    inflow rows pinned, as the rotor inflow pins them: pinning drops the
    Newton matrix of the blade's own rows (``Integrator.prescribe_inflow``),
    so a warm-up before it would leave the first real step to refactor.
    ``held``: the inflow to pin them at here (m/s; a periodic start's first,
    whose coupling updates at the first step) while each state keeps its own
    inflow unknowns, which that update's loads take; None: already pinned."""
    for b in blades:
        integ = b.integrator
        if held is None:
            integ.warm_up(dt)
            continue
        own = integ.x.copy()
        integ.prescribe_inflow(held)
        integ.warm_up(dt)
        integ.x[:] = own


class RotorRuntime(LoadIntake):
    """Live simulation of a rotor of one or more identical blades.

    Parameters
    ----------
    system : the structural model of a blade (its point loads are the
        initial loads), or a sequence of N independent instances of the same
        model, one per blade (blade k = ``system[k]``); ``from_config``
        builds them from a model file's ``rotor.blades``
    dt : integrator time step (s)
    rotor_acceleration : peak angular acceleration of speed changes (rad/s^2)
    max_rotor_speed : largest accepted speed command (rad/s)
    max_force, max_moment : largest accepted load magnitudes (N, N m)
    max_hub_velocity, max_body_rate : largest accepted |linear| (m/s) and
        |angular| (rad/s) hub velocity (``set_hub_twist``)
    max_hub_acceleration, max_body_acceleration : largest accepted
        |linear| (m/s^2) and |angular| (rad/s^2) hub acceleration
        (``set_hub_accel``)
    initial_speed : rotor speed of the initial steady state (rad/s)
    pitch_rate : peak rate of pitch-control changes (rad/s; cosine ramps
        like the speed's)
    max_pitch : largest accepted |theta0|, |theta1c|, |theta1s| (rad)
    workers : threads stepping the blades (default: one per core, at most
        one per blade; 1 steps them one after the other in the caller)
    max_airload_force, max_airload_moment : largest accepted |f| (N/m) and
        |m| (N m/m) at any station of an airload distribution
    max_airload_points : most stations accepted in one distribution
    max_bulk_loads : most loads accepted in one ``set_loads``
    inflow_interval : steps between the updates of the rotor inflow
        (``aerodynamics.inflow_coupling: rotor``; module docstring)
    blades : the rotor's blades this runtime steps (indices 0..N-1; default
        all): ``system[i]`` is blade ``blades[i]`` (sorted); with ``rotor_blades``
    rotor_blades : N, the rotor's blade count (default: one per system)
    """

    def __init__(self, system: StructuralSystem | Sequence[StructuralSystem], dt: float,
                 rotor_acceleration: float = 20.0, max_rotor_speed: float = 100.0, max_force: float = 1e5,
                 max_moment: float = 1e5, initial_speed: float = 0.0, options: TimeOptions = TimeOptions(),
                 static_options: StaticOptions = StaticOptions(), workers: int | None = None,
                 pitch_rate: float = 1.0, max_pitch: float = math.radians(20.0),
                 max_hub_velocity: float = 100.0, max_body_rate: float = 2.0, max_hub_acceleration: float = 100.0,
                 max_body_acceleration: float = 50.0, max_airload_force: float = 1e5,
                 max_airload_moment: float = 1e5, max_airload_points: int = 10000,
                 max_bulk_loads: int = 10000,
                 inflow_interval: int = 1, blades: Sequence[int] | None = None,
                 rotor_blades: int | None = None) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"time step must be positive, got {dt}")
        systems = _blade_systems(system)
        self.dt = float(dt)
        self.rotor_acceleration = float(rotor_acceleration)
        self.max_rotor_speed = float(max_rotor_speed)
        self.max_force, self.max_moment = float(max_force), float(max_moment)
        if not (pitch_rate > 0 and math.isfinite(pitch_rate)) or not (0 <= max_pitch <= math.pi / 4):
            raise ValueError("pitch_rate must be > 0 and max_pitch within 0..pi/4 rad")
        self.pitch_rate, self.max_pitch = float(pitch_rate), float(max_pitch)
        self.max_hub_velocity, self.max_body_rate = float(max_hub_velocity), float(max_body_rate)
        self.max_hub_acceleration = float(max_hub_acceleration)
        self.max_body_acceleration = float(max_body_acceleration)
        self.max_airload_force, self.max_airload_moment = float(max_airload_force), float(max_airload_moment)
        self.max_airload_points = int(max_airload_points)
        self.max_bulk_loads = int(max_bulk_loads)
        n = len(systems)
        self.rotor_blades = int(rotor_blades) if rotor_blades is not None else n
        #: the rotor's blades this runtime steps (``blades``), sorted
        self.blade_indices = blade_set(blades, self.rotor_blades)
        if len(self.blade_indices) != n:
            raise ValueError(f"{n} blade system(s) for the {len(self.blade_indices)} blade(s) "
                             f"{list(self.blade_indices)} of the rotor's {self.rotor_blades}")
        if n < self.rotor_blades and InflowCoupling.wanted(systems[0]):
            raise ValueError(f"aerodynamics.inflow_coupling rotor couples every blade's inflow, so blades "
                             f"{list(self.blade_indices)} of {self.rotor_blades} cannot be stepped apart from the "
                             "others; use inflow_coupling: blade, or step the whole rotor in one process")
        N = self.rotor_blades
        self._blades = [_start_blade(k, N, s, initial_speed, self.dt, options, static_options)
                        for k, s in zip(self.blade_indices, systems)]
        self.blades: tuple[Blade, ...] = tuple(self._blades)
        self._by_index = {b.index: b for b in self._blades}
        self._names = [blade_prefix(k, N).rstrip("/") for k in self.blade_indices]
        # the rotor-level inputs in effect, each with the one before it while no step has used it
        self._speed = HeldInput(SpeedRamp(initial_speed, initial_speed, 0.0, 0.0))
        self._pitch = HeldInput(PitchRamp((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0))
        self._hub_motion = HubMotion()                    # shaft frame (``set_hub_twist``, ``set_hub_accel``)
        self._hub = self._hub_motion.held
        self._rejections = RejectionCounts()              # rotor-level (speed, pitch, hub, blade indices)
        self.workers = max(1, min(n, _cores()) if workers is None else min(int(workers), n))
        self._stepper = LockStep(self.blades, self.dt, self.workers)
        self._recovery = Recovery(self.blades, self._stepper, self.dt, self._speed,
                                  self._pitch if self.has_pitch_links else None, self._hub, self._rejections,
                                  rotor_blades=N)
        self.inflow_interval = check_interval(inflow_interval)
        self._inflow = (InflowCoupling(self._blades, self._hub, self.inflow_interval, self.time)
                        if InflowCoupling.wanted(systems[0]) else None)
        if self._inflow is not None:
            _warm_up_pinned(self._blades, self.dt)
        #: the rotor's ``RotorInflow`` (its state and ``loads``, the blades' sums); None: per-blade inflow
        self.rotor_inflow = None if self._inflow is None else self._inflow.inflow
        # blade 0, as the single-blade API had them
        self.system = systems[0]
        self.integrator = self._blades[0].integrator
        self.probe = Probe(self.system)

    @classmethod
    def from_config(cls, config, dt: float, **kwargs) -> "RotorRuntime":
        """The rotor of a validated model file (``load_config``): N =
        ``rotor.blades`` blades, each built from the file (``blades``: only
        those of the rotor's, ``blade_set``); ``static_options`` default to
        the file's solver settings, ``inflow_interval`` to its
        ``aerodynamics.inflow_interval``."""
        from ..configuration.build import build_system

        blades = blade_set(kwargs.pop("blades", None), config.n_blades)
        systems = []
        for _ in blades:
            system, _, static_options = build_system(config)
            systems.append(system)
        kwargs.setdefault("static_options", static_options)
        kwargs.setdefault("inflow_interval", int((config.data.get("aerodynamics") or {}).get("inflow_interval") or 1))
        return cls(systems, dt, blades=blades, rotor_blades=config.n_blades, **kwargs)

    def start_periodic(self, solution) -> None:
        """Put every blade in the periodic state ``solution`` (a
        ``PeriodicSolution`` of this rotor's blade in steady flight, e.g. a
        trim's, ``periodic_start.solve_start_trim``) at its own azimuth psi_k,
        with the solution's rotor speed, controls and hub velocity in effect
        and no ramp in progress (``periodic_start``); only before the first
        step (``ValueError`` else)."""
        if self.time != 0.0 or any(b.status.steps for b in self._blades):
            raise ValueError("a periodic start is only possible before the first step")
        cond = solution.condition
        self.set_hub_twist(cond.hub_velocity, (0.0, 0.0, 0.0))       # (checked against max_hub_velocity)
        for b, integ in zip(self._blades, periodic_integrators(self._blades, solution, self.dt,
                                                               self.integrator.options, self.rotor_blades,
                                                               warm_up=self._inflow is None)):
            b.integrator = integ
        self.integrator = self._blades[0].integrator
        om, c = float(cond.rotor_speed), tuple(map(float, cond.controls))
        self._speed.value, self._pitch.value = SpeedRamp(om, om, 0.0, 0.0), PitchRamp(c, c, 0.0, 0.0)
        for held in (self._speed, self._pitch, self._hub):
            held.settle()                      # the start, not an input a failed batch could take back
        if self._inflow is not None:
            # in forward flight the solution's rotor inflow was stepped every step (analyses.periodic_inflow):
            # its last one is in the blades' unknowns; in axial flight the blades' inflows are the rotor's
            last = None if getattr(solution, "inflow", None) is None else -self.dt
            self._inflow = InflowCoupling(self._blades, self._hub, self.inflow_interval, 0.0, last)
            self.rotor_inflow = self._inflow.inflow
            _warm_up_pinned(self._blades, self.dt, None if last is None else solution.inflow[0])

    def close(self) -> None:
        """Stop the stepping threads (a later ``advance`` steps in the caller)."""
        self._stepper.close()
        self.workers = 1

    def __enter__(self) -> "RotorRuntime":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ blades
    @property
    def n_blades(self) -> int:
        """N, the rotor's blades (``blade_indices``: those this runtime steps)."""
        return self.rotor_blades

    def blade_prefix(self, k: int) -> str:
        """Topic prefix of blade k (``arrangement.blade_prefix``): ``""`` for a
        single blade, else ``"blade_<k>/"``."""
        return blade_prefix(k, self.rotor_blades)

    def _blade(self, k) -> Blade:
        """Blade k (the rotor's index), or ``InputError`` naming the valid indices."""
        b = None
        if not isinstance(k, bool) and isinstance(k, (int, np.integer)):
            b = self._by_index.get(int(k))
        if b is None:
            if len(self._blades) < self.rotor_blades:
                raise InputError(f"blade {k!r} is not stepped here; this runtime steps blades "
                                 f"{list(self.blade_indices)} of the rotor's 0..{self.rotor_blades - 1}",
                                 "no_such_blade")
            raise InputError(f"blade {k!r} does not exist; the rotor has blades 0..{self.n_blades - 1}",
                             "no_such_blade")
        return b

    # ------------------------------------------------------------------ rotor speed and pitch
    @property
    def time(self) -> float:
        return self._blades[0].integrator.t

    @property
    def rotor_speed(self) -> float:
        """Current hub speed (rad/s)."""
        return self._blades[0].integrator.inputs.rotor_speed

    @property
    def ramp(self) -> SpeedRamp:
        """The speed programme in effect."""
        return self._speed.value

    @property
    def pitch_ramp(self) -> PitchRamp:
        """The pitch programme in effect."""
        return self._pitch.value

    def ramp_done(self, t: float) -> bool:
        """Whether the speed programme has reached its target by ``t`` (s)."""
        return self._speed.value.done(t)

    def pitch_done(self, t: float) -> bool:
        """Whether the pitch programme has reached its target by ``t`` (s)."""
        return self._pitch.value.done(t)

    def command_rotor_speed(self, value: float) -> None:
        """Ramp the hub speed to ``value`` (rad/s) from now (all blades);
        ``InputError`` (counted) unless it is a finite number within
        ``max_rotor_speed`` (``inputs.speed_command``)."""
        now = self.time
        try:
            ramp = speed_command(value, self.ramp(now), now, self.max_rotor_speed, self.rotor_acceleration)
        except InputError as exc:
            self._reject(str(exc), exc.reason, what="speed")
        self._speed.replace(ramp, "speed")
        for b in self._blades:
            b.inputs_changed = True

    @property
    def has_pitch_links(self) -> bool:
        return bool(self._blades[0].system.pitch_links)

    @property
    def pitch(self) -> np.ndarray:
        """Pitch controls ``(theta0, theta1c, theta1s)`` (rad) now."""
        return self._blades[0].integrator.inputs.pitch_controls

    def command_pitch(self, theta0: float, theta1c: float, theta1s: float) -> None:
        """Ramp the pitch controls (rad; swashplate: theta = theta0 + theta1c
        cos psi + theta1s sin psi at each blade's azimuth psi) to the given
        values from now, along a cosine ramp of peak rate ``pitch_rate``;
        ``InputError`` (counted) for non-finite values, beyond ``max_pitch``
        or without pitch links (``inputs.pitch_command``)."""
        now = self.time
        try:
            ramp = pitch_command((theta0, theta1c, theta1s), self.pitch_ramp(now), now, self.max_pitch,
                                 self.pitch_rate, self.has_pitch_links)
        except InputError as exc:
            self._reject(str(exc), exc.reason, what="pitch")
        self._pitch.replace(ramp, "pitch")
        for b in self._blades:
            b.inputs_changed = True

    # ------------------------------------------------------------------ hub motion
    def set_hub_twist(self, linear, angular, frame_id: str = "rotor_shaft") -> None:
        """Set the shaft's linear velocity (m/s) and angular velocity (rad/s),
        components in the non-rotating shaft frame ``rotor_shaft``, from now
        (module docstring); ``InputError`` (counted) if ``frame_id`` is not
        ``rotor_shaft`` or a value is not finite or beyond
        ``max_hub_velocity`` / ``max_body_rate``."""
        try:
            motion = self._hub.value.with_twist(linear, angular, frame_id, self.time, self.max_hub_velocity,
                                                self.max_body_rate)
        except InputError as exc:
            self._reject(str(exc), exc.reason, what="twist")
        self._hub_motion.set(motion, "twist", self._blades)

    def set_hub_accel(self, linear, angular, frame_id: str = "rotor_shaft") -> None:
        """Set the shaft's linear acceleration (m/s^2, inertial, of the hub
        origin) and angular acceleration (rad/s^2), ``rotor_shaft``
        components, from now; the body rate follows the angular acceleration
        from its value now.  ``InputError`` (counted) as ``set_hub_twist``,
        limits ``max_hub_acceleration`` / ``max_body_acceleration``."""
        try:
            motion = self._hub.value.with_accel(linear, angular, frame_id, self.time, self.max_hub_acceleration,
                                                self.max_body_acceleration, self.max_body_rate)
        except InputError as exc:
            self._reject(str(exc), exc.reason, what="accel")
        self._hub_motion.set(motion, "accel", self._blades)

    def hub_motion(self, t: float | None = None) -> tuple[tuple, tuple, tuple, tuple]:
        """The hub motion in effect at ``t`` (default now), shaft frame
        ``rotor_shaft``: (linear velocity m/s, linear acceleration m/s^2,
        body rate rad/s, angular acceleration rad/s^2)."""
        return self._hub_motion.at(self.time if t is None else t, self.max_body_rate)

    @property
    def azimuth(self) -> float:
        """Rotor azimuth psi = int Omega dt (rad) of blade 0's frame from the
        shaft frame (``rotor_hub`` = ``rotor_shaft`` turned by psi about z);
        blade k's frame (and its integrator's azimuth) is at psi + psi_k."""
        return self._blades[0].integrator.azimuth

    def _hub_steps(self, b: Blade, n: int, speeds: np.ndarray):
        """Blade ``b``'s hub motion over its next ``n`` steps (``HubMotion.blade_steps``)."""
        return self._hub_motion.blade_steps(b, n, speeds, self.dt, self.max_body_rate)

    # ------------------------------------------------------------------ stepping
    def advance(self, t_end: float, max_steps: int | None = None, retry: bool = False) -> int:
        """Step every blade until the simulated time reaches ``t_end`` (s);
        returns the number of steps taken.  Each blade's steps run as one
        compiled batch (``Integrator.run``): inputs set before the call are
        reached at the end of the first step and held, the rotor speed
        follows its ramp step by step.

        Never raises for solver trouble (``recovery`` has the rules): when a
        step fails after the integrator's cut-backs, the batch is taken
        again without the inputs that arrived for it (rejected if it then
        goes through), else a speed or pitch ramp in progress stops at the
        last good value, else the rotor is *stalled*: it holds the last good
        state, and stepping is tried again only when the inputs of a stalled
        blade change or ``retry`` is given.  The advance in which it
        happened reports level ERROR with what was done (``status.message``,
        kept in ``status.last_recovery``).
        """
        if self._recovery.holds(retry):
            return 0
        # all blades are at the same time (lock-step): one step count and speed programme for all
        t0 = self.time
        n = math.floor((t_end - t0) / self.dt + 0.5)           # steps while t + dt/2 <= t_end
        if max_steps is not None:
            n = min(n, int(max_steps))
        if n <= 0:
            return 0
        if self._inflow is None:
            return self._recovery.take(t0, n, self._hub_steps)
        # the rotor inflow: one update per interval (module docstring)
        return self._inflow.take(lambda t, m: self._recovery.take(t, m, self._hub_steps), n, lambda: self.time)

    @property
    def stalled(self) -> bool:
        return any(b.stalled for b in self._blades)

    @property
    def status(self) -> RuntimeStatus:
        """The rotor's status: the worst level of the blades (its message and
        error named by blade when N > 1), the largest iteration count and
        residual, summed failures and input counts (``blades[k].status``:
        one blade's)."""
        return rotor_status([b.status for b in self._blades], self._names, self._rejections,
                            self._recovery.report, self._recovery.last)

    # ------------------------------------------------------------------ outputs
    def snapshot(self, blade: int = 0, detail: bool = True) -> Snapshot:
        """Blade ``blade``'s per-beam arrays, clevis loads and hub reactions of
        the current state, in the hub frame ``rotor_hub`` (``blade_snapshot``;
        ``detail`` False: without pitch links, dampers and air loads)."""
        return blade_snapshot(self._blade(blade), detail)
