"""Fuzzed model and scenario files (issue 14): bad input never gets past the validator.

Every shipped model file (``config/*.yaml``) and scenario file
(``config/scenarios/*.yaml``) is mutated into 2 100 cases with a fixed seed:
deleted fields and list items, swapped types, NaN / inf / huge / tiny /
negative numbers, wrong nesting, duplicated names and keys, unknown fields,
YAML syntax errors, bad bytes, 10 MB files, YAML alias bombs, deep nesting,
recursive aliases and every kind of broken or recursive ``extends`` chain.

Reference (the contract of docs/config.md and the CLI): each case either
loads as a valid model (scenario) or raises the project's ``ConfigError``
with a one-line message naming the file; nothing else may escape, within
5 s per case (machine shared with other jobs: the bound is generous, most
cases take a few ms).  A model (scenario) that validates must survive a
short solve: a static solve of at most 3 Newton iterations (two time steps
from its steady state) that either works or fails with the project's own
clean report (``report.converged`` False, ``IntegrationError``), never with
another exception.  A sample of the cases also goes through the real
command line in a subprocess: a config error must be exactly one
``config error:`` line on stderr with exit code 2, anything else no
traceback.
"""
from __future__ import annotations

import copy
import math
import os
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from bearingless_ros.analyses.dynamics import IntegrationError, Integrator, TimeOptions
from bearingless_ros.analyses.newton import NewtonOptions
from bearingless_ros.analyses.static import StaticOptions, solve_static
from bearingless_ros.configuration.model_config import build_system, load_config, yaml_load
from bearingless_ros.configuration.scenario import load_scenario
from bearingless_ros.configuration.schema import ConfigError
from bearingless_ros.mechanics.system import Inputs

from testkit import ROOT

SEED = 20240614
CASE_SECONDS = 5.0
CLI_SAMPLE = 12
MODELS = sorted(p.name for p in (ROOT / "config").glob("*.yaml") if p.name != "rotor_node.yaml")
SCENARIOS = sorted(p.name for p in (ROOT / "config" / "scenarios").glob("*.yaml"))
SCENARIO_MODEL = "bo105_bmr.yaml"          # the model the shipped scenarios are written for
QUICK_STATIC = StaticOptions(load_steps=1, max_cutbacks=0, newton=NewtonOptions(max_iterations=3))
QUICK_STEADY = StaticOptions(load_steps=2, max_cutbacks=2, newton=NewtonOptions(max_iterations=8))

WEIRD_VALUES = ["text", "", "x" * 300, 3, -7, 0, 2.5, True, False, None, [], {}, [1, 2, 3], {"a": 1},
                [[1.0, 2.0], [3.0]], "1e6", "inf", "nan", "rigid", [None, None, None], "start", "end",
                2 ** 70, -(2 ** 70), 10 ** 400, "ü∂ß", [["a"]], {"beam": "blade"}]
BAD_NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, -1e-308, 0.0, -0.0, -1.0, 1e30, 1e-30,
               10 ** 30, -(10 ** 30), 2 ** 63, 1e15, -1e15, 4e9]


# --------------------------------------------------------------------- case generation
def _nodes(node, path=()):
    """Every (path, value) of a parsed YAML tree, the root excluded."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield path + (k,), v
            yield from _nodes(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield path + (i,), v
            yield from _nodes(v, path + (i,))


def _parent(tree, path):
    node = tree
    for k in path[:-1]:
        node = node[k]
    return node


def _set(tree, path, value):
    _parent(tree, path)[path[-1]] = value


def _mutate_tree(tree, rng: random.Random) -> str:
    """One random structural mutation of ``tree`` in place; returns its name."""
    nodes = list(_nodes(tree))
    if not nodes:
        return "nothing"
    path, value = rng.choice(nodes)
    op = rng.choice(["delete", "delete", "type", "type", "number", "number", "number", "nest", "unwrap",
                     "duplicate", "unknown", "swap", "string"])
    if op == "number":
        numeric = [(p, v) for p, v in nodes if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if numeric:
            path, value = rng.choice(numeric)
            choice = rng.choice(BAD_NUMBERS + ["neg", "scale_up", "scale_down", "int_float"])
            if choice == "neg":
                new = -value
            elif choice == "scale_up":
                new = value * 10.0 ** rng.randint(3, 300)
            elif choice == "scale_down":
                new = value * 10.0 ** -rng.randint(3, 300)
            elif choice == "int_float":
                new = float(value) + 0.5
            else:
                new = choice
            _set(tree, path, new)
            return f"number {path}: {new!r}"
        op = "type"
    parent = _parent(tree, path)
    key = path[-1]
    if op == "delete":
        del parent[key]
    elif op == "type":
        parent[key] = copy.deepcopy(rng.choice(WEIRD_VALUES))
    elif op == "nest":
        parent[key] = rng.choice([[value], {"value": value}, [[value]], {key if isinstance(key, str) else "x": value}])
    elif op == "unwrap":
        if isinstance(value, list) and value:
            parent[key] = value[0]
        elif isinstance(value, dict) and value:
            parent[key] = next(iter(value.values()))
        else:
            parent[key] = None
    elif op == "duplicate":
        if isinstance(value, list) and value:
            value.append(copy.deepcopy(rng.choice(value)))
        elif isinstance(parent, list):
            parent.append(copy.deepcopy(value))
        elif isinstance(parent, dict):
            other = rng.choice(list(parent))
            parent[other] = copy.deepcopy(value)
    elif op == "unknown":
        target = value if isinstance(value, dict) else parent
        if isinstance(target, dict):
            target[rng.choice(["colour", "EI", "Name", "beams", "elements", "extends"])] = rng.choice(WEIRD_VALUES)
        else:
            target.append(rng.choice(WEIRD_VALUES))
    elif op == "swap":
        sib = list(parent) if isinstance(parent, dict) else list(range(len(parent)))
        other = rng.choice(sib)
        parent[key], parent[other] = parent[other], parent[key]
    elif op == "string":
        parent[key] = rng.choice(["", " ", "blade blade", "0abc", "a/b", "x" * 100000, "\u0000", "é", "beam\n",
                                  "flexbeam_1", "blade", "torque_tube", "end", "start", "clamped"])
    return f"{op} {path}"


_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _dump(tree) -> bytes:
    return yaml.dump(tree, Dumper=_DUMPER, sort_keys=False, allow_unicode=True, width=200).encode()


def _mutate_text(text: bytes, rng: random.Random) -> tuple[bytes, str]:
    """A syntax-level mutation of YAML text."""
    op = rng.choice(["insert", "insert", "delete", "truncate", "tab", "dup_line", "swap_lines", "bytes",
                     "bom", "documents", "indent", "dup_key"])
    n = len(text)
    i = rng.randrange(max(1, n))
    lines = text.split(b"\n")
    if op == "insert":
        return text[:i] + rng.choice([b":", b"[", b"]", b"{", b"}", b"&", b"*", b"!", b"|", b">", b"'", b'"', b"%",
                                      b"@", b"\t", b"- ", b": :", b"? ", b"*x", b"&x", b"!!python/object:os.system",
                                      b"!!binary", b"\n", b"#"]) + text[i:], op
    if op == "delete":
        return text[:i] + text[i + rng.randint(1, 5):], op
    if op == "truncate":
        return text[:i], op
    if op == "tab":
        k = rng.randrange(len(lines))
        lines[k] = b"\t" + lines[k].lstrip(b" ")
        return b"\n".join(lines), op
    if op == "dup_line":
        k = rng.randrange(len(lines))
        lines.insert(k, lines[k])
        return b"\n".join(lines), op
    if op == "swap_lines":
        a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[a], lines[b] = lines[b], lines[a]
        return b"\n".join(lines), op
    if op == "bytes":
        junk = rng.choice([b"\x00", b"\xff\xfe", b"\x80\x81", b"\xc3\x28", b"\x1b[31m", b"\r", b"\x0b"])
        return text[:i] + junk + text[i:], op
    if op == "bom":
        return b"\xef\xbb\xbf" + text, op
    if op == "documents":
        return text + b"\n---\n" + text, op
    if op == "indent":
        k = rng.randrange(len(lines))
        lines[k] = b" " * rng.randint(1, 7) + lines[k]
        return b"\n".join(lines), op
    # dup_key: a top-level key written twice
    keys = [ln for ln in lines if ln[:1].isalpha() and b":" in ln]
    if keys:
        return text + b"\n" + rng.choice(keys) + b"\n", op
    return text + b"\nname: again\n", op


def _big(kind: str, base: bytes) -> bytes:
    """About 10 MB of some kind of file."""
    size = 10 * 1024 * 1024
    if kind == "comment":
        return base + b"\n# " + b"x" * size + b"\n"
    if kind == "description":
        return base + b"\ndescription: '" + b"y" * size + b"'\n"
    if kind == "keypoints":
        pts = b"[1.0, 0.0, 0.0], " * (size // 17) + b"[2.0, 0.0, 0.0]"
        return (b"name: big\nbeams:\n  - name: b\n    geometry: {keypoints: [" + pts
                + b"], elements: 1}\n    section: {EA: 1.0, GJ: 1.0, EI_flap: 1.0, EI_lag: 1.0}\n"
                  b"    start: clamped\n")
    if kind == "beams":
        one = (b"  - {name: b%d, geometry: {keypoints: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], elements: 10000}, "
               b"section: {EA: 1.0, GJ: 1.0, EI_flap: 1.0, EI_lag: 1.0}, start: clamped}\n")
        return b"name: many\nbeams:\n" + b"".join(one % k for k in range(size // len(one)))
    if kind == "binary":
        return random.Random(1).randbytes(size)
    raise ValueError(kind)


def _laughs(prefix: bytes, levels: int = 9) -> bytes:
    """A YAML flow list whose last item expands to 10**(levels-1) vectors:
    each level is a list of ten aliases of the one before (billion laughs)."""
    items = [b"&%s0 [1.0, 0.0, 0.0]" % prefix]
    for k in range(1, levels):
        items.append(b"&%s%d [" % (prefix, k) + b", ".join([b"*%s%d" % (prefix, k - 1)] * 10) + b"]")
    return b"[" + b", ".join(items) + b"]"


def _without_description(base: bytes) -> bytes:
    return b"\n".join(ln for ln in base.split(b"\n") if not ln.startswith(b"description:"))


def _bomb(kind: str, base: bytes) -> bytes:
    """Files whose parsed structure is small but expands enormously (or
    without end) when walked: alias bombs in a text field and in a list of
    vectors, a self-containing list and mapping, very deep nesting."""
    if kind == "laughs":
        return _without_description(base) + b"\ndescription: " + _laughs(b"a") + b"\n"
    if kind == "laughs_keypoints":
        return base.replace(b"keypoints: [", b"keypoints: [" + _laughs(b"k")[1:-1] + b", ", 1)
    if kind == "deep":
        return _without_description(base) + b"\ndescription: " + b"[" * 100000 + b"]" * 100000 + b"\n"
    if kind == "deep_map":
        return base + b"\nrotor: " + b"{a: " * 20000 + b"1" + b"}" * 20000 + b"\n"
    if kind == "recursive":
        return _without_description(base) + b"\ndescription: &loop [1, *loop]\n"
    if kind == "recursive_map":
        return base.replace(b"geometry: {", b"geometry: &g {extra: *g, ", 1)
    if kind == "wide":             # 200 000 uses of one valid distributed load: under 1 MiB of text
        return base.replace(b"    point_loads:", b"    distributed_loads: [&d {force: [0.0, 0.0, 1.0]}, "
                            + b"*d, " * 200000 + b"*d]\n    point_loads:", 1)
    raise ValueError(kind)


def _extends_case(rng: random.Random, base_name: str, base: bytes) -> tuple[dict, str, str]:
    """Files and the main file of a broken or recursive ``extends`` chain."""
    kind = rng.choice(["self", "cycle2", "cycle3", "chain", "missing", "directory", "dev_null", "binary",
                       "not_string", "big", "absolute_self", "list", "mapping", "empty_file", "scalar_file",
                       "deep_chain_valid"])
    files: dict[str, bytes] = {}
    body = base.replace(b"extends:", b"# extends:")
    if kind == "self":
        files["m.yaml"] = b"extends: m.yaml\n" + body
    elif kind == "absolute_self":
        files["m.yaml"] = b"extends: ./sub/../m.yaml\n" + body
        files["sub/.keep"] = b""
    elif kind == "cycle2":
        files["m.yaml"] = b"extends: n.yaml\n" + body
        files["n.yaml"] = b"extends: m.yaml\nname: n\n"
    elif kind == "cycle3":
        files["m.yaml"] = b"extends: n.yaml\n" + body
        files["n.yaml"] = b"extends: o.yaml\n"
        files["o.yaml"] = b"extends: m.yaml\n"
    elif kind in ("chain", "deep_chain_valid"):
        depth = rng.choice([50, 200, 2000]) if kind == "chain" else rng.choice([3, 20])
        for k in range(depth):
            files[f"c{k}.yaml"] = b"extends: c%d.yaml\n" % (k + 1)
        files[f"c{depth}.yaml"] = b"extends: m.yaml\n" if kind == "chain" else body
        files["m.yaml"] = (b"extends: c0.yaml\n" + body) if kind == "chain" else b"extends: c0.yaml\nname: deep\n"
    elif kind == "missing":
        files["m.yaml"] = b"extends: nowhere/none.yaml\n" + body
    elif kind == "directory":
        files["m.yaml"] = b"extends: sub\n" + body
        files["sub/.keep"] = b""
    elif kind == "dev_null":
        files["m.yaml"] = rng.choice([b"extends: /dev/null\n", b"extends: /dev/zero\n", b"extends: /proc/self/fd\n"]) + body
    elif kind == "binary":
        files["m.yaml"] = b"extends: b.bin\n" + body
        files["b.bin"] = rng.randbytes(4096)
    elif kind == "not_string":
        files["m.yaml"] = rng.choice([b"extends: 5\n", b"extends: [a.yaml]\n", b"extends: null\n", b"extends: {}\n",
                                      b"extends: true\n", b"extends: ''\n"]) + body
    elif kind == "big":
        files["m.yaml"] = b"extends: big.yaml\n" + body
        files["big.yaml"] = _big("comment", b"name: big")
    elif kind == "list":
        files["m.yaml"] = b"extends: l.yaml\n" + body
        files["l.yaml"] = b"- 1\n- 2\n"
    elif kind == "mapping":
        files["m.yaml"] = b"extends: l.yaml\n" + body
        files["l.yaml"] = b"beams: {a: 1}\n"
    elif kind == "empty_file":
        files["m.yaml"] = b"extends: e.yaml\n" + body
        files["e.yaml"] = b""
    else:
        files["m.yaml"] = b"extends: s.yaml\n" + body
        files["s.yaml"] = b"just a string\n"
    return files, "m.yaml", f"extends {kind}"


def _cases():
    """The fixed list of cases: (kind, base, files {name: bytes}, main, what)."""
    rng = random.Random(SEED)
    texts = {name: (ROOT / "config" / name).read_bytes() for name in MODELS}
    scen = {name: (ROOT / "config" / "scenarios" / name).read_bytes() for name in SCENARIOS}
    bases = [("model", n, t) for n, t in texts.items()] + [("scenario", n, t) for n, t in scen.items()]
    trees = {n: yaml_load(t.decode()) for _, n, t in bases}
    cases = []
    plan = ([("tree", 1460), ("text", 400), ("extends", 160)]
            + [("big:" + k, 2) for k in ("comment", "description", "keypoints", "beams", "binary")]
            + [("bomb:" + k, 10) for k in ("laughs", "laughs_keypoints", "deep", "deep_map", "recursive",
                                          "recursive_map")] + [("bomb:wide", 4)])
    for what, count in plan:
        for _ in range(count):
            kind, name, text = rng.choice(bases)
            if what == "tree":
                tree = copy.deepcopy(trees[name])
                ops = [_mutate_tree(tree, rng) for _ in range(rng.choice([1, 1, 1, 2, 3]))]
                cases.append((kind, name, {name: _dump(tree)}, name, "; ".join(ops)))
            elif what == "text":
                new, op = _mutate_text(text, rng)
                cases.append((kind, name, {name: new}, name, op))
            elif what == "extends":
                files, main, op = _extends_case(rng, name, text)
                cases.append((kind, name, files, main, op))
            elif what.startswith("big:"):
                kind, name = "model", "table1_cantilever.yaml"
                cases.append((kind, name, {name: _big(what[4:], texts[name])}, name, what))
            else:
                needle = {"laughs_keypoints": b"keypoints: [", "recursive_map": b"geometry: {",
                          "wide": b"point_loads:"}.get(what[5:], b"")
                kind, name = "model", rng.choice([m for m in MODELS if needle in texts[m]])
                cases.append((kind, name, {name: _bomb(what[5:], texts[name])}, name, what))
    return cases


# --------------------------------------------------------------------- running a case
def _write(folder: Path, files: dict) -> None:
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for name in MODELS:                                    # what `extends` in the shipped files refers to
        shutil.copy(ROOT / "config" / name, folder / name)
    for name, data in files.items():
        p = folder / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)


class _Scenario:
    """The model the scenarios are written for, built and solved once."""
    system = None


def _scenario_system():
    if _Scenario.system is None:
        system, _, options = build_system(load_config(ROOT / "config" / SCENARIO_MODEL))
        _Scenario.system = system
    return _Scenario.system


def _run_case(kind: str, path: Path) -> tuple[str, str, float]:
    """Validate (and, if valid, briefly solve) one case in-process.
    Returns ``("error", message, seconds)`` for a ConfigError, ``("valid",
    summary, seconds)`` otherwise (seconds: loading, validation and building);
    anything else propagates (a test failure)."""
    t0 = time.perf_counter()
    if kind == "model":
        try:
            cfg = load_config(path)
            system, inputs, _ = build_system(cfg)
        except ConfigError as exc:
            return "error", str(exc), time.perf_counter() - t0
        seconds = time.perf_counter() - t0
        sol = solve_static(system, inputs, QUICK_STATIC)
        return "valid", sol.report.summary(), seconds
    system = _scenario_system()
    try:
        scenario = load_scenario(path, system)
    except ConfigError as exc:
        return "error", str(exc), time.perf_counter() - t0
    seconds = time.perf_counter() - t0
    for t in (0.0, 1e-3, 0.05, 1.0, 1e3):
        inp = scenario.inputs_at(t)
        assert math.isfinite(inp.rotor_speed)
        for ld in scenario.loads_at(t):
            assert np.all(np.isfinite(ld.force)) and np.all(np.isfinite(ld.moment))
    model_loads = list(system.point_loads)
    try:
        integ = Integrator.from_steady(system, scenario.inputs_at(0.0), scenario.loads_at(0.0),
                                       TimeOptions(max_cutbacks=1), QUICK_STEADY)
        dt = 3.92e-4
        for k in (1, 2):
            integ.step(dt, scenario.inputs_at(k * dt), scenario.loads_at(k * dt))
        return "valid", f"t = {integ.t:g} s", seconds
    except IntegrationError as exc:
        return "valid", f"clean solver failure: {exc}", seconds
    finally:
        system.set_point_loads(model_loads)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Every case run in-process: list of (case, outcome, message, seconds)."""
    root = tmp_path_factory.mktemp("fuzz")
    # compile (or load) the kernels once, outside the timed cases
    _write(root / "warm", {})
    assert _run_case("model", root / "warm" / SCENARIO_MODEL)[0] == "valid"
    _write(root / "warm", {n: (ROOT / "config" / "scenarios" / n).read_bytes() for n in SCENARIOS})
    assert _run_case("scenario", root / "warm" / SCENARIOS[0])[0] == "valid"
    out = []
    for n, case in enumerate(_cases()):
        kind, base, files, main, what = case
        folder = root / f"case{n % 8}"
        _write(folder, files)
        t0 = time.perf_counter()
        try:
            outcome, msg, seconds = _run_case(kind, folder / main)
        except Exception as exc:       # noqa: BLE001 - the test's whole point
            outcome, msg, seconds = "CRASH", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
        out.append((n, case, outcome, msg, seconds))
    return out


@pytest.mark.slow
def test_every_fuzzed_file_is_a_valid_model_or_one_config_error(outcomes):
    assert len(outcomes) >= 2000
    crashes = [(n, c[1], c[4], msg[:300]) for n, c, o, msg, _ in outcomes if o == "CRASH"]
    assert not crashes, f"{len(crashes)} cases escaped the validator:\n" + "\n".join(map(str, crashes[:40]))
    slow = [(n, c[1], c[4], round(s, 2)) for n, c, _, _, s in outcomes if s > CASE_SECONDS]
    assert not slow, f"cases over {CASE_SECONDS} s: {slow}"
    errors = [(c, msg) for _, c, o, msg, _ in outcomes if o == "error"]
    for c, msg in errors:
        assert "\n" not in msg, msg
        assert len(msg) < 2000, msg[:200]
        assert "Traceback" not in msg
    # both outcomes are well represented (the fuzzer is not all noise or all no-ops)
    n_valid = sum(o == "valid" for _, _, o, _, _ in outcomes)
    assert 0.1 * len(outcomes) < n_valid < 0.9 * len(outcomes), n_valid


@pytest.mark.slow
def test_a_sample_through_the_command_line(outcomes, tmp_path):
    """The real CLI (subprocess) on a fixed sample: config errors as one
    `config error:` line and exit 2, valid models (quick to solve: the
    small ones) without a traceback and exit 0 or 1."""
    rng = random.Random(SEED + 1)
    errors = [x for x in outcomes if x[2] == "error"]
    valid = [x for x in outcomes if x[2] == "valid" and x[1][0] == "model" and x[1][1] == "table1_cantilever.yaml"]
    sample = rng.sample(errors, min(len(errors), CLI_SAMPLE - 3)) + rng.sample(valid, min(len(valid), 3))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(ROOT)
    for n, (kind, base, files, main, what), outcome, msg, _ in sample:
        folder = tmp_path / f"cli{n}"
        _write(folder, files)
        if kind == "model":
            cmd = [sys.executable, "-m", "bearingless_ros", "static", str(folder / main)]
        else:
            cmd = [sys.executable, "-m", "bearingless_ros", "simulate", str(folder / SCENARIO_MODEL), "--scenario",
                   str(folder / main), "--dt", "3.92e-4", "--duration", "7.84e-4"]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
        assert "Traceback" not in run.stderr, (what, run.stderr[-2000:])
        if outcome == "error":
            lines = [ln for ln in run.stderr.splitlines() if ln.strip()]
            assert run.returncode == 2, (what, run.returncode, run.stderr[-500:])
            assert len(lines) == 1 and "config error:" in lines[0], (what, run.stderr[-500:])
        else:
            assert run.returncode in (0, 1), (what, run.returncode, run.stderr[-500:])
