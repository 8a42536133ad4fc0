"""Markdown tables of a study's metrics (``table.md``, the report's tables)."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Columns of a study's ``table.md``.
MD_COLUMNS = (
    "experiment",
    "label",
    "status",
    "rmse_after",
    "rmse_after_j1",
    "rmse_after_j2",
    "max_abs_e_after",
    "convergence_time_j1",
    "convergence_time_j2",
    "chattering",
    "control_effort",
    "peak_torque",
)


def markdown_table(table: pd.DataFrame, columns=None) -> str:
    """A Markdown table from a DataFrame (numbers to 4 significant digits)."""
    columns = list(columns or table.columns)

    def fmt(v):
        if isinstance(v, float | np.floating):
            return "–" if not np.isfinite(v) else f"{v:.4g}"
        return "" if v is None else str(v)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, row in table[columns].iterrows():
        lines.append("| " + " | ".join(fmt(row[c]) for c in columns) + " |")
    return "\n".join(lines) + "\n"
