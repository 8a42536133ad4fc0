"""Figures styled like the paper's: one panel per joint, labelled axes with units, legends."""

from __future__ import annotations

from pathlib import Path

import numpy as np

# matplotlib's object API (Figure, no pyplot): importing aofstsm.study leaves the user's
# backend alone (a notebook keeps its inline one), and a saved figure needs no display.
from matplotlib.figure import Figure

_UNITS = {"q": "rad", "e": "rad", "tau": "N·m"}


def _save(fig, path: Path) -> list[Path]:
    out = []
    for ext in ("png", "pdf"):
        target = path.with_suffix(f".{ext}")
        tmp = target.with_name(f".{target.name}.tmp")
        fig.savefig(tmp, dpi=130, bbox_inches="tight", format=ext)
        tmp.replace(target)
        out.append(target)
    return out


def _subplots(nrows, ncols, *, figsize, **kwargs):
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _limit_to_ok_runs(ax, results, arrays):
    """Set y-limits from the runs that did not diverge, so a blown-up run hides no other."""
    ok = [a[np.isfinite(a)] for r, a in zip(results, arrays, strict=True) if r.status == "ok"]
    ok = [a for a in ok if a.size]
    if ok and len(ok) < len(arrays):
        values = np.concatenate(ok)
        lo, hi = values.min(), values.max()
        pad = 0.1 * (hi - lo + 1e-12)
        ax.set_ylim(lo - pad, hi + pad)


def _joint_axes(n_joints, title):
    fig, axes = _subplots(n_joints, 1, figsize=(8, 2.6 * n_joints), sharex=True, squeeze=False)
    fig.suptitle(title)
    return fig, axes[:, 0]


def position(runs, results, path: Path, title: str) -> list[Path]:
    """Desired vs actual joint positions (paper Figs. 3 and 6)."""
    n = results[0].metrics.shape[0]
    fig, axes = _joint_axes(n, title)
    first = results[0]
    for j, ax in enumerate(axes):
        ax.plot(first.t, first.signal("q_d")[:, j], "k--", lw=1.5, label="desired $q_d$")
        for run, res in zip(runs, results, strict=True):
            ax.plot(res.t, res.signal("q")[:, j], lw=1.0, label=run.label)
        _limit_to_ok_runs(ax, results, [r.signal("q")[:, j] for r in results])
        ax.set_ylabel(f"$q_{j + 1}$ [rad]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def tracking_error(runs, results, path: Path, title: str, transient: float = 1.0) -> list[Path]:
    """Tracking error per joint (Figs. 2, 4, 7): the whole run, and a zoom on t ≥ transient."""
    return _error_figure(runs, results, path, title, transient, difference=False)


def tracking_error_difference(
    runs, results, path: Path, title: str, transient: float = 1.0
) -> list[Path]:
    """Tracking error per joint, and each run's error minus the last run's (Fig. 2's β effect
    is far smaller than the error itself, so the second panel shows the differences)."""
    return _error_figure(runs, results, path, title, transient, difference=True)


def _error_figure(runs, results, path, title, transient, difference):
    n = results[0].metrics.shape[0]
    fig, grid = _subplots(n, 2, figsize=(12, 2.6 * n), sharex="col", squeeze=False)
    fig.suptitle(title)
    reference = results[-1]
    for j in range(n):
        full, second = grid[j]
        for run, res in zip(runs, results, strict=True):
            e = res.signal("e")[:, j]
            full.plot(res.t, e, lw=1.0, label=run.label)
            after = res.t >= transient
            if difference:
                if res is not reference:
                    diff = e - reference.signal("e")[:, j]
                    second.plot(
                        res.t[after], diff[after], lw=0.9, label=f"{run.label} − {runs[-1].label}"
                    )
            else:
                second.plot(res.t[after], e[after], lw=0.9, label=run.label)
        _limit_to_ok_runs(full, results, [r.signal("e")[:, j] for r in results])
        full.set_ylabel(f"$e_{j + 1}$ [rad]")
        second.set_ylabel(f"$\\Delta e_{j + 1}$ [rad]" if difference else f"$e_{j + 1}$ [rad]")
        second.set_title(
            f"difference, t ≥ {transient:g} s" if difference else f"zoom, t ≥ {transient:g} s",
            fontsize=9,
        )
        for ax in (full, second):
            ax.grid(alpha=0.3)
    grid[0, 0].legend(loc="lower right", fontsize=8)
    grid[0, 1].legend(loc="upper right", fontsize=7)
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout()
    return _save(fig, path)


def torque(runs, results, path: Path, title: str) -> list[Path]:
    """Control torques per joint (Figs. 5 and 8), one row per joint and run."""
    n = results[0].metrics.shape[0]
    fig, axes = _joint_axes(n, title)
    for j, ax in enumerate(axes):
        # Drawn last-to-first so the proposed method's torque stays visible on top.
        for run, res in reversed(list(zip(runs, results, strict=True))):
            ax.plot(res.t, res.signal("tau")[:, j], lw=0.7, label=run.label)
        tau_all = np.concatenate([r.signal("tau")[:, j] for r in results])
        finite = tau_all[np.isfinite(tau_all)]
        if finite.size:
            # Clip the view to the bulk so one run's initial spike does not hide the others.
            lo, hi = np.percentile(finite, [0.5, 99.5])
            pad = 0.1 * (hi - lo + 1e-12)
            ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(f"$\\tau_{j + 1}$ [N·m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def robustness(
    table,
    axes_spec: dict,
    path: Path,
    title: str,
    metrics=("rmse_after_j1", "rmse_after_j2", "chattering"),
) -> list[Path]:
    """Metric-vs-level curves per case, one column per axis and one row per metric."""
    axis_names = list(axes_spec)
    fig, grid = _subplots(
        len(metrics),
        len(axis_names),
        figsize=(5 * len(axis_names), 3 * len(metrics)),
        squeeze=False,
    )
    fig.suptitle(title)
    for c, axis in enumerate(axis_names):
        part = table[table["axis"] == axis]
        for r, metric in enumerate(metrics):
            ax = grid[r, c]
            for case, rows in part.groupby("case", sort=False):
                rows = rows.sort_values("level")
                ok = rows["status"] == "ok"
                lost = "" if ok.all() else f" ({(~ok).sum()} diverged, not drawn)"
                ax.plot(rows["level"][ok], rows[metric][ok], "o-", label=case + lost)
            ax.set_yscale("log")
            ax.set_xlabel(axes_spec[axis].get("label", axis))
            ax.set_ylabel(metric.replace("_", " ") + (" [rad]" if "rmse" in metric else " [N·m/s]"))
            ax.grid(alpha=0.3, which="both")
    grid[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
