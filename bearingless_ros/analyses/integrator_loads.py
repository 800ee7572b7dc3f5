"""The point loads of an ``Integrator``: the loads acting now, the targets
of a run (kept across runs) and the packed model with the integrator's own
load arrays, which the compiled runner writes per step."""
from __future__ import annotations

import numpy as np

from ..mechanics.beam import PointLoad


def _load_list(loads) -> list[PointLoad]:
    return list(loads) if loads is not None else []


def _target(ld: PointLoad) -> tuple[str, int, bool]:
    return (ld.beam, int(ld.point), bool(ld.follower))


def _values_of(loads: list[PointLoad]) -> np.ndarray:
    """(len(loads), 6) force (N) and moment (N m) of point loads."""
    v = np.empty((len(loads), 6))
    for i, ld in enumerate(loads):
        if np.shape(ld.force) != (3,) or np.shape(ld.moment) != (3,):
            raise ValueError(f"point load on {ld.beam}/{ld.point}: force and moment must have 3 components each")
        v[i, :3] = ld.force
        v[i, 3:] = ld.moment
    return v


class PointLoadBook:
    """Point-load bookkeeping of ``Integrator`` (a mixin: it reads and
    writes the integrator's attributes)."""

    @property
    def loads(self) -> list[PointLoad]:
        """The point loads acting now (force N, moment N m; dead loads in
        hub-frame components, follower loads in the section frame)."""
        if self._loads_list is None:
            tg, v = self._loads_now
            self._loads_list = [PointLoad(b, p, v[i, :3].copy(), v[i, 3:].copy(), f) for i, (b, p, f) in enumerate(tg)]
        return self._loads_list

    @loads.setter
    def loads(self, loads) -> None:
        lst = _load_list(loads)
        self._loads_now = (tuple(_target(ld) for ld in lst), _values_of(lst))
        self._loads_list = lst
        self._fm_end = None               # (targets, values) of every target at the end of the last run

    def _merged_targets(self, new_targets: tuple) -> tuple:
        """Load targets of a run: those of the current loads and of the new
        ones (a target that disappears goes to zero over the first step).
        Kept across runs (targets are only added) so that the system's load
        arrays and the Jacobian pattern are not rebuilt."""
        now = self._loads_now[0]
        if ((new_targets is self._known_new or new_targets == self._known_new)
                and (now is self._known_now or now == self._known_now)):
            return self._targets
        want = set(self._loads_now[0]) | set(new_targets)
        if not want <= set(self._targets):
            self._targets = tuple(sorted(want | set(self._targets)))
        self._known_new, self._known_now = new_targets, self._loads_now[0]
        return self._targets

    def _make_index(self, targets: tuple) -> dict:
        self._index, self._index_key = {tg: i for i, tg in enumerate(targets)}, targets
        return self._index

    def _packed(self) -> tuple:
        """The system's packed model (``assembly.SystemPack``, in the plain
        form the kernels take) with the integrator's own point-load arrays
        (dead-load vector and follower values), written per step by the
        compiled runner, and its own air parameters."""
        sys_ = self.system
        key = (self._targets, sys_.pattern_version)
        if self._P_key != key or sys_.point_load_set.targets != self._targets:
            sys_.set_point_loads([PointLoad(b, p, np.zeros(3), np.zeros(3), f) for b, p, f in self._targets])
            P = sys_.pack
            loads = sys_.point_load_set
            self._dead_w = np.zeros(sys_.n)
            self._fol_w = np.zeros((len(loads.follower_index), 6))
            aero = P.aero
            if sys_.has_aerodynamics:
                # the integrator's own freestream (its start inputs' hub velocity, shaft frame): the
                # system's residual() calls (results, snapshots) write the system's copy
                self._air = sys_.set_air(self._freestream, P.aero.air.copy())
                self._write_prescribed(self._air)
                aero = aero._replace(air=self._air)
            own = P._replace(point_loads=P.point_loads._replace(dead=self._dead_w, follower_values=self._fol_w),
                             aero=aero)
            self._P, self._controls = own.plain(), own.controls
            self._dead_idx, self._dead_rows = loads.dead_index, loads.dead_rows
            self._fol_idx = loads.follower_index
            self._P_key = (self._targets, sys_.pattern_version)
        return self._P
