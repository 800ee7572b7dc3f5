"""The documentation's own rules (docs/index.md, CONTRIBUTING.md): every page is reachable from the
index, every relative link resolves, the README and the performance page stay short and state the
present, the README's test command is the one the CI runs, and every decision record is indexed."""
import re
from pathlib import Path

from testkit import ROOT

DOCS = ROOT / "docs"
PAGES = sorted([ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "CHANGELOG.md", *DOCS.rglob("*.md")])
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _links(path: Path):
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)       # not inside code blocks
    for target in LINK.findall(text):
        if "://" in target or target.startswith(("#", "mailto:")):
            continue
        yield target.split("#", 1)[0]


def test_every_relative_link_resolves():
    broken = [f"{p.relative_to(ROOT)} -> {t}" for p in PAGES for t in _links(p) if not (p.parent / t).exists()]
    assert not broken, broken


def test_every_page_is_linked_from_the_index():
    linked = {(DOCS / t).resolve() for t in _links(DOCS / "index.md")}
    pages = {p.resolve() for p in [*DOCS.glob("*.md"), *DOCS.glob("tutorials/*.md")] if p.name != "index.md"} \
        | {(DOCS / "decisions" / "README.md").resolve()}
    assert not sorted(pages - linked), sorted(str(p.relative_to(ROOT)) for p in pages - linked)


def test_every_decision_record_is_indexed_and_numbered():
    folder = DOCS / "decisions"
    records = sorted(p.name for p in folder.glob("[0-9][0-9][0-9]-*.md"))
    numbers = [int(name[:3]) for name in records]
    assert numbers == list(range(1, len(records) + 1)), numbers
    indexed = set(_links(folder / "README.md"))
    assert not [r for r in records if r not in indexed]
    for name in records:
        text = (folder / name).read_text()
        assert text.startswith(f"# {name[:3]}. "), name
        assert "decided it" in text, f"{name}: say which measurement decided it"


def test_no_diary_wording():
    """The pages state what the product does now: no references to rounds of work."""
    diary = re.compile(r"\b[Ss]top \d|\bthis (round|session)\b|\b(second|third|fourth) round\b")
    hits = [f"{p.relative_to(ROOT)}:{n}" for p in PAGES for n, line in enumerate(p.read_text().splitlines(), 1)
            if diary.search(line)]
    assert not hits, hits


def test_readme_and_performance_stay_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150
    assert len((DOCS / "performance.md").read_text().splitlines()) <= 200


def test_the_readme_test_command_is_the_ci_command():
    assert "make test" in (ROOT / ".ci" / "run").read_text().splitlines()
    assert re.search(r"^make test\b", (ROOT / "README.md").read_text(), flags=re.M)


def test_the_readme_topic_table_is_the_catalogue():
    """The README's topic table is rendered from bearingless_ros/topics (name, type, in/out, frame,
    units, rate of every topic)."""
    from bearingless_ros.topics.docs import readme_reference
    text = (ROOT / "README.md").read_text()
    assert readme_reference(text) == text, "regenerate the README's topic table: .venv/bin/python tools/gen_config_docs.py"


def test_the_cli_reference_is_the_parser():
    """docs/cli.md is what ``cli_docs.cli_reference`` makes of the command line's parser (regenerate:
    .venv/bin/python tools/gen_config_docs.py), and names every command."""
    from bearingless_ros.cli_docs import cli_reference
    page = (ROOT / "docs" / "cli.md").read_text()
    assert page == cli_reference()
    for command in ("static", "modes", "simulate", "periodic", "trim", "validate", "rotor", "compile", "log info",
                    "log compare", "sweep run", "sweep report"):
        assert f"## `{command}`" in page, command
