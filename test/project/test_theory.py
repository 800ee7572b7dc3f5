"""docs/theory.md is the formulation the code cites: its equations are numbered once, every
equation number the package and the pages cite exists there, the older citations (formulation
note F1 - F5, the paper's equations, the note's named sections) resolve through its table, every
docs page a docstring names exists, and every function its "Where the code has it" table names is
defined in the module it gives."""
import ast
import re
from pathlib import Path

from testkit import ROOT
PACKAGE = ROOT / "bearingless_ros"
THEORY = ROOT / "docs" / "theory.md"
SOURCES = sorted(PACKAGE.rglob("*.py"))
PAGES = sorted(p for p in (ROOT / "docs").rglob("*.md") if p != THEORY) + [ROOT / "README.md"]

TAG = re.compile(r"\\tag\{T(\d+)\}")
CITED = re.compile(r"\bT(\d+)\b")
OLD_NOTE = re.compile(r"formulation(?: note)? F(\d+)|\(F(\d+)\)")
OLD_SECTION = re.compile(r'formulation(?: note)?,? "([^"/]+)')
PAPER_EQ = re.compile(r"\bEqs?\.\s*\(?(\d+)\)?(?:\s*[-–]\s*(\d+))?")
DOC_PATH = re.compile(r"\bdocs/[\w./-]+?\.md\b")


def _theory() -> str:
    return THEORY.read_text()


def _numbers() -> list[int]:
    return [int(n) for n in TAG.findall(_theory())]


def _older_table() -> str:
    text = _theory()
    return text[text.index("## Older citations"):text.index("## References")]


def _paper_numbers() -> set[int]:
    """The paper's equation numbers the older-citations table maps: ``paper (a) – (b)``, ``(a), (b)``."""
    found = set()
    for line in _older_table().splitlines():
        m = re.match(r"\| paper ([^:|]+)", line)
        if not m:
            continue
        nums = [int(n) for n in re.findall(r"\((\d+)\)", m.group(1))]
        if "–" in m.group(1) and len(nums) == 2:
            found.update(range(nums[0], nums[1] + 1))
        else:
            found.update(nums)
    return found


def test_equations_are_numbered_once_in_order():
    numbers = _numbers()
    assert numbers == list(range(1, len(numbers) + 1)), numbers
    assert len(numbers) >= 50


def test_every_cited_equation_number_exists():
    known = set(_numbers())
    bad = [f"{p.relative_to(ROOT)}:{i}: T{n}" for p in SOURCES + PAGES
           for i, line in enumerate(p.read_text().splitlines(), 1) for n in CITED.findall(line)
           if int(n) not in known]
    assert not bad, bad
    theory = _theory()
    cited_in_theory = {int(n) for n in re.findall(r"\(T(\d+)\)", theory)}
    assert cited_in_theory <= known


def test_the_code_cites_the_theory():
    """The analyses and every physics term's module name their equations."""
    for rel in ("mechanics/element.py", "mechanics/rotations.py", "mechanics/joints.py", "mechanics/hinges.py",
                "mechanics/snubbers.py", "mechanics/dampers.py", "mechanics/pitch_links.py",
                "mechanics/point_loads.py", "mechanics/distributed.py", "mechanics/aerodynamics.py",
                "mechanics/inflow.py", "mechanics/assembly.py", "analyses/static.py", "analyses/modal.py", "analyses/dynamics.py", "analyses/periodic.py",
                "analyses/trim.py", "analyses/energy.py", "analyses/newton.py", "analyses/rotor_inflow.py",
                "mechanics/connections.py", "mechanics/indices.py", "mechanics/section.py"):
        assert CITED.search((PACKAGE / rel).read_text()), f"{rel} cites no equation of docs/theory.md"


def test_older_citations_resolve_through_the_table():
    table = _older_table()
    notes = {int(n) for n in re.findall(r"^\| F(\d+) ", table, flags=re.M)}
    sections = set(re.findall(r'formulation note, "([^"]+)"', table))
    papers = _paper_numbers()
    assert notes == {1, 2, 3, 4, 5} and papers == set(range(1, 15)), (notes, papers)
    bad = []
    for p in SOURCES + PAGES:
        for i, line in enumerate(p.read_text().splitlines(), 1):
            where = f"{p.relative_to(ROOT)}:{i}"
            if "M1" in line:             # (F1, F2, F3, M1, M2, M3): resultant components, not citations
                continue
            for a, b in OLD_NOTE.findall(line):
                if int(a or b) not in notes:
                    bad.append(f"{where}: F{a or b}")
            for name in OLD_SECTION.findall(line):
                if name.strip() not in sections:
                    bad.append(f"{where}: formulation note section {name!r}")
            if "paper" in line or "Eq" in line:
                for a, b in PAPER_EQ.findall(line):
                    if not set(range(int(a), int(b or a) + 1)) <= papers:
                        bad.append(f"{where}: Eq. {a}{'-' + b if b else ''}")
    assert not bad, bad


def test_nothing_cites_the_formulation_outside_the_repository():
    bad = [str(p.relative_to(ROOT)) for p in SOURCES + PAGES + [THEORY]
           if "shared/docs" in p.read_text() or "formulation.md" in p.read_text()]
    assert not bad, bad


def test_every_docs_page_a_docstring_names_exists():
    bad = [f"{p.relative_to(ROOT)}: {d}" for p in SOURCES for d in DOC_PATH.findall(p.read_text())
           if not (ROOT / d).exists()]
    assert not bad, bad


def _defined(path: Path) -> set[str]:
    return {n.name for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}


def test_every_implementation_the_page_names_exists():
    text = _theory()
    table = text[text.index("## Where the code has it"):text.index("## Older citations")]
    rows = [r for r in table.splitlines() if r.startswith("| (T")]
    assert len(rows) >= 20
    covered = set()
    for row in rows:
        eqs, modules, names = (c.strip() for c in row.strip("|").split("|"))
        nums = [int(n) for n in re.findall(r"T(\d+)", eqs)]
        covered.update(range(nums[0], nums[-1] + 1) if "–" in eqs else nums)
        defined = set().union(*(_defined(PACKAGE / m) for m in re.findall(r"`([^`]+\.py)`", modules)))
        missing = [n for n in re.findall(r"`(\w+)`", names) if n not in defined]
        assert not missing, f"{row}: {missing} not defined"
    assert covered >= set(_numbers()) - {33}, sorted(set(_numbers()) - covered)   # (T33) is a consequence
