"""Saving, restoring and re-charting the state of an ``Integrator``."""
from __future__ import annotations

from .static import charts_within
from .time_options import IntegrationError


class StateKeeping:
    """State save/restore, chart re-centring and warm-up of ``Integrator``
    (a mixin: it reads and writes the integrator's attributes)."""

    def _saved(self) -> tuple:
        return (self.t, self.x.copy(), self.xdot.copy(), self.inputs, self._loads_now, self.steps,
                self.last_report, self._d1.copy(), self._d2.copy(), self._hist, self._hist_dt,
                self._state.copy(), self.q_ref, self.recentrings, float(self._azimuth[0]))

    def _restore(self, saved: tuple) -> None:
        q_ref = self.q_ref
        (self.t, self.x, self.xdot, self.inputs, self._loads_now, self.steps, self.last_report, self._d1,
         self._d2, self._hist, self._hist_dt, self._state, self.q_ref, self.recentrings, az) = saved
        self._azimuth[0] = az
        self._loads_list = None
        self._fm_end = None
        if self.q_ref is not q_ref:
            self._cache.clear()            # the Newton matrix belongs to the other charts

    def _recentre(self) -> bool:
        """Re-centre the rotation charts on the current state if some rotation
        unknown is further than ``options.recentre_angle`` from its chart
        (class docstring); returns whether it did."""
        if charts_within(self.system, self.x, self.options.recentre_angle):
            return False
        q_new = self.system.local_chart(self.x, self.q_ref)
        self.x, self.xdot = self.system.rechart_rates(self.x, self.xdot, self.q_ref, q_new)
        self.q_ref = q_new
        self._hist = 0
        self._cache.clear()
        self.recentrings += 1
        return True

    def warm_up(self, dt: float) -> None:
        """Take two steps of ``dt`` and undo them: compiles the stepping kernels
        and factors the Newton matrix before a (real-time) run starts, so the
        first real step is not slow.  The state is left exactly as it was."""
        saved = self._saved()
        try:
            self.run(dt, 2)
        except IntegrationError:
            self._cache.clear()
        self._restore(saved)

    # ------------------------------------------------------------------ stepping
