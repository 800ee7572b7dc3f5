"""Analysis of recorded runs (MCAP): time series, tables, figures."""
from .reader import LogError, RunData, RunLog, Series

__all__ = ["LogError", "RunData", "RunLog", "Series"]
