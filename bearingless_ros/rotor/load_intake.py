"""The load inputs of a ``RotorRuntime``: point loads one by one
(``set_load``) and in bulk (``set_loads``), distributed airloads
(``set_airloads``), and the counts of what they refused (a mixin: it reads
and writes the runtime's blades and rejection counts)."""
from __future__ import annotations

from typing import Sequence

from ..mechanics.beam import PointLoad
from .blade import Blade
from .inputs import AIRLOAD_HUB_FRAME, AirloadDistribution, InputError, airload_distribution, load_set, load_values

__all__ = ["LoadIntake"]


def _put_load(b: Blade, key: tuple[str, int, bool], fx: float, fy: float, fz: float, mx: float, my: float,
              mz: float) -> None:
    """The checked load on ``key`` of blade ``b`` as its input load there
    (``set_load``, ``set_loads``): a dead load's hub-frame components turned
    into the blade's frame."""
    if not key[2] and b.azimuth != 0.0:
        c, s = b.hub_to_blade                            # hub -> blade frame: Rz(-psi_k)
        fx, fy = c * fx + s * fy, c * fy - s * fx
        mx, my = c * mx + s * my, c * my - s * mx
    b.set_input_load(key, (fx, fy, fz, mx, my, mz))


def _loads_in(force) -> int:
    """How many loads a refused ``set_loads`` counts: the rows of ``force``, at least one."""
    try:
        return max(1, len(force))
    except TypeError:
        return 1


class LoadIntake:
    """Point loads and airloads on the blades of a ``RotorRuntime``."""

    def set_load(self, target: str, force, moment, blade: int = 0) -> tuple[str, int, bool]:
        """Apply the point load on a target frame id of ``blade``, replacing
        the previous ``set_load`` load on that target; returns ``(beam,
        point, follower)``.  Force in N, moment in N m; a ``/hub_aligned``
        load in ``rotor_hub`` components (turned into the blade's frame
        here), a follower load in the section frame.  It is added to the
        model file's point load of the same target (same point and kind),
        which stays: ``loads`` has the sum, ``blades[k].input_loads`` this
        load alone."""
        b = self._by_index.get(blade) if blade.__class__ is int else None
        if b is None:
            try:
                b = self._blade(blade)
            except InputError as exc:
                self._reject(str(exc), exc.reason)
        try:
            parsed = b.target(target)
        except InputError as exc:
            self._reject(str(exc), exc.reason, b)
        beam, point, follower = parsed
        try:
            values = load_values(target, force, moment, self.max_force, self.max_moment)
        except InputError as exc:
            self._reject(str(exc), exc.reason, b)
        _put_load(b, parsed, *values)
        return beam, point, follower

    def set_loads(self, targets: Sequence[str], force, moment, blade: int = 0, index=None) -> int:
        """Apply n point loads on ``blade`` at once, load i on target frame id
        ``targets[index[i]]`` (``index`` None: on ``targets[i]``); returns n.
        ``force``, ``moment`` (n, 3) N, N m, in each target's frame as
        ``set_load`` takes them.  All of them are checked first
        (``inputs.load_set``: the checks of ``set_load``, and at most
        ``max_bulk_loads`` loads; every target of ``targets`` must exist,
        used or not): if one is refused, none is applied and all n count as
        rejected for its reason (at least one); else each is applied as
        ``set_load`` applies it, in order, and counts as one load input (a
        later load on the same target supersedes an earlier one, in this set
        or before it), so that the state is the one of the same loads sent one
        by one."""
        try:
            b = self._blade(blade)
        except InputError as exc:
            self._reject(str(exc), exc.reason, count=_loads_in(force))
        try:
            keys, rows = load_set(b.target, targets, index, force, moment, self.max_force, self.max_moment,
                                  self.max_bulk_loads)
        except InputError as exc:
            self._reject(str(exc), exc.reason, b, count=_loads_in(force))
        for key, r in zip(keys, rows):
            _put_load(b, key, *r)
        return len(rows)

    def set_airloads(self, beam: str, s, force, moment, frame: str = AIRLOAD_HUB_FRAME, blade: int = 0) -> int:
        """Replace the distributed airloads on ``beam`` of ``blade``; returns
        the number of stations (0: the airloads of that beam are removed).

        s : (n,) arc length from the beam's first point (m), non-decreasing
            (two equal stations make a jump), within [0, beam length]
        force, moment : (n, 3) force per length (N/m) and moment per length
            (N m/m) at the stations
        frame : ``rotor_hub`` - dead loads with hub-frame components (turned
            into blade k's frame here); ``<beam>/section`` - follower loads in
            the deformed section frame (they turn with the section)

        The load is linear between the stations and zero outside ``[s[0],
        s[-1]]``; each element gets its exact mean over the element
        (``element_means``) added to the model file's distributed loads.  It
        acts from the start of the next step, held.  ``InputError`` (counted
        by reason) for: a blade or beam the rotor does not have
        (``no_such_blade``, ``unknown_target``), another frame
        (``unknown_frame``), arrays of other shapes (``bad_layout``), NaN or
        inf (``non_finite``), stations not non-decreasing, outside the beam or
        a single one (``out_of_range``), more than ``max_airload_points``
        stations or any |f| > ``max_airload_force``, |m| >
        ``max_airload_moment`` (``over_limit``; at the limit is accepted)."""
        try:
            b = self._blade(blade)
        except InputError as exc:
            self._reject(str(exc), exc.reason)
        try:
            dist = airload_distribution(b.system, beam, s, force, moment, frame,
                                        b.hub_to_blade if b.azimuth != 0.0 else None, self.max_airload_force,
                                        self.max_airload_moment, self.max_airload_points)
        except InputError as exc:
            self._reject(str(exc), exc.reason, b, what="airloads")
        b.set_airloads(beam, dist)
        return 0 if dist is None else len(dist.s)

    def airloads(self, beam: str, blade: int = 0) -> AirloadDistribution | None:
        """The airload distribution in effect on ``beam`` of ``blade`` (None: none)."""
        return self._blade(blade).airloads(beam)

    def _reject(self, why: str, reason: str, blade: Blade | None = None, what: str = "", count: int = 1):
        """Count and raise ``InputError``: a rotor-level input ``what``
        (``RejectionCounts.count``), or an input of ``blade`` (``what``
        ``airloads`` also counted in its ``rejected_airloads``); ``count``:
        it was that many loads (``set_loads``)."""
        if blade is None:
            for _ in range(count):
                self._rejections.count(reason, what)
        else:
            blade.count_rejected(reason, airloads=what == "airloads", n=count)
        raise InputError(why, reason)

    @property
    def loads(self) -> list[PointLoad]:
        """Blade 0's point loads in effect, the model file's plus the
        ``set_load`` inputs per target (``blades[k].loads`` for blade k)."""
        return self._blades[0].loads

    @property
    def input_load_count(self) -> int:
        """The ``set_load`` loads in effect on all blades (targets with one,
        zero loads included), each added to the model file's loads."""
        return sum(b.input_load_count for b in self._blades)

    @property
    def pending_inputs(self) -> int:
        """Load inputs set since the last step of their blade (not yet applied)."""
        return sum(b.pending_loads for b in self._blades)

    @property
    def pending_airloads(self) -> int:
        """Airload distributions set since the last step of their blade."""
        return sum(b.pending_airloads for b in self._blades)
