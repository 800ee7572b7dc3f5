"""Built-in aerodynamics: quasi-steady blade-element (strip) theory, solved
with the structure (docs/theory.md (T37) – (T40)); the inflow is in ``inflow.py``.

Section loads (``section_airloads``, called by the element kernel, so that
static, steady, modal and time analyses all see them).  Per aerodynamic
element, in the deformed section frame B (e1 along the beam, e2 towards the
leading edge, e3 normal to the chord, suction side: the section frame of
``configuration`` with the leading edge along +e2, i.e. a blade along hub x
spinning with Omega > 0 about hub z)::

    d = (0, cos tau, sin tau)       chord direction (to the leading edge), twist tau (nose up +)
    n = (0, -sin tau, cos tau)      chord normal
    r_34 = (x_ac - c / 2) d         three-quarter-chord point (x_ac: aerodynamic centre from
                                    the reference line along d)
    W = A^T w - (V + Omega x r_34)  air velocity relative to the 3/4-chord point (B)
    W_t = W . d,  W_n = W . n,  U^2 = W_t^2 + W_n^2   (the spanwise part is left out)
    alpha = atan2(W_n, -W_t),  c_l = c_l(alpha - alpha_0),  c_d = c_d0,  c_m = c_m0   (linear law)
                               or c_l, c_d, c_m (alpha) from the airfoil table,
                               or c_l, c_d, c_m (alpha, M) with M = U / a (speed of sound a)
    f_B = (rho c / 2) U [c_l (W_n d - W_t n) + c_d (W_t d + W_n n)]     lift normal to W, drag along it
    m_B = ((rho c^2 / 2) U^2 c_m + x_ac f_n) e1                          about the reference line

with the lift curve (``lift_coefficient``) linear, ``c_l = a beta`` (``beta =
alpha - alpha_0`` in (-pi, pi]), up to the stall angle ``beta_s``, then falling
linearly to zero at 90 deg and on to ``-a beta_s`` at ``pi - beta_s``, and
linear again, ``a (beta -/+ pi)``, in reverse flow (the airfoil seen from its
trailing edge), unless an airfoil table (``AirfoilTable``: c_l, c_d, c_m
against alpha over [-pi, pi], interpolated linearly, ``table_coefficients``)
replaces it; a table with Mach rows (``AirfoilTable.mach``) is bilinear in
(alpha, M), ``M = U / a`` the Mach number of the same section-plane air
velocity (``mach_table_coefficients``; its Jacobian carries d c / d M dU /
dW, which vanishes with U like the loads).  Either is continuous all round, so that a blade at rest or in reverse
flow, whose sections see the air from any side, keeps a continuous residual
(a lift curve linear all round would jump where the flow is sideways).  With
``V, Omega`` the section's velocity and angular velocity from the
solution (element.py: ``V = A^T (omega x (r + u) + u_dot)``, ``Omega = A^T
omega + C^abT Q theta_dot``) and ``w`` the uniform air velocity in frame a
(freestream ``-v_O`` minus the induced velocity ``v_i`` along hub z).  The
angle of attack taken at the 3/4 chord carries the pitch-rate term; the loads
act at the aerodynamic centre as follower loads (per unit length, N/m and N
m/m).  ``section_airloads`` also returns their exact derivatives with
respect to W, which the element kernel chains through A, V and Omega to
the element unknowns and their rates: aerodynamic stiffness and damping are
in the one Jacobian.  With ``tip_loss`` the lift (not drag or c_m) is
multiplied by Prandtl's factor F (``tip_loss_factor``), a function of the
air velocity in frame a, ``A W``; the element kernel adds F's own
derivative (through W and through A).

The air velocity ``w`` and the inflow models (momentum, Pitt-Peters) that
set it are in ``inflow.py``.

Everything here is compiled; ``Aerodynamics`` (plain data) describes the
model-file block.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

__all__ = ["Airfoil", "AirfoilTable", "AeroBeam", "Aerodynamics", "section_airloads", "tip_loss_factor",
           "AERO_SECTION_N", "AERO_OUT_N", "TABLE_SPAN_TOLERANCE", "element_aero_sections", "lift_coefficient",
           "table_coefficients", "mach_table_coefficients", "MACH_MAX"]

# per-element section data: on, chord m, twist rad, x_ac m, lift slope 1/rad, alpha_0 rad, c_d0, c_m0,
# stall angle rad, airfoil table's first row, its angle count (0: the linear law), Prandtl tip loss: the
# number of blades N_b (0: off), the element centre's radius r / R, the table's Mach count (0: alpha only),
# 1 / speed of sound (s/m), the annulus of the element (mid radius r_m and width dr, m; blade-element
# momentum inflow, inflow.py)
AERO_SECTION_N = 17
# Mach numbers of an airfoil table lie in [0, MACH_MAX)
MACH_MAX = 1.5
# an airfoil table must span [-pi, pi] to this much (rad); beyond its ends its end values hold
TABLE_SPAN_TOLERANCE = 1e-4
# per-element outputs (aero_out): force (a, N), moment about the reference line (a, N m),
# d F_z / d (theta, u, u_dot, theta_dot) (12), d F_z / d w_z, d (h A f_B) / d w_z (3), d (h A m_B) / d w_z (3)
AERO_OUT_N = 25


@dataclass(frozen=True)
class AirfoilTable:
    """Airfoil coefficients against the angle of attack: ``alpha`` (rad,
    strictly increasing, spanning [-pi, pi] to ``TABLE_SPAN_TOLERANCE``),
    lift ``c_l``, drag ``c_d`` and pitching moment ``c_m`` (about the
    aerodynamic centre, nose up positive) at each, interpolated linearly in
    alpha (``table_coefficients``).  The values at -pi and pi are the same
    flow direction and must agree (``check``), so that the loads are
    continuous all round.

    With ``mach`` (Mach numbers, strictly increasing in [0, ``MACH_MAX``))
    ``c_l``, ``c_d``, ``c_m`` are one row per Mach number, each row a table
    against ``alpha`` as above, and the coefficients are bilinear in
    (alpha, M), the end rows holding beyond the Mach range
    (``mach_table_coefficients``)."""

    alpha: tuple
    c_l: tuple
    c_d: tuple
    c_m: tuple
    mach: tuple | None = None

    def rows(self) -> np.ndarray:
        """The table as the kernels read it (n, 4): without ``mach`` the
        rows alpha, c_l, c_d, c_m; with it, one row (M_j, 0, 0, 0) per Mach
        number, then per Mach number its block of rows alpha, c_l, c_d, c_m."""
        if self.mach is None:
            return np.column_stack([np.asarray(v, dtype=float) for v in (self.alpha, self.c_l, self.c_d, self.c_m)])
        head = np.zeros((len(self.mach), 4))
        head[:, 0] = self.mach
        blocks = [np.column_stack([np.asarray(self.alpha, dtype=float)]
                                  + [np.asarray(getattr(self, c)[j], dtype=float) for c in ("c_l", "c_d", "c_m")])
                  for j in range(len(self.mach))]
        return np.concatenate([head] + blocks)

    def check(self) -> tuple[str, str] | None:
        """``None`` if the table is valid, else ``(field, reason)``."""
        if self.mach is None:
            for name in ("c_l", "c_d", "c_m"):
                if any(isinstance(v, (list, tuple, np.ndarray)) for v in getattr(self, name)):
                    return name, "rows per Mach number need `mach` (the Mach number of each row)"
            return self._check_alpha_rows()
        m = np.asarray(self.mach, dtype=float)
        if m.ndim != 1 or m.size < 1:
            return "mach", "needs at least 1 Mach number"
        for j, v in enumerate(m):
            if not (np.isfinite(v) and 0.0 <= v < MACH_MAX):
                return f"mach[{j}]", f"must be >= 0 and < {MACH_MAX:g}, got {v:g}"
            if j > 0 and v <= m[j - 1]:
                return f"mach[{j}]", f"Mach numbers must increase strictly (got {v:g} after {m[j - 1]:g})"
        n = len(self.alpha)
        for name in ("c_l", "c_d", "c_m"):
            rows = getattr(self, name)
            if not all(isinstance(row, (list, tuple, np.ndarray)) for row in rows):
                return name, (f"with `mach` must be one row of values per Mach number ({m.size} rows of {n}), "
                              "got single values")
            if len(rows) != m.size:
                return name, f"needs one row per Mach number ({m.size}), got {len(rows)}"
        for j in range(m.size):
            bad = AirfoilTable(self.alpha, self.c_l[j], self.c_d[j], self.c_m[j])._check_alpha_rows()
            if bad is not None:
                fld = bad[0]
                if fld.startswith("c_"):                # c_l, c_l[i] -> c_l[j], c_l[j][i]
                    fld = f"{fld[:3]}[{j}]{fld[3:]}"
                return fld, bad[1]
        return None

    def _check_alpha_rows(self) -> tuple[str, str] | None:
        """``check`` of a table without Mach numbers."""
        n = len(self.alpha)
        if n < 2:
            return "alpha", f"needs at least 2 angles, got {n}"
        for name in ("c_l", "c_d", "c_m"):
            if len(getattr(self, name)) != n:
                return name, f"needs one value per angle ({n}), got {len(getattr(self, name))}"
        t = np.column_stack([np.asarray(v, dtype=float) for v in (self.alpha, self.c_l, self.c_d, self.c_m)])
        for j, name in enumerate(("alpha", "c_l", "c_d", "c_m")):
            bad = np.flatnonzero(~np.isfinite(t[:, j]))
            if bad.size:
                return f"{name}[{bad[0]}]", "must be finite"
        a = t[:, 0]
        step = np.flatnonzero(np.diff(a) <= 0)
        if step.size:
            i = int(step[0]) + 1
            return f"alpha[{i}]", f"angles must increase strictly (got {a[i]:g} after {a[i - 1]:g})"
        if a[0] > -math.pi + TABLE_SPAN_TOLERANCE or a[-1] < math.pi - TABLE_SPAN_TOLERANCE:
            return "alpha", (f"must span -pi..pi rad (to {TABLE_SPAN_TOLERANCE:g}: the section may see the air "
                             f"from any side), got {a[0]:g}..{a[-1]:g}")
        for j, name in ((1, "c_l"), (2, "c_d"), (3, "c_m")):
            lo = float(np.interp(-math.pi, a, t[:, j]))
            hi = float(np.interp(math.pi, a, t[:, j]))
            if abs(hi - lo) > 1e-6 * max(1.0, abs(lo), abs(hi)):
                return name, (f"values at alpha = -pi and pi (the same flow) must agree to 1e-6, "
                              f"got {lo:g} and {hi:g}")
        return None


@dataclass(frozen=True)
class Airfoil:
    """Airfoil data.  The linear law: lift-curve slope ``lift_slope``
    (1/rad), zero-lift angle ``alpha_0`` (rad), drag ``drag_coefficient``
    (c_d0) and pitching-moment ``moment_coefficient`` (c_m0, about the
    aerodynamic centre, nose up positive); the lift is linear up to
    ``stall_angle`` (rad, of ``alpha - alpha_0``) and falls linearly to zero
    at 90 deg beyond it (``lift_coefficient``).  A ``table``
    (``AirfoilTable``) replaces the linear law (its fields are then not
    used)."""

    lift_slope: float = 2 * math.pi
    alpha_0: float = 0.0
    drag_coefficient: float = 0.0
    moment_coefficient: float = 0.0
    stall_angle: float = 0.25
    table: AirfoilTable | None = None


@dataclass(frozen=True)
class AeroBeam:
    """Aerodynamic stations of one beam: arc lengths ``s`` (m, increasing),
    ``chord`` (m), aerodynamic ``twist`` (rad, nose up, added to the
    section's pitch from the deformed frame) and ``ac_offset`` (m, from the
    reference line towards the leading edge) at each, interpolated linearly
    at the element centres; elements whose centre lies outside ``[s[0],
    s[-1]]`` carry no air load (root cut-out)."""

    beam: str
    s: tuple
    chord: tuple
    twist: tuple
    ac_offset: tuple
    airfoil: Airfoil = field(default_factory=Airfoil)


@dataclass(frozen=True)
class Aerodynamics:
    """The model's aerodynamics: air density (kg/m^3), the aerodynamic
    beams, the inflow model (``momentum``: uniform momentum inflow solved
    with the structure; ``pitt_peters``: Pitt-Peters dynamic inflow, three
    unknowns, with ``inflow_moments`` ``single_blade`` or ``none``, module
    docstring; ``bemt``: blade-element momentum inflow, one unknown per
    aerodynamic element, ``inflow.bemt_equations``; ``none``: freestream
    only), the number of blades
    ``blades`` whose thrust the inflow carries, the rotor radius ``radius``
    (m; None = the largest radius of an aerodynamic beam's points from hub
    z), the regularising velocity ``inflow_epsilon`` (m/s) and ``tip_loss``:
    Prandtl's tip-loss factor on the lift (``tip_loss_factor``, with
    ``blades`` and ``radius``; with ``inflow="bemt"`` the factor goes into
    each annulus' momentum balance instead, and ``root_loss`` adds the root
    factor there); ``speed_of_sound`` (m/s) gives the Mach number of
    airfoil tables with Mach rows.  ``inflow_coupling``: ``blade`` (each
    blade's inflow from ``blades`` times its own loads) or ``rotor`` (one
    rotor inflow from all blades' loads, handed to the blades:
    ``rotor.inflow``)."""

    air_density: float
    beams: tuple
    inflow: str = "momentum"
    blades: int = 1
    radius: float | None = None
    inflow_epsilon: float = 0.01
    tip_loss: bool = False
    speed_of_sound: float = 340.3
    inflow_moments: str = "none"
    root_loss: bool = False
    inflow_coupling: str = "blade"


def element_aero_sections(aero: Aerodynamics, beams) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-element section data (n_elements, AERO_SECTION_N) of all
    ``beams`` (in their order), the airfoil tables (m, 4; ``AirfoilTable.rows``
    one after the other, one row of zeros if there are none) and the rotor
    radius (m)."""
    by_name = {b.name: b for b in beams}
    rows = []
    tables = []
    n_tab = 0
    r_max = 0.0
    spec = {ab.beam: ab for ab in aero.beams}
    for name in spec:
        if name not in by_name:
            raise ValueError(f"aerodynamics: unknown beam {name!r} (beams: {', '.join(by_name)})")
    for b in beams:
        out = np.zeros((b.n_elements, AERO_SECTION_N))
        ab = spec.get(b.name)
        if ab is not None:
            s = np.asarray(ab.s, dtype=float)
            if len(s) < 1 or np.any(np.diff(s) <= 0):
                raise ValueError(f"aerodynamics: beam {b.name!r}: stations s must be increasing")
            sc = b.mesh.s_centres
            on = (sc >= s[0] - 1e-12) & (sc <= s[-1] + 1e-12)
            if len(s) == 1:
                on = np.ones(b.n_elements, dtype=bool)
            af = ab.airfoil
            out[:, 0] = on
            for col, vals in ((1, ab.chord), (2, ab.twist), (3, ab.ac_offset)):
                out[:, col] = np.interp(sc, s, np.asarray(vals, dtype=float))
            out[:, 4:9] = (af.lift_slope, af.alpha_0, af.drag_coefficient, af.moment_coefficient, af.stall_angle)
            if af.table is not None:
                bad = af.table.check()
                if bad is not None:
                    raise ValueError(f"aerodynamics: beam {b.name!r}: airfoil table {bad[0]}: {bad[1]}")
                t = af.table.rows()
                out[:, 4:9] = 0.0
                out[:, 9] = n_tab
                out[:, 10] = len(af.table.alpha)
                if af.table.mach is not None:
                    a_s = aero.speed_of_sound
                    if not (math.isfinite(a_s) and a_s > 0):
                        raise ValueError(f"aerodynamics: speed of sound must be finite and > 0, got {a_s!r}")
                    out[:, 13] = len(af.table.mach)
                    out[:, 14] = 1.0 / a_s
                tables.append(t)
                n_tab += t.shape[0]
            # the annulus each element sweeps: radii of its undeformed end points from hub z
            rp = np.hypot(b.mesh.x_points[:, 0], b.mesh.x_points[:, 1])
            out[:, 15] = 0.5 * (rp[:-1] + rp[1:])
            out[:, 16] = np.abs(rp[1:] - rp[:-1])
            out[~on] = 0.0
            if on.any():
                r_max = max(r_max, float(np.hypot(b.mesh.x_points[:, 0], b.mesh.x_points[:, 1]).max()))
        rows.append(out)
    radius = aero.radius if aero.radius is not None else r_max
    sec = np.concatenate(rows)
    if aero.tip_loss and radius > 0 and aero.inflow != "bemt":      # bemt: F in the momentum balance
        centres = np.concatenate([b.mesh.x_centres for b in beams])
        on = sec[:, 0] != 0.0
        sec[on, 11] = float(aero.blades)
        sec[on, 12] = np.hypot(centres[on, 0], centres[on, 1]) / radius
    tab = np.ascontiguousarray(np.concatenate(tables)) if tables else np.zeros((1, 4))
    return np.ascontiguousarray(sec), tab, float(radius)


@njit(cache=True, error_model="numpy", inline="always")
def lift_coefficient(beta, slope, stall):
    """``(c_l, d c_l / d beta)`` at ``beta = alpha - alpha_0`` (rad, any
    value): linear up to the stall angle, a linear fall through zero at
    +-90 deg to the reversed airfoil's linear range near +-180 deg (module
    docstring)."""
    b = math.atan2(math.sin(beta), math.cos(beta))          # into (-pi, pi]
    sg = 1.0 if b >= 0.0 else -1.0
    m = abs(b)
    if m <= stall:
        return slope * b, slope
    if m >= math.pi - stall:
        return slope * (b - sg * math.pi), slope
    k = -2.0 * slope * stall / (math.pi - 2.0 * stall)
    return sg * (slope * stall + k * (m - stall)), k


@njit(cache=True, error_model="numpy", inline="always")
def table_coefficients(tab, start, count, alpha):
    """``(c_l, d c_l / d alpha, c_d, d c_d / d alpha, c_m, d c_m / d alpha)``
    of the airfoil table ``tab[start:start + count]`` (rows ``alpha, c_l,
    c_d, c_m``, alpha increasing, spanning [-pi, pi]) at ``alpha`` (rad):
    piecewise-linear interpolation, the derivative the slope of the segment
    (the right-hand one at a breakpoint); beyond the table's ends (at most
    ``TABLE_SPAN_TOLERANCE``) the end values hold, slope 0."""
    lo = start
    hi = start + count - 1
    if alpha <= tab[lo, 0]:
        return tab[lo, 1], 0.0, tab[lo, 2], 0.0, tab[lo, 3], 0.0
    if alpha >= tab[hi, 0]:
        return tab[hi, 1], 0.0, tab[hi, 2], 0.0, tab[hi, 3], 0.0
    while hi - lo > 1:                       # tab[lo, 0] <= alpha < tab[hi, 0]
        mid = (lo + hi) // 2
        if tab[mid, 0] <= alpha:
            lo = mid
        else:
            hi = mid
    inv = 1.0 / (tab[hi, 0] - tab[lo, 0])
    t = (alpha - tab[lo, 0]) * inv
    gl = (tab[hi, 1] - tab[lo, 1]) * inv
    gd = (tab[hi, 2] - tab[lo, 2]) * inv
    gm = (tab[hi, 3] - tab[lo, 3]) * inv
    return (tab[lo, 1] + t * (tab[hi, 1] - tab[lo, 1]), gl, tab[lo, 2] + t * (tab[hi, 2] - tab[lo, 2]), gd,
            tab[lo, 3] + t * (tab[hi, 3] - tab[lo, 3]), gm)


# a call, not inlined: the element kernel without Mach rows stays as small as before
@njit(cache=True, error_model="numpy")
def mach_table_coefficients(tab, start, n_alpha, n_mach, alpha, mach):
    """``(c_l, d c_l / d alpha, d c_l / d M, c_d, ..., c_m, ...)`` (9) of
    the airfoil table with Mach rows at ``tab[start:]`` (``AirfoilTable.rows``:
    ``n_mach`` rows whose first entry is the Mach number, then ``n_mach``
    blocks of ``n_alpha`` rows alpha, c_l, c_d, c_m) at ``alpha`` (rad) and
    Mach number ``mach``: bilinear, i.e. linear in M between the two Mach
    rows' ``table_coefficients``; the M-derivative is the Mach segment's
    slope (the right-hand one at a Mach number of the table), and beyond
    the first and last Mach numbers their rows hold (d / d M = 0)."""
    lo = 0
    hi = n_mach - 1
    held = True
    if mach <= tab[start, 0]:
        hi = 0
    elif mach >= tab[start + hi, 0]:
        lo = hi
    else:
        held = False
        while hi - lo > 1:                   # M_lo <= mach < M_hi
            mid = (lo + hi) // 2
            if tab[start + mid, 0] <= mach:
                lo = mid
            else:
                hi = mid
    l0, g0, d0, e0, m0, n0 = table_coefficients(tab, start + n_mach + lo * n_alpha, n_alpha, alpha)
    if held:
        return l0, g0, 0.0, d0, e0, 0.0, m0, n0, 0.0
    l1, g1, d1, e1, m1, n1 = table_coefficients(tab, start + n_mach + hi * n_alpha, n_alpha, alpha)
    inv = 1.0 / (tab[start + hi, 0] - tab[start + lo, 0])
    t = (mach - tab[start + lo, 0]) * inv
    return (l0 + t * (l1 - l0), g0 + t * (g1 - g0), (l1 - l0) * inv,
            d0 + t * (d1 - d0), e0 + t * (e1 - e0), (d1 - d0) * inv,
            m0 + t * (m1 - m0), n0 + t * (n1 - n0), (m1 - m0) * inv)


@njit(cache=True, error_model="numpy", inline="always")
def section_airloads(W, sec, tab, rho, lift_factor, fB, mB, dfW, dmW, fL, mL):
    """Loads per length ``fB`` (3,) N/m and ``mB`` (3,) N m/m (docs/theory.md (T37) – (T39); B, about the
    reference line) of a section in the relative air velocity ``W`` (3,)
    (B, m/s, at the 3/4-chord point), section data ``sec``
    (``AERO_SECTION_N``; columns 9, 10: the airfoil table's first row in
    ``tab`` and its angle count, 0 = the linear law; 13, 14: its Mach count,
    0 = none, and 1 / speed of sound), and their derivatives
    ``dfW``, ``dmW`` (3, 3) with respect to ``W`` (module docstring).  The
    lift is multiplied by ``lift_factor`` (the Prandtl tip-loss factor F,
    1 without; the derivatives are at fixed F), and ``fL``, ``mL`` (3,) are
    the lift's part of ``fB``, ``mB`` before it (for F's own derivative,
    ``tip_loss_factor``).  Zero at ``U = 0``."""
    chord = sec[1]
    ct = math.cos(sec[2])
    st = math.sin(sec[2])
    xac = sec[3]
    wt = W[1] * ct + W[2] * st
    wn = -W[1] * st + W[2] * ct
    u2 = wt * wt + wn * wn
    for a in range(3):
        fB[a] = 0.0
        mB[a] = 0.0
        fL[a] = 0.0
        mL[a] = 0.0
        for b in range(3):
            dfW[a, b] = 0.0
            dmW[a, b] = 0.0
    if u2 <= 1e-24:
        return
    u = math.sqrt(u2)
    alpha = math.atan2(wn, -wt)
    count = int(sec[10])
    n_mach = int(sec[13])
    clu = 0.0                            # d c / d U (s/m) of a table with Mach rows
    cdu = 0.0
    cmu = 0.0
    if n_mach > 0:
        cl, slope, clu, cd, dcd, cdu, cm, dcm, cmu = mach_table_coefficients(tab, int(sec[9]), count, n_mach,
                                                                             alpha, u * sec[14])
        clu *= sec[14]
        cdu *= sec[14]
        cmu *= sec[14]
    elif count > 0:
        cl, slope, cd, dcd, cm, dcm = table_coefficients(tab, int(sec[9]), count, alpha)
    else:
        cl, slope = lift_coefficient(alpha - sec[5], sec[4], sec[8])
        cd = sec[6]
        dcd = 0.0
        cm = sec[7]
        dcm = 0.0
    k = 0.5 * rho * chord
    fdl = k * u * cl * wn                # the lift's parts (before the tip-loss factor)
    fnl = -k * u * cl * wt
    fL[1] = fdl * ct - fnl * st
    fL[2] = fdl * st + fnl * ct
    mL[0] = xac * fnl
    cl *= lift_factor
    slope *= lift_factor
    clu *= lift_factor
    pd = cl * wn + cd * wt
    pn = -cl * wt + cd * wn
    fd = k * u * pd
    fn = k * u * pn
    dal_t = wn / u2
    dal_n = -wt / u2
    du_t = wt / u
    du_n = wn / u
    dfd_t = k * (du_t * pd + u * ((slope * wn + dcd * wt) * dal_t + cd))
    dfd_n = k * (du_n * pd + u * ((slope * wn + dcd * wt) * dal_n + cl))
    dfn_t = k * (du_t * pn + u * ((-slope * wt + dcd * wn) * dal_t - cl))
    dfn_n = k * (du_n * pn + u * ((-slope * wt + dcd * wn) * dal_n + cd))
    m1 = k * chord * u2 * cm + xac * fn
    dm_t = k * chord * (2.0 * cm * wt + u2 * dcm * dal_t) + xac * dfn_t
    dm_n = k * chord * (2.0 * cm * wn + u2 * dcm * dal_n) + xac * dfn_n
    if n_mach > 0:                       # the coefficients' Mach dependence: d c / d U dU / dW_t,n
        gu_d = k * u * (clu * wn + cdu * wt)
        gu_n = k * u * (-clu * wt + cdu * wn)
        gu_m = k * chord * u2 * cmu + xac * gu_n
        dfd_t += gu_d * du_t
        dfd_n += gu_d * du_n
        dfn_t += gu_n * du_t
        dfn_n += gu_n * du_n
        dm_t += gu_m * du_t
        dm_n += gu_m * du_n
    # d = (0, ct, st), n = (0, -st, ct); dW_t/dW = d, dW_n/dW = n
    fB[1] = fd * ct - fn * st
    fB[2] = fd * st + fn * ct
    mB[0] = m1
    gd1 = dfd_t * ct - dfd_n * st        # d f_d / d W_1 (component e2 of the gradient)
    gd2 = dfd_t * st + dfd_n * ct
    gn1 = dfn_t * ct - dfn_n * st
    gn2 = dfn_t * st + dfn_n * ct
    dfW[1, 1] = ct * gd1 - st * gn1
    dfW[1, 2] = ct * gd2 - st * gn2
    dfW[2, 1] = st * gd1 + ct * gn1
    dfW[2, 2] = st * gd2 + ct * gn2
    dmW[0, 1] = dm_t * ct - dm_n * st
    dmW[0, 2] = dm_t * st + dm_n * ct


@njit(cache=True, error_model="numpy", inline="always")
def tip_loss_factor(Wa, centre, blades, r_R, grad):
    """Prandtl's tip-loss factor (docs/theory.md (T40)) ``F = (2 / pi) acos(exp(-f))``, ``f = N_b
    (1 - r/R) / (2 (r/R) phi)``, of a section at radius ``r_R`` (r/R of its
    undeformed centre ``centre``, frame a) in the relative air velocity
    ``Wa`` (frame a, m/s), and ``grad`` (3,) = dF/dWa.  The inflow angle
    ``phi = atan2(|U_P|, |U_T|)`` from the velocity through the disc ``U_P =
    -Wa . z`` and the in-plane one ``U_T = -Wa . t``, ``t = z x r_hat``
    (absolute values: climb or descent, forward or reverse flow alike).  F =
    1 (gradient 0) where the section sees no inflow angle, 0 at and beyond
    the tip."""
    grad[0] = 0.0
    grad[1] = 0.0
    grad[2] = 0.0
    if r_R >= 1.0:
        return 0.0
    rc = math.hypot(centre[0], centre[1])
    if rc <= 0.0 or r_R <= 0.0:
        return 1.0
    tx = -centre[1] / rc
    ty = centre[0] / rc
    ut = -(Wa[0] * tx + Wa[1] * ty)
    up = -Wa[2]
    p = abs(up)
    q = abs(ut)
    n2 = p * p + q * q
    if n2 <= 1e-24:
        return 1.0
    phi = math.atan2(p, q)
    f = 0.5 * blades * (1.0 - r_R) / (r_R * phi) if phi > 0.0 else math.inf
    if f > 700.0:
        return 1.0
    e = math.exp(-f)
    F = 2.0 / math.pi * math.acos(e)
    # dF/dphi = dF/df df/dphi, dF/df = (2/pi) e / sqrt(1 - e^2), df/dphi = -f / phi
    dF = -2.0 / math.pi * e / math.sqrt(1.0 - e * e) * f / phi
    sp = 1.0 if up >= 0.0 else -1.0
    sq = 1.0 if ut >= 0.0 else -1.0
    dphi_p = q / n2                      # dphi/dp, dphi/dq
    dphi_q = -p / n2
    # dp/dWa = -sp z, dq/dWa = -sq t
    grad[0] = dF * dphi_q * (-sq * tx)
    grad[1] = dF * dphi_q * (-sq * ty)
    grad[2] = dF * dphi_p * (-sp)
    return F
