"""What a running rotor does when a step fails: the lock-step of its blades
and the retry/stall policy of ``RotorRuntime.advance``.

The blades step in lock-step: after a batch every blade is at the same
time; when one fails, the others are set back to the last time all of them
reached (``LockStep``).  A batch that fails after the integrator's
cut-backs (the solver diverged) does not stop the run (``Recovery.take``):

1. if inputs arrived for this batch (set since the last step), they are the
   suspects: every blade goes back to the start of the batch (the last good
   state) and the batch is taken again without them, one class more each
   time (the failing blades' new loads and airloads, which gives back the
   ones in effect before them; then new hub motion; then a new speed
   command, the speed programme before it going on; then a new pitch
   command).  If a retry goes through, the inputs taken out were the
   cause: they are rejected and the run goes on.  If the batch diverges
   without any of them too, they were not the cause (what was in effect
   before them was: e.g. an earlier load the solver followed for a while):
   they stand, nothing is rejected, the batch is taken again with them and
   2. and 3. apply to it.  So an input that removes or reduces the load
   that made the solver diverge is not blamed for it, and that load is not
   put back;
2. else, if a speed (or pitch) ramp is in progress, it stops at the value
   of the last good step (the command is rejected) and the next advance
   steps on from there;
3. else (or if that fails too) the rotor is *stalled*: every blade holds the
   state of the last time all of them reached, and stepping is tried again
   only when the inputs of a stalled blade change or the caller asks for a
   retry (inputs that stood under 1. without a step using them are still
   pending: a retry tests them again).

Rejections count under ``diverged`` (``REJECT_REASONS``; only inputs that
were taken back and without which the batch went through); the advance in
which it happened reports level ERROR with what was done
(``Recovery.report``, kept in ``Recovery.last``).

Only the blades' public surface is used: ``run``, ``save``, ``restore``,
``withdraw_pending``, ``put_back``, ``count_withdrawn``.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np

from ..topics import AIRLOADS
from .arrangement import blade_prefix
from .blade import Blade
from .inputs import HeldInput, target_frame
from .schedules import PitchRamp, SpeedRamp
from .status import RejectionCounts

__all__ = ["LockStep", "Recovery"]

#: hub motion of blade ``b`` for the next ``n`` steps at ``speeds`` ((n, 2, 3) or None: ``Blade.run``'s ``hub``)
HubSteps = Callable[[Blade, int, np.ndarray], "np.ndarray | None"]


class LockStep:
    """The blades of a rotor stepping together over a batch, on a thread
    pool of ``workers`` threads when there are several (the compiled Newton
    kernel releases the GIL)."""

    def __init__(self, blades: Sequence[Blade], dt: float, workers: int) -> None:
        self._blades = blades
        self._dt = dt
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="blade") if workers > 1 else None

    def close(self) -> None:
        """Stop the threads (later batches step in the caller)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def run(self, n: int, speeds: np.ndarray, saved: list | None, controls: np.ndarray | None,
            hub_steps: HubSteps) -> int:
        """Every blade takes up to ``n`` steps (rotor speeds ``speeds``,
        pitch controls ``controls``, hub motion from ``hub_steps``); blades
        that got further than the one that failed first are set back (from
        ``saved``, their states at the start, which are replaced by fresh
        copies) and step again to the common time.  Returns the steps all
        blades took."""
        dt = self._dt
        if len(self._blades) == 1:
            b = self._blades[0]
            return b.run(n, speeds, dt, controls, hub_steps(b, n, speeds))
        counts = self._map(lambda b: b.run(n, speeds, dt, controls, hub_steps(b, n, speeds)))
        while True:                       # lock-step: set blades that got further back
            m = min(counts)
            ahead = [k for k, c in enumerate(counts) if c > m]
            if not ahead:
                return m
            for k in ahead:
                b = self._blades[k]
                b.restore(saved[k])
                saved[k] = b.save()       # a fresh copy in case this blade must go back once more
                counts[k] = b.run(m, speeds, dt, controls, hub_steps(b, m, speeds))

    def _map(self, fn) -> list:
        if self._pool is None:
            return [fn(b) for b in self._blades]
        return list(self._pool.map(fn, self._blades))


class _BladeInputs:
    """Suspects of the first class: the new loads and airloads of the
    failing blades."""

    per_blade = True

    def __init__(self, n_blades: int) -> None:
        self._n = n_blades

    def pending(self, failed: list[Blade], had_inputs: set[int]) -> bool:
        """Whether a failing blade had new inputs (``had_inputs``: the indices of those that had)."""
        return any(b.index in had_inputs for b in failed)

    def withdraw(self, failed: list[Blade]) -> list:
        return [(b, b.withdraw_pending()) for b in failed if b.has_pending]

    def names(self, undo: list) -> list[str]:
        """Topic-style names of the withdrawn inputs (``blade_<k>/`` prefixed)."""
        pre = [(blade_prefix(b.index, self._n), b, w) for b, w in undo]
        return [p + target_frame(b.system, key) for p, b, w in pre for key in w.load_targets] + [
            AIRLOADS.name(beam, p) for p, _, w in pre for beam in w.airload_beams]

    def reject(self, undo: list, rejections: RejectionCounts) -> str:
        for b, w in undo:
            b.count_withdrawn(w)
        return f"load(s) on {', '.join(self.names(undo))} rejected (the loads before them are back in effect)"

    def put_back(self, undo: list) -> list[str]:
        for b, w in undo:
            b.put_back(w)
        return self.names(undo)


class _RotorInput:
    """Suspects of a rotor-level class: a new hub motion, speed or pitch
    command (``held``); ``rejected`` words its rejection from the withdrawn
    value, ``kept`` names it when it stands."""

    per_blade = False

    def __init__(self, held: HeldInput, rejected: Callable[[object], str], kept: str) -> None:
        self._held = held
        self._rejected = rejected
        self._kept = kept

    def pending(self, failed: list[Blade], had_inputs: set[int]) -> bool:
        return self._held.pending

    def withdraw(self, failed: list[Blade]):
        undo, self._held.value = self._held.value, self._held.before
        return undo

    def reject(self, undo, rejections: RejectionCounts) -> str:
        for kind in sorted(self._held.kinds):
            rejections.count("diverged", kind)
        self._held.settle()
        return self._rejected(undo)

    def put_back(self, undo) -> list[str]:
        self._held.value = undo
        return [self._kept]


def _vector(v) -> str:
    return ", ".join(f"{x:.4g}" for x in v)


class Recovery:
    """The retry/stall policy of a rotor's advance (module docstring) over
    its ``blades`` stepped by ``stepper``, with the rotor-level inputs
    ``speed``, ``pitch`` (None: the model has no pitch links, the controls
    are held) and ``hub`` and the counts of their rejections.

    ``report``: what the last advance did about a failed batch ("" if
    nothing failed); ``last``: the last such report of the run."""

    def __init__(self, blades: Sequence[Blade], stepper: LockStep, dt: float, speed: HeldInput,
                 pitch: HeldInput | None, hub: HeldInput, rejections: RejectionCounts,
                 rotor_blades: int | None = None) -> None:
        self._blades = blades
        self._n = len(blades) if rotor_blades is None else rotor_blades     # the rotor's, for the blade names
        self._stepper = stepper
        self._dt = dt
        self._speed, self._pitch, self._hub = speed, pitch, hub
        self._rejections = rejections
        self._held = tuple(h for h in (speed, pitch, hub) if h is not None)
        # the classes of suspects in the order they are taken out (rule 1)
        self._suspects = (
            _BladeInputs(self._n),
            _RotorInput(hub, lambda undo: "hub twist/accel rejected (the hub motion before it is back in effect)",
                        "the hub motion"),
            _RotorInput(speed, lambda undo: f"rotor speed command {undo.target:g} rad/s rejected (the speed "
                                            "programme before it goes on)", "the rotor speed command"),
        ) + (() if pitch is None else (
            _RotorInput(pitch, lambda undo: f"pitch command ({_vector(undo.target)}) rad rejected (the pitch "
                                            "programme before it goes on)", "the pitch command"),))
        self.report = ""
        self.last = ""
        self._head = ""                   # the report so far, without the error (``_note``)

    def holds(self, retry: bool) -> bool:
        """At the start of an advance (the report of the last one cleared):
        whether the rotor holds its state (rule 3: stalled, and neither did
        the inputs of a stalled blade change nor is a ``retry`` asked for)."""
        self.report = self._head = ""
        stalled = [b for b in self._blades if b.stalled]
        return bool(stalled) and not (retry or any(b.inputs_changed for b in stalled))

    def _schedules(self, t0: float, n: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Rotor speeds (n,) and pitch controls (n, 3) (None: held) at the end of each step."""
        controls = None if self._pitch is None else self._pitch.value.samples(t0, n, self._dt)
        return self._speed.value.samples(t0, n, self._dt), controls

    def take(self, t0: float, n: int, hub_steps: HubSteps) -> int:
        """Take a batch of ``n`` steps from ``t0`` (s) (the rules of the
        module docstring when it fails), each blade's hub motion from
        ``hub_steps``; returns the steps every blade took."""
        blades = self._blades
        # which blades have inputs for this batch (steps that succeed before a failing one count them
        # as applied, so ask now)
        had_inputs = {b.index for b in blades if b.has_pending}
        new_inputs = bool(had_inputs) or any(held.pending for held in self._held)
        saved = [b.save() for b in blades] if new_inputs or len(blades) > 1 else None
        speeds, controls = self._schedules(t0, n)
        m = self._stepper.run(n, speeds, saved, controls, hub_steps)
        if m < n:
            if new_inputs:
                m = self._without_suspects(t0, n, m, saved, had_inputs, hub_steps)
            self._stop_ramps(m, n)
        if m > 0:
            for held in self._held:       # a step has used them: nothing to fall back on
                held.settle()
        return m

    def _without_suspects(self, t0: float, n: int, m: int, saved: list, had_inputs: set[int],
                          hub_steps: HubSteps) -> int:
        """Rule 1: the batch again without the suspects, class by class
        (``had_inputs``: the blades with new loads or airloads); returns the
        steps taken."""
        blades = self._blades
        # the suspects: the inputs accepted for this batch; taken out class by class (and the batch taken
        # again from its start each time) until the batch goes through without them
        withdrawn: list = []              # (suspect, what puts it back) in the order taken out
        errors: list = []
        for suspect in self._suspects:
            if m == n:
                break
            failed = [b for b in blades if b.stalled]
            if not suspect.pending(failed, had_inputs):
                continue
            errors = self._restart(failed, saved)
            saved = [b.save() for b in blades]
            withdrawn.append((suspect, suspect.withdraw(failed)))
            if not suspect.per_blade:
                for b in blades:
                    b.inputs_changed = True
            speeds, controls = self._schedules(t0, n)
            m = self._stepper.run(n, speeds, saved, controls, hub_steps)
        if withdrawn and m == n:
            # the batch goes through without them: they were the cause, rejected (the inputs before them stay)
            whys = [suspect.reject(undo, self._rejections) for suspect, undo in withdrawn]
            self._note(errors, t0, "; ".join(whys))
        elif withdrawn:
            # the batch diverges without them too: they are not the cause (what was in effect before them
            # is), so they stand; the batch is taken again with them, and the rules below apply to it
            errors = self._restart([b for b in blades if b.stalled], saved)
            saved = [b.save() for b in blades]
            kept: list[str] = []
            for suspect, undo in reversed(withdrawn):
                names = suspect.put_back(undo)
                kept = names + kept if suspect.per_blade else kept + names
                for b in blades:
                    b.inputs_changed = True
            self._note(errors, t0, f"it diverges without the new input(s) too, so they are not the cause "
                                   f"and stand ({', '.join(kept)})")
            speeds, controls = self._schedules(t0, n)
            m = self._stepper.run(n, speeds, saved, controls, hub_steps)
        return m

    def _stop_ramps(self, m: int, n: int) -> None:
        """Rule 2: a speed or pitch ramp in progress when the batch stopped
        short stops at the value of the last good step."""
        integ = self._blades[0].integrator
        if m < n and not self._speed.value.done(integ.t):
            failed = [b for b in self._blades if b.stalled]
            w = integ.inputs.rotor_speed
            rejected = self._speed.value.target
            self._speed.value = SpeedRamp(w, w, integ.t, 0.0)
            self._speed.settle()
            self._rejections.count("diverged", "speed")
            for b in failed:
                b.inputs_changed = True          # the next advance tries the held speed
            self._note([(b, b.status.last_error, b.status.last_residual) for b in failed], integ.t,
                       f"speed ramp to {rejected:g} rad/s stopped at {w:g} rad/s")
        if m < n and self._pitch is not None and not self._pitch.value.done(integ.t):
            failed = [b for b in self._blades if b.stalled]
            now = tuple(float(v) for v in self._pitch.value(integ.t))
            rejected = self._pitch.value.target
            self._pitch.value = PitchRamp(now, now, integ.t, 0.0)
            self._pitch.settle()
            self._rejections.count("diverged", "pitch")
            for b in failed:
                b.inputs_changed = True
            self._note([(b, b.status.last_error, b.status.last_residual) for b in failed], integ.t,
                       f"pitch ramp to ({_vector(rejected)}) rad stopped at ({_vector(now)}) rad")

    def _restart(self, failed: list[Blade], saved: list) -> list:
        """Every blade back to the start of the batch (``saved``, which must
        be replaced by fresh copies), the failure of ``failed`` standing in
        the restored status; returns (blade, error, residual) of it."""
        errors = [(b, b.status.last_error, b.status.last_residual) for b in failed]
        for b, sv in zip(self._blades, saved):
            b.restore(sv)
        for b, err, res in errors:
            b.status.failures += 1
            b.status.last_error, b.status.last_residual = err, res
        return errors

    def _note(self, errors: list, t: float, what: str) -> None:
        """Report a recovery from a failed batch (``report`` of this advance);
        a second one in the same advance (a rule applied after another) is
        added to the first: ``...; <first>; <second> [<its error>]``."""
        n = self._n
        where = ", ".join(blade_prefix(b.index, n).rstrip("/") for b, _, _ in errors if n > 1)
        err = errors[0][1] if errors else ""
        head = self._head or f"solver diverged{' on ' + where if where else ''} in the batch from t = {t:.6g} s; "
        self._head = f"{head}{what}; "
        self.report = self.last = f"{head}{what}" + (f" [{err}]" if err else "")
