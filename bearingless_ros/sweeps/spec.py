"""Sweep files: the schema, override paths and the expansion into cases.

A sweep file names a base model file (and, for time runs, a scenario file),
the analysis, and the variations: a ``grid`` (cartesian product of values
per override path) and/or an explicit list of ``cases``, each a set of
overrides addressed by a path into the model, the scenario or the analysis
settings (``rotor.rotor_speed``, ``snubbers[0].stiffness_translation``,
``beams[name=blade].point_loads[0].force``, ``scenario.loads[0].force``,
``analysis.dt``).  ``load_sweep`` validates everything before anything runs:
every path against the file formats' schemas, every case's merged model and
scenario against their validators, and builds every case's structural
system once; an error names the sweep file, the case and the path.

Each ``Case`` carries what a worker needs and nothing that lives on the
driver's disk: the merged model as YAML text (``extends`` resolved, the
overrides applied), the merged scenario text and the analysis settings.
Its ``key`` is a hash of exactly those, so a rerun recognises a finished
case whatever it is called.

How an override path is read and applied is ``paths``'s.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..configuration.build import build_system
from ..configuration.model_schema import MODEL_SCHEMA, ModelConfig, validate_model
from ..configuration.reading import parse_yaml_file, read_text, read_yaml_sourced, yaml_load
from ..configuration.scenario import SCENARIO_SCHEMA, scenario_from_data
from ..configuration.schema import REQUIRED, ConfigError, Flag, ListOf, Number, Record, Spec, Text, Vector
from .paths import PathError, _describe, _plain, apply_override, parse_path

__all__ = ["SWEEP_SCHEMA", "ANALYSIS", "CASE", "SweepError", "Sweep", "Case", "load_sweep", "parse_path",
           "apply_override", "MAX_CASES", "ANALYSES"]

MAX_CASES = 100_000
ANALYSES = ("static", "modes", "simulate", "trim")
CASE_NAME = r"[A-Za-z0-9_][A-Za-z0-9_.+-]*"


class SweepError(ConfigError):
    """An invalid sweep file: ``file: where: problem`` (``where`` names the
    field, or the case and the override path)."""


# --------------------------------------------------------------------- specs
@dataclass(frozen=True)
class Overrides(Spec):
    """Mapping of override path -> value (checked against the model,
    scenario and analysis schemas when the cases are expanded)."""

    def type_name(self) -> str:
        return "mapping of path: value"

    def allowed(self) -> str:
        return "override paths (see above)"

    def validate(self, value, file, path):
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise SweepError(file, path, f"must be a mapping of override path: value, got {_describe(value)}")
        for k in value:
            if not isinstance(k, str):
                raise SweepError(file, path, f"override path must be a string, got {_describe(k)}")
        return dict(value)


@dataclass(frozen=True)
class Grid(Spec):
    """Mapping of override path -> list of values (the grid's axes)."""

    def type_name(self) -> str:
        return "mapping of path: list of values"

    def allowed(self) -> str:
        return "at least one path, each with at least one value"

    def validate(self, value, file, path):
        if value is None:
            return None
        if not isinstance(value, dict):
            raise SweepError(file, path, f"must be a mapping of override path: list of values, got {_describe(value)}")
        if not value:
            raise SweepError(file, path, "empty grid: give at least one override path with a list of values")
        for k, v in value.items():
            if not isinstance(k, str):
                raise SweepError(file, path, f"override path must be a string, got {_describe(k)}")
            if not isinstance(v, list):
                raise SweepError(file, f"{path}: {k}", f"must be a list of values (one per grid point), "
                                                     f"got {_describe(v)}")
            if not v:
                raise SweepError(file, f"{path}: {k}", "empty list of values: a grid axis needs at least one")
        return dict(value)


def _check_analysis(a: dict) -> None:
    if a["type"] == "simulate":
        if a["dt"] is None:
            raise ValueError("dt", "required for analysis type simulate (time step, s)")
        if a["duration"] is not None and a["dt"] > a["duration"]:
            raise ValueError("dt", f"must not exceed duration ({a['duration']:g} s)")
    else:
        given = [k for k in _SIMULATE_ONLY if a[k] != _DEFAULTS[k] and not (k == "harmonics" and a["type"] == "trim")]
        if given:
            raise ValueError(given[0], f"only used by analysis type simulate (this sweep runs {a['type']})")
    if a["type"] == "trim":
        if (a["thrust"] is None) == (a["thrust_coefficient"] is None):
            raise ValueError("thrust", "analysis type trim needs exactly one of thrust (N) and thrust_coefficient")
        if a["flapping"] is not None and a["hub_moments"] is not None:
            raise ValueError("hub_moments", "give flapping or hub_moments, not both")
        if 2 * a["harmonics"] >= a["steps_per_revolution"]:
            raise ValueError("harmonics", f"{a['harmonics']}P needs more than {2 * a['harmonics']} "
                                          "steps_per_revolution")
    else:
        given = [k for k in _TRIM_ONLY if a[k] != _DEFAULTS[k]]
        if given:
            raise ValueError(given[0], f"only used by analysis type trim (this sweep runs {a['type']})")
    if a["type"] != "modes":
        given = [k for k in _MODES_ONLY if a[k] != _DEFAULTS[k]]
        if given:
            raise ValueError(given[0], f"only used by analysis type modes (this sweep runs {a['type']})")


ANALYSIS = Record(
    title="what each case runs",
    doc="`static`: the static (steady, at `rotor.rotor_speed`) solve; `modes`: the same steady solve and "
        "the modes about it (its rows have the static results too); `simulate`: a time run of the "
        "scenario (generalized-alpha), statistics of its series and an MCAP recording; `trim`: the "
        "collective and cyclic that meet a thrust and a flapping (or hub-moment) target in steady flight "
        "(docs/aeromechanics.md), the trimmed controls and the harmonics of the trimmed periodic state.  "
        "Angles in rad throughout (controls, flapping).",
    fields={
        "type": Text(doc="the analysis", choices=ANALYSES),
        "modes": Number(doc="number of modes (`modes`)", integer=True, minimum=1, maximum=100, default=8),
        "unloaded": Flag(doc="linearise about the steady state without the model's point loads (`modes`, "
                             "as `modes --unloaded`)", default=False),
        "duration": Number(doc="simulated time (`simulate`; default: the scenario's `duration`)", unit="s",
                           minimum=0.0, exclusive_minimum=True, maximum=1e5, default=None),
        "dt": Number(doc="time step (`simulate`, required there)", unit="s", minimum=0.0, exclusive_minimum=True,
                     maximum=1.0, default=None),
        "rho_inf": Number(doc="numerical dissipation, spectral radius at infinity (`simulate`)", minimum=0.0,
                          maximum=1.0, default=0.8),
        "statistics_from": Number(doc="start of the window of the time-series statistics and harmonics "
                                      "(`simulate`; skips a start transient)", unit="s", minimum=0.0, default=0.0),
        "harmonics": Number(doc="highest harmonic of the rotor speed reported, 1P..NP (`simulate`, `trim`)",
                            integer=True, minimum=0, maximum=24, default=4),
        "record_rate": Number(doc="rate of the samples in the case's MCAP recording, in simulated time "
                                  "(`simulate`; 0 = no recording)", unit="Hz", minimum=0.0, maximum=1e5,
                              default=100.0),
        "thrust": Number(doc="rotor thrust target (`trim`; or `thrust_coefficient`)", unit="N", minimum=0.0,
                         exclusive_minimum=True, maximum=1e9, default=None),
        "thrust_coefficient": Number(doc="thrust coefficient target T / (rho pi R^2 (Omega R)^2) (`trim`)",
                                     minimum=0.0, exclusive_minimum=True, maximum=0.1, default=None),
        "flapping": Vector(doc="first-harmonic tip flapping target [beta_1c, beta_1s] (`trim`; default [0, 0]: "
                               "wind-tunnel trim)", unit="rad", length=2, limit=0.5, default=None),
        "hub_moments": Vector(doc="rotor hub roll and pitch moment targets [M_x, M_y], shaft frame (`trim`, "
                                  "instead of `flapping`)", unit="N m", length=2, limit=1e9, default=None),
        "advance_ratio": Number(doc="advance ratio mu = V / (Omega R) of the flight, the air from azimuth 180 deg "
                                    "(`trim`)", minimum=0.0, maximum=1.0, default=0.0),
        "climb_ratio": Number(doc="climb velocity / (Omega R), the air down through the disc (`trim`)",
                              minimum=-0.5, maximum=0.5, default=0.0),
        "rotor_speed": Number(doc="rotor speed of the flight (`trim`; default the model's `rotor.nominal_speed`)",
                              unit="rad/s", minimum=0.0, exclusive_minimum=True, maximum=1e4, default=None),
        "collective": Number(doc="first guess of theta0 (`trim`): start from a collective that makes thrust",
                             unit="rad", minimum=-0.785, maximum=0.785, default=0.0),
        "cyclic_cos": Number(doc="first guess of theta1c (`trim`)", unit="rad", minimum=-0.785, maximum=0.785,
                             default=0.0),
        "cyclic_sin": Number(doc="first guess of theta1s (`trim`)", unit="rad", minimum=-0.785, maximum=0.785,
                             default=0.0),
        "steps_per_revolution": Number(doc="time steps of a revolution of the periodic solves (`trim`)",
                                       integer=True, minimum=16, maximum=20000, default=360),
        "max_iterations": Number(doc="trim iterations, each one periodic solve (`trim`)", integer=True,
                                 minimum=1, maximum=200, default=20),
    },
    check=_check_analysis,
)
_SIMULATE_ONLY = ("duration", "dt", "rho_inf", "statistics_from", "harmonics", "record_rate")
_MODES_ONLY = ("modes", "unloaded")
_TRIM_ONLY = ("thrust", "thrust_coefficient", "flapping", "hub_moments", "advance_ratio", "climb_ratio",
              "rotor_speed", "collective", "cyclic_cos", "cyclic_sin", "steps_per_revolution", "max_iterations")
_DEFAULTS = {k: ANALYSIS.fields[k].default for k in _SIMULATE_ONLY + _MODES_ONLY + _TRIM_ONLY}

CASE = Record(
    title="one explicit case",
    fields={
        "name": Text(doc="case name, unique in the sweep (default `case_<k>`)", pattern=CASE_NAME, default=None),
        "set": Overrides(doc="overrides of this case, applied after the sweep's `set`", default={}),
    },
)


def _check_sweep(s: dict) -> None:
    if s["grid"] is None and s["cases"] is None:
        raise ValueError("", "give a grid and/or a list of cases (nothing to sweep)")
    if s["cases"] is not None and not s["cases"]:
        raise ValueError("cases", "empty list of cases: give at least one, or leave cases out")


SWEEP_SCHEMA = Record(
    title="sweep file",
    doc="A set of cases of one model: the base files, the analysis and the variations. Cases are the "
        "grid's points (cartesian product, the first path varying slowest) followed by the explicit cases.",
    fields={
        "name": Text(doc="sweep name (default: the file name without extension)", pattern=CASE_NAME, default=None),
        "description": Text(doc="free text", default=""),
        "model": Text(doc="base model file (docs/config.md), path relative to the sweep file"),
        "scenario": Text(doc="scenario file of the time runs (docs/config.md, \"Scenario files\"), relative to "
                             "the sweep file; default: spin-up to `rotor.nominal_speed` with the model's loads",
                         default=None),
        "analysis": ANALYSIS,
        "set": Overrides(doc="overrides applied to every case (before the grid's and the case's)", default={}),
        "grid": Grid(doc="the grid: each override path with its list of values; one case per combination",
                     default=None),
        "cases": ListOf(doc="explicit cases (after the grid's)", item=CASE, default=None),
    },
    check=_check_sweep,
)


# --------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """One case of a sweep: its ``overrides`` (path -> value, in the order
    applied), the merged model and scenario YAML texts, the validated
    analysis settings and the ``key`` (hash of those three)."""

    name: str
    index: int
    overrides: dict
    model_yaml: str
    scenario_yaml: str | None
    analysis: dict
    key: str
    model_name: str = ""

    def task(self, sweep: "Sweep") -> dict:
        """What a worker gets: plain data, no paths to the driver's disk."""
        return {"sweep": sweep.name, "case": self.name, "key": self.key, "model_yaml": self.model_yaml,
                "scenario_yaml": self.scenario_yaml, "analysis": dict(self.analysis),
                "overrides": dict(self.overrides), "label": f"{sweep.path} case {self.name}"}


@dataclass
class Sweep:
    """A validated sweep file and its cases (``varied``: the override paths
    whose value differs between cases)."""

    path: str
    name: str
    description: str
    text: str
    model_path: str
    scenario_path: str | None
    analysis: dict
    cases: list[Case] = field(default_factory=list)
    paths: list[str] = field(default_factory=list)
    varied: list[str] = field(default_factory=list)

    @property
    def analysis_type(self) -> str:
        return self.analysis["type"]


def dump_yaml(data) -> str:
    """YAML text of plain data that reads back equal (floats by repr)."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110, allow_unicode=True)


def case_key(model_yaml: str, scenario_yaml: str | None, analysis: dict) -> str:
    """SHA-256 (hex) of a case's merged model text, scenario text and analysis settings."""
    if analysis.get("type") != "trim":       # (the keys of sweeps from before the trim settings stay theirs)
        analysis = {k: v for k, v in analysis.items() if k not in _TRIM_ONLY}
    blob = json.dumps({"model": model_yaml, "scenario": scenario_yaml, "analysis": analysis}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _target(path: str, tokens, has_scenario: bool):
    head = tokens[0][1]
    if head == "scenario":
        if not has_scenario:
            raise PathError(f"{path}: the sweep gives no scenario file to override")
        return "scenario", tokens[1:]
    if head == "analysis":
        return "analysis", tokens[1:]
    return "model", tokens


def _where(exc: ConfigError) -> str:
    return f"{exc.path}: " if exc.path else ""


def _file_error(rel: str, path: Path, exc: ConfigError) -> str:
    """``REL: [FILE: ]FIELD: problem`` of an error of the base file ``rel``
    (``FILE`` when another file of its `extends` chain is at fault)."""
    other = f"{exc.file}: " if exc.file != str(path) else ""
    return f"{rel}: {other}{_where(exc)}{exc.message}"


def _check_base(model: dict, sources, model_path: Path, rel: str, file: str, build: bool):
    """Validate the base model as a model file (and, with ``build``, build
    it: its structural system, else None); an error is ``model: REL: ...``
    naming the field (and the file of the `extends` chain that wrote it)."""
    p = str(model_path)
    try:
        cfg = validate_model(_plain(model), p, sources)
        return build_system(cfg)[0] if build else None
    except ConfigError as exc:
        raise SweepError(file, "model", _file_error(rel, model_path, exc)) from None


def _read(base: Path, rel: str, file: str, field_name: str) -> tuple[Path, dict, object]:
    p = (base / rel) if not Path(rel).is_absolute() else Path(rel)
    try:
        data, sources = read_yaml_sourced(p)
    except ConfigError as exc:
        raise SweepError(file, field_name, _file_error(rel, p, exc)) from None
    data = _plain(data)
    data.pop("extends", None)           # merged: the text stands alone
    return p, data, sources


class _Expander:
    """Applies and validates overrides for one sweep (errors name the case)."""

    def __init__(self, file: str, model: dict, scenario: dict | None, analysis: dict, model_label: str,
                 scenario_label: str | None) -> None:
        self.file, self.model, self.scenario, self.analysis = file, model, scenario, analysis
        self.model_label, self.scenario_label = model_label, scenario_label
        self._parsed: dict[str, tuple] = {}

    def tokens(self, path: str, where: str) -> tuple[str, list]:
        """(``model``/``scenario``/``analysis``, tokens inside it) of a path."""
        if path not in self._parsed:
            try:
                self._parsed[path] = _target(path, parse_path(path), self.scenario is not None)
            except PathError as exc:
                raise SweepError(self.file, where, str(exc)) from None
        return self._parsed[path]

    def check_path(self, path: str, where: str) -> None:
        """The path leads to a field of the base files (value not checked)."""
        target, toks = self.tokens(path, where)
        if not toks:
            raise SweepError(self.file, where, f"{path}: names the whole {target}; address a field inside it")
        data, schema, root = self._base(target)
        try:
            apply_override(data, schema, toks, None, root)
        except PathError as exc:
            raise SweepError(self.file, where, str(exc)) from None

    def _base(self, target: str):
        if target == "model":
            return _plain(self.model), MODEL_SCHEMA, ""
        if target == "scenario":
            return _plain(self.scenario), SCENARIO_SCHEMA, "scenario"
        return _plain(self.analysis), ANALYSIS, "analysis"

    def expand(self, name: str, index: int, overrides: dict, where: str, build: bool = True,
               set_where: str | None = None) -> Case:
        """The case of ``overrides``; an error names ``where``, or
        ``set_where`` (default ``where``) when applying the overrides or
        validating the merged files fails (the place the overrides came from)."""
        set_where = set_where or where
        data = {"model": _plain(self.model), "scenario": _plain(self.scenario), "analysis": _plain(self.analysis)}
        for path, value in overrides.items():
            target, toks = self.tokens(path, set_where)
            _, schema, root = self._base(target)
            try:
                apply_override(data[target], schema, toks, value, root)
            except PathError as exc:
                raise SweepError(self.file, set_where, str(exc)) from None
        try:
            analysis = ANALYSIS.validate(data["analysis"], self.file, "analysis")
            model = MODEL_SCHEMA.validate(data["model"], self.model_label, "")
        except ConfigError as exc:
            raise SweepError(self.file, set_where, _case_error(exc, self.scenario_label)) from None
        model_yaml = dump_yaml(data["model"])
        if yaml_load(model_yaml) != data["model"]:          # the text a worker parses is the model validated here
            raise SweepError(self.file, where, "the merged model does not survive a YAML round trip "
                                               "(please report this)")
        scenario_yaml = None if data["scenario"] is None else dump_yaml(data["scenario"])
        if build:
            try:
                system, _, _ = build_system(ModelConfig(self.model_label, model))
                if data["scenario"] is not None:
                    scenario = scenario_from_data(data["scenario"], system, self.scenario_label)
                    if analysis["duration"] is None and scenario.duration is None:
                        raise ConfigError(self.file, "analysis.duration",
                                          "required: the scenario sets no duration")
                elif analysis["type"] == "simulate" and analysis["duration"] is None:
                    raise ConfigError(self.file, "analysis.duration", "required (there is no scenario file "
                                                                      "to take it from)")
            except ConfigError as exc:
                raise SweepError(self.file, where, _case_error(exc, self.scenario_label)) from None
        return Case(name, index, dict(overrides), model_yaml, scenario_yaml, analysis,
                    case_key(model_yaml, scenario_yaml, analysis), model["name"])


def _case_error(exc: ConfigError, scenario_label: str | None) -> str:
    """``<file kind> <field path>: <problem>`` of a case's validation error."""
    if exc.path.startswith("analysis"):
        return f"{exc.path}: {exc.message}"
    what = "scenario" if exc.file == scenario_label else "model"
    return f"{what} {exc.path}: {exc.message}" if exc.path else f"{what}: {exc.message}"


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


def load_sweep(path: str | Path, build: bool = True) -> Sweep:
    """Read and validate a sweep file and expand it into cases
    (``SweepError`` naming the file, the case and the path on any problem).
    ``build``: also build every case's structural system (catches what only
    the assembled model can tell, e.g. a point index past a beam's end)."""
    p = Path(path)
    file = str(path)
    try:               # the model files' parser: size, encoding, alias and structure limits, one-line errors
        text = read_text(p)
        raw = parse_yaml_file(p, text=text)
    except ConfigError as exc:
        raise SweepError(file, exc.path, exc.message) from None
    if raw is None:
        raise SweepError(file, "", "file is empty")
    if not isinstance(raw, dict):
        raise SweepError(file, "", "must be a mapping of fields")
    try:
        d = SWEEP_SCHEMA.validate(raw, file, "")
    except SweepError:
        raise
    except ConfigError as exc:
        raise SweepError(file, exc.path, exc.message) from None
    base = p.parent
    model_path, model, sources = _read(base, d["model"], file, "model")
    scenario_path, scenario = (None, None)
    if d["scenario"] is not None:
        if d["analysis"]["type"] != "simulate":
            raise SweepError(file, "scenario", f"only used by analysis type simulate (this sweep runs "
                                               f"{d['analysis']['type']})")
        scenario_path, scenario, _ = _read(base, d["scenario"], file, "scenario")
    # the base files on their own first: their errors are theirs, not the first case's
    system = _check_base(model, sources, model_path, d["model"], file, build)
    if system is not None and scenario is not None:
        try:
            scenario_from_data(_plain(scenario), system, str(scenario_path))
        except ConfigError as exc:
            raise SweepError(file, "scenario", _file_error(d["scenario"], scenario_path, exc)) from None
    analysis_raw = _plain(raw.get("analysis") or {})
    ex = _Expander(file, model, scenario, analysis_raw, str(model_path),
                   None if scenario_path is None else str(scenario_path))
    common = d["set"]
    for k in common:
        ex.check_path(k, f"set: {k}")
    if common:                                     # the sweep's set on its own: its errors name it
        ex.expand("", 0, common, "set", build=False)
    specs: list[tuple[str, dict, str, str | None]] = []        # (name, overrides, where, where of its set)
    grid = d["grid"]
    if grid is not None:
        for k in grid:
            ex.check_path(k, f"grid: {k}")
            if k in common:
                raise SweepError(file, f"grid: {k}", "also in the sweep's set: give it in one place")
        n_grid = math.prod(len(v) for v in grid.values())
        if n_grid > MAX_CASES:
            raise SweepError(file, "grid", f"{n_grid} combinations; at most {MAX_CASES} cases per sweep")
        # each value alone first, so that a bad value is named by its axis and position
        for k, values in grid.items():
            for i, v in enumerate(values):
                ex.expand("", 0, {**common, k: v}, f"grid: {k}[{i}] = {_fmt(v)}", build=False)
        width = max(4, len(str(n_grid - 1)))
        for i, combo in enumerate(itertools.product(*grid.values())):
            ov = dict(zip(grid, combo))
            label = ", ".join(f"{k} = {_fmt(v)}" for k, v in ov.items())
            specs.append((f"grid_{i:0{width}d}", {**common, **ov}, label, None))
    for i, c in enumerate(d["cases"] or []):
        name = c["name"] or f"case_{i}"
        for k in c["set"]:
            ex.check_path(k, f"case {name!r} (cases[{i}]): set: {k}")
        specs.append((name, {**common, **c["set"]}, f"cases[{i}]", f"case {name!r} (cases[{i}]): set"))
    if len(specs) > MAX_CASES:
        raise SweepError(file, "cases", f"{len(specs)} cases; at most {MAX_CASES} per sweep")
    cases: list[Case] = []
    names: dict[str, str] = {}                     # name -> where the file gives it
    keys: dict[str, str] = {}
    for i, (name, ov, label, set_where) in enumerate(specs):
        where = f"case {name!r} ({label})" if label else f"case {name!r}"
        if name in names:
            raise SweepError(file, where, f"duplicate case name (also {names[name]})")
        names[name] = label if set_where else f"the grid's case {i}: {label}"
        case = ex.expand(name, i, ov, where, build=build, set_where=set_where)
        if case.key in keys:
            raise SweepError(file, where, f"runs exactly what case {keys[case.key]!r} runs (same merged model, "
                                          "scenario and analysis); drop one")
        keys[case.key] = name
        cases.append(case)
    paths = list(dict.fromkeys(k for c in cases for k in c.overrides))
    varied = [k for k in paths if len({json.dumps(c.overrides.get(k), sort_keys=True) for c in cases}) > 1]
    return Sweep(file, d["name"] or p.stem, d["description"], text, str(model_path),
                 None if scenario_path is None else str(scenario_path), d["analysis"],
                 cases, paths, varied)
