"""The rotor package (``bearingless_ros.rotor``): the blade's public
run/save/restore/withdraw surface that the recovery policy is built on, and
the package's boundaries (the former module paths, no private access to a
blade from outside ``rotor/blade.py``)."""
from __future__ import annotations

import ast
import importlib
import sys

import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.system import Inputs
from bearingless_ros.rotor import Blade

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
PKG = ROOT / "bearingless_ros"
DT = 1e-3


def _blade() -> Blade:
    """Blade 0 of the small rotor in its steady state at 20 rad/s."""
    system, _, so = build_system(load_config(SMALL))
    b = Blade(0, 0.0, system)
    b.integrator = Integrator.from_steady(system, Inputs(rotor_speed=20.0), b.loads, TimeOptions(rho_inf=0.5), so)
    return b


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    # within the Newton tolerance: a restored integrator may keep another Newton matrix
    return np.abs(a - b).max() < 1e-9 * max(1.0, np.abs(b).max())


def test_blade_restore_undoes_a_run_and_its_bookkeeping():
    """``save`` with a tip load pending, ``run`` 5 steps (the load applied,
    status counted), ``restore``: the time, pending load and counts are
    those saved, and the next 5 steps match a twin blade that never ran the
    undone ones (reference: the twin, within the Newton tolerance).  Fails
    if ``restore`` leaves the run's pending set or status in place."""
    b, twin = _blade(), _blade()
    speeds = np.full(5, 20.0)
    for x in (b, twin):
        x.set_input_load(("blade", 6, True), (0.0, 0.0, 50.0, 0.0, 0.0, 0.0))
    saved = b.save()
    assert b.run(5, speeds, DT) == 5
    assert b.pending_loads == 0 and b.status.applied_inputs == 1 and b.status.steps == 5
    b.restore(saved)
    assert b.integrator.t == 0.0 and b.pending_loads == 1 and b.has_pending
    assert b.status.applied_inputs == 0 and b.status.steps == 0
    assert b.run(5, speeds, DT) == 5 and twin.run(5, speeds, DT) == 5
    assert b.integrator.t == twin.integrator.t and _close(b.integrator.x, twin.integrator.x)
    assert b.status.applied_inputs == twin.status.applied_inputs == 1


def test_withdrawn_inputs_put_back_or_counted():
    """``withdraw_pending`` takes a new load (replacing an applied one) and
    new airloads out: the applied load is back in effect, nothing pending;
    ``put_back`` restores the new ones, pending as before; after a second
    withdrawal ``count_withdrawn`` counts both as ``diverged`` (one of them
    an airload).  Reference: the values set, by hand."""
    b = _blade()
    key = ("blade", 6, True)
    b.set_input_load(key, (0.0, 0.0, 10.0, 0.0, 0.0, 0.0))
    assert b.run(1, np.full(1, 20.0), DT) == 1                 # 10 N applied
    b.set_input_load(key, (0.0, 0.0, 30.0, 0.0, 0.0, 0.0))
    from bearingless_ros.rotor.inputs import AirloadDistribution
    n = b.system.layout("blade").beam.n_elements
    dist = AirloadDistribution("rotor_hub", np.array([0.0, 1.0]), np.zeros((2, 3)), np.zeros((2, 3)),
                               np.ones((n, 6)))
    b.set_airloads("blade", dist)
    w = b.withdraw_pending()
    assert w.load_targets == [key] and w.airload_beams == ["blade"]
    assert b.input_loads[key].force[2] == 10.0 and b.airloads("blade") is None and not b.has_pending
    b.put_back(w)
    assert b.input_loads[key].force[2] == 30.0 and b.airloads("blade") is dist
    assert b.pending_loads == 1 and b.pending_airloads == 1
    b.count_withdrawn(b.withdraw_pending())
    st = b.status
    assert st.rejected_by_reason == {"diverged": 2} and st.rejected_airloads == {"diverged": 1}
    assert st.rejected_inputs == 2 and b.input_loads[key].force[2] == 10.0


def _imports(path) -> list[str]:
    """The absolute module names a file imports (relative ones resolved)."""
    rel = path.relative_to(ROOT).with_suffix("")
    package = list(rel.parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out += [mod] + [f"{mod}.{a.name}" for a in node.names]
    return out


def test_nothing_imports_the_former_module_paths():
    """The package, tests, benchmarks and tools import the rotor from
    ``bearingless_ros.rotor``; ``bearingless_ros.runtime`` and
    ``bearingless_ros.blades`` are left to outside callers (they warn)."""
    old = {"bearingless_ros.runtime", "bearingless_ros.blades"}
    files = [p for d in ("bearingless_ros", "test", "bench", "tools") for p in (ROOT / d).rglob("*.py")]
    shims = {PKG / "runtime.py", PKG / "blades.py"}
    found = [(str(p.relative_to(ROOT)), m) for p in files if p not in shims for m in _imports(p) if m in old]
    assert not found, found


@pytest.mark.parametrize("old, new, names", [
    ("bearingless_ros.runtime", "bearingless_ros.rotor",
     ["RotorRuntime", "Blade", "Snapshot", "SpeedRamp", "PitchRamp", "RuntimeStatus", "InputError", "parse_target",
      "HubMotionState", "blade_prefix", "REJECT_REASONS", "AirloadDistribution", "AIRLOAD_HUB_FRAME",
      "DamperState", "SHAFT_FRAME"]),
    ("bearingless_ros.blades", "bearingless_ros.rotor.arrangement",
     ["blade_azimuth", "blade_prefix", "split_blade", "azimuth_matrix", "azimuth_quaternion", "BLADE_SEGMENT"]),
])
def test_former_module_paths_still_work_and_warn(old, new, names):
    """Importing a former path gives the same objects as the new home, with
    one DeprecationWarning naming the new home."""
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        mod = importlib.import_module(old)
    home = importlib.import_module(new)
    assert sorted(mod.__all__) == sorted(names)
    for name in names:
        assert getattr(mod, name) is getattr(home, name), name


def _private_names(tree: ast.Module) -> set[str]:
    """The private attributes and methods of class ``Blade`` (``self._x``, ``def _x``)."""
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Blade")
    names = {n.name for n in cls.body if isinstance(n, ast.FunctionDef) and n.name.startswith("_")
             and not n.name.startswith("__")}
    names |= {n.attr for n in ast.walk(cls) if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
              and n.value.id == "self" and n.attr.startswith("_") and not n.attr.startswith("__")}
    return names


def test_nothing_outside_the_blade_touches_its_privates():
    """The runtime, the recovery policy, the node and the benchmarks use the
    blade's public surface only: no ``<blade>._x`` for a private ``_x`` of
    ``Blade`` outside ``rotor/blade.py`` (an own ``self._x`` of another
    class may share the name)."""
    private = _private_names(ast.parse((PKG / "rotor" / "blade.py").read_text()))
    assert {"_pending", "_values", "_air", "_sums"} <= private
    files = [p for d in (PKG, ROOT / "bench") for p in d.rglob("*.py") if p != PKG / "rotor" / "blade.py"]
    found = []
    for p in files:
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.Attribute) and n.attr in private and not (
                    isinstance(n.value, ast.Name) and n.value.id == "self"):
                found.append((str(p.relative_to(ROOT)), n.lineno, n.attr))
    assert not found, found
