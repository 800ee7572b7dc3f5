"""The test suite's own rules (CONTRIBUTING.md, "Tests"), read from the test files with ``ast``.

- A test that starts a node or an rclpy participant carries the ``ros`` marker (on the test or
  its module), so ``make test-fast`` (``-m "not ros and not slow"``) never talks DDS.  A test
  uses ROS when it calls ``start_node``, ``Peer`` or ``rclpy.init``, directly, through a helper
  function of its module, or through a fixture of its module.  (At run time ``start_node`` and
  ``Peer`` refuse to run in an unmarked test: ``testkit.require_marker``.)
- A ``validation`` test has a docstring, and it (or its module's) says what the test is
  compared with ("reference", "analytic", "exact") and how closely ("within", "%", "1e-").
- Tests find the repository and the test data through ``testkit`` (``ROOT``, ``DATA``), never
  relative to their own file, and never patch ``sys.path``: a test file works from any folder
  of ``test/``.  Helpers come from ``testkit``, not from ``conftest``.
- Test file names are unique across the folders of ``test/`` and every folder holding tests is
  on pytest.ini's ``pythonpath`` (pytest imports test files by their base name).
"""
from __future__ import annotations

import ast
import configparser
import re

import pytest

from testkit import ROOT, TEST_DIR, require_marker

ROS_CALLS = {"start_node", "Peer"}
TEST_FILES = sorted(p for p in TEST_DIR.rglob("test_*.py") if "data" not in p.relative_to(TEST_DIR).parts)
HELPER_FILES = sorted(p for p in TEST_DIR.rglob("*.py") if p not in TEST_FILES)


def _marks(decorators) -> set[str]:
    """Marker names in ``pytest.mark.X`` / ``pytest.mark.X(...)`` expressions."""
    out = set()
    for dec in decorators:
        for node in ast.walk(dec):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute) \
                    and node.value.attr == "mark":
                out.add(node.attr)
    return out


def _module_marks(tree: ast.Module) -> set[str]:
    return _marks(n.value for n in tree.body if isinstance(n, ast.Assign)
                  and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in n.targets))


def _calls_ros(fn: ast.FunctionDef) -> bool:
    for node in ast.walk(fn):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            if name in ROS_CALLS:
                return True
            if name == "init" and isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) \
                    and f.value.id == "rclpy":
                return True
    return False


def _called_names(fn: ast.FunctionDef) -> set[str]:
    return {n.func.id for n in ast.walk(fn) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}


def ros_tests_without_marker(source: str) -> list[str]:
    """Names of the test functions of ``source`` that use ROS (see the
    module docstring) without the ``ros`` marker on them or their module."""
    tree = ast.parse(source)
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    uses = {name for name, fn in functions.items() if _calls_ros(fn)}
    while True:        # through module helpers and fixtures (a fixture is a parameter's name)
        more = {name for name, fn in functions.items() if name not in uses
                and (_called_names(fn) & uses or {a.arg for a in fn.args.args} & uses)}
        if not more:
            break
        uses |= more
    if "ros" in _module_marks(tree):
        return []
    return [name for name in sorted(uses) if name.startswith("test_")
            and "ros" not in _marks(functions[name].decorator_list)]


def test_every_test_using_ros_is_marked_ros():
    missing = {str(p.relative_to(ROOT)): names for p in TEST_FILES
               if (names := ros_tests_without_marker(p.read_text()))}
    assert not missing, f"tests that start a node or an rclpy participant need @pytest.mark.ros: {missing}"


def test_the_ros_check_sees_direct_helper_and_fixture_use():
    """The check above can fail: each way of reaching ROS without the marker is found."""
    src = '''
import pytest
def _helper(d):
    return start_node(d)
@pytest.fixture
def run():
    p = Peer(3)
def test_direct():
    rclpy.init()
def test_helper():
    _helper(1)
def test_fixture(run):
    pass
@pytest.mark.ros
def test_marked(run):
    pass
def test_plain():
    pass
'''
    assert ros_tests_without_marker(src) == ["test_direct", "test_fixture", "test_helper"]
    assert ros_tests_without_marker("import pytest\npytestmark = [pytest.mark.ros]\n" + src) == []


def test_require_marker_refuses_an_unmarked_test(monkeypatch):
    """The run-time side: a helper that needs ROS fails an unmarked test with one line."""
    class Item:
        nodeid = "test/test_x.py::test_y"

        def get_closest_marker(self, name):
            return None
    import testkit
    monkeypatch.setattr(testkit, "current_test", Item())
    with pytest.raises(RuntimeError, match=r"test_y starts a node: mark it `ros`"):
        require_marker("ros", "starts a node")


def test_validation_tests_state_their_reference():
    bare = []
    for p in TEST_FILES:
        tree = ast.parse(p.read_text())
        whole = "validation" in _module_marks(tree)
        module_doc = ast.get_docstring(tree) or ""
        for fn in tree.body:
            if isinstance(fn, ast.FunctionDef) and fn.name.startswith("test_") \
                    and (whole or "validation" in _marks(fn.decorator_list)):
                doc = ast.get_docstring(fn) or ""
                if not doc or not re.search(r"referen|exact|analytic|within|\d\s*%|\b1e-\d", doc + module_doc, re.I):
                    bare.append(f"{p.name}::{fn.name}")
    assert not bare, f"validation tests whose docstring names no reference and tolerance: {bare}"


def test_tests_neither_patch_sys_path_nor_locate_files_by_their_own_path():
    found = []
    for p in TEST_FILES + HELPER_FILES:
        text = p.read_text()
        if p.name != "testkit.py" and re.search(r"Path\(__file__\)|os\.path\.\w+\(__file__", text):
            found.append(f"{p.name}: file paths from __file__ (use testkit.ROOT / DATA)")
        if re.search(r"sys\.path\.(insert|append)|sys\.path\s*[+]?=", text):
            found.append(f"{p.name}: sys.path patched (pytest.ini's pythonpath finds the test folders)")
        if re.search(r"^\s*(from conftest import|import conftest)", text, re.M):
            found.append(f"{p.name}: imports conftest (import helpers from testkit)")
    assert not found, found


def test_test_files_are_importable_from_any_folder():
    names = [p.name for p in TEST_FILES]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    ini = configparser.ConfigParser()
    ini.read(ROOT / "pytest.ini")
    on_path = {(ROOT / d).resolve() for d in ini["pytest"]["pythonpath"].split()}
    folders = {p.parent.resolve() for p in TEST_FILES} | {TEST_DIR}
    assert folders <= on_path, sorted(str(f.relative_to(ROOT)) for f in folders - on_path)
