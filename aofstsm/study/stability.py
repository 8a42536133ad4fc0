"""Stability maps (``conf/experiment/stability.yaml``): where a controller stays stable and how
well it tracks, over a grid of two settings, as heat maps.

A map crosses two settings (``x`` and ``y``, each a dotted config key with a ``base`` and
``levels``: value = base × level, element-wise for a per-joint base) on one base case (its
``overrides``). Every cell runs ``study.seeds`` times (noise seeds 0 … n−1) and shows

- the divergence fraction: the share of its seeds that diverged (``status != "ok"``);
- the tracking: the median over its finished seeds of the RMSE after the transient
  (``rmse_after``, all joints, docs/model.md §8), blank where every seed diverged.

The grid's runs go through the study runner as one batch, like any study's
(:func:`aofstsm.study.runner.run_study`); this module expands them and draws the maps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

#: The map's tracking metric (overall RMSE after the transient, rad).
TRACKING = "rmse_after"


def _values(spec: dict, field: str) -> list:
    """The values of one map axis: ``base × level`` per level (a list base: per joint)."""
    base = spec.get("base", 1.0)
    levels = spec.get("levels")
    if not levels or not all(isinstance(v, (int, float)) and v > 0 for v in levels):
        raise ValueError(
            f"{field}.levels = {levels!r} is not allowed: a non-empty list of numbers > 0"
        )
    if isinstance(base, list):
        return [[float(b) * float(v) for b in base] for v in levels]
    return [float(base) * float(v) for v in levels]


def map_runs(settings: dict, base: tuple[str, ...], seeds) -> list[tuple]:
    """The runs of every map of ``settings["maps"]``: ``(label, case, overrides, config, axis,
    level)`` fields of :class:`aofstsm.study.definitions.StudyRun`, where ``case`` is the map's
    name and ``axis`` is ``"x_index,y_index"`` (the cell). One composition per map: the cell's
    settings and the seed are replaced on the composed config. ``seeds``: each cell's seeds
    (``study.seeds`` as :mod:`aofstsm.study.definitions` reads it)."""
    from aofstsm.app.compose import compose, to_run_config

    maps = settings.get("maps") or {}
    if not maps:
        raise ValueError("study.maps is empty: a stability study needs at least one map")
    out = []
    for name, spec in maps.items():
        ov = (*base, *spec.get("overrides", []))
        config = to_run_config(compose(list(ov)))
        xs = _values(spec["x"], f"study.maps.{name}.x")
        ys = _values(spec["y"], f"study.maps.{name}.y")
        kx, ky = spec["x"]["key"], spec["y"]["key"]
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                cell = config.replace(**{kx: x, ky: y})
                for seed in seeds:
                    extra = (f"{kx}={x}", f"{ky}={y}", f"seed={seed}")
                    label = f"{name}: {kx} = {x}, {ky} = {y}, seed = {seed}"
                    out.append(
                        (label, name, (*ov, *extra), cell.replace(seed=seed), f"{i},{j}", None)
                    )
    return out


def cells(table: pd.DataFrame) -> pd.DataFrame:
    """One row per map cell: ``map``, ``i``, ``j`` (indices into the levels), ``n`` seeds,
    ``diverged_fraction`` and the median ``rmse_after`` over the finished seeds."""
    rows = []
    for (name, cell), part in table.groupby(["case", "axis"], sort=False):
        i, j = (int(v) for v in str(cell).split(","))
        ok = part["status"] == "ok"
        finished = part.loc[ok, TRACKING].to_numpy(dtype=float)
        finished = finished[np.isfinite(finished)]
        rows.append(
            {
                "map": name,
                "i": i,
                "j": j,
                "n": len(part),
                "diverged_fraction": float((~ok).mean()),
                TRACKING: float(np.median(finished)) if finished.size else np.nan,
            }
        )
    return pd.DataFrame(rows)


def _grid(c: pd.DataFrame, column: str, nx: int, ny: int) -> np.ndarray:
    """``column`` of one map's cells as an (ny, nx) array (row j = y level j), NaN where
    absent."""
    grid = np.full((ny, nx), np.nan)
    grid[c["j"].to_numpy(), c["i"].to_numpy()] = c[column].to_numpy(dtype=float)
    return grid


def _g(v: float) -> str:
    return "—" if not np.isfinite(v) else f"{v:.3g}"


def _tick(v) -> str:
    if isinstance(v, list):
        return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
    return f"{v:.3g}"


def stability_figure(table: pd.DataFrame, maps: dict, title: str):
    """Two heat maps per map, side by side: the divergence fraction (0 … 1, one colour scale
    for every map) and the median RMSE after the transient (log scale; a cell where every
    seed diverged is hatched grey and marked ×). Each cell shows its value."""
    from matplotlib.colors import LogNorm, Normalize

    from aofstsm.plotting.draw import new_figure, paper_style

    c = cells(table)
    names = list(maps)
    with paper_style():
        fig, axes = new_figure(len(names), 2, width="two", row_height=3.0)
        for r, name in enumerate(names):
            spec = maps[name]
            part = c[c["map"] == name]
            xs = _values(spec["x"], "x")
            ys = _values(spec["y"], "y")
            div = _grid(part, "diverged_fraction", len(xs), len(ys))
            rmse = _grid(part, TRACKING, len(xs), len(ys))
            finite = rmse[np.isfinite(rmse) & (rmse > 0)]
            panels = (
                (div, Normalize(0.0, 1.0), "Reds", "diverged fraction", "{:.2g}"),
                (
                    rmse,
                    LogNorm(finite.min(), finite.max()) if finite.size else Normalize(0, 1),
                    "viridis",
                    "median RMSE after the transient [rad]",
                    "{:.1e}",  # two digits: the text fits its cell; the colour bar resolves more
                ),
            )
            for col, (grid, norm, cmap, what, fmt) in enumerate(panels):
                ax = axes[r, col]
                ax.grid(False)  # the house style's grid would cut through the cells
                ax.set_facecolor("0.85")  # a cell with no value (all seeds diverged)
                image = ax.imshow(
                    np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=norm
                )
                fig.colorbar(image, ax=ax, label=what, shrink=0.9)
                for (j, i), v in np.ndenumerate(grid):
                    if np.isfinite(v):
                        # Light text on the dark end of the map, dark on the light end.
                        dark = norm(v) > 0.6 if cmap == "Reds" else norm(v) < 0.4
                        text = fmt.format(v).replace("e-0", "e-")
                        color = "w" if dark else "k"
                    else:
                        text, color = "×", "k"
                    ax.text(i, j, text, ha="center", va="center", fontsize=4.5, color=color)
                ax.set_xticks(range(len(xs)), [_tick(v) for v in xs], rotation=45, ha="right")
                ax.set_yticks(range(len(ys)), [_tick(v) for v in ys])
                ax.set_xlabel(spec["x"].get("label", spec["x"]["key"]))
                ax.set_ylabel(spec["y"].get("label", spec["y"]["key"]))
                ax.set_title(f"{spec.get('label', name)}\n{what}")
        seeds = int(c["n"].max()) if len(c) else 0
        fig.suptitle(f"{title}\n(each cell: {seeds} noise seeds; × : every seed diverged)")
    return fig


def stability(table: pd.DataFrame, maps: dict, path: Path, title: str) -> list[Path]:
    """The stability maps (:func:`stability_figure`) as PNG + PDF."""
    from aofstsm.plotting.draw import save_figure

    return save_figure(stability_figure(table, maps, title), path)


def markdown(table: pd.DataFrame, maps: dict) -> str:
    """The report's section: per map, the divergence fraction over the grid (rows: y levels,
    columns: x levels) and the median RMSE after the transient."""
    c = cells(table)
    if c.empty:
        return "(not run)\n"
    out = []
    for name, spec in maps.items():
        part = c[c["map"] == name]
        xs, ys = _values(spec["x"], "x"), _values(spec["y"], "y")
        n = int(part["n"].max()) if len(part) else 0
        div = _grid(part, "diverged_fraction", len(xs), len(ys))
        rmse = _grid(part, TRACKING, len(xs), len(ys))
        kx, ky = spec["x"]["key"], spec["y"]["key"]
        lost = float(np.nanmean(div)) if div.size else np.nan
        out.append(
            f"**{spec.get('label', name)}** ({len(xs)} × {len(ys)} cells, {n} noise seeds "
            f"each; {100 * lost:.0f} % of all runs diverged). Each cell: diverged fraction / "
            f"median `{TRACKING}` [rad] of the finished seeds (— where all diverged).\n"
        )
        head = [f"{ky} \\ {kx}", *(_tick(v) for v in xs)]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "---|" * len(head))
        for j, y in enumerate(ys):
            row = [f"{div[j, i]:.2g} / {_g(rmse[j, i])}" for i in range(len(xs))]
            out.append("| " + " | ".join([_tick(y), *row]) + " |")
        out.append("")
    return "\n".join(out) + "\n"
