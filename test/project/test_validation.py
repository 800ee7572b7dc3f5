"""docs/validation.md is the output of `python -m bearingless_ros validate --write docs/validation.md`:
its cases are the registry's (``bearingless_ros.validation.CASES``), in order; the fast cases,
recomputed here, are within their stated tolerances and give the page's results to the digits it
prints.  The tolerances are the registry's: stated once."""
import re

import pytest

from bearingless_ros.validation import CASES, run_cases
from bearingless_ros.validation.table import PAGE_INTRO, TABLE_HEADER

from testkit import ROOT
PAGE = ROOT / "docs" / "validation.md"
REGENERATE = "regenerate: .venv/bin/python -m bearingless_ros validate --write docs/validation.md"


def _rows() -> dict[str, list[str]]:
    rows = {}
    for line in PAGE.read_text().splitlines():
        m = re.match(r"\| `([\w.]+)` \|", line)
        if m:
            rows[m.group(1)] = [c.strip() for c in line.strip("|").split("|")]
    return rows


def _number(cell: str) -> float:
    return float(cell.split()[0])


def test_the_page_is_the_command_output_for_the_registry():
    text = PAGE.read_text()
    assert text.startswith(PAGE_INTRO + TABLE_HEADER + "\n"), REGENERATE
    assert list(_rows()) == [c.key for c in CASES], REGENERATE
    assert len({c.key for c in CASES}) == len(CASES)


def test_every_case_states_its_reference_and_passes_on_the_page():
    rows = _rows()
    for c in CASES:
        assert c.reference and c.source and 0 < c.tolerance < 0.1, c.key
        row = rows[c.key]
        assert row[3] == c.reference and row[4] == c.source and row[8] == f"{c.tolerance:.0e}", REGENERATE
        assert row[9] == "yes" and float(row[7]) <= c.tolerance, c.key


@pytest.fixture(scope="module")
def fast_results():
    return run_cases(fast=True)


def test_fast_cases_recomputed_are_within_tolerance(fast_results):
    assert len(fast_results) >= 15
    bad = [f"{r.case.key}: error {r.error:.2e} > {r.case.tolerance:.0e}" for r in fast_results if not r.passed]
    assert not bad, bad


def test_fast_cases_recomputed_give_the_page_results(fast_results):
    """To the six significant digits the page prints (half a unit of the last one)."""
    rows = _rows()
    for r in fast_results:
        row = rows[r.case.key]
        for cell, value in ((row[5], r.result), (row[6], r.reference)):
            assert abs(_number(cell) - value) <= 5.0001e-6 * abs(value) + 1e-300, (r.case.key, cell, value, REGENERATE)


def test_a_case_outside_its_tolerance_fails_the_command(monkeypatch, capsys):
    """The command's exit code is 1 and its one-line summary names the case."""
    from dataclasses import replace

    from bearingless_ros import cli
    from bearingless_ros.validation import cases as cases_module
    wrong = replace(CASES[0], compute=lambda: (1.1, 1.0))
    monkeypatch.setattr(cases_module, "CASES", (wrong,))
    assert cli.main(["validate"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and CASES[0].key in err[0] and "outside tolerance" in err[0]
