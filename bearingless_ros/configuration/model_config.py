"""The model YAML: schema, loading and building the structural system.

``load_config(path)`` validates a YAML file against ``MODEL_SCHEMA`` and
returns a ``ModelConfig``; ``build_system(config)`` turns it into a
``StructuralSystem`` plus solver options.  Every field, unit, default and
range is documented in ``docs/config.md``, rendered from the schema.
"""
from __future__ import annotations

import math
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..analyses.newton import NewtonOptions
from ..analyses.static import StaticOptions
from ..mechanics.aerodynamics import MACH_MAX, TABLE_SPAN_TOLERANCE, AeroBeam, Aerodynamics, Airfoil, AirfoilTable
from ..mechanics.beam import Beam, DistributedLoad, PointLoad
from ..mechanics.connections import Clevis, Damper, Hinge, Joint, PitchLink, PointRef, Snubber
from ..mechanics.geometry import Arc, Polyline
from ..mechanics.section import Section, diagonal_section
from ..mechanics.system import Inputs, StructuralSystem
from .schema import (
    REQUIRED, Choice, ConfigError, Flag, ListOf, Matrix, Number, Record, Text, Vector,
)

__all__ = ["MODEL_SCHEMA", "ModelConfig", "load_config", "validate_model", "build_system", "ConfigError", "yaml_load",
           "read_yaml", "read_text", "parse_yaml_file", "resolve_point", "MAX_BLADES"]

NAME = r"[A-Za-z][A-Za-z0-9_]*"
MAX_BLADES = 16                  # largest accepted rotor.blades (real rotors have up to 8)
MAX_ARC_TURNS = 100              # largest accepted arc angle, in full turns
MAX_FILE_BYTES = 1 << 20         # model, scenario and sweep files: at most 1 MiB (real ones are a few kB)
MAX_VALUES = 500_000             # values in one file, every use of a YAML alias counted (alias bombs)
MAX_DEPTH = 64                   # nesting levels of one file
MAX_EXTENDS = 32                 # files in one `extends` chain
MAX_BEAM_ELEMENTS = 10_000       # elements of one beam
MAX_MODEL_ELEMENTS = 20_000      # elements of all beams of a model (one blade)
# Physical ranges (SI): far beyond any rotor, small enough that no product of
# them overflows in the solver.
MAX_LENGTH = 1e5                 # m: coordinates, radii, arc lengths, offsets
MIN_STIFFNESS, MAX_STIFFNESS = 1e-12, 1e18   # N, N m^2: sectional stiffness
MAX_MASS = 1e6                   # kg/m, kg, kg m: sectional mass and inertia
MAX_LOAD = 1e12                  # N, N m, N/m, N m/m: applied loads
MAX_SPRING, MAX_DAMPER = 1e18, 1e15          # snubber N/m, N m/rad and N s/m, N m s/rad
MAX_ACCELERATION = 1e4           # m/s^2: gravity
MAX_ANGLE = 200 * math.pi        # rad: pretwist, prescribed rotations (100 turns)
MAX_ARC_ELEMENT_ANGLE = math.pi / 2   # largest turn of one arc element (its chord must stay well defined)

# --------------------------------------------------------------------- specs
def _pos(doc, unit, default=None, **kw):
    """A required (or defaulted) number > 0."""
    from .schema import REQUIRED
    return Number(doc=doc, unit=unit, default=REQUIRED if default is None else default,
                  minimum=0.0, exclusive_minimum=True, **kw)


def _stiffness(doc, unit, allow_infinite=False):
    return Number(doc=doc, unit=unit, default=None, minimum=MIN_STIFFNESS, maximum=MAX_STIFFNESS,
                  allow_infinite=allow_infinite)


def _check_section(sec: dict) -> None:
    diag = [k for k in ("EA", "GJ", "EI_flap", "EI_lag") if sec[k] is not None]
    if sec["stiffness_matrix"] is None and len(diag) < 4:
        missing = [k for k in ("EA", "GJ", "EI_flap", "EI_lag") if sec[k] is None]
        raise ValueError(missing[0], "required field is missing (or give stiffness_matrix)")
    if sec["stiffness_matrix"] is not None and (diag or sec["GA2"] is not None or sec["GA3"] is not None):
        raise ValueError("stiffness_matrix", "give either stiffness_matrix or the diagonal "
                                             "shorthand (EA, GA2, GA3, GJ, EI_flap, EI_lag), not both")
    if sec["stiffness_matrix"] is not None:
        k = np.array(sec["stiffness_matrix"])
        if not np.allclose(k, k.T, rtol=1e-9, atol=0.0):
            raise ValueError("stiffness_matrix", "must be symmetric")
        if np.linalg.eigvalsh(0.5 * (k + k.T)).min() <= 0:
            raise ValueError("stiffness_matrix", "must be positive definite")
    if sec["mass_matrix"] is not None:
        if any(sec[k] not in (None, 0.0) for k in ("mass_per_length", "i22", "i33")) or sec["i11"] is not None:
            raise ValueError("mass_matrix", "give either mass_matrix or mass_per_length/i11/i22/i33, not both")
        m = np.array(sec["mass_matrix"])
        if not np.allclose(m, m.T, rtol=1e-9, atol=1e-300):
            raise ValueError("mass_matrix", "must be symmetric")
        if np.linalg.eigvalsh(0.5 * (m + m.T)).min() < -1e-12 * max(1.0, abs(m).max()):
            raise ValueError("mass_matrix", "must be positive semi-definite")


SECTION = Record(
    title="cross-section properties",
    doc="Diagonal shorthand (`EA`, `GJ`, `EI_flap`, `EI_lag` required, `GA2`/`GA3` optional) "
        "or a full `stiffness_matrix`; mass by `mass_per_length`/`i11`/`i22`/`i33`/`mass_offset` "
        "or a full `mass_matrix`. Section frame b: e1 along the beam, e2 lag/in-plane, "
        "e3 flap/out-of-plane.",
    fields={
        "EA": _stiffness("axial stiffness", "N"),
        "GA2": _stiffness("shear stiffness along e2; omit for shear-rigid", "N", allow_infinite=True),
        "GA3": _stiffness("shear stiffness along e3; omit for shear-rigid", "N", allow_infinite=True),
        "GJ": _stiffness("torsional stiffness", "N m^2"),
        "EI_flap": _stiffness("flap bending stiffness (about e2, deflection along e3)", "N m^2"),
        "EI_lag": _stiffness("lag bending stiffness (about e3, deflection along e2)", "N m^2"),
        "stiffness_matrix": Matrix(doc="full symmetric positive-definite 6x6 sectional stiffness, "
                                       "order (F1, F2, F3, M1, M2, M3) vs (gamma11, 2gamma12, 2gamma13, "
                                       "kappa1, kappa2, kappa3)", unit="N, N m, N m^2", default=None,
                                   limit=MAX_STIFFNESS),
        "mass_per_length": Number(doc="mass per unit length", unit="kg/m", default=0.0, minimum=0,
                                  maximum=MAX_MASS),
        "i11": Number(doc="polar (torsional) mass moment of inertia per length; default i22 + i33",
                      unit="kg m", default=None, minimum=0, maximum=MAX_MASS),
        "i22": Number(doc="mass moment of inertia per length about e2 (flapwise)", unit="kg m",
                      default=0.0, minimum=0, maximum=MAX_MASS),
        "i33": Number(doc="mass moment of inertia per length about e3 (lagwise)", unit="kg m",
                      default=0.0, minimum=0, maximum=MAX_MASS),
        "mass_offset": Vector(doc="centre-of-mass offset (xi2, xi3) from the reference line", unit="m",
                              length=2, default=[0.0, 0.0], limit=MAX_LENGTH),
        "mass_matrix": Matrix(doc="full symmetric 6x6 sectional mass matrix (instead of the shorthand)",
                              unit="kg/m, kg, kg m", default=None, limit=MAX_MASS),
    },
    check=_check_section,
)

SECTION_STATION = Record(
    title="section at a station",
    doc="A section at arc length `s`. Element properties are the stiffness and mass "
        "interpolated linearly in `s` at the element centre (compliance, where a section is "
        "rigid in some mode), constant beyond the first and last station.",
    fields={"s": Number(doc="arc length of the station from the beam start", unit="m", minimum=0.0,
                        maximum=MAX_LENGTH),
            **SECTION.fields},
    check=_check_section,
)


def element_count(g: dict) -> int:
    """Elements of a validated geometry mapping, as ``mesh_reference_line``
    will make them (at least one per segment)."""
    if isinstance(g["elements"], list):
        return int(sum(g["elements"]))
    if g["keypoints"] is None:
        return int(g["elements"])
    seg = np.linalg.norm(np.diff(np.array(g["keypoints"], dtype=float), axis=0), axis=1)
    if len(seg) == 1:
        return int(g["elements"])
    return int(np.sum(np.maximum(1, np.round(g["elements"] * seg / seg.sum()))))


def _check_geometry(g: dict) -> None:
    if g["keypoints"] is not None:
        kp = np.array(g["keypoints"], dtype=float)
        seg = np.linalg.norm(np.diff(kp, axis=0), axis=1)
        if np.any(seg <= 1e-12):
            k = int(np.argmin(seg))
            raise ValueError(f"keypoints[{k + 1}]", "zero-length segment (coincides with the previous keypoint)")
        if isinstance(g["elements"], list) and len(g["elements"]) != len(seg):
            raise ValueError("elements", f"{len(g['elements'])} counts given for {len(seg)} segments")
    n = element_count(g)
    if n > MAX_BEAM_ELEMENTS:
        raise ValueError("elements", f"makes {n} elements; a beam may have at most {MAX_BEAM_ELEMENTS} "
                                     "(at least one per keypoint segment)")
    if g["arc"] is not None:
        counts = g["elements"] if isinstance(g["elements"], list) else [g["elements"]]
        if len(counts) != 1:
            raise ValueError("elements", f"{len(counts)} counts given for an arc (one segment)")
        per = g["arc"]["angle"] / counts[0]
        if per > MAX_ARC_ELEMENT_ANGLE * (1 + 1e-12):
            raise ValueError("elements", f"each element of the arc turns by {per:.4g} rad; at most pi/2 "
                                         f"(give at least {math.ceil(g['arc']['angle'] / MAX_ARC_ELEMENT_ANGLE)} "
                                         "elements)")
    if g["twist"] is not None and g["twist_stations"] is not None:
        if len(g["twist"]) != len(g["twist_stations"]):
            raise ValueError("twist", f"{len(g['twist'])} values for {len(g['twist_stations'])} twist_stations")
        if any(b <= a for a, b in zip(g["twist_stations"], g["twist_stations"][1:])):
            raise ValueError("twist_stations", "must be strictly increasing")


ARC = Record(
    title="circular arc",
    fields={
        "start": Vector(doc="start point", unit="m", default=[0.0, 0.0, 0.0], limit=MAX_LENGTH),
        "tangent": Vector(doc="initial tangent direction", default=[1.0, 0.0, 0.0], nonzero=True),
        "axis": Vector(doc="axis the arc turns about (normal to tangent)", default=[0.0, 0.0, 1.0], nonzero=True),
        "radius": Number(doc="radius of curvature", unit="m", minimum=1e-6, maximum=MAX_LENGTH),
        "angle": Number(doc="total turning angle; more than 2 pi winds the arc into a coil of several "
                            "turns (in one plane); each element may turn by at most pi/2", unit="rad",
                        minimum=0.0, exclusive_minimum=True, maximum=MAX_ARC_TURNS * 2 * math.pi),
    },
)

GEOMETRY = Record(
    title="reference line and mesh",
    fields={
        "keypoints": ListOf(doc="points of a polyline reference line, hub frame",
                            item=Vector(unit="m", limit=MAX_LENGTH), min_items=2, default=None),
        "arc": ARC,
        "elements": Choice(doc="number of elements (total, spread by segment length, at least one per "
                               "segment) or one count per segment; at most 10000 in a beam",
                           options=(Number(integer=True, minimum=1, maximum=10000),
                                    ListOf(item=Number(integer=True, minimum=1, maximum=10000), min_items=1)),
                           default=10),
        "normal": Vector(doc="reference direction for the section axis e3 (its part normal to the beam)",
                         default=[0.0, 0.0, 1.0], nonzero=True),
        "twist": ListOf(doc="pretwist angles about e1 at `twist_stations` (default: at the keypoints, "
                            "or uniform if one value)", item=Number(unit="rad", minimum=-MAX_ANGLE,
                                                                     maximum=MAX_ANGLE),
                     min_items=1, default=None),
        "twist_stations": ListOf(doc="arc lengths of the twist values",
                                 item=Number(unit="m", minimum=0.0, maximum=MAX_LENGTH),
                                 min_items=1, default=None),
    },
    one_required=(("keypoints", "arc"),),
    check=_check_geometry,
)

PRESCRIBED = Record(
    title="prescribed support",
    fields={
        "type": Text(doc="support kind", choices=("prescribed",)),
        "displacement": Vector(doc="prescribed displacement; `null` leaves a component free",
                               unit="m", nullable=True, default=None, limit=MAX_LENGTH),
        "rotation": Vector(doc="prescribed rotation vector (axis x angle, any number of turns); omit to leave "
                               "rotation free", unit="rad", default=None, limit=MAX_ANGLE),
    },
)

BOUNDARY = Choice(
    doc="end condition: `free`, `clamped` (cantilever, Eq. 9) or a prescribed support",
    options=(Text(choices=("free", "clamped")), PRESCRIBED),
    default="free",
)

POINT_LOAD = Record(
    title="point load",
    fields={
        "at": Choice(doc="point: `start`, `end` or a point index 0..N",
                     options=(Text(choices=("start", "end")), Number(integer=True, minimum=0)), default=None),
        "s": Number(doc="arc length of the point (must be a mesh point)", unit="m", minimum=0.0,
                    maximum=MAX_LENGTH, default=None),
        "force": Vector(doc="force", unit="N", default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "moment": Vector(doc="moment", unit="N m", default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "follower": Flag(doc="false: dead load in hub-frame components; true: follower load in the "
                             "deformed section frame B (turns with the section)", default=False),
    },
    one_required=(("at", "s"),),
)

DISTRIBUTED_LOAD = Record(
    title="distributed load",
    fields={
        "force": Vector(doc="force per unit length", unit="N/m", default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "moment": Vector(doc="moment per unit length", unit="N m/m", default=[0.0, 0.0, 0.0], limit=MAX_LOAD),
        "follower": Flag(doc="false: hub-frame components; true: deformed section frame B", default=False),
        "s_range": ListOf(doc="[s_start, s_end] arc-length range (elements whose centre lies in it); "
                              "default the whole beam", item=Number(unit="m", minimum=0.0, maximum=MAX_LENGTH),
                          min_items=2, max_items=2, default=None),
    },
)

BEAM = Record(
    title="one beam",
    fields={
        "name": Text(doc="unique beam name (letters, digits, underscores)", pattern=NAME),
        "geometry": GEOMETRY,
        "section": SECTION,
        "sections": ListOf(doc="sections at stations along the beam (instead of `section`)",
                           item=SECTION_STATION, min_items=1, default=None),
        "start": BOUNDARY,
        "end": BOUNDARY,
        "point_loads": ListOf(doc="concentrated loads", item=POINT_LOAD, default=[]),
        "distributed_loads": ListOf(doc="loads per unit length", item=DISTRIBUTED_LOAD, default=[]),
        "damping": Choice(doc="structural damping mu in s (stiffness-proportional, Kelvin-Voigt: damping "
                              "stresses = mu K (gamma_dot, kappa_dot)): one number for all strains or 6 "
                              "numbers per strain component [gamma_1, gamma_2, gamma_3, kappa_1, kappa_2, "
                              "kappa_3] (BeamDyn's mu); a mode of circular frequency omega of a uniform "
                              "beam gets damping ratio mu omega / 2; 0 = undamped",
                          options=(Number(unit="s", minimum=0.0, maximum=10.0),
                                   Vector(unit="s", length=6, minimum=0.0)),
                          default=0.0),
    },
    one_required=(("section", "sections"),),
)

ROTOR = Record(
    title="hub frame motion",
    fields={
        "rotor_speed": Number(doc="rotor speed Omega about hub z of the static/steady solve "
                                  "(`static --rotor-speed` overrides it)", unit="rad/s",
                              default=0.0, minimum=-1e4, maximum=1e4),
        "nominal_speed": Number(doc="nominal rotor speed (target of the default spin-up of time runs)",
                                unit="rad/s", default=0.0, minimum=0.0, maximum=1e4),
        "spin_up_time": Number(doc="duration of the default spin-up from rest to `nominal_speed` "
                                   "(cosine ramp) of time runs", unit="s", default=5.0, minimum=0.0,
                               exclusive_minimum=True, maximum=1e4),
        "gravity": Vector(doc="gravitational acceleration in the hub frame", unit="m/s^2",
                          default=[0.0, 0.0, 0.0], limit=MAX_ACCELERATION),
        "blades": Number(doc="number N of identical blades, blade k at azimuth 2 pi k / N about hub z "
                             "(each the model's beams, supports and loads in its own blade-aligned frame); "
                             "the node and `RotorRuntime` run all of them, `static`, `modes` and "
                             "`simulate` analyse one (the blades are independent)",
                         integer=True, minimum=1, maximum=MAX_BLADES, default=1),
    },
)

SOLVER = Record(
    title="static solver",
    fields={
        "load_steps": Number(doc="initial number of load increments", integer=True, minimum=1,
                             maximum=10000, default=1),
        "max_iterations": Number(doc="Newton iterations per load step", integer=True, minimum=1,
                                 maximum=1000, default=30),
        "tolerance": Number(doc="scaled residual norm at which Newton stops", minimum=1e-15,
                            maximum=1e-3, default=1e-10),
        "max_cutbacks": Number(doc="step halvings allowed in one solve", integer=True, minimum=0,
                               maximum=100, default=20),
    },
)


POINT_REF = Record(
    title="a point of a beam",
    fields={
        "beam": Text(doc="beam name", pattern=NAME),
        "at": Choice(doc="point: `start`, `end` or a point index 0..N",
                     options=(Text(choices=("start", "end")), Number(integer=True, minimum=0)), default=None),
        "s": Number(doc="arc length of the point from the beam start (must be a mesh point)", unit="m",
                    minimum=0.0, maximum=MAX_LENGTH, default=None),
    },
    one_required=(("at", "s"),),
)

def _optional_point(doc: str) -> Record:
    """``POINT_REF`` as an optional field (default None) with its own doc."""
    return Record(title=POINT_REF.title, fields=POINT_REF.fields, one_required=POINT_REF.one_required,
                  default=None, doc=doc)


CLEVIS = Record(
    title="rigid clevis (paper Sec. 2.2, Eqs. 7-8)",
    doc="The blade root (`master`) and the outboard ends of the flexbeams and the torque tube "
        "(`members`) move as one rigid body; the constant offsets come from the undeformed "
        "geometry. The joint multipliers are the clevis loads.",
    default=None,
    fields={
        "name": Text(doc="name used in results", pattern=NAME, default="clevis"),
        "master": POINT_REF,
        "members": ListOf(doc="beam points tied to the master", item=POINT_REF, min_items=1),
    },
)

JOINT = Record(
    title="generic rigid joint (pitch link, extra support)",
    doc="Ties `slave` to `master` (or to the ground when `master` is omitted) along the given "
        "translation axes and, if `rotation`, in rotation (Eqs. 7-8); one Lagrange multiplier "
        "per constrained component.",
    fields={
        "name": Text(doc="unique joint name", pattern=r"[A-Za-z][A-Za-z0-9_/]*"),
        "slave": POINT_REF,
        "master": _optional_point("omit for a joint to the ground"),
        "axes": ListOf(doc="unit vectors (hub frame) of the constrained translations; `[]` for none",
                       item=Vector(nonzero=True), default=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                       max_items=3),
        "rotation": Flag(doc="tie the three rotations", default=True),
        "displacement": Vector(doc="prescribed ground displacement (ground joints only)", unit="m",
                               default=[0.0, 0.0, 0.0], limit=MAX_LENGTH),
    },
)

SNUBBER = Record(
    title="elastomeric snubber (paper Sec. 2.3, Eqs. 13-14)",
    doc="6-DOF spring and damper between a torque-tube point and a flexbeam point, diagonal in "
        "`axes`.",
    fields={
        "name": Text(doc="name used in results", pattern=NAME, default="snubber"),
        "torque_tube": POINT_REF,
        "flexbeam": POINT_REF,
        "stiffness_translation": Vector(doc="k_u per axis", unit="N/m", minimum=0.0, limit=MAX_SPRING),
        "stiffness_rotation": Vector(doc="k_theta per axis", unit="N m/rad", minimum=0.0, limit=MAX_SPRING),
        "damping_translation": Vector(doc="C_u per axis", unit="N s/m", minimum=0.0, default=[0.0, 0.0, 0.0],
                                      limit=MAX_DAMPER),
        "damping_rotation": Vector(doc="C_theta per axis", unit="N m s/rad", minimum=0.0,
                                   default=[0.0, 0.0, 0.0], limit=MAX_DAMPER),
        "axes": Matrix(doc="rows: the snubber axes as orthonormal unit vectors in the hub frame",
                       rows=3, cols=3, default=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    },
)


def _check_damper(d: dict) -> None:
    lin = d["stiffness"] is not None or d["damping"] is not None
    if lin == (d["elastomeric"] is not None):
        raise ValueError("give either stiffness/damping (linear) or elastomeric, not both or neither")
    if (d["hub_point"] is None) == (d["point_b"] is None):
        raise ValueError("give exactly one of point_b (a second beam point) and hub_point (the hub)")


ELASTOMER = Record(
    title="elastomeric damper properties",
    doc="Complex stiffness K' (1 + i eta) at the reference frequency, represented as the spring "
        "K = K' and the viscous damping c = eta K' / (2 pi f_ref) (matches the loss stiffness at f_ref).",
    default=None,
    fields={
        "storage_stiffness": _pos("storage stiffness K'", "N/m", maximum=1e12),
        "loss_factor": Number(doc="loss factor eta = K''/K'", minimum=0.0, maximum=10.0),
        "reference_frequency": _pos("frequency f_ref at which K' and eta are given (typically the lag "
                                    "frequency or 1/rev)", "Hz", maximum=1e5),
    },
)

DAMPER = Record(
    title="axial spring-damper / lag damper",
    doc="Acts along the line joining its two deformed attachment points (beam point `point_a` and "
        "beam point `point_b`, or the fixed `hub_point`): tension T = K (l - L0) + c l_dot, L0 the "
        "undeformed distance. Give `stiffness`/`damping` or `elastomeric`. Its stroke l - L0, rate l_dot "
        "and force T are reported per step.",
    fields={
        "name": Text(doc="unique damper name used in results", pattern=NAME),
        "point_a": POINT_REF,
        "point_b": _optional_point("second beam point (or give hub_point)"),
        "hub_point": Vector(doc="fixed attachment point in the hub frame (instead of point_b)", unit="m",
                            default=None),
        "stiffness": Number(doc="linear stiffness K", unit="N/m", minimum=0.0, maximum=1e12, default=None),
        "damping": Number(doc="linear viscous damping c", unit="N s/m", minimum=0.0, maximum=1e12, default=None),
        "elastomeric": ELASTOMER,
    },
    check=_check_damper,
)


HINGE = Record(
    title="hinge (flap, lag or feathering hinge)",
    doc="Leaves `slave` free to turn relative to `master` (or to the hub when `master` is omitted) "
        "about one axis, against an optional torsional spring and damper; translations and the other "
        "two rotations are tied (3 + 2 Lagrange multipliers). The axis turns with the master's "
        "section (it is fixed in the hub frame for a hinge to the hub). Its angle (slave relative to "
        "master, right-handed about the axis: [0, -1, 0] makes flap up positive for a blade along hub x), "
        "rate and the spring-damper moment are reported.",
    fields={
        "name": Text(doc="unique hinge name used in results", pattern=NAME),
        "slave": POINT_REF,
        "master": _optional_point("omit for a hinge to the hub"),
        "axis": Vector(doc="hinge axis (normalised), e.g. [0, 1, 0] flap, [0, 0, 1] lag, [1, 0, 0] feathering "
                           "for a blade along hub x", nonzero=True, limit=1e6),
        "axis_frame": Text(doc="components of `axis`: `hub` (hub frame) or `section` (the undeformed section "
                               "axes of the master point, of the slave point for a hinge to the hub; x along "
                               "the beam)", choices=("hub", "section"), default="hub"),
        "stiffness": Number(doc="torsional spring about the axis", unit="N m/rad", minimum=0.0, maximum=MAX_SPRING,
                            default=0.0),
        "damping": Number(doc="torsional damper about the axis", unit="N m s/rad", minimum=0.0, maximum=MAX_DAMPER,
                          default=0.0),
    },
)

SWASHPLATE = Record(
    title="swashplate attachment of a pitch link",
    doc="Where the link's lower end sits on the rotating swashplate ring, in the hub frame of the blade "
        "(undeformed, zero pitch): at `radius` from the shaft, `phase` ahead of the blade's pitch axis "
        "(positive in the direction of rotation), `height` along hub z. The plate lifts it by "
        "kappa sin theta(psi) (docs/config.md, pitch links).",
    fields={
        "radius": Number(doc="attachment radius", unit="m", minimum=0.0, maximum=MAX_LENGTH),
        "phase": Number(doc="azimuth of the attachment ahead of the pitch axis", unit="rad", minimum=-math.pi,
                        maximum=math.pi, default=0.0),
        "height": Number(doc="height of the attachment (hub z)", unit="m", minimum=-MAX_LENGTH, maximum=MAX_LENGTH),
    },
)

PITCH_LINK = Record(
    title="pitch link and swashplate",
    doc="An axial spring-damper from the end of a rigid pitch horn (arm `horn_arm` from beam point "
        "`horn`, turning with that section) to the swashplate, whose attachment moves along hub z by "
        "z = kappa sin theta(psi), theta(psi) = theta0 + theta1c cos psi + theta1s sin psi the commanded "
        "pitch (`--collective/--cyclic-cos/--cyclic-sin`, scenario `pitch`, node topic `swashplate`) at "
        "the blade azimuth psi, kappa the horn's effective arm about `pitch_axis` (so that a rigid link "
        "on a torsionally rigid blade gives theta). Its stroke, rate, tension and the load on the horn "
        "are reported.",
    fields={
        "name": Text(doc="unique pitch-link name used in results and topics", pattern=NAME),
        "horn": POINT_REF,
        "horn_arm": Vector(doc="from the horn's beam point to the link's upper end (hub frame, undeformed)",
                           unit="m", limit=MAX_LENGTH, nonzero=True),
        "swashplate": SWASHPLATE,
        "pitch_axis": Vector(doc="the blade's pitch (feathering) axis in the hub frame; its azimuth is the "
                                 "blade's", default=[1.0, 0.0, 0.0], nonzero=True, limit=1e6),
        "stiffness": _pos("axial stiffness K of the link", "N/m", maximum=1e12),
        "damping": Number(doc="axial viscous damping c of the link", unit="N s/m", minimum=0.0, maximum=1e12,
                          default=0.0),
    },
)


AERO_STATION = Record(
    title="aerodynamic station",
    fields={
        "s": Number(doc="arc length of the station from the beam start", unit="m", minimum=0.0, maximum=MAX_LENGTH),
        "chord": _pos("chord c", "m", maximum=MAX_LENGTH),
        "twist": Number(doc="aerodynamic pitch of the chord, nose up positive (built-in twist plus any fixed "
                            "pitch), added to the deformed section's own pitch; the shipped BO-105 files use "
                            "-8 deg of linear twist = -0.13963 rad", unit="rad", default=0.0,
                        minimum=-0.5 * math.pi, maximum=0.5 * math.pi),
        "ac_offset": Number(doc="aerodynamic centre (quarter chord) ahead of the reference line along the chord "
                                "(towards the leading edge, +e2); the three-quarter chord is c/2 behind it",
                            unit="m", default=0.0, minimum=-MAX_LENGTH, maximum=MAX_LENGTH),
    },
)

def _airfoil_table(t: dict) -> AirfoilTable:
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
    bad = _airfoil_table(t).check()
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
        "steady uniform state in hover is the momentum inflow; `none`: freestream only.",
    default=None,
    fields={
        "enabled": Flag(doc="false switches the block off (e.g. in a file that `extends` one with air)",
                        default=True),
        "air_density": _pos("air density rho", "kg/m^3", maximum=100.0),
        "inflow": Text(doc="inflow model", choices=("momentum", "pitt_peters", "none"), default="momentum"),
        "inflow_moments": Text(doc="Pitt-Peters only: the rotor hub moments (thrust first moments) that drive the "
                                   "cyclic states v_s, v_c: `none` leaves them out (the cyclic states then follow "
                                   "the thrust through the wake skew alone; zero in hover); `single_blade` takes "
                                   "`blades` times this blade's moment at its azimuth (the single-blade estimate: "
                                   "a blade's steady thrust makes it a rotating moment that a rotor of identical "
                                   "blades does not have, so in hover it gives a spurious inflow gradient along "
                                   "the blade)", choices=("none", "single_blade"), default="none"),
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
                             "its inflow angle from the air velocity; exact in the Jacobian)", default=False),
        "speed_of_sound": Number(doc="speed of sound a of the Mach number M = U / a of airfoil tables with `mach` "
                                     "(340.3 m/s: ISA sea level)", unit="m/s", default=340.3, minimum=100.0,
                                 maximum=2000.0),
        "beams": ListOf(doc="the aerodynamic beams (the blade; optionally others)", item=AERO_BEAM, min_items=1),
    },
)


def _check_model(m: dict) -> None:
    names = [b["name"] for b in m["beams"]]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise ValueError(f"beams[{i}].name", f"duplicate beam name {n!r}")
    total = sum(element_count(b["geometry"]) for b in m["beams"])
    if total > MAX_MODEL_ELEMENTS:
        raise ValueError("beams", f"{total} elements in all; a model may have at most {MAX_MODEL_ELEMENTS}")


MODEL_SCHEMA = Record(
    title="model file",
    doc="A structural model: beams, their supports and loads.",
    fields={
        "extends": Text(doc="a model file (path relative to this one) whose fields this file "
                            "overrides: mappings merge key by key, lists and values replace",
                        default=None),
        "name": Text(doc="model name", default="model"),
        "description": Text(doc="free text", default=""),
        "rotor": ROTOR,
        "beams": ListOf(doc="the beams of the model", item=BEAM, min_items=1),
        "clevis": CLEVIS,
        "joints": ListOf(doc="further rigid joints", item=JOINT, default=[]),
        "snubbers": ListOf(doc="elastomeric snubbers", item=SNUBBER, default=[]),
        "dampers": ListOf(doc="axial spring-dampers (lag dampers)", item=DAMPER, default=[]),
        "hinges": ListOf(doc="hinges (one free rotation, optional spring and damper)", item=HINGE, default=[]),
        "pitch_links": ListOf(doc="pitch links to the swashplate (pitch control)", item=PITCH_LINK, default=[]),
        "aerodynamics": AERODYNAMICS,
        "solver": SOLVER,
    },
    check=_check_model,
)


# --------------------------------------------------------------------- loading
class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """SafeLoader (libyaml's parser where available) that reads ``1e6`` and
    ``1.0e6`` as floats (YAML 1.2 style; PyYAML's YAML 1.1 resolver would
    make them strings) and rejects a key given twice in one mapping (YAML
    says keys are unique; PyYAML would silently keep the last)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:          # unhashable: the base class says so
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {key!r}", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def yaml_load(text: str):
    """Parse YAML text with the project's loader."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - SafeLoader subclass


@dataclass(frozen=True)
class ModelConfig:
    """A validated model file: ``data`` is the filled mapping."""

    path: str
    data: dict
    sources: Any = field(default=None, repr=False, compare=False)   # see ``read_yaml_sourced``

    @property
    def name(self) -> str:
        return self.data["name"]

    @property
    def n_blades(self) -> int:
        """``rotor.blades``: the number of identical blades of the rotor."""
        return int(self.data["rotor"]["blades"])


def _merge(base: dict, base_src, over: dict, over_src: str) -> tuple[dict, tuple]:
    """``base`` overridden by ``over`` (mappings merge key by key, lists and
    values replace), and where each part of the result came from.

    Sources: a file's label (str) for a value written whole in that file, or
    ``(label, {key: source})`` for a mapping merged from several files
    (``label``: the file that did the merging).  Only the merged mappings get
    a dict of their keys, so this costs no more than the merge itself."""
    out = dict(base)
    keys = dict(base_src[1]) if isinstance(base_src, tuple) else dict.fromkeys(base, base_src)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k], keys[k] = _merge(out[k], keys[k], v, over_src)
        else:
            out[k], keys[k] = v, over_src
    return out, (over_src, keys)


def _source_of(sources, path: str):
    """The label of the file that wrote the value at the dotted field ``path``
    (as in ``ConfigError.path``); for a value no file gives (a missing field),
    the file that wrote, or merged, the nearest mapping above it."""
    while isinstance(sources, tuple):
        label, keys = sources
        best = None
        for k in keys:
            name = str(k)
            if path == name or path.startswith((name + ".", name + "[")):
                if best is None or len(name) > len(str(best)):
                    best = k
        if best is None:
            return label
        path = path[len(str(best)):]
        path = path[1:] if path.startswith(".") else path
        sources = keys[best]
    return sources


def locate_error(exc: ConfigError, file: str, sources) -> ConfigError:
    """``exc`` (raised with ``file``, the top file of an `extends` chain read
    by ``read_yaml_sourced``) naming instead the file that wrote the
    offending value."""
    if sources is None or isinstance(sources, str) or exc.file != file:
        return exc
    label = _source_of(sources, exc.path)
    return exc if label == file else ConfigError(label, exc.path, exc.message)


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _short_path(p: str) -> str:
    """A path for a one-line message: a very long one (e.g. an `extends`
    value of thousands of characters) keeps its start and end; control
    characters (a newline in an `extends` value) are shown escaped."""
    if not p.isprintable():
        p = "".join(c if c.isprintable() else repr(c)[1:-1] for c in p)
    return p if len(p) <= 300 else f"{p[:120]}...({len(p)} characters)...{p[-120:]}"


class _Unreadable(Exception):
    """A file that cannot be read at all: ``reason`` (short, for the
    `extends` that names it) and ``message`` (for the file given itself)."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason, self.message = reason, message


def _read_text(path: Path, label: str | None = None) -> str:
    """The UTF-8 text of a regular file of at most ``MAX_FILE_BYTES``
    (errors name ``label``, by default the path).  Raises ``_Unreadable``
    if it is missing, not a regular file or cannot be opened."""
    p = _short_path(str(path)) if label is None else label
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise _Unreadable("not a regular file", "not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise ConfigError(p, "", f"file is {st.st_size} bytes; model, scenario and sweep files may have at most "
                                     f"{MAX_FILE_BYTES} bytes (1 MiB)")
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        why = exc.strerror or str(exc)
        reason = "no such file" if isinstance(exc, FileNotFoundError) else why[:1].lower() + why[1:]
        raise _Unreadable(reason, f"cannot read file ({why})") from None
    if len(data) > MAX_FILE_BYTES:                      # grew while we looked
        raise ConfigError(p, "", f"file has more than {MAX_FILE_BYTES} bytes (1 MiB)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ConfigError(p, "", f"not UTF-8 text (line {line}: byte {data[exc.start:exc.start + 1]!r})") from None


def _check_tree(root, file: str) -> None:
    """Reject parsed YAML that would make validation explode: more than
    ``MAX_VALUES`` values (an alias counts every time it is used: alias
    bombs), deeper than ``MAX_DEPTH``, or a structure that contains itself
    (a recursive alias).  Iterative, so it cannot itself recurse too deeply."""
    count = 0
    active: set[int] = set()
    stack = [(root, 0, False)]
    while stack:
        node, depth, leaving = stack.pop()
        if leaving:
            active.discard(id(node))
            continue
        count += 1
        if count > MAX_VALUES:
            raise ConfigError(file, "", f"more than {MAX_VALUES} values (every use of a YAML alias counts)")
        if isinstance(node, (dict, list)):
            if id(node) in active:
                raise ConfigError(file, "", "a YAML alias refers to a structure that contains it (recursive)")
            if depth >= MAX_DEPTH:
                raise ConfigError(file, "", f"nested more than {MAX_DEPTH} levels deep")
            active.add(id(node))
            stack.append((node, depth, True))
            stack.extend((c, depth + 1, False) for c in (node.values() if isinstance(node, dict) else node))


def read_text(path: Path, label: str | None = None) -> str:
    """The text of a model, scenario or sweep file (UTF-8, at most
    ``MAX_FILE_BYTES``); any problem is a one-line ``ConfigError`` naming
    the file (as ``label``, by default its path)."""
    try:
        return _read_text(path, label)
    except _Unreadable as exc:
        raise ConfigError(_short_path(str(path)) if label is None else label, "", exc.message) from None


def parse_yaml_file(path: Path, label: str | None = None, text: str | None = None):
    """Parse one YAML file (no `extends`): size, encoding and structure are
    checked, every problem is a one-line ``ConfigError`` naming the file
    (as ``label``, by default its path).  ``text``: the file's text if
    already read."""
    p = str(path) if label is None else label
    if text is None:
        text = read_text(path, label)
    try:
        raw = yaml_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = getattr(exc, "problem", None) or exc
        raise ConfigError(p, "", _one_line(f"invalid YAML ({where}{what})")) from None
    except RecursionError:
        raise ConfigError(p, "", f"invalid YAML (nested more than {MAX_DEPTH} levels deep)") from None
    except (ValueError, OverflowError) as exc:      # e.g. a date that does not exist, a 5000-digit integer
        raise ConfigError(p, "", _one_line(f"invalid YAML value ({exc})")) from None
    _check_tree(raw, p)
    return raw


def _extends_label(path: Path, via: tuple[str, ...]) -> str:
    """How errors name a file reached through `extends`: ``via`` are the
    files that extend it, from the top file to its direct child."""
    shown = _short_path(str(path))
    if not via:
        return shown
    if len(via) == 1:
        return f"{shown} (extended by {via[0]})"
    return f"{shown} (extended by {via[-1]}, in the extends chain of {via[0]})"


def _read_chain(path: Path, real: Path, via: tuple[str, ...], chain: tuple[str, ...], text: str | None):
    """``read_yaml_sourced`` for ``path`` (as reached, for messages; ``real``:
    the path its `extends` is relative to), extended by the files ``via``
    (labels, top first) whose resolved paths are ``chain``."""
    p = str(path) if not via else _extends_label(path, via)
    raw = parse_yaml_file(path, p if via else None, text)
    if raw is None:
        raise ConfigError(p, "", "file is empty")
    if not isinstance(raw, dict):
        raise ConfigError(p, "", "must be a mapping of fields")
    base = raw.get("extends")
    if base is None:
        return raw, p
    if not isinstance(base, str):
        raise ConfigError(p, "extends", f"must be a file name, got {base!r}")
    base_path = (real.parent / base).resolve()
    base_shown = path.parent / base          # as reached, for messages (relative stays relative)
    try:
        if base_shown != base_path and base_shown.resolve() != base_path:    # e.g. `path` is a symlink elsewhere
            base_shown = base_path
    except (OSError, RuntimeError, ValueError):
        base_shown = base_path
    here = str(real.resolve())
    if str(base_path) in chain + (here,):
        raise ConfigError(p, "extends", f"circular extends ({base})")
    if len(chain) + 1 >= MAX_EXTENDS:
        raise ConfigError(p, "extends", f"more than {MAX_EXTENDS} files in the extends chain")
    via_base = via + (_short_path(str(path)),)
    try:
        base_text = _read_text(base_path, _extends_label(base_shown, via_base))
    except _Unreadable as exc:
        raise ConfigError(p, "extends", f"cannot read {_short_path(base)} ({exc.reason})") from None
    inherited, sources = _read_chain(base_shown, base_path, via_base, chain + (here,), base_text)
    inherited.pop("extends", None)
    if isinstance(sources, tuple):
        sources[1].pop("extends", None)
    merged, sources = _merge(inherited, sources, {k: v for k, v in raw.items() if k != "extends"}, p)
    merged["extends"] = base
    sources[1]["extends"] = p
    return merged, sources


def read_yaml_sourced(path: Path) -> tuple[dict, Any]:
    """``read_yaml`` and where each value came from: ``locate_error`` turns
    an error about the merged mapping into one naming the file of the chain
    that wrote the value (a parent as ``base.yaml (extended by model.yaml)``)."""
    return _read_chain(path, path, (), (), None)


def read_yaml(path: Path) -> dict:
    """Parse a model file with its `extends` chain merged (not yet validated)."""
    return read_yaml_sourced(path)[0]


def load_config(path: str | Path) -> ModelConfig:
    """Read and validate a model YAML file (``ConfigError`` on any problem,
    naming the file of the `extends` chain that wrote the offending value)."""
    raw, sources = read_yaml_sourced(Path(path))
    return validate_model(raw, str(path), sources)


def validate_model(raw: dict, path: str, sources=None) -> ModelConfig:
    """The ``ModelConfig`` of the merged mapping ``raw`` of the model file
    ``path`` (``ConfigError`` naming the file of its `extends` chain that
    wrote the offending value: ``sources`` of ``read_yaml_sourced``)."""
    try:
        data = MODEL_SCHEMA.validate(raw, path, "")
    except ConfigError as exc:
        raise locate_error(exc, path, sources) from None
    return ModelConfig(path, data, sources)


# --------------------------------------------------------------------- building
def _section(sec: dict) -> Section:
    if sec["mass_matrix"] is not None:
        mass = np.array(sec["mass_matrix"], dtype=float)
    else:
        mass = diagonal_section(1, 1, 1, 1, mass_per_length=sec["mass_per_length"], i11=sec["i11"],
                                i22=sec["i22"], i33=sec["i33"], mass_offset=tuple(sec["mass_offset"])).mass
    if sec["stiffness_matrix"] is not None:
        return Section.from_stiffness(np.array(sec["stiffness_matrix"], dtype=float), mass)
    s = diagonal_section(sec["EA"], sec["GJ"], sec["EI_flap"], sec["EI_lag"], GA2=sec["GA2"], GA3=sec["GA3"])
    return Section(s.compliance, mass)


def _line(g: dict):
    normal = np.array(g["normal"], dtype=float)
    if g["keypoints"] is not None:
        kp = np.array(g["keypoints"], dtype=float)
        seg = np.linalg.norm(np.diff(kp, axis=0), axis=1)
        default_st = np.concatenate([[0.0], np.cumsum(seg)])
    else:
        a = g["arc"]
        default_st = np.array([0.0, a["radius"] * a["angle"]])
    tw = g["twist"]
    if tw is None:
        st, ang = np.zeros(1), np.zeros(1)
    elif g["twist_stations"] is not None:
        st, ang = np.array(g["twist_stations"]), np.array(tw)
    elif len(tw) == 1:
        st, ang = np.zeros(1), np.array(tw)
    elif len(tw) == len(default_st):
        st, ang = default_st, np.array(tw)
    else:
        raise ValueError("twist", f"{len(tw)} values for {len(default_st)} keypoints; give twist_stations")
    if g["keypoints"] is not None:
        return Polyline(twist_stations=st, twist_angles=ang, keypoints=kp, normal=normal)
    return Arc(twist_stations=st, twist_angles=ang, start=np.array(a["start"]),
               tangent=np.array(a["tangent"]), axis=np.array(a["axis"]), radius=a["radius"],
               angle=a["angle"], normal=normal)


def _point_index(beam: Beam, spec: dict, file: str, path: str) -> int:
    if spec.get("s") is not None:
        try:
            return beam.point_at(spec["s"])
        except ValueError as exc:
            raise ConfigError(file, f"{path}.s", str(exc)) from None
    at = spec["at"]
    if at == "start":
        return 0
    if at == "end":
        return beam.n_elements
    if at > beam.n_elements:
        raise ConfigError(file, f"{path}.at", f"beam '{beam.name}' has points 0..{beam.n_elements}, got {at}")
    return int(at)


def _support_joint(beam: Beam, point: int, bc, file: str, path: str) -> Joint | None:
    ref = PointRef(beam.name, point)
    if bc == "free":
        return None
    if bc == "clamped":
        if point == 0:
            return Joint(f"hub/{beam.name}", ref, role="hub")
        return Joint(f"support/{beam.name}/{point}", ref, role="support")
    disp = bc["displacement"]
    rot = bc["rotation"]
    if disp is None and rot is None:
        raise ConfigError(file, path, "a prescribed support needs displacement and/or rotation")
    axes = np.eye(3)[[i for i in range(3) if disp is not None and disp[i] is not None]]
    u = np.array([0.0 if disp is None or v is None else v for v in (disp or [0, 0, 0])])
    return Joint(f"support/{beam.name}/{point}", ref, None, axes=axes, rotation=rot is not None,
                 prescribed_displacement=u,
                 prescribed_rotation=np.zeros(3) if rot is None else np.array(rot, dtype=float),
                 role="support")


def resolve_point(beams: dict[str, Beam], spec: dict, file: str, path: str) -> PointRef:
    """A validated point mapping -> PointRef (clear error for unknown beams)."""
    name = spec["beam"]
    if name not in beams:
        raise ConfigError(file, f"{path}.beam", f"unknown beam {name!r} (beams: {', '.join(beams)})")
    return PointRef(name, _point_index(beams[name], spec, file, path))


def build_beam(spec: dict, file: str, path: str) -> Beam:
    """A Beam from one validated `beams[]` entry."""
    g = spec["geometry"]
    try:
        line = _line(g)
    except ValueError as exc:
        fld, msg = exc.args if len(exc.args) == 2 else ("", str(exc))
        raise ConfigError(file, f"{path}.geometry.{fld}".rstrip("."), msg) from None
    if spec["section"] is not None:
        sections = _section(spec["section"])
    else:
        sections = [(st["s"], _section(st)) for st in spec["sections"]]
    dls = []
    for i, d in enumerate(spec["distributed_loads"]):
        lo, hi = d["s_range"] if d["s_range"] is not None else (0.0, math.inf)
        if hi < lo:
            raise ConfigError(file, f"{path}.distributed_loads[{i}].s_range", "must be [s_start, s_end] with s_end >= s_start")
        dls.append(DistributedLoad(np.array(d["force"]), np.array(d["moment"]), d["follower"], lo, hi))
    try:
        return Beam(spec["name"], line, g["elements"], sections, dls, damping=spec["damping"])
    except ValueError as exc:
        raise ConfigError(file, f"{path}.geometry", str(exc)) from None


def _check_supported(beams, joints, snubbers, file: str) -> None:
    """Every beam must be tied to the ground through joints or snubbers,
    otherwise the static problem has rigid-body modes (singular Jacobian)."""
    grounded = set()
    links = [(j.slave.beam, None if j.master is None else j.master.beam) for j in joints]
    links += [(s.t.beam, s.f.beam) for s in snubbers]
    grounded.update(a for a, b in links if b is None)
    changed = True
    while changed:
        changed = False
        for a, b in links:
            if b is None:
                continue
            if (a in grounded) != (b in grounded):
                grounded.update((a, b))
                changed = True
    for i, b in enumerate(beams):
        if b.name not in grounded:
            raise ConfigError(file, f"beams[{i}]", f"beam '{b.name}' is not supported: give it a clamped or "
                                                  "prescribed end, or connect it to a supported beam")


def _aerodynamics(a: dict, by_name: dict, blades: int, file: str) -> Aerodynamics:
    """The ``aerodynamics:`` block as ``mechanics.aerodynamics.Aerodynamics``."""
    beams = []
    for k, ab in enumerate(a["beams"]):
        path = f"aerodynamics.beams[{k}]"
        if ab["beam"] not in by_name:
            raise ConfigError(file, f"{path}.beam", f"unknown beam {ab['beam']!r} (beams: {', '.join(by_name)})")
        if ab["beam"] in [b.beam for b in beams]:
            raise ConfigError(file, f"{path}.beam", f"beam {ab['beam']!r} is listed twice")
        st = ab["stations"]
        length = by_name[ab["beam"]].length
        if st[-1]["s"] > length * (1 + 1e-9):
            raise ConfigError(file, f"{path}.stations[{len(st) - 1}].s",
                              f"must be <= the beam's length {length:g} m, got {st[-1]['s']:g}")
        af = ab["airfoil"]
        table = None if af["table"] is None else _airfoil_table(af["table"])
        beams.append(AeroBeam(ab["beam"], tuple(x["s"] for x in st), tuple(x["chord"] for x in st),
                              tuple(x["twist"] for x in st), tuple(x["ac_offset"] for x in st),
                              Airfoil(af["lift_slope"], af["alpha_0"], af["drag_coefficient"],
                                      af["moment_coefficient"], af["stall_angle"], table)))
    return Aerodynamics(a["air_density"], tuple(beams), inflow=a["inflow"], blades=int(blades), radius=a["radius"],
                        inflow_epsilon=a["inflow_epsilon"], tip_loss=a["tip_loss"],
                        speed_of_sound=a["speed_of_sound"], inflow_moments=a["inflow_moments"])


def build_system(config: ModelConfig) -> tuple[StructuralSystem, Inputs, StaticOptions]:
    """The structural system, its operating inputs and static solver options
    (a ``ConfigError`` names the file of the `extends` chain that wrote the
    offending value)."""
    try:
        return _build_system(config)
    except ConfigError as exc:
        raise locate_error(exc, config.path, config.sources) from None


def _build_system(config: ModelConfig) -> tuple[StructuralSystem, Inputs, StaticOptions]:
    d, file = config.data, config.path
    beams, joints, loads = [], [], []
    for i, spec in enumerate(d["beams"]):
        path = f"beams[{i}]"
        beam = build_beam(spec, file, path)
        beams.append(beam)
        for end, point in (("start", 0), ("end", beam.n_elements)):
            j = _support_joint(beam, point, spec[end], file, f"{path}.{end}")
            if j is not None:
                joints.append(j)
        for k, pl in enumerate(spec["point_loads"]):
            pt = _point_index(beam, pl, file, f"{path}.point_loads[{k}]")
            loads.append(PointLoad(beam.name, pt, np.array(pl["force"]), np.array(pl["moment"]), pl["follower"]))
    by_name = {b.name: b for b in beams}
    clevises = []
    if d["clevis"] is not None:
        c = d["clevis"]
        master = resolve_point(by_name, c["master"], file, "clevis.master")
        members = tuple(resolve_point(by_name, m, file, f"clevis.members[{k}]") for k, m in enumerate(c["members"]))
        for k, m in enumerate(members):
            if m == master or m in members[:k]:
                raise ConfigError(file, f"clevis.members[{k}]", f"point {m} is listed twice in the clevis")
        clevises.append(Clevis(c["name"], master, members))
    for k, js in enumerate(d["joints"]):
        path = f"joints[{k}]"
        slave = resolve_point(by_name, js["slave"], file, f"{path}.slave")
        master = None if js["master"] is None else resolve_point(by_name, js["master"], file, f"{path}.master")
        axes = np.array(js["axes"], dtype=float).reshape(-1, 3)
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True) if len(axes) else axes
        if len(axes) == 0 and not js["rotation"]:
            raise ConfigError(file, path, "constrains nothing: give axes and/or rotation: true")
        offset = np.zeros(3) if master is None else (
            by_name[slave.beam].mesh.x_points[slave.point] - by_name[master.beam].mesh.x_points[master.point])
        joints.append(Joint(js["name"], slave, master, offset=offset, axes=axes, rotation=js["rotation"],
                            prescribed_displacement=np.array(js["displacement"]), role="joint"))
    snubbers = []
    for k, sn in enumerate(d["snubbers"]):
        path = f"snubbers[{k}]"
        t = resolve_point(by_name, sn["torque_tube"], file, f"{path}.torque_tube")
        f = resolve_point(by_name, sn["flexbeam"], file, f"{path}.flexbeam")
        if t.beam == f.beam:
            raise ConfigError(file, path, "torque_tube and flexbeam points must be on different beams")
        ax = np.array(sn["axes"], dtype=float)
        if not np.allclose(ax @ ax.T, np.eye(3), atol=1e-9):
            raise ConfigError(file, f"{path}.axes", "rows must be orthonormal unit vectors")
        snubbers.append(Snubber(sn["name"], t, f, k_u=np.array(sn["stiffness_translation"]),
                                k_theta=np.array(sn["stiffness_rotation"]),
                                c_u=np.array(sn["damping_translation"]),
                                c_theta=np.array(sn["damping_rotation"]), axes=ax))
    names = [j.name for j in joints] + [f"{c.name}/{m.beam}" for c in clevises for m in c.members]
    for k, n in enumerate(names):
        if n in names[:k]:
            raise ConfigError(file, "joints", f"joint name {n!r} is used twice")
    hinges = []
    for k, hs in enumerate(d["hinges"]):
        path = f"hinges[{k}]"
        slave = resolve_point(by_name, hs["slave"], file, f"{path}.slave")
        master = None if hs["master"] is None else resolve_point(by_name, hs["master"], file, f"{path}.master")
        if master is not None and master.beam == slave.beam:
            raise ConfigError(file, f"{path}.master", "slave and master must be on different beams")
        axis = np.array(hs["axis"], dtype=float)
        if hs["axis_frame"] == "section":
            ref = slave if master is None else master
            axis = by_name[ref.beam].mesh.point_frames[ref.point] @ axis
        axis = axis / np.linalg.norm(axis)
        offset = np.zeros(3) if master is None else (
            by_name[slave.beam].mesh.x_points[slave.point] - by_name[master.beam].mesh.x_points[master.point])
        hinges.append(Hinge(hs["name"], slave, master, axis=axis, stiffness=hs["stiffness"], damping=hs["damping"],
                            offset=offset))
    names = [j.name for j in joints] + [f"{c.name}/{m.beam}" for c in clevises for m in c.members]
    for k, h in enumerate(hinges):
        if h.name in names:
            raise ConfigError(file, f"hinges[{k}].name", f"name {h.name!r} is already used by a joint or hinge")
        names.append(h.name)
    all_joints = joints + [h.translation_joint() for h in hinges] + [
        j for c in clevises for j in c.joints({r: by_name[r.beam].mesh.x_points[r.point] for r in (c.master, *c.members)})]
    _check_supported(beams, all_joints, snubbers, file)
    dampers = []
    for k, dm in enumerate(d["dampers"]):
        path = f"dampers[{k}]"
        if dm["name"] in [x.name for x in dampers]:
            raise ConfigError(file, f"{path}.name", f"damper name {dm['name']!r} is used twice")
        a = resolve_point(by_name, dm["point_a"], file, f"{path}.point_a")
        b = None if dm["point_b"] is None else resolve_point(by_name, dm["point_b"], file, f"{path}.point_b")
        hub = np.zeros(3) if dm["hub_point"] is None else np.array(dm["hub_point"], dtype=float)
        xa = by_name[a.beam].mesh.x_points[a.point]
        xb = hub if b is None else by_name[b.beam].mesh.x_points[b.point]
        if np.linalg.norm(xb - xa) < 1e-9 * max(1.0, np.linalg.norm(xa)):
            raise ConfigError(file, path, "the two attachment points coincide; an axial damper needs a "
                                          "line of action (points apart)")
        if dm["elastomeric"] is not None:
            el_ = dm["elastomeric"]
            dampers.append(Damper.elastomeric(dm["name"], a, b, el_["storage_stiffness"], el_["loss_factor"],
                                              el_["reference_frequency"], hub_point=hub))
        else:
            dampers.append(Damper(dm["name"], a, b, stiffness=dm["stiffness"] or 0.0,
                                  damping=dm["damping"] or 0.0, hub_point=hub))
    links = []
    for k, pl in enumerate(d["pitch_links"]):
        path = f"pitch_links[{k}]"
        if pl["name"] in [x.name for x in links] or pl["name"] in names:
            raise ConfigError(file, f"{path}.name", f"name {pl['name']!r} is used twice")
        horn = resolve_point(by_name, pl["horn"], file, f"{path}.horn")
        ep = np.array(pl["pitch_axis"], dtype=float)
        sw = pl["swashplate"]
        az = math.atan2(ep[1], ep[0]) + sw["phase"]
        xb = np.array([sw["radius"] * math.cos(az), sw["radius"] * math.sin(az), sw["height"]])
        xa = by_name[horn.beam].mesh.x_points[horn.point] + np.array(pl["horn_arm"], dtype=float)
        n0 = xb - xa
        if np.linalg.norm(n0) < 1e-6 or abs(n0[2]) < 0.1 * np.linalg.norm(n0):
            raise ConfigError(file, f"{path}.swashplate", "the link (horn end to swashplate point) must have a "
                                                          "length and lie closer to hub z than 84 deg: the "
                                                          "swashplate moves its lower end along hub z")
        links.append(PitchLink(pl["name"], horn, np.array(pl["horn_arm"], dtype=float), xb, pl["stiffness"],
                               pl["damping"], ep / np.linalg.norm(ep)))
    aero = None if d["aerodynamics"] is None or not d["aerodynamics"]["enabled"] else _aerodynamics(
        d["aerodynamics"], by_name, d["aerodynamics"]["blades"] or d["rotor"]["blades"], file)
    try:
        system = StructuralSystem(beams, joints, snubbers, loads, gravity=d["rotor"]["gravity"],
                                  name=d["name"], clevises=clevises, dampers=dampers, hinges=hinges,
                                  pitch_links=links, aerodynamics=aero)
    except ValueError as exc:
        raise ConfigError(file, "", str(exc)) from None
    sv = d["solver"]
    options = StaticOptions(load_steps=sv["load_steps"], max_cutbacks=sv["max_cutbacks"],
                            newton=NewtonOptions(tolerance=sv["tolerance"], max_iterations=sv["max_iterations"]))
    return system, Inputs(rotor_speed=d["rotor"]["rotor_speed"]), options
