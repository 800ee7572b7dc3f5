"""Run the validation cases and render their results as Markdown: the table that
``python -m bearingless_ros validate`` prints and docs/validation.md holds."""
from __future__ import annotations

import time
from dataclasses import dataclass

from . import cases as _registry
from .cases import Case

__all__ = ["CaseResult", "run_cases", "validation_table", "validation_page", "PAGE_INTRO", "TABLE_HEADER"]

TABLE_HEADER = ("| case | analysis | quantity | reference | source | result | reference value | error "
                "| tolerance | pass | equations |\n|---|---|---|---|---|---|---|---|---|---|---|")

PAGE_INTRO = """# Validation

Each case solves a small model with the package's analyses and compares one quantity with an
independent reference: an analytic solution, a textbook result or another code's published value.
The error is relative to the reference (to the scale named in the quantity where the reference is
zero); a case passes when its error is within its tolerance.  The equations each case exercises are
those of [theory.md](theory.md).  The cases and tolerances are defined once, in
`bearingless_ros/validation/cases.py`; the tests (test/project/test_validation.py) recompute the fast ones
against this page and assert the same tolerances.  The test files name more checks of each feature
(exact Jacobians against finite differences, conservation, convergence orders, model files and
commands): [aerodynamics.md](aerodynamics.md), [aeromechanics.md](aeromechanics.md) and
[model.md](model.md) quote them.

The table below is the output of one command, which takes under 10 s on the 2-core machine of
[performance.md](performance.md) (the time and periodic cases about 3 s of it; `--fast` leaves them
out):

```sh
.venv/bin/python -m bearingless_ros validate                           # prints the table
.venv/bin/python -m bearingless_ros validate --write docs/validation.md   # rewrites this page
```

"""


@dataclass(frozen=True)
class CaseResult:
    """A case's result, its reference value, error and wall time (s)."""

    case: Case
    result: float
    reference: float
    error: float
    seconds: float

    @property
    def passed(self) -> bool:
        return self.error <= self.case.tolerance


def run_cases(cases=None, fast: bool = False) -> list[CaseResult]:
    """Compute ``cases`` (default the registry, ``cases.CASES``; without the slow ones if
    ``fast``), in order."""
    out = []
    for c in _registry.CASES if cases is None else cases:
        if fast and c.slow:
            continue
        t0 = time.perf_counter()
        result, reference = c.compute()
        out.append(CaseResult(c, float(result), float(reference), c.error(result, reference),
                              time.perf_counter() - t0))
    return out


def _num(v: float) -> str:
    return f"{v:.6g}"


def _row(r: CaseResult) -> str:
    c = r.case
    unit = f" {c.unit}" if c.unit else ""
    cells = (f"`{c.key}`", c.analysis, c.quantity, c.reference, c.source, _num(r.result) + unit,
             _num(r.reference) + unit, f"{r.error:.1e}", f"{c.tolerance:.0e}", "yes" if r.passed else "**no**",
             c.equations)
    return "| " + " | ".join(cells) + " |"


def validation_table(results: list[CaseResult]) -> str:
    """The Markdown table of ``results``: one row per case."""
    return "\n".join([TABLE_HEADER, *(_row(r) for r in results)]) + "\n"


def validation_page(results: list[CaseResult]) -> str:
    """docs/validation.md: the introduction and the table of ``results``."""
    return PAGE_INTRO + validation_table(results)
