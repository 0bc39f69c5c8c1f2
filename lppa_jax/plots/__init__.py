"""Figures of the thesis reproduced from sweep results (matplotlib, Agg backend; files only)."""
