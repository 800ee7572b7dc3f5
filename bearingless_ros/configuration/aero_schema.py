"""The ``aerodynamics:`` block of a model file: its tables.

Stations, airfoils (the linear law or a table against the angle of attack
and, optionally, the Mach number), the aerodynamic beams and the inflow
settings, in the spec language of ``schema``; ``airfoil_table`` turns a
validated table into ``mechanics.aerodynamics.AirfoilTable`` (the checks
and the model build share it).
"""
from __future__ import annotations

import math

from ..mechanics.aerodynamics import MACH_MAX, TABLE_SPAN_TOLERANCE, AirfoilTable
from .limits import MAX_BLADES, MAX_LENGTH, NAME
from .schema import REQUIRED, Choice, Flag, ListOf, Number, Record, Text, positive

__all__ = ["AERODYNAMICS", "AERO_BEAM", "AERO_STATION", "AIRFOIL", "AIRFOIL_TABLE", "airfoil_table"]


AERO_STATION = Record(
    title="aerodynamic station",
    fields={
        "s": Number(doc="arc length of the station from the beam start", unit="m", minimum=0.0, maximum=MAX_LENGTH),
        "chord": positive("chord c", "m", maximum=MAX_LENGTH),
        "twist": Number(doc="aerodynamic pitch of the chord, nose up positive (built-in twist plus any fixed "
                            "pitch), added to the deformed section's own pitch; the shipped BO-105 files use "
                            "-8 deg of linear twist = -0.13963 rad", unit="rad", default=0.0,
                        minimum=-0.5 * math.pi, maximum=0.5 * math.pi),
        "ac_offset": Number(doc="aerodynamic centre (quarter chord) ahead of the reference line along the chord "
                                "(towards the leading edge, +e2); the three-quarter chord is c/2 behind it",
                            unit="m", default=0.0, minimum=-MAX_LENGTH, maximum=MAX_LENGTH),
    },
)


def airfoil_table(t: dict) -> AirfoilTable:
    """The validated ``table:`` mapping as ``AirfoilTable`` (rows per Mach
    number as tuples)."""
    def rows(v):
        return tuple(tuple(r) if isinstance(r, list) else r for r in v)
    mach = None if t["mach"] is None else tuple(t["mach"])
    return AirfoilTable(tuple(t["alpha"]), rows(t["c_l"]), rows(t["c_d"]), rows(t["c_m"]), mach)


def _check_airfoil_table(t: dict) -> None:
    if t["c_m"] is None:
        zeros = [0.0] * len(t["alpha"])
        t["c_m"] = zeros if t["mach"] is None else [list(zeros) for _ in t["mach"]]
    bad = airfoil_table(t).check()
    if bad is not None:
        raise ValueError(*bad)


def _coefficients(doc: str, lo: float, default=REQUIRED) -> Choice:
    """A coefficient of the airfoil table: one value per angle, or (with
    `mach`) one row of them per Mach number."""
    value = Number(minimum=lo, maximum=10.0)
    return Choice(doc=doc + "; with `mach`, one such row per Mach number", default=default,
                  options=(ListOf(item=value, min_items=2, max_items=2000),
                           ListOf(item=ListOf(item=value, min_items=2, max_items=2000), min_items=1,
                                  max_items=100)))


AIRFOIL_TABLE = Record(
    title="airfoil table",
    doc="Airfoil coefficients against the angle of attack alpha (between the chord and the air velocity at the "
        "three-quarter chord), interpolated linearly in alpha (the Jacobian carries each segment's slope). The "
        f"angles increase strictly and span -pi..pi (to {TABLE_SPAN_TOLERANCE:g} rad; beyond the ends the end "
        "values hold), since a section can see the air from any side (at rest, in reverse flow); the values at "
        "-pi and pi (the same flow) agree to 1e-6, so that the loads are continuous all round. With `mach`, "
        "`c_l`, `c_d` and `c_m` are one row per Mach number (each row as long as `alpha`) and the coefficients "
        "are bilinear in (alpha, M), M = U / `aerodynamics.speed_of_sound` with U the air speed at the "
        "three-quarter chord in the section plane (the velocity alpha is taken from); beyond the first and "
        "last Mach numbers their rows hold.",
    fields={
        "alpha": ListOf(doc="angles of attack", item=Number(unit="rad", minimum=-4.0, maximum=4.0), min_items=2,
                        max_items=2000),
        "mach": ListOf(doc=f"Mach numbers of the rows of `c_l`, `c_d`, `c_m`, strictly increasing, each >= 0 and "
                           f"< {MACH_MAX:g}; omitted: no Mach dependence", item=Number(minimum=0.0, maximum=MACH_MAX, exclusive_maximum=True),
                       default=None, min_items=1, max_items=100),
        "c_l": _coefficients("lift coefficient at each angle", -10.0),
        "c_d": _coefficients("drag coefficient at each angle", -1.0),
        "c_m": _coefficients("pitching-moment coefficient about the aerodynamic centre at each angle, nose up "
                             "positive; default zeros", -10.0, default=None),
    },
    default=None,
    check=_check_airfoil_table,
)

AIRFOIL = Record(
    title="airfoil",
    doc="Airfoil data: the linear law c_l = a (alpha - alpha_0) up to the stall angle (then falling linearly to "
        "zero at 90 deg; in reverse flow linear again, the airfoil seen from its trailing edge), c_d = c_d0, "
        "c_m = c_m0; or a `table` of c_l, c_d, c_m against alpha, which replaces it.",
    fields={
        "lift_slope": Number(doc="lift-curve slope a", unit="1/rad", default=2 * math.pi, minimum=0.0,
                             maximum=20.0),
        "alpha_0": Number(doc="zero-lift angle of attack", unit="rad", default=0.0, minimum=-0.5, maximum=0.5),
        "drag_coefficient": Number(doc="profile drag coefficient c_d0", default=0.0, minimum=0.0, maximum=2.0),
        "moment_coefficient": Number(doc="pitching-moment coefficient c_m0 about the aerodynamic centre, nose up "
                                         "positive", default=0.0, minimum=-1.0, maximum=1.0),
        "stall_angle": Number(doc="angle of attack (from alpha_0) up to which the lift is linear; beyond it c_l "
                                  "falls linearly to zero at 90 deg (and on, continuously, to the reversed airfoil's "
                                  "linear range in reverse flow)", unit="rad", default=0.25, minimum=0.02,
                              maximum=1.5),
        "table": AIRFOIL_TABLE,
    },
    replaces=(("table", ("lift_slope", "alpha_0", "drag_coefficient", "moment_coefficient", "stall_angle")),),
)


def _check_aero_beam(b: dict) -> None:
    s = [st["s"] for st in b["stations"]]
    for i in range(1, len(s)):
        if s[i] <= s[i - 1]:
            raise ValueError(f"stations[{i}].s", f"stations must have increasing s (got {s[i]:g} after {s[i - 1]:g})")


AERO_BEAM = Record(
    title="aerodynamic beam",
    doc="Air loads act on the elements of `beam` whose centre lies between the first and the last station "
        "(a root cut-out is where the stations start; one station: the whole beam, uniform); chord, twist and "
        "aerodynamic-centre offset are "
        "interpolated linearly in s at the element centres. The section's leading edge is along +e2 of the "
        "section frame (a blade along hub x spinning with positive rotor speed).",
    fields={
        "beam": Text(doc="beam name", pattern=NAME),
        "stations": ListOf(doc="stations along the beam", item=AERO_STATION, min_items=1),
        "airfoil": AIRFOIL,
    },
    check=_check_aero_beam,
)

def _check_aerodynamics(a: dict) -> None:
    if a["inflow_coupling"] == "rotor" and a["inflow"] not in ("momentum", "pitt_peters"):
        raise ValueError("inflow_coupling", f"rotor needs `inflow: momentum` or `pitt_peters` (a rotor-level "
                                            f"uniform or Pitt-Peters state), got inflow {a['inflow']!r}")
    if a["inflow_interval"] != 1 and a["inflow_coupling"] != "rotor":
        raise ValueError("inflow_interval", f"needs `inflow_coupling: rotor` (the interval of the rotor inflow's "
                                            f"updates), got inflow_coupling {a['inflow_coupling']!r}")
    if a["root_loss"] and a["inflow"] != "bemt":
        raise ValueError("root_loss", f"needs `inflow: bemt` (the loss is in its annuli' momentum balance), got "
                                      f"inflow {a['inflow']!r}")


AERODYNAMICS = Record(
    title="built-in aerodynamics (quasi-steady blade elements and inflow)",
    doc="Off unless given. Quasi-steady blade-element (strip) theory on the aerodynamic beams: the air "
        "velocity at the three-quarter chord from the section's motion, the freestream (minus the hub "
        "velocity) and the inflow; lift, drag and moment per length as follower loads, solved with the "
        "structure (exact Jacobian: aerodynamic stiffness and damping are in every analysis). Inflow "
        "`momentum`: uniform momentum inflow (Glauert, forward flight from the hub velocity) with the "
        "rotor's thrust (`rotor.blades` times this blade's), one extra unknown; `pitt_peters`: Pitt-Peters "
        "dynamic inflow, three extra unknowns v_0, v_s, v_c (m/s; induced velocity v_0 + v_s (r/R) sin psi + "
        "v_c (r/R) cos psi at shaft azimuth psi) with R M v_dot + L^-1(chi, V) v = (T, M_s/R, M_c/R)/(rho A), "
        "M = diag(8/(3 pi), 16/(45 pi), 16/(45 pi)), the wake-skew matrix L from the hub velocity; its "
        "steady uniform state in hover is the momentum inflow; `bemt`: blade-element momentum theory, one "
        "induced velocity v_e per aerodynamic element from its annulus' momentum balance N_b T_e = 4 pi rho F "
        "r dr v_e sqrt(V_xy^2 + (V_z + v_e)^2 + eps^2) (hover and axial flight; Prandtl's tip and root loss F "
        "in the balance with `tip_loss`, `root_loss`); `none`: freestream only.",
    default=None,
    check=_check_aerodynamics,
    fields={
        "enabled": Flag(doc="false switches the block off (e.g. in a file that `extends` one with air)",
                        default=True),
        "air_density": positive("air density rho", "kg/m^3", maximum=100.0),
        "inflow": Text(doc="inflow model", choices=("momentum", "pitt_peters", "bemt", "none"), default="momentum"),
        "inflow_moments": Text(doc="Pitt-Peters only: the rotor hub moments (thrust first moments) that drive the "
                                   "cyclic states v_s, v_c: `none` leaves them out (the cyclic states then follow "
                                   "the thrust through the wake skew alone; zero in hover); `single_blade` takes "
                                   "`blades` times this blade's moment at its azimuth (the single-blade estimate: "
                                   "a blade's steady thrust makes it a rotating moment that a rotor of identical "
                                   "blades does not have, so in hover it gives a spurious inflow gradient along "
                                   "the blade)", choices=("none", "single_blade"), default="none"),
        "inflow_coupling": Text(doc="how the blades of a rotor share the inflow: `blade` (each blade solves its "
                                    "own inflow from `blades` times its own thrust and moments: the per-blade "
                                    "approximation) or `rotor` (momentum or Pitt-Peters only: one rotor inflow from "
                                    "the sum of all blades' thrust and hub moments, handed to every blade once per "
                                    "coupling interval of the time run, a delay of one interval; in the one-blade "
                                    "steady, periodic and trim analyses it is the blade's own inflow in axial "
                                    "flight (exact for identical blades), and in forward flight the periodic state's "
                                    "inflow is iterated from the blades at their azimuths, with steps per "
                                    "revolution a multiple of `blades`; docs/aeromechanics.md)", choices=("blade", "rotor"), default="blade"),
        "inflow_interval": Number(doc="`inflow_coupling: rotor` only: time steps between the updates of the rotor "
                                      "inflow in a time run (the blades' loads summed, the inflow solved and held "
                                      "over the next interval: a delay of one interval; 1 = every step); the node's "
                                      "`inflow_interval` parameter overrides it", integer=True, minimum=1,
                                  maximum=100000, default=1),
        "blades": Number(doc="number of blades whose thrust (and, Pitt-Peters, moments) the inflow carries "
                             "(a one-blade model of an N-bladed rotor gives N); default `rotor.blades`", integer=True, minimum=1,
                         maximum=MAX_BLADES, default=None),
        "radius": Number(doc="rotor radius R of the inflow's disc area and of the coefficients; default the "
                             "largest distance of an aerodynamic beam's point from hub z", unit="m", default=None,
                         minimum=0.0, exclusive_minimum=True, maximum=MAX_LENGTH),
        "inflow_epsilon": Number(doc="small velocity that keeps the inflow equation regular at zero thrust "
                                     "(T = 2 rho A v_i sqrt(V_xy^2 + (V_z + v_i)^2 + eps^2))", unit="m/s",
                                 default=0.01, minimum=0.0, exclusive_minimum=True, maximum=10.0),
        "tip_loss": Flag(doc="Prandtl's tip-loss factor F = (2/pi) acos(exp(-N (1 - r/R) / (2 (r/R) phi))) on the "
                             "lift of each aerodynamic element (N = `blades`, r the element centre's radius, phi "
                             "its inflow angle from the air velocity; exact in the Jacobian); with `inflow: bemt` "
                             "the factor multiplies each annulus' momentum balance instead, phi = (V_z + v_e) / "
                             "(Omega r) (Leishman 3.3.9)", default=False),
        "root_loss": Flag(doc="`inflow: bemt` only: Prandtl's root-loss factor F_root = (2/pi) acos(exp(-N (r - r_0) "
                              "/ (2 r phi))) in each annulus' momentum balance, r_0 the inner edge of the innermost "
                              "aerodynamic element (the root cut-out)", default=False),
        "speed_of_sound": Number(doc="speed of sound a of the Mach number M = U / a of airfoil tables with `mach` "
                                     "(340.3 m/s: ISA sea level)", unit="m/s", default=340.3, minimum=100.0,
                                 maximum=2000.0),
        "beams": ListOf(doc="the aerodynamic beams (the blade; optionally others)", item=AERO_BEAM, min_items=1),
    },
)
