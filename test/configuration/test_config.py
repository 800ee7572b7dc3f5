"""Configuration: validation errors, CLI behaviour, docs kept in sync.

Bad input must give a one-line error naming the file, the field and what is
allowed, exit code 2 and no traceback (issue: solver core, "Interface").
"""
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from bearingless_ros.configuration.docs import config_reference
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.configuration.schema import ConfigError

from testkit import ROOT

GOOD = {
    "name": "t",
    "beams": [{
        "name": "beam",
        "geometry": {"keypoints": [[0, 0, 0], [1, 0, 0]], "elements": 8},
        "section": {"EA": 1e6, "GJ": 10.0, "EI_flap": 2.0, "EI_lag": 20.0},
        "start": "clamped",
        "point_loads": [{"at": "end", "force": [0, 0, 1.0]}],
    }],
}


def _write(tmp_path, data, name="m.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


def _mutate(path, value):
    import copy
    d = copy.deepcopy(GOOD)
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


BAD = [
    # (mutation path, value, expected field in message, expected text)
    (("beams", 0, "section", "EI_flap"), KeyError, "beams[0].section.EI_flap", "required"),
    (("beams", 0, "section", "EA"), "big", "beams[0].section.EA", "must be a number"),
    (("beams", 0, "section", "GJ"), -5.0, "beams[0].section.GJ", "must be >= 1e-12, <= 1e+18 N m^2, got -5"),
    (("beams", 0, "section", "EA"), 1e300, "beams[0].section.EA", "<= 1e+18 N"),
    (("beams", 0, "geometry", "keypoints"), [[0, 0, 0], [1e300, 0, 0]], "beams[0].geometry.keypoints[1][0]",
     "<= 100000 m"),
    (("beams", 0, "point_loads", 0, "force"), [0, 0, 1e30], "beams[0].point_loads[0].force[2]", "<= 1e+12 N"),
    (("beams", 0, "point_loads", 0, "force"), [0, 0, 10 ** 400], "beams[0].point_loads[0].force[2]",
     "must be finite"),
    (("beams", 0, "geometry", "elements"), 10001, "beams[0].geometry.elements", "<= 10000"),
    (("beams", 0, "geometry"), {"keypoints": [[k, 0, 0] for k in range(10003)], "elements": 1},
     "beams[0].geometry.elements", "makes 10002 elements"),
    (("beams", 0, "geometry"), {"arc": {"radius": 1.0, "angle": 20.0}, "elements": 12},
     "beams[0].geometry.elements", "at most pi/2"),
    (("beams", 0, "geometry", "keypoints"), [[0, 0, 0], [0, 0, 0]], "beams[0].geometry.keypoints[1]", "zero-length"),
    (("beams", 0, "section", "EIflap"), 3.0, "beams[0].section.EIflap", "unknown field"),
    (("beams", 0, "geometry", "elements"), 0, "beams[0].geometry.elements", ">= 1"),
    (("beams", 0, "start"), "welded", "beams[0].start", "one of free, clamped"),
    (("beams", 0, "point_loads", 0, "at"), 99, "beams[0].point_loads[0].at", "points 0..8"),
    (("beams", 0, "point_loads", 0, "force"), [0, 1], "beams[0].point_loads[0].force", "list of 3 numbers"),
    (("beams", 0, "start"), "free", "beams[0]", "not supported"),
    (("solver",), {"tolerance": 0.5}, "solver.tolerance", "<= 0.001"),
    (("beams", 0, "section", "mass_per_length"), float("nan"), "beams[0].section.mass_per_length", "finite"),
    (("beams", 0, "damping"), -0.01, "beams[0].damping", "must be >= 0, <= 10 s"),
    (("beams", 0, "damping"), [0.01, 0.02], "beams[0].damping", "number or list of 6 numbers"),
    (("beams", 0, "damping"), [0, 0, 0, -1, 0, 0], "beams[0].damping[3]", ">= 0"),
    (("beams", 0, "damping"), "lots", "beams[0].damping", "number or list of 6 numbers"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": "end"}, "hub_point": [1, 0.2, 0]}],
     "dampers[0]", "stiffness/damping (linear) or elastomeric"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": "end"}, "damping": 1.0}],
     "dampers[0]", "exactly one of point_b"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": "end"}, "hub_point": [1, 0, 0],
                     "damping": 1.0}], "dampers[0]", "coincide"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "rotor", "at": "end"}, "hub_point": [1, 1, 0],
                     "damping": 1.0}], "dampers[0].point_a.beam", "unknown beam"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": 3}, "hub_point": [1, 1, 0],
                     "elastomeric": {"storage_stiffness": 1e4, "loss_factor": 0.5, "reference_frequency": 0}}],
     "dampers[0].elastomeric.reference_frequency", "> 0"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": 3}, "hub_point": [1, 1, 0],
                     "damping": 1.0, "elastomeric": {"storage_stiffness": 1e4, "loss_factor": 0.5,
                                                     "reference_frequency": 7.0}}],
     "dampers[0]", "not both"),
    (("dampers",), [{"name": "d", "point_a": {"beam": "beam", "at": 3}, "hub_point": [1, 1, 0], "damping": 1.0},
                    {"name": "d", "point_a": {"beam": "beam", "at": 4}, "hub_point": [1, 1, 0], "damping": 1.0}],
     "dampers[1].name", "used twice"),
]


@pytest.mark.parametrize("path,value,field,text", BAD, ids=[b[2] + ":" + b[3] for b in BAD])
def test_bad_config_names_file_field_and_rule(tmp_path, path, value, field, text):
    p = _write(tmp_path, _mutate(path, value))
    with pytest.raises(ConfigError) as exc:
        build_system(load_config(p))
    msg = str(exc.value)
    assert str(p) in msg and field in msg and text in msg, msg
    assert "\n" not in msg


def test_duplicate_beam_names(tmp_path):
    d = _mutate(("name",), "x")
    d["beams"].append(dict(d["beams"][0]))
    with pytest.raises(ConfigError, match=r"beams\[1\]\.name: duplicate beam name 'beam'"):
        load_config(_write(tmp_path, d))


def test_yaml_syntax_error_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="invalid YAML.*line 3"):
        load_config(_write(tmp_path, "name: a\nbeams: [\n"))
    with pytest.raises(ConfigError, match="cannot read file"):
        load_config(tmp_path / "nope.yaml")


def test_scientific_notation_without_sign_is_a_number(tmp_path):
    p = _write(tmp_path, "name: a\nbeams:\n - name: b\n   geometry: {keypoints: [[0,0,0],[1,0,0]]}\n"
                         "   section: {EA: 1.0e6, GJ: 1e2, EI_flap: 5e1, EI_lag: 1.0E3}\n   start: clamped\n")
    cfg = load_config(p)
    assert cfg.data["beams"][0]["section"]["EA"] == 1.0e6


def test_full_matrices_and_stations(tmp_path):
    k = np.diag([1e6, 1e5, 1e5, 10.0, 2.0, 20.0])
    k[1, 5] = k[5, 1] = 100.0         # bend-shear coupling
    d = _mutate(("beams", 0, "section"), None)
    del d["beams"][0]["section"]
    d["beams"][0]["sections"] = [
        {"s": 0.0, "stiffness_matrix": k.tolist(), "mass_per_length": 1.0},
        {"s": 1.0, "stiffness_matrix": (2 * k).tolist(), "mass_per_length": 2.0},
    ]
    system, _, _ = build_system(load_config(_write(tmp_path, d)))
    c = system.compliance
    assert np.allclose(np.linalg.inv(c[0]), k * (1 + 1 / 16), rtol=1e-12)   # first centre s = 1/16
    assert system.mass[-1, 0, 0] == pytest.approx(1 + 15 / 16)
    k[0, 1] = 5.0                      # not symmetric
    d["beams"][0]["sections"][0]["stiffness_matrix"] = k.tolist()
    with pytest.raises(ConfigError, match=r"sections\[0\]\.stiffness_matrix: must be symmetric"):
        load_config(_write(tmp_path, d))


def test_arc_geometry_and_prescribed_support(tmp_path):
    d = _mutate(("beams", 0, "geometry"), {"arc": {"radius": 2.0, "angle": 0.5}, "elements": 6})
    d["beams"][0]["end"] = {"type": "prescribed", "displacement": [None, None, 0.001]}
    system, _, _ = build_system(load_config(_write(tmp_path, d)))
    assert [j.name for j in system.joints] == ["hub/beam", "support/beam/6"]
    assert system.joints[1].n_rows == 1


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *args], capture_output=True,
                          text=True, cwd=cwd or ROOT)


def test_cli_static_writes_json(tmp_path):
    out = tmp_path / "out.json"
    proc = _cli("static", str(ROOT / "config" / "table1_cantilever.yaml"), "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "tip displacement" in proc.stdout
    d = json.loads(out.read_text())
    b = d["beams"]["beam"]
    n = 20
    assert np.array(b["points"]).shape == (n + 1, 3)
    assert np.array(b["displacements"]).shape == (n + 1, 3)
    assert np.array(b["rotations"]).shape == (n + 1, 3)
    assert np.array(b["forces"]).shape == (n, 3)
    assert np.array(b["moments"]).shape == (n, 3)
    assert b["converged"] is True and b["iterations"] >= 1
    assert d["converged"] is True
    # Mattiasson (1981), P L^2 / EI = 1 (the file's 50 N on EI_flap = 50 N m^2, L = 1 m):
    # -u/L = 0.05643, w/L = 0.30172, tip rotation 0.46135 rad; the 20-element
    # mesh within 0.5 % of each (observed -0.15 %, -0.05 %, +0.01 %)
    tip = np.array(b["points"])[-1]
    assert 1.0 - tip[0] == pytest.approx(0.05643, rel=5e-3)
    assert tip[2] == pytest.approx(0.30172, rel=5e-3) and abs(tip[1]) < 1e-12
    assert -np.array(b["rotations"])[-1][1] == pytest.approx(0.46135, rel=5e-3)
    assert "hub/beam" in d["joints"]


def test_cli_bad_config_exits_2_with_one_line(tmp_path):
    p = _write(tmp_path, _mutate(("beams", 0, "section", "EA"), -1.0))
    proc = _cli("static", str(p))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "beams[0].section.EA" in lines[0] and str(p) in lines[0]


def test_cli_bad_arguments_exit_2():
    proc = _cli("static")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    proc = _cli("frobnicate")
    assert proc.returncode == 2


def test_docs_config_md_is_current():
    """docs/config.md is generated from the schema; regenerate with
    `python tools/gen_config_docs.py` when this fails."""
    assert (ROOT / "docs" / "config.md").read_text() == config_reference()


def test_shipped_configs_are_valid():
    for p in sorted((ROOT / "config").glob("*.yaml")):
        if p.name == "rotor_node.yaml":
            continue
        build_system(load_config(p))


def test_shipped_scenarios_are_valid():
    """config/scenarios/*.yaml are written for config/bo105_bmr.yaml."""
    from bearingless_ros.configuration.scenario import load_scenario
    system, _, _ = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    scenarios = sorted((ROOT / "config" / "scenarios").glob("*.yaml"))
    assert scenarios
    for p in scenarios:
        sc = load_scenario(p, system)
        assert sc.duration and len(sc.loads) >= 1


# --------------------------------------------------------------------- files (issue 14)
def _err(path, where=None) -> str:
    with pytest.raises(ConfigError) as info:
        build_system(load_config(path))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(where or path))
    return msg


def test_duplicate_yaml_keys_are_an_error(tmp_path):
    """YAML keys are unique; PyYAML alone would keep the last one silently."""
    p = _write(tmp_path, yaml.safe_dump(GOOD) + "name: again\n")
    assert "duplicate key 'name'" in _err(p)
    # merge keys (<<) are not duplicates: explicit keys override the merged ones
    ok = _write(tmp_path, """
name: t
beams:
  - {name: a, geometry: {keypoints: [[0, 0, 0], [1, 0, 0]]}, start: clamped,
     section: &s {EA: 1.0e6, GJ: 10.0, EI_flap: 2.0, EI_lag: 20.0}}
  - {name: b, geometry: {keypoints: [[0, 1, 0], [1, 1, 0]]}, start: clamped,
     section: {<<: *s, EI_flap: 3.0}}
""", "merge.yaml")
    sec = load_config(ok).data["beams"][1]["section"]
    assert sec["EI_flap"] == 3.0 and sec["EA"] == 1.0e6


def test_files_that_are_too_big_or_not_files_or_not_text(tmp_path):
    big = _write(tmp_path, yaml.safe_dump(GOOD) + "# " + "x" * (1 << 20) + "\n", "big.yaml")
    assert "at most 1048576 bytes" in _err(big)
    assert "not a regular file" in _err(tmp_path)
    assert "not a regular file" in _err("/dev/zero")
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(yaml.safe_dump(GOOD).encode() + b"description: \xff\xfe\n")
    assert "not UTF-8 text (line" in _err(bad)
    day = _write(tmp_path, yaml.safe_dump(GOOD) + "description: 2024-13-45\n", "day.yaml")
    assert "invalid YAML value" in _err(day)


def test_alias_bombs_recursive_aliases_and_deep_nesting(tmp_path):
    lines = ["a0: &a0 [0.0, 0.0, 0.0]"] + [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]"
                                            for k in range(1, 8)]
    bomb = _write(tmp_path, "\n".join(lines).replace("a7: &a7", "description: &a7") + "\n"
                  + yaml.safe_dump(GOOD), "bomb.yaml")
    assert "more than 500000 values" in _err(bomb)
    rec = _write(tmp_path, "rotor: &r {gravity: *r}\n" + yaml.safe_dump({k: v for k, v in GOOD.items()}),
                 "rec.yaml")
    assert "recursive" in _err(rec)
    deep = _write(tmp_path, yaml.safe_dump(GOOD) + "description: " + "[" * 70 + "]" * 70 + "\n", "deep.yaml")
    assert "nested more than 64 levels" in _err(deep)


def test_extends_chains_are_bounded(tmp_path):
    _write(tmp_path, GOOD, "base.yaml")
    for k in range(40):
        _write(tmp_path, f"extends: {'base' if k == 0 else f'c{k - 1}'}.yaml\n", f"c{k}.yaml")
    assert load_config(tmp_path / "c20.yaml").name == "t"              # 22 files: fine
    # the file whose `extends` would be the 33rd is named
    assert "more than 32 files in the extends chain" in _err(tmp_path / "c39.yaml", tmp_path / "c8.yaml")
    _write(tmp_path, "extends: /dev/zero\n", "z.yaml")
    assert _err(tmp_path / "z.yaml") == f"{tmp_path / 'z.yaml'}: extends: cannot read /dev/zero (not a regular file)"


def _bad(**changes):
    """GOOD with some of its beam's section values replaced."""
    import copy
    d = copy.deepcopy(GOOD)
    d["beams"][0]["section"].update(changes)
    return d


def test_extends_errors_name_the_file_that_wrote_the_value(tmp_path):
    """With `extends`, a validation error names the file of the chain in
    which the offending value (or unknown field) is written, and, for a
    parent, the file that extends it (and the top file of a longer chain)."""
    base, child = tmp_path / "base.yaml", tmp_path / "child.yaml"
    _write(tmp_path, "extends: base.yaml\nname: child\n", "child.yaml")
    _write(tmp_path, _bad(EI_flap=-5), "base.yaml")
    assert _err(child, base) == (f"{base} (extended by {child}): beams[0].section.EI_flap: "
                                 "must be >= 1e-12, <= 1e+18 N m^2, got -5")
    _write(tmp_path, _bad(EX=1.0), "base.yaml")
    assert _err(child, base).startswith(f"{base} (extended by {child}): beams[0].section.EX: unknown field")
    # merged mappings: the file that wrote the offending leaf is named
    _write(tmp_path, {**GOOD, "solver": {"tolerance": 0.5}}, "base.yaml")
    _write(tmp_path, "extends: base.yaml\nsolver: {max_iterations: 20}\n", "child.yaml")
    assert _err(child, base).startswith(f"{base} (extended by {child}): solver.tolerance: must be")
    _write(tmp_path, {**GOOD, "solver": {"tolerance": 1e-8}}, "base.yaml")
    _write(tmp_path, "extends: base.yaml\nsolver: {max_iterations: 0}\n", "child.yaml")
    assert _err(child).startswith(f"{child}: solver.max_iterations: must be >= 1")
    # a three-file chain: the nearest child and the top file are named
    top = tmp_path / "top.yaml"
    _write(tmp_path, "extends: child.yaml\nname: top\n", "top.yaml")
    _write(tmp_path, "extends: base.yaml\nrotor: {blades: 2}\n", "child.yaml")
    _write(tmp_path, _bad(GJ=-1), "base.yaml")
    assert _err(top, base).startswith(f"{base} (extended by {child}, in the extends chain of {top}): "
                                      "beams[0].section.GJ: must be")
    _write(tmp_path, "extends: base.yaml\nrotor: {blades: 17}\n", "child.yaml")
    _write(tmp_path, GOOD, "base.yaml")
    assert _err(top, child).startswith(f"{child} (extended by {top}): rotor.blades: must be")
    # a required field that no file gives: the top file
    _write(tmp_path, {"name": "no beams"}, "base.yaml")
    _write(tmp_path, "extends: base.yaml\n", "child.yaml")
    assert _err(top) == f"{top}: beams: required field is missing"
    # errors found while building the system are placed the same way
    d = _bad()
    d["beams"][0]["point_loads"][0]["at"] = 99
    _write(tmp_path, d, "base.yaml")
    assert _err(top, base).startswith(f"{base} (extended by {child}, in the extends chain of {top}): "
                                      "beams[0].point_loads[0].at: beam 'beam' has points 0..8, got 99")
    _write(tmp_path, GOOD, "base.yaml")
    _write(tmp_path, "extends: child.yaml\ndampers: [{name: d, point_a: {beam: rotor, at: end}, "
                     "hub_point: [1, 1, 0], damping: 1.0}]\n", "top.yaml")
    assert _err(top).startswith(f"{top}: dampers[0].point_a.beam: unknown beam 'rotor'")
    # a parent that is not valid YAML
    _write(tmp_path, "name: a\nbeams: [\n", "base.yaml")
    assert _err(child, base).startswith(f"{base} (extended by {child}): invalid YAML")


def test_extends_errors_name_the_file_as_reached(tmp_path):
    """A parent is shown by the path it is reached by (relative paths stay
    relative), as the command line shows the file it was given."""
    sub = tmp_path / "sub"
    sub.mkdir()
    _write(sub, _bad(EI_flap=-5), "neg.yaml")
    _write(tmp_path, "extends: sub/neg.yaml\n", "m.yaml")
    proc = _cli("static", "m.yaml", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.strip() == (
        "bearingless-rotor: config error: sub/neg.yaml (extended by m.yaml): beams[0].section.EI_flap: "
        "must be >= 1e-12, <= 1e+18 N m^2, got -5"), proc.stderr


def test_extends_that_cannot_be_read_names_the_extends_field(tmp_path):
    """A parent that is missing or not a file is an error of the `extends`
    field that names it, in the file that has that field."""
    m, mid = tmp_path / "m.yaml", tmp_path / "mid.yaml"
    _write(tmp_path, "extends: nope.yaml\nname: x\n", "m.yaml")
    assert _err(m) == f"{m}: extends: cannot read nope.yaml (no such file)"
    (tmp_path / "sub").mkdir()
    _write(tmp_path, f"extends: {tmp_path / 'sub'}\n", "m.yaml")
    assert _err(m) == f"{m}: extends: cannot read {tmp_path / 'sub'} (not a regular file)"
    _write(tmp_path, "extends: sub\n", "m.yaml")
    assert _err(m) == f"{m}: extends: cannot read sub (not a regular file)"
    _write(tmp_path, "extends: mid.yaml\n", "m.yaml")
    _write(tmp_path, "extends: gone/nope.yaml\n", "mid.yaml")
    assert _err(m, mid) == f"{mid} (extended by {m}): extends: cannot read gone/nope.yaml (no such file)"
    # the file given on the command line itself: as before
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read file \(No such file"):
        load_config(tmp_path / "nope.yaml")


def test_model_element_total_is_bounded(tmp_path):
    beams = [{**GOOD["beams"][0], "name": f"b{k}", "geometry": {"keypoints": [[0, k, 0], [1, k, 0]],
                                                              "elements": 9000}} for k in range(3)]
    assert "27000 elements in all; a model may have at most 20000" in _err(_write(tmp_path, {**GOOD, "beams": beams}))


def test_damping_and_dampers_build_into_the_system(tmp_path):
    """`damping` (scalar and 6-vector) reaches every element; a linear and an
    elastomeric damper get K and c = eta K' / (2 pi f_ref) (hand value)."""
    import copy
    d = copy.deepcopy(GOOD)
    d["beams"][0]["damping"] = 0.002
    d["dampers"] = [
        {"name": "lin", "point_a": {"beam": "beam", "at": "end"}, "hub_point": [1.0, 0.5, 0.0],
         "stiffness": 100.0, "damping": 3.0},
        {"name": "elast", "point_a": {"beam": "beam", "s": 0.5}, "point_b": {"beam": "beam", "at": "end"},
         "elastomeric": {"storage_stiffness": 2e4, "loss_factor": 0.4, "reference_frequency": 5.0}},
    ]
    sys_, _, _ = build_system(load_config(_write(tmp_path, d)))
    assert np.all(sys_.damping == 0.002) and sys_.damping.shape == (8, 6)
    lin, el = sys_.dampers
    assert (lin.stiffness, lin.damping, lin.b) == (100.0, 3.0, None)
    assert el.b.point == 8 and el.a.point == 4
    assert el.stiffness == 2e4 and abs(el.damping - 0.4 * 2e4 / (2 * np.pi * 5.0)) < 1e-12
    d["beams"][0]["damping"] = [0.0, 0.0, 0.0, 0.001, 0.002, 0.003]
    sys_, _, _ = build_system(load_config(_write(tmp_path, d)))
    assert np.array_equal(sys_.damping[3], [0.0, 0.0, 0.0, 0.001, 0.002, 0.003])


# every public name model_config defined before the configuration was split into reading, limits,
# model_schema, aero_schema and build (and the scenario data types moved to analyses.scenario)
_OLD_MODEL_CONFIG_NAMES = (
    "AERODYNAMICS", "AERO_BEAM", "AERO_STATION", "AIRFOIL", "AIRFOIL_TABLE", "ARC", "BEAM", "BOUNDARY", "CLEVIS",
    "ConfigError", "DAMPER", "DISTRIBUTED_LOAD", "ELASTOMER", "GEOMETRY", "HINGE", "JOINT", "MAX_ACCELERATION",
    "MAX_ANGLE", "MAX_ARC_ELEMENT_ANGLE", "MAX_ARC_TURNS", "MAX_BEAM_ELEMENTS", "MAX_BLADES", "MAX_DAMPER",
    "MAX_DEPTH", "MAX_EXTENDS", "MAX_FILE_BYTES", "MAX_LENGTH", "MAX_LOAD", "MAX_MASS", "MAX_MODEL_ELEMENTS",
    "MAX_SPRING", "MAX_STIFFNESS", "MAX_VALUES", "MIN_STIFFNESS", "MODEL_SCHEMA", "ModelConfig", "NAME",
    "PITCH_LINK", "POINT_LOAD", "POINT_REF", "PRESCRIBED", "ROTOR", "SECTION", "SECTION_STATION", "SNUBBER",
    "SOLVER", "SWASHPLATE", "build_beam", "build_system", "element_count", "load_config", "locate_error",
    "parse_yaml_file", "read_text", "read_yaml", "read_yaml_sourced", "resolve_point", "validate_model", "yaml_load",
)
_OLD_SCENARIO_NAMES = ("SCENARIO_SCHEMA", "Scenario", "LoadHistory", "HubMotion", "VectorSchedule", "load_scenario",
                       "scenario_from_data", "default_scenario")


def test_old_configuration_imports_keep_working():
    """``configuration.model_config`` and ``configuration.scenario`` still
    give every name they gave (the same objects as their new homes), and
    the package's API names are those objects."""
    import bearingless_ros
    from bearingless_ros.analyses import scenario as scenario_types
    from bearingless_ros.configuration import build, model_config, model_schema, reading, scenario, schema

    missing = [n for n in _OLD_MODEL_CONFIG_NAMES if not hasattr(model_config, n)]
    missing += [f"scenario.{n}" for n in _OLD_SCENARIO_NAMES if not hasattr(scenario, n)]
    assert not missing, missing
    assert model_config.build_system is build.build_system is bearingless_ros.build_system
    assert model_config.MODEL_SCHEMA is model_schema.MODEL_SCHEMA and model_config.read_yaml is reading.read_yaml
    assert model_config.ConfigError is schema.ConfigError is bearingless_ros.ConfigError
    assert model_config.load_config is bearingless_ros.load_config
    assert scenario.Scenario is scenario_types.Scenario and scenario.default_scenario is scenario_types.default_scenario
