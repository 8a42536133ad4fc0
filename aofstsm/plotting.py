"""Figures from results tables (floor 5). Uses matplotlib's object API, so it needs no display
and no pyplot state: the figure is returned, and :meth:`~matplotlib.figure.Figure.savefig`
writes it."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from aofstsm.results import pivot


def metric_vs(
    df: pd.DataFrame,
    metric: str = "rmse_after",
    x: str = "controller.beta",
    by: str = "controller.nu",
    *,
    logy: bool | None = None,
    ax=None,
    title: str | None = None,
) -> Figure:
    """``metric`` against ``x``, one line per value of ``by`` (e.g. RMSE vs β per ν).

    ``df`` is a summary table (:func:`aofstsm.results.load`); only ``ok`` runs are drawn, so a
    diverged run leaves a gap. ``logy`` defaults to a log axis when the values span more than a
    decade.
    """
    table = pivot(df, metric, index=x, columns=by)
    if ax is None:
        fig = Figure(figsize=(6.0, 4.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    for value in table.columns:
        ax.plot(table.index, table[value], marker="o", label=f"{by} = {value:g}")
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    values = table.to_numpy()
    values = values[np.isfinite(values) & (values > 0)]
    if logy is None:
        logy = values.size > 0 and values.max() > 10 * values.min()
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or f"{metric} vs {x}")
    return fig
