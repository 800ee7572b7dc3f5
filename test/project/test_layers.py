"""The package's layers: each part imports only the parts below it.

Every module of ``bearingless_ros`` is read with ``ast`` (its module-level
imports and those inside functions alike) and each import is attributed to
a *part*: a subpackage (``analyses``) or a module at the package root
(``cli``).  The parts are ordered once, in ``LAYERS``, lowest first:
a part may import its own modules and any part of a lower layer, never one
of its own layer or above.  So no part depends on one that is meant to
build on it, and no two parts import each other.  The package's
``__init__`` (the public API, loading its names from the layers on first
use) is above every layer, and importing the package itself (for
``__version__``) is allowed everywhere.
"""
from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

from testkit import ROOT

PACKAGE = ROOT / "bearingless_ros"

# lowest first; the parts of one layer are independent of each other
LAYERS = (
    ("mechanics", "codec"),                # codec: the messages' CDR bytes (numpy only)
    ("analyses", "topics"),                # topics: the node's topics and their names (codec's encoders)
    ("configuration",),                    # builds the analyses' options from the model file
    ("rotor",),                            # the running rotor: inputs, blades, recovery, snapshots
    ("runtime", "blades"),                 # the rotor's former module paths, deprecated re-exports of rotor/
    ("compile",),                          # precompile runs every analysis and the runtime
    ("recording", "plots", "validation"),   # validation: the cases with stated references (analyses)
    ("ros", "logs", "sweeps", "flight"),   # flight: the periodic and trim commands (steady flight)
    ("cli",),
    ("cli_docs",),                         # the command line's reference page, from its parser
    ("__main__",),
)

# imports that break the layering today, each with the work that removes it; an entry that no longer
# occurs fails the test, so the list only shrinks
KNOWN_EXCEPTIONS: dict[tuple[str, str], str] = {}

# modules the package root may hold: the public API, the command line and `python -m`
ROOT_MODULES = {"__init__", "__main__", "cli", "cli_docs"}
# root modules that are to leave the root: runtime and blades only re-export rotor/ (deprecated, for
# callers outside the package)
PENDING_ROOT_MODULES = {"runtime", "blades"}


def _module_name(path: Path) -> tuple[str, ...]:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return parts[:-1] if parts[-1] == "__init__" else parts


def _imports(path: Path):
    """``(imported module, line)`` of every import of ``path`` within the
    package, as dotted-name tuples (``from . import x`` gives the
    package's ``x``, which may be a module or a name)."""
    mod = _module_name(path)
    package = mod if path.name == "__init__.py" else mod[:-1]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield tuple(alias.name.split(".")), node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                base += tuple(node.module.split(".")) if node.module else ()
            else:
                base = tuple(node.module.split("."))
            if node.module is None or base == (PACKAGE.name,):
                for alias in node.names:          # `from . import compile`: each name may be a part
                    yield base + (alias.name,), node.lineno
            else:
                yield base, node.lineno


def _part(dotted: tuple[str, ...], parts: set[str]) -> str | None:
    """The part of a module inside the package (None: the package itself
    or a name of its ``__init__``)."""
    if len(dotted) < 2 or dotted[1] not in parts:
        return None
    return dotted[1]


def _package_parts() -> set[str]:
    subpackages = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    return subpackages | {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}


def part_imports() -> dict[tuple[str, str], list[str]]:
    """``(importing part, imported part) -> ["file:line", ...]`` over every
    import between two different parts."""
    parts = _package_parts()
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for path in sorted(PACKAGE.rglob("*.py")):
        src = _part(_module_name(path), parts)
        if src is None:                                   # the package's __init__: the public API
            continue
        for dotted, line in _imports(path):
            if dotted[0] != PACKAGE.name:
                continue
            dst = _part(dotted, parts)
            if dst is not None and dst != src:
                edges[(src, dst)].append(f"{path.relative_to(ROOT)}:{line}")
    return dict(edges)


def _layer_of() -> dict[str, int]:
    return {part: i for i, layer in enumerate(LAYERS) for part in layer}


def test_every_part_has_a_layer():
    """A new subpackage or root module must be placed in ``LAYERS``."""
    layer = _layer_of()
    assert len(layer) == sum(len(x) for x in LAYERS), "a part is listed twice in LAYERS"
    assert sorted(_package_parts() - set(layer)) == [], "place these parts in LAYERS"
    assert sorted(set(layer) - _package_parts()) == [], "LAYERS names parts that do not exist"


def test_no_part_imports_its_own_layer_or_above():
    layer = _layer_of()
    edges = part_imports()
    bad = [f"{src} -> {dst} ({', '.join(where)})" for (src, dst), where in sorted(edges.items())
           if layer.get(dst, -1) >= layer.get(src, -1) and (src, dst) not in KNOWN_EXCEPTIONS]
    assert not bad, "imports against the layering (lowest first: " + " < ".join(
        "/".join(x) for x in LAYERS) + "):\n  " + "\n  ".join(bad)
    stale = sorted(set(KNOWN_EXCEPTIONS) - set(edges))
    assert not stale, f"known exceptions that no longer occur (remove them from KNOWN_EXCEPTIONS): {stale}"


def test_no_import_cycle_between_parts():
    """Over every import between parts, the known exceptions included."""
    graph: dict[str, set[str]] = defaultdict(set)
    for src, dst in part_imports():
        graph[src].add(dst)
    cycles = []
    state: dict[str, int] = {}                       # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(path[path.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, "import cycles between parts:\n  " + "\n  ".join(cycles)


def test_package_root_holds_only_the_public_api_and_the_command_line():
    root = {p.stem for p in PACKAGE.glob("*.py")}
    assert sorted(root - ROOT_MODULES - PENDING_ROOT_MODULES) == [], \
        "a module at the package root: put it in the part it belongs to"
    assert sorted(PENDING_ROOT_MODULES - root) == [], "moved: remove it from PENDING_ROOT_MODULES"


#: lines a module may have, and a class
MODULE_LINES, CLASS_LINES = 600, 400
#: the modules and classes allowed beyond those sizes, each with the reason it is one piece
LARGE: dict[str, str] = {
    "mechanics/element.py": "the compiled beam element: one residual (F1, F3) with its exact Jacobian, "
                            "written once for every analysis; splitting it splits the equations",
    "mechanics/inflow.py": "compiled kernels: the momentum, Pitt-Peters and BEMT inflow rows with their exact "
                           "Jacobians and the induced velocity they give each element, sharing their helpers",
}


def test_modules_and_classes_stay_small():
    """No module over ``MODULE_LINES`` lines and no class over
    ``CLASS_LINES``, but those in ``LARGE`` (each with its reason)."""
    big = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        text = path.read_text()
        if text.count("\n") > MODULE_LINES and rel not in LARGE:
            big.append(f"{rel}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef) and node.end_lineno - node.lineno + 1 > CLASS_LINES \
                    and f"{rel}:{node.name}" not in LARGE:
                big.append(f"{rel}: class {node.name} {node.end_lineno - node.lineno + 1} lines")
    assert not big, "split these (or say in LARGE why they are one piece):\n  " + "\n  ".join(big)
    gone = [k for k in LARGE if not (PACKAGE / k.split(":")[0]).exists()]
    assert not gone, f"LARGE names modules that do not exist: {gone}"


def test_the_node_class_is_thin():
    """``RotorNode`` wires the node's parts (ros/): at most 300 lines."""
    tree = ast.parse((PACKAGE / "ros" / "node.py").read_text())
    node = next(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef) and n.name == "RotorNode")
    assert node.end_lineno - node.lineno + 1 <= 300
