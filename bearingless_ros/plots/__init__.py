"""Figures (matplotlib, non-interactive Agg backend)."""
