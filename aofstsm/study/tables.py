"""A study's metrics table (one row per run) and its Markdown (``table.md``, the report's
tables)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from aofstsm import diagnostics, family
from aofstsm.metrics import METRIC_NAMES
from aofstsm.results.spectra import CUTOFF, torque_power_above
from aofstsm.values import ConfigError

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
    "chattering_hf",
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


#: Columns of the metrics table (docs/model.md §8), overall values; per-joint RMSE follows.
TABLE_METRICS = (
    "rmse_after",
    "max_abs_e_after",
    "convergence_time",
    "chattering",
    "chattering_hf",
    "control_effort",
    "peak_torque",
)


def _sliding_key(c) -> str:
    """What the sliding condition depends on: the reference, the plant, N, k2 and ς̂(0) (not the
    noise, the observer or β), so the runs of a study share a handful of evaluations."""
    ctrl = c.controller
    return repr((ctrl.kind, ctrl.N, ctrl.k2, ctrl.sigma_hat0, c.plant, c.trajectory, c.T, c.dt))


def sliding_margins(configs) -> list[tuple[float, ...] | None]:
    """Per config, the fraction of the run's steps where super-twisting's necessary sliding
    condition |dη_eq/dt| ≤ k2 fails, per joint (docs/model.md §6;
    :func:`aofstsm.diagnostics.sliding_condition`); ``None`` for a controller the condition does
    not apply to."""
    cache: dict[str, tuple[float, ...] | None] = {}
    out = []
    for c in configs:
        if c.controller.kind not in diagnostics.SUPER_TWISTING:
            out.append(None)
            continue
        key = _sliding_key(c)
        if key not in cache:
            try:
                cache[key] = tuple(float(v) for v in diagnostics.sliding_condition(c).violated)
            except ConfigError:
                cache[key] = None
        out.append(cache[key])
    return out


def _power_above(res) -> np.ndarray:
    """:func:`torque_power_above` at :data:`CUTOFF`, NaN where the run cannot give it."""
    n = res.metrics.shape[0]
    if res.timeseries is None or res.t is None or len(res.t) < 2:
        return np.full(n, np.nan)
    if 0.5 / float(res.t[1] - res.t[0]) <= CUTOFF:  # the records' Nyquist frequency
        return np.full(n, np.nan)
    return torque_power_above(res, CUTOFF)


def metrics_table(name: str, runs, results, sliding: bool = True) -> pd.DataFrame:
    """One row per run: study, label, case, axis/level, status, the docs/model.md §8 metrics and
    ``sliding_margin_j*`` (the fraction of the run where the sliding condition fails, §6; NaN for
    controllers that are not super-twisting) and ``torque_power_above_j*`` (the fraction of the
    applied torque's power above 50 Hz after the transient, §8; NaN for a run that kept no time
    series, or whose records are too sparse to resolve 50 Hz).

    ``sliding=False`` leaves out the ``sliding_margin_j*`` columns: the claims' paired samples
    each draw their own plant and reference, so the condition would be evaluated once per
    sample (about 0.2 s each), and no verdict or report reads it there.
    """
    rows = []
    configs = [run.config for run in runs]
    margins = sliding_margins(configs) if sliding else [False] * len(configs)
    for run, res, margin in zip(runs, results, margins, strict=True):
        c = run.config
        row = {
            "experiment": name,
            "overrides": " ".join(o for o in run.overrides if not o.startswith("experiment=")),
            "label": run.label,
            "case": run.case,
            "controller": c.controller.kind,
            # the observer's own label (SF, OF, or a user observer's LABEL or name)
            "feedback": family.label("observer", c.observer.feedback),
            "beta": c.controller.beta,
            "k1_bar": str(c.controller.k1_bar),
            "N": str(c.controller.N),
            "memory": c.memory.kind,
            "definition": c.memory.definition,
            "noise_power": c.noise.power,
            "axis": run.axis,
            "level": run.level,
            "status": res.status,
            "t_stop": res.t_stop,
        }
        overall = res.overall
        for m in TABLE_METRICS:
            row[m] = overall[m]
        for j in range(res.metrics.shape[0]):
            for m in ("rmse_after", "convergence_time", "chattering", "chattering_hf"):
                row[f"{m}_j{j + 1}"] = float(res.metrics[j, METRIC_NAMES.index(m)])
            if margin is not False:
                row[f"sliding_margin_j{j + 1}"] = np.nan if margin is None else margin[j]
        for j, fraction in enumerate(_power_above(res)):
            row[f"torque_power_above_j{j + 1}"] = fraction
        rows.append(row)
    return pd.DataFrame(rows)
