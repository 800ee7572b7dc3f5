"""docs/ros.md's parameter tables against the node's own declarations
(``ros.parameters.PARAMETERS``, ``ros.trim_start.TRIM_PARAMETERS``): every
parameter the node declares has a row, every row is a parameter, and the
row's default and range are the descriptor's.  The reference is the code
the node declares its parameters with, the page is what a user reads."""
from __future__ import annotations

import math
import re

import pytest

from testkit import ROOT

pytest.importorskip("rclpy")

from bearingless_ros.ros.parameters import PARAMETERS  # noqa: E402
from bearingless_ros.ros.trim_start import TRIM_PARAMETERS  # noqa: E402

HEADER = "| parameter | default | unit / range | meaning |"
NUMBER = r"[-+−]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"


def _rows() -> dict[str, tuple[str, str]]:
    """name -> (default cell, unit / range cell) of every parameter table of
    docs/ros.md (a row may name several parameters: `a`, `b`, `c`; a row
    naming a family, `trim_*`, points at another table)."""
    rows, inside = {}, False
    for line in (ROOT / "docs" / "ros.md").read_text().splitlines():
        if line.strip() == HEADER:
            inside = True
            continue
        if inside and not line.startswith("|"):
            inside = False
        if not inside or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if "*" in cells[0]:               # a pointer to another table (`initial_state`, `trim_*`)
            continue
        for name in re.findall(r"`(\w+)`", cells[0]):
            assert name not in rows, f"{name} has two rows"
            rows[name] = (cells[1], cells[2])
    return rows


def _numbers(text: str) -> list[float]:
    return [float(v.replace("−", "-")) for v in re.findall(NUMBER, text)]


def _declared() -> dict:
    """The node's parameters and rclpy's own ``use_sim_time``, which the page lists beside them."""
    from rcl_interfaces.msg import ParameterDescriptor
    return {**PARAMETERS, **TRIM_PARAMETERS, "use_sim_time": (False, ParameterDescriptor())}


def test_every_parameter_has_one_row_and_every_row_is_a_parameter():
    rows, declared = _rows(), _declared()
    assert sorted(set(declared) - set(rows)) == [], "parameters without a row in docs/ros.md"
    assert sorted(set(rows) - set(declared)) == [], "rows of docs/ros.md that are not node parameters"


def test_each_row_states_the_declared_default_and_range():
    rows = _rows()
    wrong = []
    for name, (default, desc) in _declared().items():
        cell, unit = rows[name]
        if isinstance(default, bool):
            ok = cell.strip("`").lower() == str(default).lower()
        elif isinstance(default, (int, float)):
            got = _numbers(cell)
            ok = bool(got) and math.isclose(got[0], float(default), rel_tol=1e-9, abs_tol=0.0)
        elif isinstance(default, str):
            ok = cell.strip("`") == (default or '""')
        elif isinstance(default, (list, tuple)):
            ok = _numbers(cell) == [float(v) for v in default]
        else:                             # None: a default the node works out (`blades`: every blade)
            ok = bool(cell)
        if not ok:
            wrong.append(f"{name}: default {default!r}, page {cell!r}")
        ranges = list(desc.floating_point_range) + list(desc.integer_range)
        if ranges:
            lo, hi = ranges[0].from_value, ranges[0].to_value
            bracket = re.search(r"\[([^\]]*)\]", unit)
            got = _numbers(bracket.group(1)) if bracket else []
            if len(got) != 2 or not (math.isclose(got[0], lo, rel_tol=1e-3, abs_tol=1e-12)
                                     and math.isclose(got[1], hi, rel_tol=1e-3, abs_tol=1e-12)):
                wrong.append(f"{name}: range [{lo:g}, {hi:g}], page {unit!r}")
    assert not wrong, "docs/ros.md differs from the declarations:\n  " + "\n  ".join(wrong)
