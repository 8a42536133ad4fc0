"""The robustness study's statistics (``conf/experiment/robustness.yaml``): each point of an
axis runs over n noise seeds; a point's metric is the mean over the seeds that did not diverge,
with its 95 % bootstrap CI (``scipy.stats.bootstrap``, percentile method), and its divergence
fraction counts every seed.

A point whose seeds give one value (no noise on that axis level, say) has a CI of zero width;
a point with fewer than two finished seeds has no CI (NaN), and one with none has no mean.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

# The claims' confidence level and resample count (a fixed generator seed per point: a rerun
# draws the same bands).
from aofstsm.study.claims import CONFIDENCE, N_RESAMPLES

#: The metrics the figure and the report summarise.
METRICS = ("rmse_after_j1", "rmse_after_j2", "chattering")


def mean_ci(values, confidence: float = CONFIDENCE, seed: int = 0) -> tuple[float, float, float]:
    """Mean of the finite ``values`` and its bootstrap ``confidence`` interval (percentile).

    Returns ``(mean, low, high)``; the interval is NaN with fewer than two finite values, and
    ``(mean, mean, mean)`` when they are all equal (the bootstrap distribution is a point).
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (np.nan, np.nan, np.nan)
    mean = float(x.mean())
    if x.size < 2:
        return (mean, np.nan, np.nan)
    if np.ptp(x) == 0.0:
        return (mean, mean, mean)
    from scipy.stats import bootstrap

    res = bootstrap(
        (x,),
        lambda v, axis=-1: np.mean(v, axis=axis),
        vectorized=True,
        confidence_level=confidence,
        n_resamples=N_RESAMPLES,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return (mean, float(res.confidence_interval.low), float(res.confidence_interval.high))


def summarise(table: pd.DataFrame, metrics=METRICS) -> pd.DataFrame:
    """One row per (axis, case, level): ``n`` seeds, ``diverged`` of them, and per metric its
    mean over the finished seeds with ``<metric>_low`` / ``<metric>_high`` (the CI)."""
    rows = []
    keys = ["axis", "case", "level"]
    for (axis, case, level), part in table.groupby(keys, sort=False, dropna=False):
        ok = part["status"] == "ok"
        first = part.iloc[0]
        row = {
            "axis": axis,
            "case": case,
            "level": level,
            "controller": first["controller"],
            "feedback": first["feedback"],
            "n": len(part),
            "diverged": int((~ok).sum()),
        }
        for m in metrics:
            row[m], row[f"{m}_low"], row[f"{m}_high"] = mean_ci(part.loc[ok, m])
        rows.append(row)
    return pd.DataFrame(rows)


def _g(v: float) -> str:
    return "—" if not np.isfinite(v) else f"{v:.3g}"


def markdown(table: pd.DataFrame, metrics=("rmse_after_j1", "rmse_after_j2")) -> str:
    """The report's robustness tables, one per metric: a row per axis and case (axis by axis,
    so the cases at one axis sit together), a column per level, each cell ``level: mean
    [95 % CI]`` over the seeds, with ``†k/n`` where k of its n seeds diverged."""
    s = summarise(table, metrics)
    if s.empty:
        return "(not run)\n"
    # Axis by axis, cases in the study's order (categoricals keep the order of appearance).
    s = s.assign(
        _axis=pd.Categorical(s["axis"], list(dict.fromkeys(s["axis"]))),
        _case=pd.Categorical(s["case"], list(dict.fromkeys(s["case"]))),
    )
    width = int(s.groupby(["axis", "case"], sort=False).size().max())
    out = []
    for m in metrics:
        head = ["axis", "case", *(f"level {k + 1}" for k in range(width))]
        out += [f"**{m}** [{'rad' if m.startswith('rmse') else 'N·m/s'}]\n"]
        out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for (axis, case), rows in s.groupby(["_axis", "_case"], observed=True):
            cells = []
            for r in rows.sort_values("level").itertuples(index=False):
                r = r._asdict()
                lost = f" †{r['diverged']}/{r['n']}" if r["diverged"] else ""
                cells.append(
                    f"{r['level']:g}: {_g(r[m])} [{_g(r[m + '_low'])}, {_g(r[m + '_high'])}]" + lost
                )
            cells += [""] * (width - len(cells))
            out.append("| " + " | ".join([str(axis), str(case), *cells]) + " |")
        out.append("")
    return "\n".join(out)
