"""Validation cases with stated references (``cases.CASES``) and the table of their results
(``table``), which ``python -m bearingless_ros validate`` prints and docs/validation.md holds."""
from .cases import CASES, Case, case
from .table import CaseResult, run_cases, validation_page, validation_table

__all__ = ["CASES", "Case", "case", "CaseResult", "run_cases", "validation_table", "validation_page"]
